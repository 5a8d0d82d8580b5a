//! What a scenario run produced: the samples, each step's figures, each
//! stick release's figures, the verdict of every check (one per step,
//! release or window it applies to; one failing when it applies to
//! nothing), as text, JSON, CSV and JUnit XML (pure).

use std::fmt::Write as _;

use serde::Serialize;

use super::criteria::{self, Kind, Release};
use super::{Check, Scenario};
use crate::control::metrics::{step_metrics, StepMetrics};

/// One board sample of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t_s: f64,
    /// Heading target the scenario set, rad (accumulated).
    pub setpoint_rad: f64,
    /// True yaw, rad (accumulated).
    pub yaw_rad: f64,
    /// Pulses: port rear, starboard rear, vertical.
    pub pulses: [u16; 3],
    /// Differential PWM applied.
    pub u_pwm: f64,
    /// The yaw stick the scenario holds, -1..1.
    pub stick: f64,
    /// The disturbance torque the scenario applies, PWM.
    pub disturbance_pwm: f64,
    /// True depth, m.
    pub depth_m: f64,
    /// The depth the vehicle reports (AHRS2), m, once it reports one.
    pub depth_est_m: Option<f64>,
}

/// One step's figures.
#[derive(Debug, Clone, Serialize)]
pub struct StepReport {
    /// When the step was commanded, s.
    pub t_s: f64,
    pub step_rad: f64,
    #[serde(flatten)]
    pub metrics: StepMetrics,
}

/// A failed criterion.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Failure {
    /// The step or release it failed on (1-based; 0: a window, or nothing).
    pub step: usize,
    pub metric: String,
    /// The value measured (NaN when there was nothing to measure).
    pub value: f64,
    pub limit: String,
    /// Why, when it is not the value: what the criterion found nothing of.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// One verdict, as a JUnit test case.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Case {
    /// `step 1 overshoot_pct < 25`, `release 1 bounce_back_deg < 2`,
    /// `heading_rms_deg < 3 from 10 to 60`.
    pub name: String,
    /// The failure message, if it failed.
    pub failure: Option<String>,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub sim_seconds: f64,
    pub wall_seconds: f64,
    pub steps: Vec<StepReport>,
    /// Every stick release's figures.
    pub releases: Vec<Release>,
    pub failures: Vec<Failure>,
    /// Every verdict, in the order of the file's checks.
    pub cases: Vec<Case>,
    /// Failsafe messages the vehicle sent during the run.
    pub failsafes: Vec<String>,
}

fn metric(m: &StepMetrics, name: &str) -> f64 {
    match name {
        "tp_s" => m.tp_s,
        "ts2_s" => m.ts2_s,
        "ts5_s" => m.ts5_s,
        "overshoot_pct" => m.overshoot_pct,
        "rise_s" => m.rise_s,
        "ss_error" => m.ss_error,
        "peak_effort_pwm" => m.peak_effort_pwm,
        "itae" => m.itae,
        "ise" => m.ise,
        "iae" => m.iae,
        _ => f64::NAN,
    }
}

/// Figures of every step in `samples`: each step runs from its command to the
/// next step (or the end). `steps` lists (time, size) of the step commands;
/// the response starts at the first sample after the command.
pub fn build(
    scn: &Scenario,
    samples: &[Sample],
    steps: &[(f64, f64)],
    failsafes: Vec<String>,
    wall_seconds: f64,
) -> Report {
    let mut out = Vec::new();
    for (k, &(t0, size)) in steps.iter().enumerate() {
        let t_end = steps.get(k + 1).map_or(f64::INFINITY, |s| s.0);
        let seg: Vec<&Sample> = samples
            .iter()
            .filter(|s| s.t_s >= t0 && s.t_s < t_end)
            .collect();
        let Some(first) = seg.first() else { continue };
        // The step is relative: timed and sized from where the vehicle was.
        let y0 = first.yaw_rad;
        let start = seg.iter().find(|s| s.t_s > t0).map_or(t0, |s| s.t_s);
        let t: Vec<f64> = seg.iter().map(|s| s.t_s).collect();
        let y: Vec<f64> = seg.iter().map(|s| s.yaw_rad).collect();
        let u: Vec<f64> = seg.iter().map(|s| s.u_pwm).collect();
        // The controller first sees the new target at the first sample after
        // the command, so the response is timed from there (as offline).
        let m = step_metrics(&t, &y, &u, start, y0, size);
        out.push(StepReport {
            t_s: t0,
            step_rad: size,
            metrics: m,
        });
    }
    let releases = criteria::releases(samples);
    let (mut failures, mut cases) = (Vec::new(), Vec::new());
    for c in &scn.checks {
        evaluate(c, samples, &out, &releases, &mut failures, &mut cases);
    }
    if scn.no_failsafe {
        let failure = (!failsafes.is_empty()).then(|| failsafes.join("; "));
        if let Some(f) = &failure {
            failures.push(Failure {
                step: 0,
                metric: "no_failsafe".into(),
                value: failsafes.len() as f64,
                limit: f.clone(),
                reason: None,
            });
        }
        cases.push(Case {
            name: "no failsafe".into(),
            failure,
        });
    }
    Report {
        sim_seconds: samples.last().map_or(0.0, |s| s.t_s),
        wall_seconds,
        steps: out,
        releases,
        failures,
        cases,
        failsafes,
    }
}

/// The verdicts of one check: on each step or release in its window, or on
/// the window; a failure saying why when it applies to nothing.
fn evaluate(
    c: &Check,
    samples: &[Sample],
    steps: &[StepReport],
    releases: &[Release],
    failures: &mut Vec<Failure>,
    cases: &mut Vec<Case>,
) {
    let inside = |t: f64| t >= c.from_s && t <= c.to_s;
    let window = if c.from_s > 0.0 || c.to_s.is_finite() {
        format!(" in {}..{} s", c.from_s, c.to_s)
    } else {
        String::new()
    };
    let mut verdict = |label: String, n: usize, v: Option<f64>, nothing: &str| {
        let (ok, reason) = match v {
            Some(v) if v.is_finite() => (c.passes(v), None),
            _ => (false, Some(nothing.to_string())),
        };
        let value = v.unwrap_or(f64::NAN);
        let failure = (!ok).then(|| match &reason {
            Some(r) => format!("{}: {r}", c.describe()),
            None => format!("{} = {value:.4}", c.metric),
        });
        if !ok {
            failures.push(Failure {
                step: n,
                metric: c.metric.clone(),
                value,
                limit: c.describe(),
                reason: reason.clone(),
            });
        }
        cases.push(Case {
            name: label,
            failure,
        });
    };
    match criteria::kind(&c.metric) {
        Some(Kind::Step) => {
            let mine: Vec<(usize, &StepReport)> = steps
                .iter()
                .enumerate()
                .filter(|(_, s)| inside(s.t_s))
                .collect();
            if mine.is_empty() {
                let why = format!("applies to nothing: no heading step was commanded{window}");
                verdict(c.describe(), 0, None, &why);
            }
            for (i, s) in mine {
                let v = metric(&s.metrics, &c.metric);
                verdict(
                    format!("step {} {}", i + 1, c.describe()),
                    i + 1,
                    Some(v),
                    "",
                );
            }
        }
        Some(Kind::Release) => {
            let mine: Vec<(usize, &Release)> = releases
                .iter()
                .enumerate()
                .filter(|(_, r)| inside(r.t_s))
                .collect();
            if mine.is_empty() {
                let why = format!("applies to nothing: no yaw stick release{window}");
                verdict(c.describe(), 0, None, &why);
            }
            for (i, r) in mine {
                let v = match c.metric.as_str() {
                    "bounce_back_deg" => r.bounce_back_deg,
                    _ => r.release_settle_s,
                };
                verdict(
                    format!("release {} {}", i + 1, c.describe()),
                    i + 1,
                    Some(v),
                    "",
                );
            }
        }
        Some(Kind::Window) | None => {
            let v = criteria::window(samples, c.from_s, c.to_s, &c.metric);
            let why = format!(
                "applies to nothing: no samples{} with a heading to hold",
                if window.is_empty() {
                    " in the run".to_string()
                } else {
                    window.clone()
                }
            );
            verdict(c.describe(), 0, v, &why);
        }
    }
}

impl Report {
    pub fn text(&self) -> String {
        let mut s = format!(
            "{:.1} simulated s in {:.2} wall s ({:.0}x real time)\n",
            self.sim_seconds,
            self.wall_seconds,
            self.sim_seconds / self.wall_seconds.max(1e-9)
        );
        for (i, r) in self.steps.iter().enumerate() {
            let m = &r.metrics;
            let _ = writeln!(
                s,
                "step {} at {:.2} s ({:+.3} rad): tp {:.3} s, ts2 {:.3} s, ts5 {:.3} s, overshoot {:.2} %, ss error {:.2e} rad, peak effort {:.0} PWM, ITAE {:.4}, ISE {:.4}, IAE {:.4}",
                i + 1, r.t_s, r.step_rad, m.tp_s, m.ts2_s, m.ts5_s, m.overshoot_pct, m.ss_error, m.peak_effort_pwm, m.itae, m.ise, m.iae
            );
        }
        for (i, r) in self.releases.iter().enumerate() {
            let _ = writeln!(
                s,
                "release {} at {:.2} s: bounce-back {:.2} deg, settled in {:.2} s",
                i + 1,
                r.t_s,
                r.bounce_back_deg,
                r.release_settle_s
            );
        }
        for f in &self.failures {
            let _ = match &f.reason {
                Some(r) => writeln!(s, "FAILED: {}: {r}", f.limit),
                None => writeln!(
                    s,
                    "FAILED: {} {}: {} = {:.4}, needs {}",
                    if f.step == 0 { "window" } else { "item" },
                    f.step,
                    f.metric,
                    f.value,
                    f.limit
                ),
            };
        }
        s
    }

    /// JUnit XML: one test case per verdict ([`Report::cases`]).
    pub fn junit(&self, name: &str) -> String {
        let esc = |t: &str| {
            t.replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;")
                .replace('"', "&quot;")
        };
        let failed = self.cases.iter().filter(|c| c.failure.is_some()).count();
        let mut x = format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuite name=\"{}\" tests=\"{}\" failures=\"{}\" time=\"{:.3}\">\n",
            esc(name),
            self.cases.len(),
            failed,
            self.wall_seconds
        );
        for c in &self.cases {
            let _ = write!(
                x,
                "  <testcase classname=\"{}\" name=\"{}\"",
                esc(name),
                esc(&c.name)
            );
            match &c.failure {
                Some(f) => {
                    let _ = writeln!(x, ">\n    <failure message=\"{}\"/>\n  </testcase>", esc(f));
                }
                None => x.push_str("/>\n"),
            }
        }
        x.push_str("</testsuite>\n");
        x
    }
}

/// The run as CSV: time, setpoint, yaw, thruster pulses, true and
/// reported depth (empty before the vehicle reports one).
pub fn csv(samples: &[Sample]) -> String {
    let mut s = String::from(
        "time_s,setpoint_rad,yaw_rad,port_pwm,starboard_pwm,vertical_pwm,diff_pwm,depth_m,depth_est_m\n",
    );
    for p in samples {
        let est = p.depth_est_m.map_or(String::new(), |d| format!("{d:.4}"));
        let _ = writeln!(
            s,
            "{:.3},{:.6},{:.6},{},{},{},{:.1},{:.4},{est}",
            p.t_s,
            p.setpoint_rad,
            p.yaw_rad,
            p.pulses[0],
            p.pulses[1],
            p.pulses[2],
            p.u_pwm,
            p.depth_m
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_and_junit() {
        let scn = Scenario::parse("check overshoot_pct < 10\ncheck tp_s > 0\n", "t").unwrap();
        // Commanded at 1.0 s; an under-damped response (zeta 0.3: 37 % overshoot).
        let (zeta, wn) = (0.3f64, 3.0f64);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let resp = |t: f64| {
            1.0 - (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin())
        };
        let samples: Vec<Sample> = (0..=500)
            .map(|k| {
                let t = k as f64 * 0.02;
                let after = (t - 1.02).max(0.0);
                Sample {
                    t_s: t,
                    setpoint_rad: if t < 1.0 { 0.0 } else { 0.5 },
                    yaw_rad: if t < 1.02 { 0.0 } else { 0.5 * resp(after) },
                    pulses: [1500; 3],
                    u_pwm: 0.0,
                    stick: 0.0,
                    disturbance_pwm: 0.0,
                    depth_m: 0.0,
                    depth_est_m: None,
                }
            })
            .collect();
        let r = build(&scn, &samples, &[(1.0, 0.5)], Vec::new(), 0.1);
        assert_eq!(r.steps.len(), 1);
        let m = &r.steps[0].metrics;
        assert!((m.overshoot_pct - 37.2).abs() < 0.5, "{}", m.overshoot_pct);
        assert!((m.tp_s - std::f64::consts::PI / wd).abs() < 0.021);
        assert_eq!(r.failures.len(), 1);
        assert_eq!(r.failures[0].metric, "overshoot_pct");
        let x = r.junit("demo");
        assert!(x.contains("tests=\"2\" failures=\"1\""));
        // A tripped failsafe fails `check no_failsafe`.
        let strict = Scenario::parse("check no_failsafe\n", "t").unwrap();
        let r = build(
            &strict,
            &samples,
            &[(1.0, 0.5)],
            vec!["GCS failsafe: disarming".into()],
            0.1,
        );
        assert_eq!(r.failures.len(), 1);
        assert!(r.junit("demo").contains("GCS failsafe: disarming"));
        let clean = build(&strict, &samples, &[(1.0, 0.5)], Vec::new(), 0.1);
        assert!(clean.failures.is_empty());
        assert_eq!(csv(&samples).lines().count(), 502);
    }
}
