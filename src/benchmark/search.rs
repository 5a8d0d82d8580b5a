//! The controllers the benchmark compares, and the one tuner both
//! structures get for this plant: a seeded random search (log-uniform over
//! each gain's range, the starting gains as the first candidate) on one
//! cost over the benchmark's own figures at nominal inertia (station RMS,
//! bounce-back, 30 deg step overshoot and settling, effort RMS and total
//! variation), each candidate
//! flown through the daemon as the benchmark flies it. The same search,
//! budget and cost tune the paper's PI and ArduSub's cascade, so the rows
//! compare structures, not tuning effort.
//!
//! In: settings and a model. Out: the [`Controller`]s, in table order.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::scenarios::{Case, STATION_FROM_S};
use super::{fly, parallel, BenchError, Controller, Settings};
use crate::control::ardusub_yaw::{YawConfig, PWM_PER_UNIT};
use crate::model::plants::Model;
use crate::scenario::criteria;

/// The robust tuner's gains (`rovpilot tune --method robust
/// --plant tf|armax`, docs/design.md): kp, ki.
pub fn robust_gains(model: &Model) -> Option<(f32, f32)> {
    match model {
        Model::Tf => Some((96.70, 24.52)),
        Model::Armax => Some((64.05, 17.25)),
        _ => None,
    }
}

/// The paper's PI with its commanded heading shaped by `input_tc_s`
/// (YAW_INPUT_TC; 0: the paper's loop).
pub fn pi(name: &str, kp: f32, ki: f32, input_tc_s: f32) -> Controller {
    Controller {
        name: name.to_string(),
        kp,
        ki,
        params: vec![
            ("YAW_CTRL".into(), 0.0),
            ("YAW_INPUT_TC".into(), input_tc_s),
        ],
    }
}

/// The vehicle's default shaping of a commanded heading, s (YAW_INPUT_TC).
pub fn default_input_tc_s() -> f32 {
    crate::params::Param::YAW_INPUT_TC.def().default
}

/// ArduSub's cascade with these gains (filters, shaping: Sub defaults).
pub fn cascade(
    name: &str,
    ang_p: f32,
    rate_p_pwm: f32,
    rate_i_pwm: f32,
    imax_pwm: f32,
    flte_hz: f32,
) -> Controller {
    Controller {
        name: name.to_string(),
        kp: 260.0,
        ki: 70.0,
        params: vec![
            ("YAW_CTRL".into(), 1.0),
            ("ATC_ANG_YAW_P".into(), ang_p),
            ("ATC_RAT_YAW_P".into(), rate_p_pwm),
            ("ATC_RAT_YAW_I".into(), rate_i_pwm),
            ("ATC_RAT_YAW_IMAX".into(), imax_pwm),
            ("ATC_RAT_YAW_FLTE".into(), flte_hz),
        ],
    }
}

/// ArduSub's Sub defaults, the rate gains scaled by [`PWM_PER_UNIT`].
pub fn cascade_sub_defaults() -> Controller {
    let d = YawConfig::sub_defaults();
    cascade(
        "ArduSub Sub defaults",
        d.ang_p,
        d.rate_p_pwm,
        d.rate_i_pwm,
        d.imax_pwm,
        d.flte_hz,
    )
}

/// Station-keeping effort of a controller: RMS and total variation of the
/// yaw command, PWM.
#[derive(Debug, Clone, Copy)]
pub struct Effort {
    pub rms_pwm: f64,
    pub tv_pwm: f64,
}

/// The benchmark's settings with the search's shorter station case (40 s).
fn short(set: &Settings) -> Settings {
    Settings {
        station_s: 40.0,
        ..set.clone()
    }
}

/// A station run's heading error RMS (deg) and effort.
fn station_figures(samples: &[crate::scenario::report::Sample]) -> Option<(f64, Effort)> {
    let w = |n: &str| criteria::window(samples, STATION_FROM_S, f64::INFINITY, n);
    Some((
        w("heading_rms_deg")?,
        Effort {
            rms_pwm: w("effort_rms_pwm")?,
            tv_pwm: w("effort_tv_pwm")?,
        },
    ))
}

/// The station-keeping effort of `c` on `model` at nominal inertia, as the
/// search measures it (the cap of the effort-matched searches).
fn station_effort(
    set: &Settings,
    model: &Model,
    c: &Controller,
    dir: &std::path::Path,
) -> Option<Effort> {
    let scn = Case::Station.scenario(&short(set), model.clone(), 1.0, c);
    let (_, samples) = fly(&scn, &dir.join("effort")).ok()?;
    station_figures(&samples).map(|(_, e)| e)
}

/// The tuner's cost of `c` on `model` at nominal inertia; with `cap`, a
/// candidate using more station-keeping effort (RMS or total variation)
/// than the cap is out.
fn cost(
    set: &Settings,
    model: &Model,
    c: &Controller,
    cap: Option<Effort>,
    dir: &std::path::Path,
) -> f64 {
    let short = short(set);
    let mut j = 0.0;
    for case in [Case::Station, Case::Step30, Case::Bounce] {
        let scn = case.scenario(&short, model.clone(), 1.0, c);
        let Ok((rep, samples)) = fly(&scn, &dir.join(case.name())) else {
            return 1e6;
        };
        j += match case {
            // Effort counts as its RMS and its total variation (the
            // twitching on sensor noise pilots hear and thrusters wear on).
            Case::Station => match station_figures(&samples) {
                Some((_, e))
                    if cap.is_some_and(|c| e.rms_pwm > c.rms_pwm || e.tv_pwm > c.tv_pwm) =>
                {
                    return 1e6;
                }
                Some((r, e)) => r + e.rms_pwm / 50.0 + e.tv_pwm / 500.0,
                None => return 1e6,
            },
            Case::Step30 => match rep.steps.first() {
                Some(s) if s.metrics.ts2_s.is_finite() => {
                    0.05 * s.metrics.overshoot_pct + 0.2 * s.metrics.ts2_s
                }
                _ => return 1e6,
            },
            _ => match criteria::releases(&samples).first() {
                Some(r) => r.bounce_back_deg + 0.2 * r.release_settle_s,
                None => return 1e6,
            },
        };
    }
    if j.is_finite() {
        j
    } else {
        1e6
    }
}

/// Log-uniform within `lo..hi`.
fn log_uniform(rng: &mut ChaCha8Rng, lo: f32, hi: f32) -> f32 {
    (lo.ln() + rng.random::<f32>() * (hi.ln() - lo.ln())).exp()
}

/// The best of `n` candidates (the first is `start`), by [`cost`]; `None`
/// when none had a finite cost (with a cap: none within it).
fn search(
    set: &Settings,
    model: &Model,
    tag: &str,
    cap: Option<Effort>,
    start: Controller,
    sample: impl Fn(&mut ChaCha8Rng) -> Controller,
) -> Option<Controller> {
    let mut rng = ChaCha8Rng::seed_from_u64(set.seed ^ 0x5eed);
    let mut cands = vec![start];
    for _ in 1..set.tune_candidates {
        cands.push(sample(&mut rng));
    }
    let costs = parallel(&cands, set, &format!("search {tag}"), |i, c| {
        cost(
            set,
            model,
            c,
            cap,
            &set.work_dir.join(format!("tune-{tag}-{i}")),
        )
    });
    let best = (0..cands.len())
        .filter(|&i| costs[i] < 1e6)
        .min_by(|&a, &b| costs[a].total_cmp(&costs[b]))?;
    Some(cands.swap_remove(best))
}

/// The controllers of the table for `model`: the paper's PI 260/70 as the
/// paper flies it, the vehicle's default (the same PI with its commanded
/// heading shaped, YAW_INPUT_TC), the robust tuner's PI, ArduSub's cascade
/// with the Sub defaults scaled, and each structure tuned by the same
/// search twice: free, and at no more station-keeping effort than the
/// paper's PI 260/70 (the "at no more effort"). The searched PI
/// keeps the default's shaping, as the searched cascade keeps ArduSub's.
pub fn controllers(
    set: &Settings,
    model: Model,
) -> Result<(Vec<Controller>, Vec<String>), BenchError> {
    let tc = default_input_tc_s();
    let paper = pi("PI 260/70 (paper GA)", 260.0, 70.0, 0.0);
    let default = pi(
        &format!("PI 260/70, input TC {tc} s (default)"),
        260.0,
        70.0,
        tc,
    );
    let mut out = vec![paper.clone(), default];
    let mut notes = Vec::new();
    if let Some((kp, ki)) = robust_gains(&model) {
        out.push(pi(&format!("PI {kp}/{ki} (robust)"), kp, ki, 0.0));
    }
    out.push(cascade_sub_defaults());
    if set.tune_candidates == 0 {
        return Ok((out, notes));
    }
    let cap = station_effort(set, &model, &paper, &set.work_dir.join("tune-cap"));
    for (tag, cap, label) in [
        ("", None, "searched"),
        ("-capped", cap, "searched, effort <= paper's"),
    ] {
        let n = set.tune_candidates;
        let none = |what: &str| {
            let c = cap.unwrap_or(Effort {
                rms_pwm: f64::NAN,
                tv_pwm: f64::NAN,
            });
            format!(
                "{}: no {what} of {n} candidates kept station at or under the paper PI's effort \
                 (RMS {:.1} PWM, total variation {:.0} PWM over {STATION_FROM_S}..40 s)",
                super::model_name(&model),
                c.rms_pwm,
                c.tv_pwm
            )
        };
        let t = search(
            set,
            &model,
            &format!("pi{tag}"),
            cap,
            pi("", 260.0, 70.0, tc),
            |r| {
                pi(
                    "",
                    log_uniform(r, 50.0, 1500.0),
                    log_uniform(r, 5.0, 600.0),
                    tc,
                )
            },
        );
        match t {
            Some(t) => out.push(pi(
                &format!("PI {:.0}/{:.0}, input TC {tc} s ({label})", t.kp, t.ki),
                t.kp,
                t.ki,
                tc,
            )),
            None => notes.push(none("PI")),
        }
        let d = YawConfig::sub_defaults();
        let start = cascade(
            "",
            d.ang_p,
            d.rate_p_pwm,
            d.rate_i_pwm,
            d.imax_pwm,
            d.flte_hz,
        );
        let t = search(set, &model, &format!("ardusub{tag}"), cap, start, |r| {
            cascade(
                "",
                log_uniform(r, 0.5, 12.0),
                log_uniform(r, 20.0, 2000.0),
                log_uniform(r, 2.0, 5000.0),
                log_uniform(r, 0.05, 1.0) * PWM_PER_UNIT,
                log_uniform(r, 0.3, 20.0),
            )
        });
        let Some(t) = t else {
            notes.push(none("cascade"));
            continue;
        };
        let g = |n: &str| {
            t.params
                .iter()
                .find(|(k, _)| k == n)
                .map_or(0.0, |(_, v)| *v)
        };
        out.push(cascade(
            &format!(
                "ArduSub P{:.2} rate {:.0}/{:.0}/{:.0} FLTE {:.1} ({label})",
                g("ATC_ANG_YAW_P"),
                g("ATC_RAT_YAW_P"),
                g("ATC_RAT_YAW_I"),
                g("ATC_RAT_YAW_IMAX"),
                g("ATC_RAT_YAW_FLTE"),
            ),
            g("ATC_ANG_YAW_P"),
            g("ATC_RAT_YAW_P"),
            g("ATC_RAT_YAW_I"),
            g("ATC_RAT_YAW_IMAX"),
            g("ATC_RAT_YAW_FLTE"),
        ));
    }
    Ok((out, notes))
}
