//! Step-response figures from sampled time series (pure maths).
//!
//! In: times, outputs, control efforts, and the step's start and size. Out:
//! peak time, settling times (2 % and 5 % bands), overshoot, rise time
//! (10-90 %), steady-state error, peak control effort, and the cost integrals
//! of the paper's equations 29 to 31 (ITAE, ISE, IAE), by the trapezoid rule.
//! Times are measured from the step.

/// Figures of one step response (field names are the `--json` contract of
/// `rovpilot analyze`; NaN becomes `null`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StepMetrics {
    /// Time of the largest excursion towards the step.
    pub tp_s: f64,
    /// Time after which the response stays within 2 % of the step.
    pub ts2_s: f64,
    /// The same for 5 %.
    pub ts5_s: f64,
    /// Excursion past the target, percent of the step (0 when none).
    pub overshoot_pct: f64,
    /// Time from 10 % to 90 % of the step (NaN if never reached).
    pub rise_s: f64,
    /// |target - final output|.
    pub ss_error: f64,
    /// Largest |control effort|.
    pub peak_effort_pwm: f64,
    pub itae: f64,
    pub ise: f64,
    pub iae: f64,
}

/// Computes the figures of a step from `y0` to `y0 + step` that began at `t0`.
/// Samples before `t0` are ignored. `u` may be empty.
pub fn step_metrics(t: &[f64], y: &[f64], u: &[f64], t0: f64, y0: f64, step: f64) -> StepMetrics {
    let n = t.len().min(y.len());
    let idx: Vec<usize> = (0..n).filter(|&i| t[i] >= t0).collect();
    let nan = f64::NAN;
    if idx.is_empty() || step == 0.0 || !step.is_finite() {
        return StepMetrics {
            tp_s: nan,
            ts2_s: nan,
            ts5_s: nan,
            overshoot_pct: nan,
            rise_s: nan,
            ss_error: nan,
            peak_effort_pwm: nan,
            itae: nan,
            ise: nan,
            iae: nan,
        };
    }
    // Normalised response: 0 before, 1 at the target.
    let x = |i: usize| (y[i] - y0) / step;
    let tt = |i: usize| t[i] - t0;
    let (mut peak_i, mut peak) = (idx[0], f64::NEG_INFINITY);
    for &i in &idx {
        if x(i) > peak {
            peak = x(i);
            peak_i = i;
        }
    }
    let settle = |band: f64| -> f64 {
        let mut ts = 0.0;
        for w in idx.windows(2) {
            if (x(w[0]) - 1.0).abs() > band {
                ts = tt(w[1]);
            }
        }
        if let Some(&last) = idx.last() {
            if (x(last) - 1.0).abs() > band {
                return nan;
            }
        }
        ts
    };
    let cross = |level: f64| -> Option<f64> {
        let mut prev: Option<usize> = None;
        for &i in &idx {
            if x(i) >= level {
                return Some(match prev {
                    Some(p) if x(i) != x(p) => {
                        tt(p) + (level - x(p)) / (x(i) - x(p)) * (tt(i) - tt(p))
                    }
                    _ => tt(i),
                });
            }
            prev = Some(i);
        }
        None
    };
    let rise = match (cross(0.1), cross(0.9)) {
        (Some(a), Some(b)) => b - a,
        _ => nan,
    };
    let (mut itae, mut ise, mut iae) = (0.0, 0.0, 0.0);
    for w in idx.windows(2) {
        let (a, b) = (w[0], w[1]);
        let h = tt(b) - tt(a);
        let ea = y0 + step - y[a];
        let eb = y0 + step - y[b];
        itae += h * (tt(a) * ea.abs() + tt(b) * eb.abs()) / 2.0;
        ise += h * (ea * ea + eb * eb) / 2.0;
        iae += h * (ea.abs() + eb.abs()) / 2.0;
    }
    let last = *idx.last().unwrap_or(&0);
    let peak_effort = idx
        .iter()
        .filter_map(|&i| u.get(i))
        .fold(0.0f64, |m, v| m.max(v.abs()));
    StepMetrics {
        tp_s: tt(peak_i),
        ts2_s: settle(0.02),
        ts5_s: settle(0.05),
        overshoot_pct: ((peak - 1.0) * 100.0).max(0.0),
        rise_s: rise,
        ss_error: (y0 + step - y[last]).abs(),
        peak_effort_pwm: peak_effort,
        itae,
        ise,
        iae,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit step response of wn^2 / (s^2 + 2 zeta wn s + wn^2), 0 < zeta < 1.
    fn second_order(t: f64, zeta: f64, wn: f64) -> f64 {
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let phi = (1.0 - zeta * zeta).sqrt().atan2(zeta);
        1.0 - (-zeta * wn * t).exp() / (1.0 - zeta * zeta).sqrt() * (wd * t + phi).sin()
    }

    #[test]
    fn textbook_second_order_figures() {
        let (zeta, wn) = (0.45, 1.75);
        let dt = 1e-4;
        let t: Vec<f64> = (0..200_000).map(|i| i as f64 * dt).collect();
        let y: Vec<f64> = t.iter().map(|&t| 0.5 * second_order(t, zeta, wn)).collect();
        let m = step_metrics(&t, &y, &[], 0.0, 0.0, 0.5);
        let wd = wn * (1.0f64 - zeta * zeta).sqrt();
        let os = 100.0 * (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
        assert!(
            (m.tp_s - std::f64::consts::PI / wd).abs() < 1e-3,
            "{}",
            m.tp_s
        );
        assert!(
            (m.overshoot_pct - os).abs() < 1e-3,
            "{} vs {os}",
            m.overshoot_pct
        );
        // Settling: the classic 4/(zeta wn) and 3/(zeta wn) are envelope
        // estimates; the true figures sit below them.
        assert!(m.ts2_s < 4.0 / (zeta * wn) && m.ts2_s > 0.7 * 4.0 / (zeta * wn));
        assert!(m.ts5_s < 3.0 / (zeta * wn) && m.ts5_s > 0.6 * 3.0 / (zeta * wn));
        assert!(m.ss_error < 1e-6);
        // IAE of the pure step error integrates to about 2 zeta / wn * 0.5 for
        // small overshoot; here just check it is positive and finite.
        assert!(m.iae > 0.0 && m.itae > 0.0 && m.ise > 0.0);
    }

    #[test]
    fn cost_integrals_of_a_known_error() {
        // y rises linearly to the target in 1 s, then stays: e = 1 - t on [0, 1].
        let t: Vec<f64> = (0..=2000).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|&t| t.min(1.0)).collect();
        let m = step_metrics(&t, &y, &[], 0.0, 0.0, 1.0);
        assert!((m.iae - 0.5).abs() < 1e-6);
        assert!((m.ise - 1.0 / 3.0).abs() < 1e-6);
        assert!((m.itae - 1.0 / 6.0).abs() < 1e-6);
        assert!((m.rise_s - 0.8).abs() < 1e-9);
        assert_eq!(m.overshoot_pct, 0.0);
    }

    #[test]
    fn negative_steps_and_offsets() {
        let t: Vec<f64> = (0..=3000).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 1.0 {
                    2.0
                } else {
                    2.0 - 0.5 * second_order(t - 1.0, 0.5, 5.0)
                }
            })
            .collect();
        let m = step_metrics(&t, &y, &[], 1.0, 2.0, -0.5);
        let os = 100.0 * (-0.5 * std::f64::consts::PI / 0.75f64.sqrt()).exp();
        assert!((m.overshoot_pct - os).abs() < 1e-2);
    }
}
