//! The coupled benchmark through the whole daemon (`rovpilot analyze depth
//! --coupled`): the axes flown at once in ALT_HOLD, as a pilot flies them,
//! to see what one axis costs another. On the trim after a short dive:
//! surge steps at full forward and full reverse stick (`JS_GAIN_DEFAULT`
//! 1: the rear thrusters' whole span) with the heading held
//! (heading and depth error while the rear thrusters, which also steer,
//! push the vehicle), then yaw turns at half stick with the surge stick
//! centred (depth error while they turn it).
//!
//! The independent loops (the heading PI and ArduSub's depth cascade,
//! `DEPTH_CTRL 0`) against the stacked LQI's depth row (`DEPTH_CTRL 1`),
//! the MIMO design that is flyable here (on the paper's models its gain is
//! block diagonal: `tune::mimo`). The mixer shares the rear thrusters'
//! limits yaw first in both.
//!
//! In: the depth laws to fly, a seed, a folder for the runs. Out: one
//! [`CoupledRow`] per law. Deterministic: a run depends only on its
//! scenario and seed.

use std::path::Path;

use super::depth::{fly_laws, law_params};
use super::BenchError;
use crate::control::depth_sim::Law;
use crate::scenario::report::Sample;

/// The scenario's times, s.
const SURGE_AT_S: f64 = 35.0;
const TURNS_AT_S: f64 = 95.0;
const END_S: f64 = 150.0;

/// What the axes cost each other under one law.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CoupledRow {
    pub name: String,
    /// Largest heading change from where it was held, during the surge
    /// steps, deg; and its RMS.
    pub surge_heading_max_deg: f64,
    pub surge_heading_rms_deg: f64,
    /// The rear thrusters' largest offset during the surge steps, us (400
    /// is full: the steps drive them into their limits).
    pub surge_rear_peak_pwm: f64,
    /// Largest true depth change during the surge steps, m.
    pub surge_depth_max_m: f64,
    /// How far the yaw turns turned the vehicle, deg (largest heading
    /// change from where they began).
    pub turns_yaw_deg: f64,
    /// Largest true depth change during the yaw turns, m.
    pub turns_depth_max_m: f64,
    /// Total variation of the rear thrusters' pulses (summed) and of the
    /// vertical one, from the surge steps to the end, us.
    pub rear_tv_pwm: f64,
    pub vertical_tv_pwm: f64,
}

/// The scenario for `law`.
pub fn scenario_text(law: &Law, seed: u64) -> String {
    format!(
        "# The coupled benchmark through the daemon (src/benchmark/coupled.rs)\n\
         plant first-principles\nseed {seed}\nduration {END_S}\n{}\
         # Full stick is the thrusters' full span, so the surge steps saturate them.\n\
         param JS_GAIN_DEFAULT 1\n\
         at 1 mode ALT_HOLD\nat 5 throttle -1\nat 15 throttle 0\n\
         at {SURGE_AT_S} forward 1\nat 50 forward 0\nat 65 forward -1\nat 80 forward 0\n\
         at {TURNS_AT_S} stick 0.5\nat 105 stick 0\nat 120 stick -0.5\nat 130 stick 0\n\
         # Asks for the reported depth at every sample.\n\
         check depth_error_m < 100\n",
        law_params(law),
    )
}

/// The figures of a run's samples.
pub fn figures(name: &str, s: &[Sample]) -> CoupledRow {
    let span = |a: f64, b: f64| s.iter().filter(move |x| x.t_s >= a && x.t_s < b);
    let first = |a: f64| s.iter().find(|x| x.t_s >= a);
    let (yaw0, depth0) = first(SURGE_AT_S).map_or((0.0, 0.0), |x| (x.yaw_rad, x.depth_m));
    let (mut max_deg, mut sum2, mut n, mut surge_depth) = (0.0f64, 0.0, 0usize, 0.0f64);
    for x in span(SURGE_AT_S, TURNS_AT_S) {
        let e = (x.yaw_rad - yaw0).to_degrees();
        max_deg = max_deg.max(e.abs());
        sum2 += e * e;
        n += 1;
        surge_depth = surge_depth.max((x.depth_m - depth0).abs());
    }
    let rear_peak = span(SURGE_AT_S, TURNS_AT_S)
        .flat_map(|x| [x.pulses[0], x.pulses[1]])
        .map(|p| (p as f64 - 1500.0).abs())
        .fold(0.0, f64::max);
    let (yaw1, depth1) = first(TURNS_AT_S).map_or((0.0, 0.0), |x| (x.yaw_rad, x.depth_m));
    let turns_yaw = span(TURNS_AT_S, END_S)
        .map(|x| (x.yaw_rad - yaw1).to_degrees().abs())
        .fold(0.0, f64::max);
    let turns_depth = span(TURNS_AT_S, END_S)
        .map(|x| (x.depth_m - depth1).abs())
        .fold(0.0, f64::max);
    let window: Vec<&Sample> = span(SURGE_AT_S, END_S).collect();
    let tv = |ch: &[usize]| -> f64 {
        window
            .windows(2)
            .map(|w| {
                ch.iter()
                    .map(|&c| (w[1].pulses[c] as f64 - w[0].pulses[c] as f64).abs())
                    .sum::<f64>()
            })
            .sum()
    };
    CoupledRow {
        name: name.to_string(),
        surge_heading_max_deg: max_deg,
        surge_heading_rms_deg: (sum2 / n.max(1) as f64).sqrt(),
        surge_rear_peak_pwm: rear_peak,
        surge_depth_max_m: surge_depth,
        turns_yaw_deg: turns_yaw,
        turns_depth_max_m: turns_depth,
        rear_tv_pwm: tv(&[0, 1]),
        vertical_tv_pwm: tv(&[2]),
    }
}

/// Flies each `(name, law)` through the daemon, one after another.
pub fn run_all(
    laws: &[(String, Law)],
    seed: u64,
    work_dir: &Path,
) -> Result<Vec<CoupledRow>, BenchError> {
    fly_laws(
        laws,
        seed,
        work_dir,
        "coupled benchmark",
        scenario_text,
        figures,
    )
}
