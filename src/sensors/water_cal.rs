//! The compass calibration nobody has (pure): in the water, yaw only. A
//! submarine cannot be tumbled once wet, and every payload changes its
//! field; what it can do is turn on its own thrusters. A level turn shows
//! the magnetometer's horizontal field as an ellipse: its centre is the
//! horizontal hard iron, its shape the horizontal soft iron. The gyro says
//! how far the vehicle turned (at least two full turns are asked) and
//! judges the fit: the heading from the corrected field must follow the
//! gyro's.
//!
//! In: samples (raw field mGauss, gyro yaw rate rad/s, accelerometer mg,
//! time). Out: COMPASS_OFS_X/Y, COMPASS_DIA_X/Y, COMPASS_ODI_X (the terms
//! a level turn can see; the vertical ones stay as they were), the fit's
//! quality, the earth field as calibrated; or why not.

use super::estimator::wrap_pi;
use super::field::FieldCheck;
use super::fit;
use super::mag::MagCorrection;

/// One sample of a turn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnSample {
    pub time_s: f64,
    /// Raw field, body frame, mGauss.
    pub mag_mgauss: [f64; 3],
    /// Body yaw rate, rad/s (the calibrated gyro).
    pub yaw_rate_rad_s: f64,
    /// Specific force, mg (its direction only).
    pub accel_mg: [f64; 3],
}

/// What the turn's fit must meet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaterLimits {
    /// Least turn, rad (two full turns).
    pub min_turn_rad: f64,
    /// Largest RMS residual of the ellipse, as a fraction of its radius.
    pub max_fitness_frac: f64,
    /// Largest RMS disagreement of the corrected heading with the gyro's, rad.
    pub max_gyro_rms_rad: f64,
    /// Largest tilt while turning, rad (a level turn).
    pub max_tilt_rad: f64,
}

impl Default for WaterLimits {
    fn default() -> Self {
        WaterLimits {
            min_turn_rad: 2.0 * std::f64::consts::TAU,
            max_fitness_frac: 0.05,
            max_gyro_rms_rad: 5f64.to_radians(),
            max_tilt_rad: 15f64.to_radians(),
        }
    }
}

/// A successful fit.
#[derive(Debug, Clone, PartialEq)]
pub struct WaterFit {
    /// How far the gyro says it turned, rad.
    pub turned_rad: f64,
    /// COMPASS_OFS_X/Y, mGauss.
    pub offsets_mgauss: [f64; 2],
    /// COMPASS_DIA_X/Y.
    pub diag: [f64; 2],
    /// COMPASS_ODI_X (xy).
    pub offdiag_xy: f64,
    /// The horizontal field's strength, mGauss.
    pub horizontal_mgauss: f64,
    /// RMS residual of the ellipse, mGauss.
    pub fitness_mgauss: f64,
    /// RMS of the corrected heading less the gyro's, rad.
    pub gyro_rms_rad: f64,
    /// The earth field's strength and inclination as the corrected field
    /// shows them (mGauss, deg), for the field check.
    pub field_mgauss: f64,
    pub inclination_deg: f64,
}

/// Why the turn did not calibrate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WaterCalError {
    #[error("too few samples ({0}); record at least a minute of turning")]
    TooFew(usize),
    #[error("the turn was too small: {turned_deg:.0} deg by the gyro, {need_deg:.0} needed")]
    TooSmall { turned_deg: f64, need_deg: f64 },
    #[error("the vehicle was not level: tilted {tilt_deg:.0} deg while turning")]
    NotLevel { tilt_deg: f64 },
    #[error("the fit is too poor: residual {fitness_mgauss:.1} mGauss ({pct:.1} % of the field; {max_pct:.1} % allowed)")]
    PoorFit {
        fitness_mgauss: f64,
        pct: f64,
        max_pct: f64,
    },
    #[error("the corrected heading disagrees with the gyro by {rms_deg:.1} deg RMS ({max_deg:.1} allowed): the field changed during the turn")]
    GyroDisagrees { rms_deg: f64, max_deg: f64 },
}

/// Fits the turn `samples`; `current` is the calibration in use (its
/// vertical terms are kept).
pub fn fit_turn(
    samples: &[TurnSample],
    current: &MagCorrection,
    limits: &WaterLimits,
) -> Result<WaterFit, WaterCalError> {
    if samples.len() < 100 {
        return Err(WaterCalError::TooFew(samples.len()));
    }
    // How far it turned, and the gyro's own heading at each sample.
    let mut gyro_yaw = Vec::with_capacity(samples.len());
    let mut yaw = 0.0;
    for (i, s) in samples.iter().enumerate() {
        if i > 0 {
            let dt = (s.time_s - samples[i - 1].time_s).clamp(0.0, 0.5);
            yaw += 0.5 * (s.yaw_rate_rad_s + samples[i - 1].yaw_rate_rad_s) * dt;
        }
        gyro_yaw.push(yaw);
    }
    let turned = yaw.abs();
    if turned < limits.min_turn_rad {
        return Err(WaterCalError::TooSmall {
            turned_deg: turned.to_degrees(),
            need_deg: limits.min_turn_rad.to_degrees(),
        });
    }
    let tilt = samples
        .iter()
        .map(|s| {
            let [x, y, z] = s.accel_mg;
            (x.hypot(y)).atan2(-z).abs()
        })
        .fold(0.0, f64::max);
    if tilt > limits.max_tilt_rad {
        return Err(WaterCalError::NotLevel {
            tilt_deg: tilt.to_degrees(),
        });
    }
    let points: Vec<Vec<f64>> = samples
        .iter()
        .map(|s| vec![s.mag_mgauss[0], s.mag_mgauss[1]])
        .collect();
    let m = fit::fit(&points);
    let fitness = m.fitness(&points);
    let frac = fitness / m.radius.max(1e-9);
    if frac > limits.max_fitness_frac || !fitness.is_finite() {
        return Err(WaterCalError::PoorFit {
            fitness_mgauss: fitness,
            pct: frac * 100.0,
            max_pct: limits.max_fitness_frac * 100.0,
        });
    }
    // The heading the corrected field gives must follow the gyro's: the
    // difference, less its mean and a gyro drift (a straight line), is the
    // fit's error in degrees, which a residual in mGauss cannot show.
    let diffs: Vec<f64> = samples
        .iter()
        .zip(&gyro_yaw)
        .map(|(s, g)| {
            let c = m.correct(&[s.mag_mgauss[0], s.mag_mgauss[1]]);
            // Heading from the level field: -atan2(y, x); the body turns
            // +yaw, the field turns the other way.
            let h = (-c[1]).atan2(c[0]);
            wrap_pi((h - g) as f32) as f64
        })
        .collect();
    let gyro_rms = detrended_rms(
        &samples.iter().map(|s| s.time_s).collect::<Vec<_>>(),
        &unwrap(&diffs),
    );
    if gyro_rms > limits.max_gyro_rms_rad {
        return Err(WaterCalError::GyroDisagrees {
            rms_deg: gyro_rms.to_degrees(),
            max_deg: limits.max_gyro_rms_rad.to_degrees(),
        });
    }
    let (d, o) = m.diag_offdiag();
    // The corrected field with the new horizontal terms and the vertical
    // ones in use: its strength and inclination for the field check.
    let mut new = *current;
    new.offsets_mgauss[0] = m.offsets[0] as f32;
    new.offsets_mgauss[1] = m.offsets[1] as f32;
    new.diag[0] = d[0] as f32;
    new.diag[1] = d[1] as f32;
    new.offdiag = [o[0] as f32, 0.0, 0.0];
    let (mut str_sum, mut inc_sum) = (0.0, 0.0);
    for s in samples {
        let c = new.apply(s.mag_mgauss.map(|v| v as f32), [0.0; 3]);
        let (st, inc) = FieldCheck::measure([c[0], c[1], c[2]]);
        str_sum += st as f64;
        inc_sum += inc as f64;
    }
    let n = samples.len() as f64;
    Ok(WaterFit {
        turned_rad: turned,
        offsets_mgauss: [m.offsets[0], m.offsets[1]],
        diag: [d[0], d[1]],
        offdiag_xy: o[0],
        horizontal_mgauss: m.radius,
        fitness_mgauss: fitness,
        gyro_rms_rad: gyro_rms,
        field_mgauss: str_sum / n,
        inclination_deg: (inc_sum / n).to_degrees(),
    })
}

/// Angles made continuous (no jumps of 2 pi).
fn unwrap(a: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(a.len());
    let mut offset = 0.0;
    for (i, v) in a.iter().enumerate() {
        if i > 0 {
            let d = v - a[i - 1];
            if d > std::f64::consts::PI {
                offset -= std::f64::consts::TAU;
            } else if d < -std::f64::consts::PI {
                offset += std::f64::consts::TAU;
            }
        }
        out.push(v + offset);
    }
    out
}

/// RMS of `y` about its least-squares line in `t`.
fn detrended_rms(t: &[f64], y: &[f64]) -> f64 {
    let n = t.len() as f64;
    let (mt, my) = (t.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let stt: f64 = t.iter().map(|v| (v - mt).powi(2)).sum();
    let sty: f64 = t.iter().zip(y).map(|(a, b)| (a - mt) * (b - my)).sum();
    let slope = if stt > 0.0 { sty / stt } else { 0.0 };
    let ss: f64 = t
        .iter()
        .zip(y)
        .map(|(a, b)| (b - my - slope * (a - mt)).powi(2))
        .sum();
    (ss / n).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A level turn at `rate` for `secs` through a board with hard iron
    /// `ofs` and an xy soft-iron term, with a field change `bump` (mGauss
    /// on x) in the middle third.
    fn turn(rate: f64, secs: f64, ofs: [f64; 3], bump: f64) -> Vec<TurnSample> {
        let n = (secs * 50.0) as usize;
        (0..n)
            .map(|i| {
                let t = i as f64 * 0.02;
                let psi = rate * t;
                let (s, c) = psi.sin_cos();
                let (bx, by) = (200.0 * c, -200.0 * s);
                let extra = if (n / 3..2 * n / 3).contains(&i) {
                    bump
                } else {
                    0.0
                };
                TurnSample {
                    time_s: t,
                    mag_mgauss: [
                        bx * 0.95 + 0.03 * by - ofs[0] + extra,
                        0.03 * bx + by * 1.04 - ofs[1],
                        400.0 - ofs[2],
                    ],
                    yaw_rate_rad_s: rate,
                    accel_mg: [0.0, 0.0, -1000.0],
                }
            })
            .collect()
    }

    #[test]
    fn two_turns_find_the_horizontal_hard_iron() {
        let f = fit_turn(
            &turn(0.3, 50.0, [130.0, -90.0, 50.0], 0.0),
            &MagCorrection::default(),
            &WaterLimits::default(),
        )
        .unwrap();
        assert!(
            (f.offsets_mgauss[0] - 130.0).abs() < 1.0 && (f.offsets_mgauss[1] + 90.0).abs() < 1.0,
            "{f:?}"
        );
        assert!(f.gyro_rms_rad.to_degrees() < 0.5, "{f:?}");
        assert!(f.turned_rad > 4.0 * std::f64::consts::PI);
    }

    #[test]
    fn a_small_turn_or_a_changing_field_is_refused_with_the_reason() {
        let e = fit_turn(
            &turn(0.3, 20.0, [0.0; 3], 0.0),
            &MagCorrection::default(),
            &WaterLimits::default(),
        )
        .unwrap_err();
        assert!(matches!(e, WaterCalError::TooSmall { .. }), "{e}");
        assert!(e.to_string().contains("too small"));
        let e = fit_turn(
            &turn(0.3, 50.0, [0.0; 3], 60.0),
            &MagCorrection::default(),
            &WaterLimits::default(),
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                WaterCalError::PoorFit { .. } | WaterCalError::GyroDisagrees { .. }
            ),
            "{e}"
        );
    }
}
