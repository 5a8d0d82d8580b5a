//! `rovpilot tune --method robust` as a script sees it: its JSON (feasible,
//! violations, per-inertia figures), its margins checked by an independent
//! computation (a dense frequency sweep of C(jw) G(jw) evaluated here from
//! the plant's numerator and denominator, not `margins.rs`), and its gains
//! flown through the daemon in lock-step (a 0.5 rad GUIDED step within 5 %
//! of `rovpilot analyze`).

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

/// `p(jw)` by Horner, as (re, im).
fn eval(p: &[f64], w: f64) -> (f64, f64) {
    p.iter().fold((0.0, 0.0), |(re, im), c| {
        // (re + j im) (j w) + c
        (-im * w + c, re * w)
    })
}

/// Phase margin (deg) and gain margin (dB, `None`: infinite) of
/// `L(jw) = (kp jw + ki) / (jw) * b(jw) / a(jw)`, from a dense log sweep
/// with linear interpolation between samples.
fn sweep_margins(kp: f64, ki: f64, num: &[f64], den: &[f64]) -> (f64, Option<f64>) {
    let l = |w: f64| {
        let (br, bi) = eval(num, w);
        let (ar, ai) = eval(den, w);
        // (ki + j kp w) / (j w) = kp - j ki / w
        let (cr, ci) = (kp, -ki / w);
        let (nr, ni) = (cr * br - ci * bi, cr * bi + ci * br);
        let d = ar * ar + ai * ai;
        ((nr * ar + ni * ai) / d, (ni * ar - nr * ai) / d)
    };
    let n = 400_000;
    let (mut pm, mut gm) = (None, None);
    let mut prev: Option<(f64, f64, f64)> = None; // (|L|, unwrapped phase deg, w)
    for k in 0..=n {
        let w = 10f64.powf(-4.0 + 7.0 * k as f64 / n as f64);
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
            let (pm, gm) = sweep_margins(kp, ki, &num, &d);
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
            // A reported PM violation is the same shortfall the sweep sees.
            let missed = violations.iter().any(|x| {
                x["requirement"] == "phase_margin_deg" && x["inertia_scale"].as_f64() == Some(k)
            });
            assert_eq!(missed, pm < 60.0, "{name} x{k}: PM {pm}");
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
