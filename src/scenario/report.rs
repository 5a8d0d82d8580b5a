//! What a scenario run produced: the samples, each step's figures, the
//! verdict of every check, as text, JSON, CSV and JUnit XML (pure).

use std::fmt::Write as _;

use serde::Serialize;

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
    pub step: usize,
    pub metric: String,
    pub value: f64,
    pub limit: String,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub sim_seconds: f64,
    pub wall_seconds: f64,
    pub steps: Vec<StepReport>,
    pub failures: Vec<Failure>,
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
    let mut failures = check(&scn.checks, &out);
    if scn.no_failsafe && !failsafes.is_empty() {
        failures.push(Failure {
            step: 0,
            metric: "no_failsafe".into(),
            value: failsafes.len() as f64,
            limit: failsafes.join("; "),
        });
    }
    Report {
        sim_seconds: samples.last().map_or(0.0, |s| s.t_s),
        wall_seconds,
        steps: out,
        failures,
        failsafes,
    }
}

fn check(checks: &[Check], steps: &[StepReport]) -> Vec<Failure> {
    let mut f = Vec::new();
    for (i, s) in steps.iter().enumerate() {
        for c in checks {
            let v = metric(&s.metrics, &c.metric);
            let ok = if c.below { v < c.limit } else { v > c.limit };
            if !ok {
                f.push(Failure {
                    step: i + 1,
                    metric: c.metric.clone(),
                    value: v,
                    limit: format!("{} {}", if c.below { "<" } else { ">" }, c.limit),
                });
            }
        }
    }
    f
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
        for f in &self.failures {
            let _ = writeln!(
                s,
                "FAILED: step {}: {} = {:.4}, needs {}",
                f.step, f.metric, f.value, f.limit
            );
        }
        s
    }

    /// JUnit XML: one test case per (step, check), and one for `no_failsafe`.
    pub fn junit(&self, name: &str, checks: &[Check], no_failsafe: bool) -> String {
        let esc = |t: &str| {
            t.replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;")
                .replace('"', "&quot;")
        };
        let total = self.steps.len() * checks.len() + usize::from(no_failsafe);
        let mut x = format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuite name=\"{}\" tests=\"{}\" failures=\"{}\" time=\"{:.3}\">\n",
            esc(name),
            total,
            self.failures.len(),
            self.wall_seconds
        );
        for (i, _) in self.steps.iter().enumerate() {
            for c in checks {
                let case = format!(
                    "step {} {} {} {}",
                    i + 1,
                    c.metric,
                    if c.below { "<" } else { ">" },
                    c.limit
                );
                let _ = write!(
                    x,
                    "  <testcase classname=\"{}\" name=\"{}\"",
                    esc(name),
                    esc(&case)
                );
                match self
                    .failures
                    .iter()
                    .find(|f| f.step == i + 1 && f.metric == c.metric)
                {
                    Some(f) => {
                        let _ = writeln!(
                            x,
                            ">\n    <failure message=\"{} = {:.4}\"/>\n  </testcase>",
                            esc(&f.metric),
                            f.value
                        );
                    }
                    None => x.push_str("/>\n"),
                }
            }
        }
        if no_failsafe {
            let _ = write!(
                x,
                "  <testcase classname=\"{}\" name=\"no failsafe\"",
                esc(name)
            );
            if self.failsafes.is_empty() {
                x.push_str("/>\n");
            } else {
                let _ = writeln!(
                    x,
                    ">\n    <failure message=\"{}\"/>\n  </testcase>",
                    esc(&self.failsafes.join("; "))
                );
            }
        }
        x.push_str("</testsuite>\n");
        x
    }
}

/// The run as CSV: time, setpoint, yaw, thruster pulses.
pub fn csv(samples: &[Sample]) -> String {
    let mut s =
        String::from("time_s,setpoint_rad,yaw_rad,port_pwm,starboard_pwm,vertical_pwm,diff_pwm\n");
    for p in samples {
        let _ = writeln!(
            s,
            "{:.3},{:.6},{:.6},{},{},{},{:.1}",
            p.t_s, p.setpoint_rad, p.yaw_rad, p.pulses[0], p.pulses[1], p.pulses[2], p.u_pwm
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
        let x = r.junit("demo", &scn.checks, false);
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
        assert!(r
            .junit("demo", &[], true)
            .contains("GCS failsafe: disarming"));
        let clean = build(&strict, &samples, &[(1.0, 0.5)], Vec::new(), 0.1);
        assert!(clean.failures.is_empty());
        assert_eq!(csv(&samples).lines().count(), 502);
    }
}
