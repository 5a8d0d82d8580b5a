//! Attitude estimation from the board's IMU samples (pure maths, no I/O).
//!
//! In: SCALED_IMU-style samples (gyro rad/s, accelerometer, magnetometer, a
//! timestamp). Out: roll, pitch, yaw and body rates. Roll and pitch use the
//! paper's complementary filter (equations 1 and 2 of
//! `shared/paper/yaw-rov-paper.txt`); yaw integrates the gyro, as the paper's
//! board does, and is pulled towards the tilt-compensated magnetometer heading
//! with a slow complementary gain when a magnetometer is present.
//!
//! Equation 1 as printed weights the accelerometer by `alpha = tc/(tc + 1/fs)`,
//! which is close to 1 and would make the gyro useless; the conventional form,
//! used here, puts `alpha` on the gyro path and `1 - alpha` on the
//! accelerometer, so `tc` is the filter's time constant.

pub use crate::model::angle::wrap_pi;

/// One IMU sample in SI units.
#[derive(Debug, Clone, Copy, Default)]
pub struct ImuSample {
    /// Sample time on the board's clock.
    pub time_us: u64,
    /// Body rates (x forward, y right, z down), rad/s.
    pub gyro_rad_s: [f32; 3],
    /// Specific force, any consistent unit (only its direction is used).
    pub accel: [f32; 3],
    /// Magnetic field in the body frame, any unit; all zero when absent.
    pub mag: [f32; 3],
}

/// Estimated attitude.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Attitude {
    /// Time of the sample this estimate is for, on the board's clock.
    pub time_us: u64,
    pub roll_rad: f32,
    pub pitch_rad: f32,
    /// Heading, wrapped to (-pi, pi].
    pub yaw_rad: f32,
    pub roll_rate_rad_s: f32,
    pub pitch_rate_rad_s: f32,
    pub yaw_rate_rad_s: f32,
}

/// Filter settings.
#[derive(Debug, Clone, Copy)]
pub struct EstimatorConfig {
    /// Complementary filter time constant for roll and pitch (equation 2's t_c).
    pub tilt_tc_s: f32,
    /// Time constant with which the magnetometer corrects the integrated yaw.
    pub yaw_mag_tc_s: f32,
    /// A gap between samples longer than this restarts the filter.
    pub max_gap_s: f32,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        EstimatorConfig {
            tilt_tc_s: 0.5,
            yaw_mag_tc_s: 10.0,
            max_gap_s: 0.5,
        }
    }
}

/// The estimator's state between samples.
#[derive(Debug, Clone)]
pub struct Estimator {
    /// Settings.
    pub config: EstimatorConfig,
    /// Last estimate, `None` until the first sample.
    last: Option<Attitude>,
    /// Samples folded in since the last restart (for the initial alignment).
    samples: u32,
}

impl Estimator {
    pub fn new(config: EstimatorConfig) -> Estimator {
        Estimator {
            config,
            last: None,
            samples: 0,
        }
    }

    /// Forgets the state; the next sample starts the filter afresh.
    pub fn reset(&mut self) {
        self.last = None;
        self.samples = 0;
    }

    /// Takes an attitude fused elsewhere (a board that sends ATTITUDE).
    pub fn set(&mut self, att: Attitude) {
        self.last = Some(att);
    }

    pub fn attitude(&self) -> Option<Attitude> {
        self.last
    }

    /// Folds in one sample. Non-finite samples are ignored (the estimate stays).
    pub fn update(&mut self, s: &ImuSample) -> Option<Attitude> {
        let finite = s
            .gyro_rad_s
            .iter()
            .chain(s.accel.iter())
            .chain(s.mag.iter())
            .all(|v| v.is_finite());
        if !finite {
            return self.last;
        }
        let [ax, ay, az] = s.accel;
        let have_acc = ax * ax + ay * ay + az * az > 0.0;
        // Accelerometer tilt: at rest the specific force points up (-z body).
        let acc_roll = if have_acc { (-ay).atan2(-az) } else { 0.0 };
        let acc_pitch = if have_acc {
            ax.atan2((ay * ay + az * az).sqrt())
        } else {
            0.0
        };
        let [p, q, r] = s.gyro_rad_s;
        let prev = self.last.filter(|l| {
            let dt = s.time_us as f64 - l.time_us as f64;
            dt > 0.0 && dt <= self.config.max_gap_s as f64 * 1e6
        });
        let (roll, pitch, yaw_gyro, dt) = match prev {
            None => (acc_roll, acc_pitch, None, 0.0),
            Some(l) => {
                let dt = (s.time_us - l.time_us) as f32 * 1e-6;
                let alpha = self.config.tilt_tc_s / (self.config.tilt_tc_s + dt);
                let roll = alpha * (l.roll_rad + p * dt) + (1.0 - alpha) * acc_roll;
                let pitch = alpha * (l.pitch_rad + q * dt) + (1.0 - alpha) * acc_pitch;
                (roll, pitch, Some((l.yaw_rad, l.yaw_rate_rad_s)), dt)
            }
        };
        // Euler yaw rate from body rates.
        let cp = pitch.cos().max(1e-3);
        let yaw_rate = (q * roll.sin() + r * roll.cos()) / cp;
        let mag_yaw = mag_heading(s.mag, roll, pitch);
        // The gyro reports the rate averaged over the sample period (the
        // MPU-9250's low-pass filter): rate times period is the turn since
        // the last sample.
        let predict = |(y, _r0): (f32, f32)| y + yaw_rate * dt;
        let yaw = match (yaw_gyro, mag_yaw) {
            (None, Some(m)) => m,
            (None, None) => 0.0,
            (Some(prev), None) => wrap_pi(predict(prev)),
            (Some(prev), Some(m)) => {
                let pred = predict(prev);
                // Initial alignment: average the first magnetometer headings
                // (gain 1/n) until the complementary gain takes over.
                let k =
                    (dt / (self.config.yaw_mag_tc_s + dt)).max(1.0 / (self.samples as f32 + 1.0));
                wrap_pi(pred + k * wrap_pi(m - pred))
            }
        };
        self.samples = if prev.is_some() {
            self.samples.saturating_add(1)
        } else {
            1
        };
        let att = Attitude {
            time_us: s.time_us,
            roll_rad: roll,
            pitch_rad: pitch,
            yaw_rad: yaw,
            roll_rate_rad_s: p,
            pitch_rate_rad_s: q,
            yaw_rate_rad_s: yaw_rate,
        };
        self.last = Some(att);
        Some(att)
    }
}

/// Tilt-compensated magnetic heading, or `None` without a magnetometer.
pub fn mag_heading(mag: [f32; 3], roll: f32, pitch: f32) -> Option<f32> {
    let [mx, my, mz] = mag;
    if mx * mx + my * my + mz * mz <= 0.0 {
        return None;
    }
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    // Rotate the body-frame field into the level frame.
    let xh = mx * cp + my * sr * sp + mz * cr * sp;
    let yh = my * cr - mz * sr;
    Some(wrap_pi((-yh).atan2(xh)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    fn level(time_us: u64, r: f32, mag: [f32; 3]) -> ImuSample {
        ImuSample {
            time_us,
            gyro_rad_s: [0.0, 0.0, r],
            accel: [0.0, 0.0, -1.0],
            mag,
        }
    }

    #[test]
    fn wrap_pi_range() {
        assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-5);
        assert!((wrap_pi(-PI) - PI).abs() < 1e-5);
        assert!((wrap_pi(0.5_f32) - 0.5).abs() < 1e-7);
        assert!((wrap_pi(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-5);
    }

    #[test]
    fn integrates_a_constant_yaw_rate_without_magnetometer() {
        let mut e = Estimator::new(EstimatorConfig::default());
        for i in 0..=50 {
            e.update(&level(i * 20_000, 0.5, [0.0; 3]));
        }
        let a = e.attitude().unwrap();
        assert!((a.yaw_rad - 0.5).abs() < 1e-4, "{}", a.yaw_rad);
        assert!(a.roll_rad.abs() < 1e-6 && a.pitch_rad.abs() < 1e-6);
    }

    #[test]
    fn magnetometer_heading_matches_rotation_and_pulls_drift_back() {
        let psi: f32 = 1.0;
        // Earth field (north, east, down) = (0.2, 0, 0.4) seen from a body at yaw psi.
        let mag = [0.2 * psi.cos(), -0.2 * psi.sin(), 0.4];
        assert!((mag_heading(mag, 0.0, 0.0).unwrap() - psi).abs() < 1e-5);
        let mut e = Estimator::new(EstimatorConfig::default());
        // A gyro bias of 0.01 rad/s would drift 6 rad in 10 minutes; the
        // magnetometer holds the error near bias * tc.
        for i in 0..30_000u64 {
            e.update(&level(i * 20_000, 0.01, mag));
        }
        let err = wrap_pi(e.attitude().unwrap().yaw_rad - psi);
        assert!(err.abs() < 0.15, "{err}");
    }

    #[test]
    fn non_finite_samples_are_ignored_and_gaps_restart() {
        let mut e = Estimator::new(EstimatorConfig::default());
        e.update(&level(0, 0.0, [0.0; 3]));
        let before = e.attitude();
        e.update(&ImuSample {
            time_us: 20_000,
            gyro_rad_s: [f32::NAN, 0.0, 0.0],
            ..Default::default()
        });
        assert_eq!(e.attitude(), before);
        // A 2 s gap: no integration across it.
        let a = e.update(&level(2_000_000, 5.0, [0.0; 3])).unwrap();
        assert_eq!(a.yaw_rad, 0.0);
    }

    #[test]
    fn tilt_from_accelerometer() {
        let mut e = Estimator::new(EstimatorConfig::default());
        let roll: f32 = 0.3;
        let s = ImuSample {
            time_us: 0,
            gyro_rad_s: [0.0; 3],
            accel: [0.0, -roll.sin(), -roll.cos()],
            mag: [0.0; 3],
        };
        let a = e.update(&s).unwrap();
        assert!((a.roll_rad - roll).abs() < 1e-5);
    }
}
