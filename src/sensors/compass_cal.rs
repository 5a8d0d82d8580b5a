//! The onboard compass calibration on the bench (pure), as ArduPilot's
//! CompassCalibrator behaves: samples taken only where the field has not
//! been yet (no two closer than the spacing 300 evenly spread points would
//! have), a sphere fit when 300 are in, the samples thinned at the fitted
//! radius and refilled, then a sphere and an ellipsoid fit, judged by
//! their RMS residual (COMPASS_CAL_FIT) and the limits ArduPilot holds.
//!
//! In: raw magnetometer samples (mGauss) with the gravity direction the
//! accelerometer gives at each, and the time. Out: the status, the
//! completion (a percentage and an 80-cell coverage mask for
//! MAG_CAL_PROGRESS), and the result for MAG_CAL_REPORT and the
//! parameters: offsets, soft-iron matrix, fitness, and the earth field's
//! strength and inclination as calibrated (for the field check).

use super::fit::{self, Ellipsoid};

/// Samples in each step (COMPASS_CAL_NUM_SAMPLES).
pub const SAMPLES: usize = 300;

/// Where a calibration is (MAG_CAL_STATUS's numbers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalStatus {
    NotStarted = 0,
    WaitingToStart = 1,
    RunningStepOne = 2,
    RunningStepTwo = 3,
    Success = 4,
    Failed = 5,
    BadOrientation = 6,
    BadRadius = 7,
}

impl CalStatus {
    /// Whether the calibration has ended (a report is due).
    pub fn finished(self) -> bool {
        matches!(
            self,
            CalStatus::Success
                | CalStatus::Failed
                | CalStatus::BadOrientation
                | CalStatus::BadRadius
        )
    }
}

/// The limits a fit must meet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalLimits {
    /// Largest RMS residual, mGauss (COMPASS_CAL_FIT).
    pub fitness_mgauss: f64,
    /// Largest offset on any axis, mGauss (COMPASS_OFFS_MAX).
    pub offsets_max_mgauss: f64,
}

impl Default for CalLimits {
    fn default() -> Self {
        CalLimits {
            fitness_mgauss: 16.0,
            offsets_max_mgauss: 1800.0,
        }
    }
}

/// What a finished calibration found.
#[derive(Debug, Clone, PartialEq)]
pub struct CalResult {
    /// COMPASS_OFS_X/Y/Z, mGauss.
    pub offsets_mgauss: [f64; 3],
    /// COMPASS_DIA_X/Y/Z.
    pub diag: [f64; 3],
    /// COMPASS_ODI_X/Y/Z (xy, xz, yz).
    pub offdiag: [f64; 3],
    /// RMS residual, mGauss.
    pub fitness_mgauss: f64,
    /// The corrected field's strength, mGauss.
    pub strength_mgauss: f64,
    /// Its mean inclination below the horizon, deg.
    pub inclination_deg: f64,
}

/// One calibration of one compass.
#[derive(Debug, Clone)]
pub struct CompassCal {
    limits: CalLimits,
    status: CalStatus,
    /// Accepted samples and the unit "down" in the body frame at each.
    samples: Vec<([f64; 3], [f64; 3])>,
    /// Samples kept by the thinning at the start of step two.
    kept: usize,
    model: Ellipsoid,
    start_us: u64,
    retry: bool,
    attempt: u8,
    result: Option<CalResult>,
}

/// Smallest distance between two accepted samples on a sphere of `radius`:
/// the spacing of evenly spread points, as ArduPilot's calibrator computes it.
pub fn min_spacing(radius: f64) -> f64 {
    let faces = (2 * SAMPLES - 4) as f64;
    let a = 4.0 * std::f64::consts::PI / (3.0 * faces) + std::f64::consts::PI / 3.0;
    let theta = 0.5 * (a.cos() / (1.0 - a.cos())).acos();
    radius * 2.0 * (theta / 2.0).sin()
}

impl CompassCal {
    /// A calibration that starts taking samples `delay_s` after `now_us`;
    /// with `retry` a failed fit starts again.
    pub fn new(limits: CalLimits, now_us: u64, delay_s: f64, retry: bool) -> CompassCal {
        CompassCal {
            limits,
            status: CalStatus::WaitingToStart,
            samples: Vec::with_capacity(SAMPLES),
            kept: 0,
            model: Ellipsoid::identity(3, 200.0),
            start_us: now_us + (delay_s.clamp(0.0, 60.0) * 1e6) as u64,
            retry,
            attempt: 1,
            result: None,
        }
    }

    pub fn status(&self) -> CalStatus {
        self.status
    }

    pub fn attempt(&self) -> u8 {
        self.attempt
    }

    pub fn result(&self) -> Option<&CalResult> {
        self.result.as_ref()
    }

    /// Folds in one sample: `raw` the field (mGauss), `down` the direction
    /// of gravity in the body frame (any length).
    pub fn push(&mut self, raw: [f64; 3], down: [f64; 3], now_us: u64) {
        if self.status == CalStatus::WaitingToStart && now_us >= self.start_us {
            self.status = CalStatus::RunningStepOne;
        }
        if !matches!(
            self.status,
            CalStatus::RunningStepOne | CalStatus::RunningStepTwo
        ) {
            return;
        }
        if !raw.iter().chain(down.iter()).all(|v| v.is_finite()) || raw == [0.0; 3] {
            return;
        }
        let spacing = min_spacing(self.model.radius);
        let far = self.samples.iter().all(|(s, _)| dist(s, &raw) >= spacing);
        if !far {
            return;
        }
        self.samples.push((raw, down));
        if self.samples.len() < SAMPLES {
            return;
        }
        let points: Vec<Vec<f64>> = self.samples.iter().map(|(s, _)| s.to_vec()).collect();
        match self.status {
            CalStatus::RunningStepOne => {
                self.model = fit::fit_sphere(&points, &fit::initial_guess(&points));
                if !(150.0..950.0).contains(&self.model.radius) {
                    self.fail(CalStatus::BadRadius);
                    return;
                }
                self.thin();
                self.status = CalStatus::RunningStepTwo;
            }
            _ => {
                let sphere = fit::fit_sphere(&points, &self.model);
                self.model = fit::fit_ellipsoid(&points, &sphere);
                self.judge(&points);
            }
        }
    }

    /// Drops samples closer than the spacing at the fitted radius.
    fn thin(&mut self) {
        let spacing = min_spacing(self.model.radius);
        let mut kept: Vec<([f64; 3], [f64; 3])> = Vec::with_capacity(SAMPLES);
        for s in self.samples.drain(..) {
            if kept.iter().all(|k| dist(&k.0, &s.0) >= spacing) {
                kept.push(s);
            }
        }
        self.kept = kept.len();
        self.samples = kept;
    }

    fn judge(&mut self, points: &[Vec<f64>]) {
        let m = &self.model;
        let fitness = m.fitness(points);
        let (d, o) = m.diag_offdiag();
        let ok = fitness <= self.limits.fitness_mgauss
            && (150.0..950.0).contains(&m.radius)
            && m.offsets
                .iter()
                .all(|v| v.abs() < self.limits.offsets_max_mgauss)
            && d.iter().all(|v| (0.2..5.0).contains(v))
            && o.iter().all(|v| v.abs() < 1.0);
        if !ok {
            self.fail(CalStatus::Failed);
            if let Some(r) = self.result.as_mut() {
                r.fitness_mgauss = fitness;
            }
            return;
        }
        // The earth's field as calibrated: its strength, and the mean angle
        // the corrected field makes with the horizontal plane.
        let inc: f64 = self
            .samples
            .iter()
            .filter_map(|(s, down)| {
                let b = m.correct(s);
                let g = nalgebra::Vector3::from(*down);
                let (bn, gn) = (b.norm(), g.norm());
                (bn > 0.0 && gn > 0.0).then(|| {
                    let c = (b[0] * g[0] + b[1] * g[1] + b[2] * g[2]) / (bn * gn);
                    c.clamp(-1.0, 1.0).asin().to_degrees()
                })
            })
            .sum::<f64>()
            / self.samples.len() as f64;
        self.result = Some(CalResult {
            offsets_mgauss: [m.offsets[0], m.offsets[1], m.offsets[2]],
            diag: [d[0], d[1], d[2]],
            offdiag: [o[0], o[1], o[2]],
            fitness_mgauss: fitness,
            strength_mgauss: m.radius,
            inclination_deg: inc,
        });
        self.status = CalStatus::Success;
    }

    fn fail(&mut self, status: CalStatus) {
        let m = &self.model;
        let (d, o) = m.diag_offdiag();
        self.result = Some(CalResult {
            offsets_mgauss: [m.offsets[0], m.offsets[1], m.offsets[2]],
            diag: [d[0], d[1], d[2]],
            offdiag: [o[0], o[1], o[2]],
            fitness_mgauss: f64::NAN,
            strength_mgauss: m.radius,
            inclination_deg: 0.0,
        });
        if self.retry {
            self.attempt = self.attempt.saturating_add(1);
            self.samples.clear();
            self.kept = 0;
            self.model = Ellipsoid::identity(3, 200.0);
            self.status = CalStatus::RunningStepOne;
        } else {
            self.status = status;
        }
    }

    /// Percentage done, as MAG_CAL_PROGRESS reports it.
    pub fn completion_pct(&self) -> u8 {
        let n = self.samples.len() as f64;
        let pct = match self.status {
            CalStatus::RunningStepOne => 33.3 * n / SAMPLES as f64,
            CalStatus::RunningStepTwo => {
                let k = self.kept as f64;
                33.3 + 66.7 * (n - k) / (SAMPLES as f64 - k).max(1.0)
            }
            CalStatus::Success => 100.0,
            _ => 0.0,
        };
        pct.clamp(0.0, 100.0) as u8
    }

    /// The sphere's 80 cells (8 bands of equal area, 10 sectors each) the
    /// corrected samples have reached, one bit each.
    pub fn completion_mask(&self) -> [u8; 10] {
        let mut mask = [0u8; 10];
        for (s, _) in &self.samples {
            let v = self.model.correct(s);
            let n = v.norm();
            if n <= 0.0 {
                continue;
            }
            let z = (v[2] / n).clamp(-1.0, 1.0);
            let band = (((z + 1.0) / 2.0 * 8.0) as usize).min(7);
            let lon = v[1].atan2(v[0]) + std::f64::consts::PI;
            let sector = ((lon / std::f64::consts::TAU * 10.0) as usize).min(9);
            let cell = band * 10 + sector;
            mask[cell / 8] |= 1 << (cell % 8);
        }
        mask
    }
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, UnitQuaternion, Vector3};

    #[test]
    fn the_spacing_is_ardupilots() {
        assert!((min_spacing(200.0) / 200.0 - 0.1099).abs() < 1e-3);
    }

    /// Tumbles a distorted board and feeds the calibrator until it ends.
    fn tumble(ofs: Vector3<f64>, e: Matrix3<f64>, noise: f64) -> CompassCal {
        let mut cal = CompassCal::new(CalLimits::default(), 0, 0.0, false);
        let earth = Vector3::new(200.0, 0.0, 400.0);
        let inv = e.try_inverse().unwrap();
        let mut q = UnitQuaternion::identity();
        let mut seed = 7u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) as f64 / (1u64 << 31) as f64) - 0.5
        };
        for i in 0..(50 * 600u64) {
            let t = i as f64 * 0.02;
            let axis = Vector3::new(
                (0.23 * t).sin() + 0.4,
                (0.17 * t + 1.0).cos(),
                (0.11 * t + 2.0).sin() * 0.8,
            );
            q *= UnitQuaternion::from_scaled_axis(axis.normalize() * 60f64.to_radians() * 0.02);
            let b = q.inverse_transform_vector(&earth);
            let m = inv * b - ofs + Vector3::new(rnd(), rnd(), rnd()) * noise;
            let down = q.inverse_transform_vector(&Vector3::z());
            cal.push([m.x, m.y, m.z], [down.x, down.y, down.z], i * 20_000);
            if cal.status().finished() {
                break;
            }
        }
        cal
    }

    #[test]
    fn a_tumbled_board_is_calibrated_within_a_few_mgauss() {
        let e = Matrix3::new(1.05, 0.02, 0.0, 0.02, 0.97, -0.03, 0.0, -0.03, 1.0);
        let cal = tumble(Vector3::new(130.0, -90.0, 50.0), e, 4.0);
        assert_eq!(cal.status(), CalStatus::Success, "{:?}", cal.result());
        let r = cal.result().unwrap();
        for (got, want) in r.offsets_mgauss.iter().zip([130.0, -90.0, 50.0]) {
            assert!((got - want).abs() < 3.0, "{r:?}");
        }
        assert!(r.fitness_mgauss < 3.0, "{r:?}");
        assert!((r.inclination_deg - 63.43).abs() < 1.0, "{r:?}");
        assert_eq!(cal.completion_pct(), 100);
        let cells: u32 = cal.completion_mask().iter().map(|b| b.count_ones()).sum();
        assert!(cells >= 70, "{cells} cells");
    }

    #[test]
    fn a_noisy_field_fails_the_fitness() {
        let cal = tumble(Vector3::zeros(), Matrix3::identity(), 200.0);
        assert_eq!(cal.status(), CalStatus::Failed, "{:?}", cal.result());
    }

    #[test]
    fn nothing_is_taken_before_the_delay() {
        let mut cal = CompassCal::new(CalLimits::default(), 0, 2.0, false);
        cal.push([100.0, 0.0, 0.0], [0.0, 0.0, 1.0], 1_000_000);
        assert_eq!(
            (cal.status(), cal.completion_pct()),
            (CalStatus::WaitingToStart, 0)
        );
        cal.push([100.0, 0.0, 0.0], [0.0, 0.0, 1.0], 2_000_000);
        assert_eq!(cal.status(), CalStatus::RunningStepOne);
    }
}
