//! The heading benchmark's figures as scenario criteria (pure): besides the
//! step figures of [`crate::control::metrics`], figures over a time window
//! the file names (station keeping, drift, effort) and figures of each yaw
//! stick release (bounce-back), so a user's SITL pipeline can pin them.
//!
//! In: a run's [`Sample`]s. Out: one value per window, or per release.
//!
//! The heading error is measured against the heading the vehicle was asked
//! to hold: the scenario's setpoint (which follows its steps), re-based after
//! each stick release to the heading the vehicle captured (found in the
//! samples by the vehicle's own rule: stopped, [`CAPTURE_RATE_RAD_S`] for
//! [`CAPTURE_QUIET_US`], at least [`RELATCH_DELAY_US`] after release).
//! Samples while the pilot steers, or before the capture, have no reference
//! and are left out of the heading figures.

use super::report::Sample;
use crate::vehicle::heading::{
    BRAKE_TIMEOUT_US, CAPTURE_QUIET_US, CAPTURE_RATE_RAD_S, RELATCH_DELAY_US,
};

/// What a metric is measured on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Each heading step commanded in the window.
    Step,
    /// The window as a whole.
    Window,
    /// Each yaw stick release in the window.
    Release,
}

/// Figures over the window.
pub const WINDOW_METRICS: &[&str] = &[
    "heading_rms_deg",
    "heading_p95_deg",
    "heading_max_deg",
    "drift_deg",
    "effort_rms_pwm",
    "effort_tv_pwm",
    "saturation_s",
    "depth_error_m",
    "depth_hold_m",
];

/// Figures of each stick release.
pub const RELEASE_METRICS: &[&str] = &["bounce_back_deg", "release_settle_s"];

/// A stick position beyond this steers (YAW_DZ's default).
pub const STICK_DEAD_ZONE: f64 = 0.05;

/// A differential command this close to THR_LIMIT (400) counts as saturated, PWM.
pub const SATURATED_PWM: f64 = 399.5;

/// Band of the release settling time around the heading finally held, deg.
pub const RELEASE_SETTLE_BAND_DEG: f64 = 1.0;

/// A release is measured for at most this long, s (and only until the
/// stick, the setpoint or the disturbance changes).
pub const RELEASE_HORIZON_S: f64 = 10.0;

/// One release's figures.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Release {
    /// When the stick returned to centre, s.
    pub t_s: f64,
    /// Largest heading reversal after the release: how far the heading came
    /// back from the furthest point it reached in the turn's direction, deg.
    pub bounce_back_deg: f64,
    /// Time from the release until the heading stays within
    /// [`RELEASE_SETTLE_BAND_DEG`] of the heading held at the end, s.
    pub release_settle_s: f64,
}

/// The heading each sample should have had (None while the pilot steers or
/// before a release's capture), rad.
pub fn reference(samples: &[Sample]) -> Vec<Option<f64>> {
    let mut offset = 0.0;
    let mut steering = false;
    let mut released: Option<f64> = None;
    let mut quiet_since: Option<f64> = None;
    let (delay, quiet, timeout) = (
        RELATCH_DELAY_US as f64 * 1e-6,
        CAPTURE_QUIET_US as f64 * 1e-6,
        BRAKE_TIMEOUT_US as f64 * 1e-6,
    );
    let mut out = Vec::with_capacity(samples.len());
    for (i, s) in samples.iter().enumerate() {
        if s.stick.abs() > STICK_DEAD_ZONE {
            steering = true;
            released = None;
            out.push(None);
            continue;
        }
        if steering {
            steering = false;
            released = Some(s.t_s);
            quiet_since = None;
        }
        if let Some(t0) = released {
            let rate = i
                .checked_sub(1)
                .map(|j| (s.yaw_rad - samples[j].yaw_rad) / (s.t_s - samples[j].t_s).max(1e-6))
                .unwrap_or(0.0);
            if rate.abs() < CAPTURE_RATE_RAD_S as f64 {
                quiet_since.get_or_insert(s.t_s);
            } else {
                quiet_since = None;
            }
            let stopped = quiet_since.is_some_and(|q| s.t_s - q >= quiet - 1e-9);
            if (s.t_s - t0 >= delay - 1e-9 && stopped) || s.t_s - t0 >= timeout {
                offset = s.yaw_rad - s.setpoint_rad;
                released = None;
            } else {
                out.push(None);
                continue;
            }
        }
        out.push(Some(s.setpoint_rad + offset));
    }
    out
}

/// `name` (one of [`WINDOW_METRICS`]) over the samples in `from_s..=to_s`;
/// None when the window holds too few samples (or, for the heading figures,
/// none with a reference).
pub fn window(samples: &[Sample], from_s: f64, to_s: f64, name: &str) -> Option<f64> {
    let refs = reference(samples);
    let idx: Vec<usize> = (0..samples.len())
        .filter(|&i| samples[i].t_s >= from_s && samples[i].t_s <= to_s)
        .collect();
    if idx.len() < 2 {
        return None;
    }
    let errs_deg: Vec<f64> = idx
        .iter()
        .filter_map(|&i| refs[i].map(|r| (samples[i].yaw_rad - r).to_degrees().abs()))
        .collect();
    let dt_s = |i: usize| samples.get(i + 1).map_or(0.0, |n| n.t_s - samples[i].t_s);
    let u: Vec<f64> = idx.iter().map(|&i| samples[i].u_pwm).collect();
    match name {
        "heading_rms_deg" | "heading_p95_deg" | "heading_max_deg" if errs_deg.is_empty() => None,
        "heading_rms_deg" => {
            Some((errs_deg.iter().map(|e| e * e).sum::<f64>() / errs_deg.len() as f64).sqrt())
        }
        "heading_p95_deg" => {
            let mut e = errs_deg;
            e.sort_by(f64::total_cmp);
            let k = ((0.95 * e.len() as f64).ceil() as usize).clamp(1, e.len()) - 1;
            Some(e[k])
        }
        "heading_max_deg" => Some(errs_deg.iter().fold(0.0, |m: f64, e| m.max(*e))),
        "drift_deg" => {
            let (a, b) = (samples[idx[0]].yaw_rad, samples[idx[idx.len() - 1]].yaw_rad);
            Some((b - a).to_degrees().abs())
        }
        "effort_rms_pwm" => Some((u.iter().map(|v| v * v).sum::<f64>() / u.len() as f64).sqrt()),
        "effort_tv_pwm" => Some(u.windows(2).map(|w| (w[1] - w[0]).abs()).sum()),
        "depth_error_m" => idx
            .iter()
            .filter_map(|&i| {
                samples[i]
                    .depth_est_m
                    .map(|e| (e - samples[i].depth_m).abs())
            })
            .reduce(f64::max),
        "depth_hold_m" => {
            let d0 = samples[idx[0]].depth_m;
            Some(
                idx.iter()
                    .map(|&i| (samples[i].depth_m - d0).abs())
                    .fold(0.0, f64::max),
            )
        }
        "saturation_s" => Some(
            idx.iter()
                .filter(|&&i| samples[i].u_pwm.abs() >= SATURATED_PWM)
                .map(|&i| dt_s(i))
                .sum(),
        ),
        _ => None,
    }
}

/// Every stick release in the samples, with its figures; a release is
/// measured until the stick, the setpoint or the disturbance changes, for at
/// most [`RELEASE_HORIZON_S`].
pub fn releases(samples: &[Sample]) -> Vec<Release> {
    let mut out = Vec::new();
    let mut i = 0;
    while i + 1 < samples.len() {
        let (a, b) = (&samples[i], &samples[i + 1]);
        if a.stick.abs() > STICK_DEAD_ZONE && b.stick.abs() <= STICK_DEAD_ZONE {
            let dir = a.stick.signum();
            let end = samples[i + 1..]
                .iter()
                .position(|s| {
                    s.stick.abs() > STICK_DEAD_ZONE
                        || s.setpoint_rad != b.setpoint_rad
                        || s.disturbance_pwm != b.disturbance_pwm
                        || s.t_s - b.t_s > RELEASE_HORIZON_S
                })
                .map_or(samples.len(), |k| i + 1 + k);
            let seg = &samples[i + 1..end];
            let mut furthest = f64::NEG_INFINITY;
            let mut reversal = 0.0f64;
            for s in seg {
                let y = dir * s.yaw_rad.to_degrees();
                furthest = furthest.max(y);
                reversal = reversal.max(furthest - y);
            }
            let tail = &seg[seg.len().saturating_sub(25)..];
            let final_deg =
                tail.iter().map(|s| s.yaw_rad.to_degrees()).sum::<f64>() / tail.len() as f64;
            let settle = seg
                .iter()
                .rposition(|s| (s.yaw_rad.to_degrees() - final_deg).abs() > RELEASE_SETTLE_BAND_DEG)
                .map_or(0.0, |k| {
                    seg.get(k + 1).map_or(seg[k].t_s, |n| n.t_s) - b.t_s
                });
            out.push(Release {
                t_s: b.t_s,
                bounce_back_deg: reversal,
                release_settle_s: settle,
            });
            i = end;
        } else {
            i += 1;
        }
    }
    out
}

/// What kind of metric `name` is, if it is one.
pub fn kind(name: &str) -> Option<Kind> {
    if super::STEP_METRICS.contains(&name) {
        Some(Kind::Step)
    } else if WINDOW_METRICS.contains(&name) {
        Some(Kind::Window)
    } else if RELEASE_METRICS.contains(&name) {
        Some(Kind::Release)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t_s: f64, yaw_deg: f64, stick: f64, u_pwm: f64) -> Sample {
        Sample {
            t_s,
            setpoint_rad: 0.0,
            yaw_rad: yaw_deg.to_radians(),
            pulses: [1500; 3],
            u_pwm,
            stick,
            disturbance_pwm: 0.0,
            depth_m: 0.0,
            depth_est_m: None,
        }
    }

    /// 2 s of turning at 45 deg/s, released at 2 s; coasts to 100 deg, comes
    /// back to 95 and stays.
    fn burst() -> Vec<Sample> {
        (0..=500)
            .map(|k| {
                let t = k as f64 * 0.02;
                let (yaw, stick) = if t < 2.0 {
                    (45.0 * t, 1.0)
                } else if t < 2.5 {
                    (90.0 + 20.0 * (t - 2.0), 0.0)
                } else if t < 3.5 {
                    (100.0 - 5.0 * (t - 2.5), 0.0)
                } else {
                    (95.0, 0.0)
                };
                sample(t, yaw, stick, if t < 2.0 { 400.0 } else { 20.0 })
            })
            .collect()
    }

    #[test]
    fn a_release_is_measured_from_its_furthest_point() {
        let r = releases(&burst());
        assert_eq!(r.len(), 1);
        assert!((r[0].t_s - 2.0).abs() < 1e-9);
        assert!((r[0].bounce_back_deg - 5.0).abs() < 0.01, "{r:?}");
        // Within 1 deg of 95 from 3.3 s on.
        assert!((r[0].release_settle_s - 1.32).abs() < 0.03, "{r:?}");
        // A turn to the left mirrors it.
        let left: Vec<Sample> = burst()
            .into_iter()
            .map(|s| Sample {
                yaw_rad: -s.yaw_rad,
                stick: -s.stick,
                ..s
            })
            .collect();
        assert!((releases(&left)[0].bounce_back_deg - 5.0).abs() < 0.01);
    }

    #[test]
    fn heading_error_is_measured_from_the_captured_heading() {
        let s = burst();
        let refs = reference(&s);
        assert!(refs[50].is_none(), "steering has no reference");
        // Captured once still (3.5 s + 0.2 s), at 95 deg.
        let cap = refs.iter().position(|r| r.is_some()).unwrap();
        assert!((s[cap].t_s - 3.7).abs() < 0.03, "{}", s[cap].t_s);
        assert!((refs[cap].unwrap().to_degrees() - 95.0).abs() < 1e-6);
        assert_eq!(window(&s, 4.0, 10.0, "heading_rms_deg"), Some(0.0));
        assert!((window(&s, 0.0, 10.0, "saturation_s").unwrap() - 2.0).abs() < 0.03);
        assert!((window(&s, 4.0, 10.0, "effort_rms_pwm").unwrap() - 20.0).abs() < 1e-9);
        assert!((window(&s, 1.0, 3.0, "effort_tv_pwm").unwrap() - 380.0).abs() < 1e-9);
        assert!((window(&s, 0.0, 10.0, "drift_deg").unwrap() - 95.0).abs() < 1e-6);
        // A window with no samples, or with no reference, measures nothing.
        assert_eq!(window(&s, 20.0, 30.0, "effort_rms_pwm"), None);
        assert_eq!(window(&s, 0.5, 1.5, "heading_rms_deg"), None);
    }

    #[test]
    fn every_metric_has_one_kind() {
        for m in WINDOW_METRICS.iter().chain(RELEASE_METRICS) {
            assert!(kind(m).is_some());
        }
        assert_eq!(kind("overshoot_pct"), Some(Kind::Step));
        assert_eq!(kind("bounce_back_deg"), Some(Kind::Release));
        assert_eq!(kind("speed"), None);
    }
}
