//! `rovpilot tune --method robust` as a script sees it: its JSON (feasible,
//! the margins met, violations, per-inertia figures), its margins checked by
//! an independent computation of the loop as it runs at 50 Hz (a dense
//! frequency sweep of C(z) G(z) on the unit circle, the plant's hold
//! discretised here in closed form from its poles and residues, not by
//! `margins.rs`'s matrix exponential), and its gains flown through the
//! daemon in lock-step (a 0.5 rad GUIDED step within 5 % of `rovpilot
//! analyze`).

mod common;

use serde_json::Value;

use common::rovpilot;

fn json(args: &[&str], dir: &std::path::Path) -> Value {
    let o = rovpilot(args, dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

/// Equation 18 and equation 20 (numerator, denominator, highest power first).
fn plant(name: &str) -> (Vec<f64>, Vec<f64>) {
    match name {
        "tf" => (vec![0.01394], vec![1.0, 2.08, 0.4681]),
        _ => (vec![6.653e-5, 0.01068], vec![1.0, 1.563, 0.3512]),
    }
}

/// A complex number, as (re, im): the test's own arithmetic.
type C = (f64, f64);

fn mul(a: C, b: C) -> C {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

fn div(a: C, b: C) -> C {
    let d = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
}

/// `p(x)` for real coefficients, highest power first.
fn eval_real(p: &[f64], x: f64) -> f64 {
    p.iter().fold(0.0, |acc, c| acc * x + c)
}

/// The loop as it runs at 50 Hz, computed here without the daemon's
/// matrix exponential: the plant's poles (it is second order, with real
/// distinct poles at every inertia) and residues, each held by the
/// zero-order hold over `dt` in closed form, `r/p (e^pT - 1)/(z - e^pT)`,
/// and the PI as `control::Pi` steps it, `kp + ki T z/(z - 1)`.
fn sampled_loop(kp: f64, ki: f64, num: &[f64], den: &[f64], dt: f64) -> impl Fn(f64) -> C {
    let (a, b, c) = (den[0], den[1], den[2]);
    let disc = (b * b - 4.0 * a * c).sqrt();
    let poles = [(-b + disc) / (2.0 * a), (-b - disc) / (2.0 * a)];
    // Residue of N/D at p: N(p) / D'(p).
    let terms: Vec<(f64, f64)> = poles
        .iter()
        .map(|&p| {
            let r = eval_real(num, p) / (2.0 * a * p + b);
            (r / p * ((p * dt).exp() - 1.0), (p * dt).exp())
        })
        .collect();
    let (kp, ki) = (kp, ki);
    move |w: f64| {
        let z = ((w * dt).cos(), (w * dt).sin());
        let g = terms.iter().fold((0.0, 0.0), |acc, &(k, e)| {
            let t = div((k, 0.0), (z.0 - e, z.1));
            (acc.0 + t.0, acc.1 + t.1)
        });
        let ci = mul(div(z, (z.0 - 1.0, z.1)), (ki * dt, 0.0));
        mul((kp + ci.0, ci.1), g)
    }
}

/// Phase margin (deg) and gain margin (dB, `None`: infinite) of the loop
/// `l`, from a dense log sweep up to `w_max` with linear interpolation
/// between samples.
fn sweep_margins(l: impl Fn(f64) -> C, w_max: f64) -> (f64, Option<f64>) {
    let n = 400_000;
    let span = w_max.log10() + 4.0;
    let (mut pm, mut gm) = (None, None);
    let mut prev: Option<(f64, f64, f64)> = None; // (|L|, unwrapped phase deg, w)
    for k in 0..=n {
        let w = 10f64.powf(-4.0 + span * k as f64 / n as f64);
        let (re, im) = l(w);
        let mag = (re * re + im * im).sqrt();
        let mut ph = im.atan2(re).to_degrees();
        if let Some((_, q, _)) = prev {
            ph += 360.0 * ((q - ph) / 360.0).round();
        }
        if let Some((m0, p0, _)) = prev {
            if pm.is_none() && (m0 - 1.0) * (mag - 1.0) <= 0.0 && m0 != mag {
                let f = (m0 - 1.0) / (m0 - mag);
                pm = Some(180.0 + p0 + f * (ph - p0));
            }
            if gm.is_none() && (p0 + 180.0) * (ph + 180.0) <= 0.0 && p0 != ph {
                let f = (p0 + 180.0) / (p0 - ph);
                gm = Some(-20.0 * (m0 + f * (mag - m0)).log10());
            }
        }
        prev = Some((mag, ph, w));
    }
    (pm.expect("|L| crosses 1"), gm)
}

#[test]
fn robust_gains_margins_agree_with_an_independent_sweep_and_fly_through_the_daemon() {
    let dir = common::temp_dir("tune-robust");
    for name in ["tf", "armax"] {
        let v = json(
            &["tune", "--method", "robust", "--plant", name, "--json"],
            &dir,
        );
        assert_eq!(v["method"], "robust");
        let (kp, ki) = (v["kp"].as_f64().unwrap(), v["ki"].as_f64().unwrap());
        let feasible = v["feasible"].as_bool().unwrap();
        let violations = v["violations"].as_array().unwrap();
        assert_eq!(feasible, violations.is_empty(), "{name}: {v}");
        for x in violations {
            assert!(
                x["requirement"].is_string() && x["inertia_scale"].is_f64(),
                "{x}"
            );
        }
        let points = v["inertia"].as_array().unwrap();
        let scales: Vec<f64> = points
            .iter()
            .map(|p| p["inertia_scale"].as_f64().unwrap())
            .collect();
        assert_eq!(scales, [0.5, 0.75, 1.0, 1.25, 1.5]);
        let (num, den) = plant(name);
        for p in points {
            let k = p["inertia_scale"].as_f64().unwrap();
            let mut d = den.clone();
            d[0] *= k;
            let dt = v["sample_period_s"].as_f64().unwrap();
            assert_eq!(dt, 0.02, "the board's 50 Hz");
            let nyquist = std::f64::consts::PI / dt * (1.0 - 1e-6);
            let (pm, gm) = sweep_margins(sampled_loop(kp, ki, &num, &d, dt), nyquist);
            let got_pm = p["phase_margin_deg"].as_f64().unwrap();
            assert!(
                (got_pm - pm).abs() < 0.05,
                "{name} x{k}: PM {got_pm} vs sweep {pm}"
            );
            match (p["gain_margin_db"].as_f64(), gm) {
                (None, None) => {}
                (Some(a), Some(b)) => assert!((a - b).abs() < 0.05, "{name} x{k}: GM {a} vs {b}"),
                other => panic!("{name} x{k}: GM {other:?}"),
            }
            // The margins are hard: met at every inertia, as the sweep sees.
            assert!(pm >= 60.0 - 0.05, "{name} x{k}: PM {pm}");
            assert!(gm.is_none_or(|g| g >= 10.0), "{name} x{k}: GM {gm:?}");
            eprintln!(
                "{name} x{k}: kp {kp:.2} ki {ki:.2}: sampled PM {pm:.1} deg (tuner {got_pm:.1}), GM {}",
                gm.map_or("inf".into(), |g| format!("{g:.1} dB"))
            );
        }
        assert_eq!(v["margins_met"], true, "{name}: {v}");
        // What is missed is a time requirement, named with its shortfall.
        for x in violations {
            let r = x["requirement"].as_str().unwrap();
            assert!(
                ["overshoot_pct", "settling2_s", "peak_s"].contains(&r),
                "{x}"
            );
            assert!(x["by"].as_f64().unwrap() > 0.0, "{x}");
        }

        // Fly them: a 0.5 rad GUIDED step through the daemon, in lock-step,
        // as the tuner designed the loop (unshaped) and as the vehicle flies
        // it by default (shaped by YAW_INPUT_TC), each against `analyze`.
        let (kp_s, ki_s) = (format!("{kp:.3}"), format!("{ki:.3}"));
        for tc in ["0", "0.9"] {
            let file = dir.join(format!("robust-{name}-{tc}.scn"));
            std::fs::write(
            &file,
            format!(
                "plant {name}\nseed 1\ngains {kp_s} {ki_s}\nparam YAW_INPUT_TC {tc}\nduration 30\nat 0.5 mode GUIDED\nat 1 step 0.5\n"
            ),
        )
        .unwrap();
            let out = dir.join(format!("robust-{name}-{tc}-run"));
            let (f, o) = (file.display().to_string(), out.display().to_string());
            let run = json(
                &[
                    "--log-level",
                    "warn",
                    "sitl",
                    "--scenario",
                    &f,
                    "--out",
                    &o,
                    "--report",
                    "--json",
                ],
                &dir,
            );
            let sim = json(
                &[
                    "analyze",
                    "--plant",
                    name,
                    "--kp",
                    &kp_s,
                    "--ki",
                    &ki_s,
                    "--input-tc",
                    tc,
                    "--json",
                ],
                &dir,
            );
            let step = &run["steps"][0];
            // A shaped step has no peak to time; its rise and settling instead.
            let keys: &[&str] = if tc == "0" {
                &["tp_s", "overshoot_pct"]
            } else {
                &["rise_s", "ts5_s"]
            };
            for k in keys {
                let (got, want) = (step[k].as_f64().unwrap(), sim[k].as_f64().unwrap());
                assert!(
                    (got - want).abs() <= 0.05 * want.abs(),
                    "{name}, YAW_INPUT_TC {tc}: {k} flown {got} vs analyze {want}"
                );
            }
        }
    }
}
