//! The depth benchmark through the whole daemon (`rovpilot analyze depth
//! --daemon`): the offline benchmark's flights ([`crate::control::depth_sim`])
//! as a scenario in lock-step SITL, so every part the vehicle has is in the
//! loop (the board's pressure sensor and accelerometer with their noise, the
//! estimator, ALT_HOLD with the pilot's stick, the mixer, the board link):
//! a 10 s dive at full stick and its release (overrun, bounce back), then
//! holds of 30 s after a +1 N and (back at the trim for 30 s between) a
//! -1 N step of buoyancy from the trim,
//! the largest error of the reported depth, and the vertical thruster's
//! effort (RMS and total variation over the holds).
//!
//! In: the depth laws to fly (the cascade's gains, or the LQI's), a seed, a folder for the runs. Out: one
//! [`DepthRow`] per controller. Deterministic: a run depends only on its
//! scenario and seed.

use std::path::Path;

use super::{fly, BenchError};
use crate::control::depth_sim::{DepthFigures, Law};
use crate::model::heave::TRIM_BUOYANCY_N;
use crate::scenario::report::Sample;
use crate::scenario::Scenario;

/// The scenario's times, s.
const DIVE_AT_S: f64 = 20.0;
const RELEASE_AT_S: f64 = 30.0;
const UP_STEP_AT_S: f64 = 50.0;
const BACK_AT_S: f64 = 80.0;
const DOWN_STEP_AT_S: f64 = 110.0;
const END_S: f64 = 140.0;

/// What one controller did: the offline benchmark's figures.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DepthRow {
    pub name: String,
    #[serde(flatten)]
    pub figures: DepthFigures,
}

/// The parameters that select and tune `law`.
pub(crate) fn law_params(law: &Law) -> String {
    match law {
        Law::Psc(g) => format!(
            "param DEPTH_CTRL 0\nparam PSC_POSZ_P {}\nparam PSC_VELZ_P {}\nparam PSC_ACCZ_P {}\n\
             param PSC_ACCZ_I {}\nparam PSC_ACCZ_D {}\nparam PSC_ACCZ_IMAX {}\nparam PSC_ACCZ_FLTE {}\n",
            g.pos_p, g.vel_p, g.acc_p, g.acc_i, g.acc_d, g.acc_imax, g.acc_filt_hz
        ),
        Law::Lqi(k) => format!(
            "param DEPTH_CTRL 1\nparam DEPTH_LQI_P {}\nparam DEPTH_LQI_D {}\nparam DEPTH_LQI_I {}\n",
            k.pos_pwm_m, k.vel_pwm_m_s, k.int_pwm_m_s
        ),
    }
}

/// The scenario for `law`.
pub fn scenario_text(law: &Law, seed: u64) -> String {
    format!(
        "# The depth benchmark through the daemon (src/benchmark/depth.rs)\n\
         plant first-principles\nseed {seed}\nduration {END_S}\n{}\
         at 1 mode ALT_HOLD\n\
         at {DIVE_AT_S} throttle -1\nat {RELEASE_AT_S} throttle 0\n\
         at {UP_STEP_AT_S} buoyancy {}\nat {BACK_AT_S} buoyancy {TRIM_BUOYANCY_N}\n\
         at {DOWN_STEP_AT_S} buoyancy {}\n\
         # Asks for the reported depth at every sample.\n\
         check depth_error_m < 100\n",
        law_params(law),
        TRIM_BUOYANCY_N + 1.0,
        TRIM_BUOYANCY_N - 1.0,
    )
}

/// The figures of a run's samples.
pub fn figures(name: &str, s: &[Sample]) -> DepthRow {
    let at = |t: f64| s.iter().find(|x| x.t_s >= t);
    let span = |a: f64, b: f64| s.iter().filter(move |x| x.t_s >= a && x.t_s < b);
    let released = at(RELEASE_AT_S).map_or(0.0, |x| x.depth_m);
    let deepest = span(RELEASE_AT_S, UP_STEP_AT_S)
        .map(|x| x.depth_m)
        .fold(released, f64::max);
    let last = s
        .iter()
        .rfind(|x| x.t_s >= RELEASE_AT_S && x.t_s < UP_STEP_AT_S)
        .map_or(released, |x| x.depth_m);
    let mut hold_dev_m: f64 = 0.0;
    let holds = [(UP_STEP_AT_S, BACK_AT_S), (DOWN_STEP_AT_S, END_S)];
    for (a, b) in holds {
        let held = at(a).map_or(0.0, |x| x.depth_m);
        for x in span(a, b) {
            hold_dev_m = hold_dev_m.max((x.depth_m - held).abs());
        }
    }
    let est_err_m = span(2.0, END_S)
        .filter_map(|x| x.depth_est_m.map(|e| (e - x.depth_m).abs()))
        .fold(0.0, f64::max);
    let (mut sum2, mut n, mut tv) = (0.0, 0usize, 0.0);
    for (a, b) in holds {
        let u: Vec<f64> = span(a, b).map(|x| x.pulses[2] as f64 - 1500.0).collect();
        sum2 += u.iter().map(|v| v * v).sum::<f64>();
        n += u.len();
        tv += u.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>();
    }
    let rms = (sum2 / n.max(1) as f64).sqrt();
    DepthRow {
        name: name.to_string(),
        figures: DepthFigures {
            overrun_m: deepest - released,
            bounce_m: deepest - last,
            hold_dev_m,
            est_err_m,
            effort_rms_pwm: rms,
            effort_tv_pwm: tv,
        },
    }
}

/// Flies each `(name, gains)` through the daemon, one after another.
pub fn run_all(
    controllers: &[(String, Law)],
    seed: u64,
    work_dir: &Path,
) -> Result<Vec<DepthRow>, BenchError> {
    fly_laws(
        controllers,
        seed,
        work_dir,
        "depth benchmark",
        scenario_text,
        figures,
    )
}

/// Flies the scenario `text` makes of each `(name, law)` through the
/// daemon, one after another, in `work_dir`, and measures each run's
/// samples with `measure`: what the depth benchmarks share.
pub(crate) fn fly_laws<R>(
    laws: &[(String, Law)],
    seed: u64,
    work_dir: &Path,
    what: &str,
    text: fn(&Law, u64) -> String,
    measure: fn(&str, &[Sample]) -> R,
) -> Result<Vec<R>, BenchError> {
    laws.iter()
        .enumerate()
        .map(|(i, (name, law))| {
            let fail = |err: String| BenchError::Run {
                case: name.clone(),
                err,
            };
            let scn = Scenario::parse(&text(law, seed), what).map_err(|e| fail(e.to_string()))?;
            let dir = work_dir.join(format!("{}-{i}", what.replace(' ', "-")));
            let (_, samples) = fly(&scn, &dir).map_err(fail)?;
            Ok(measure(name, &samples))
        })
        .collect()
}
