//! Attitude estimation from the board's IMU samples (pure maths, no I/O).
//!
//! In: IMU samples already corrected by the calibrations ([`super::mag`]'s
//! compass correction, the gyro's offsets), and the settings. Out: roll,
//! pitch, true heading and body rates, the gyro's yaw bias as learnt, and
//! whether the compass is trusted. Roll and pitch use the paper's
//! complementary filter (equations 1 and 2 of
//! `shared/paper/yaw-rov-paper.txt`); yaw integrates the gyro, as the paper's
//! board does, pulled towards the tilt-compensated magnetometer heading by a
//! second-order complementary filter: its proportional path (time constant
//! `yaw_mag_tc_s`) corrects the heading and its integral path learns the
//! gyro's yaw bias, so a bias that changes while running leaves no standing
//! error. While the field disagrees with the earth's as calibrated
//! ([`super::field`]) the heading leans on the gyro alone.
//!
//! Equation 1 as printed weights the accelerometer by `alpha = tc/(tc + 1/fs)`,
//! which is close to 1 and would make the gyro useless; the conventional form,
//! used here, puts `alpha` on the gyro path and `1 - alpha` on the
//! accelerometer, so `tc` is the filter's time constant.

pub use crate::model::angle::wrap_pi;

use super::field::{FieldCheck, FieldVerdict};

/// One IMU sample in SI units.
#[derive(Debug, Clone, Copy, Default)]
pub struct ImuSample {
    /// Sample time on the board's clock.
    pub time_us: u64,
    /// Body rates (x forward, y right, z down), rad/s.
    pub gyro_rad_s: [f32; 3],
    /// Specific force, any consistent unit (only its direction is used).
    pub accel: [f32; 3],
    /// Magnetic field in the body frame, mGauss; all zero when absent.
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
    /// Whether the integral path learns the gyro's yaw bias (critically
    /// damped with the proportional path).
    pub learn_bias: bool,
    /// A gap between samples longer than this restarts the filter.
    pub max_gap_s: f32,
    /// Magnetic declination, added to the magnetic heading (COMPASS_DEC).
    pub declination_rad: f32,
    /// Whether the magnetometer is used at all (COMPASS_USE).
    pub use_mag: bool,
    /// The earth's field as calibrated, to check the readings against.
    pub field: FieldCheck,
    /// Level trims subtracted from roll and pitch (AHRS_TRIM_X/Y).
    pub trim_rad: [f32; 2],
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        EstimatorConfig {
            tilt_tc_s: 0.5,
            yaw_mag_tc_s: 10.0,
            learn_bias: true,
            max_gap_s: 0.5,
            declination_rad: 0.0,
            use_mag: true,
            field: FieldCheck::default(),
            trim_rad: [0.0; 2],
        }
    }
}

/// What the heading leans on now.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MagUse {
    /// No magnetometer readings (absent, unhealthy, or COMPASS_USE 0).
    None,
    /// The field agrees with the earth's: fused.
    Fused,
    /// The field is disturbed: the gyro alone, until it agrees again.
    Disturbed(FieldVerdict),
}

/// The bias the integral path may learn, rad/s (about 6 deg/s).
pub const MAX_BIAS_RAD_S: f32 = 0.1;

/// The estimator's state between samples.
#[derive(Debug, Clone)]
pub struct Estimator {
    /// Settings.
    pub config: EstimatorConfig,
    /// Last estimate (untrimmed), `None` until the first sample.
    last: Option<Attitude>,
    /// Samples folded in since the last restart (for the initial alignment).
    samples: u32,
    /// The gyro's yaw bias as learnt, rad/s.
    yaw_bias_rad_s: f32,
    /// What the heading leaned on at the last sample.
    mag_use: MagUse,
    /// Samples in a row the field has agreed, while disturbed.
    agreeing: u32,
}

impl Estimator {
    pub fn new(config: EstimatorConfig) -> Estimator {
        Estimator {
            config,
            last: None,
            samples: 0,
            yaw_bias_rad_s: 0.0,
            mag_use: MagUse::None,
            agreeing: 0,
        }
    }

    /// Forgets the state; the next sample starts the filter afresh (the
    /// bias learnt is kept: it belongs to the gyro, not to the motion).
    pub fn reset(&mut self) {
        self.last = None;
        self.samples = 0;
    }

    /// Forgets the heading and the bias learnt (a new compass calibration:
    /// what was fused before was fused wrong); the next samples align afresh.
    pub fn realign(&mut self) {
        self.reset();
        self.yaw_bias_rad_s = 0.0;
    }

    /// Takes an attitude fused elsewhere (a board that sends ATTITUDE).
    pub fn set(&mut self, att: Attitude) {
        self.last = Some(att);
    }

    /// The estimate, with the level trims applied.
    pub fn attitude(&self) -> Option<Attitude> {
        self.last.map(|mut a| {
            a.roll_rad -= self.config.trim_rad[0];
            a.pitch_rad -= self.config.trim_rad[1];
            a
        })
    }

    /// The gyro's yaw bias as learnt, rad/s.
    pub fn yaw_bias_rad_s(&self) -> f32 {
        self.yaw_bias_rad_s
    }

    /// What the heading leaned on at the last sample.
    pub fn mag_use(&self) -> MagUse {
        self.mag_use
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
            return self.attitude();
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
        let (roll, pitch, yaw_prev, dt) = match prev {
            None => (acc_roll, acc_pitch, None, 0.0),
            Some(l) => {
                let dt = (s.time_us - l.time_us) as f32 * 1e-6;
                let alpha = self.config.tilt_tc_s / (self.config.tilt_tc_s + dt);
                let roll = alpha * (l.roll_rad + p * dt) + (1.0 - alpha) * acc_roll;
                let pitch = alpha * (l.pitch_rad + q * dt) + (1.0 - alpha) * acc_pitch;
                (roll, pitch, Some(l.yaw_rad), dt)
            }
        };
        // Euler yaw rate from body rates, less the bias learnt.
        let cp = pitch.cos().max(1e-3);
        let yaw_rate = (q * roll.sin() + r * roll.cos()) / cp - self.yaw_bias_rad_s;
        let mag_yaw = self.fused_heading(s.mag, roll, pitch);
        // The gyro reports the rate averaged over the sample period (the
        // MPU-9250's low-pass filter): rate times period is the turn since
        // the last sample.
        let yaw = match (yaw_prev, mag_yaw) {
            (None, Some(m)) => m,
            (None, None) => 0.0,
            (Some(prev), None) => wrap_pi(prev + yaw_rate * dt),
            (Some(prev), Some(m)) => {
                let pred = prev + yaw_rate * dt;
                let err = wrap_pi(m - pred);
                // Initial alignment: average the first magnetometer headings
                // (gain 1/n) until the complementary gain takes over.
                let tc = self.config.yaw_mag_tc_s;
                let k = (dt / (tc + dt)).max(1.0 / (self.samples as f32 + 1.0));
                // The bias is learnt only near level and slow in roll and
                // pitch, where the compass's heading is good (not while the
                // vehicle is tumbled on the bench).
                let steady =
                    roll.abs() < 0.35 && pitch.abs() < 0.35 && p.abs() < 0.5 && q.abs() < 0.5;
                if self.config.learn_bias && self.samples > 50 && steady {
                    // Critical damping: ki = (1 / tc)^2 / 4.
                    let ki = 0.25 / (tc * tc);
                    self.yaw_bias_rad_s = (self.yaw_bias_rad_s - ki * err * dt)
                        .clamp(-MAX_BIAS_RAD_S, MAX_BIAS_RAD_S);
                }
                wrap_pi(pred + k * err)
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
        self.attitude()
    }

    /// The true heading the magnetometer gives, if it is used and trusted
    /// now; updates [`Self::mag_use`].
    fn fused_heading(&mut self, mag: [f32; 3], roll: f32, pitch: f32) -> Option<f32> {
        let level = if self.config.use_mag {
            level_field(mag, roll, pitch)
        } else {
            None
        };
        let Some(h) = level else {
            self.mag_use = MagUse::None;
            return None;
        };
        let verdict = self.config.field.check(h);
        // Back to the compass only after it has agreed for a while (2 s at
        // 50 Hz): a field at the edge of its tolerance does not flap.
        self.mag_use = match (self.mag_use, verdict) {
            (_, Some(v)) => {
                self.agreeing = 0;
                MagUse::Disturbed(v)
            }
            (MagUse::Disturbed(v), None) if self.agreeing < 100 => {
                self.agreeing += 1;
                MagUse::Disturbed(v)
            }
            _ => MagUse::Fused,
        };
        if self.mag_use != MagUse::Fused {
            return None;
        }
        let [xh, yh, _] = h;
        Some(wrap_pi((-yh).atan2(xh) + self.config.declination_rad))
    }
}

/// The body-frame field turned into the level frame (north-ish, east-ish,
/// down) by roll and pitch, or `None` without a magnetometer.
pub fn level_field(mag: [f32; 3], roll: f32, pitch: f32) -> Option<[f32; 3]> {
    let [mx, my, mz] = mag;
    if mx * mx + my * my + mz * mz <= 0.0 {
        return None;
    }
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let xh = mx * cp + my * sr * sp + mz * cr * sp;
    let yh = my * cr - mz * sr;
    let zv = -mx * sp + my * sr * cp + mz * cr * cp;
    Some([xh, yh, zv])
}

/// Tilt-compensated magnetic heading, or `None` without a magnetometer.
pub fn mag_heading(mag: [f32; 3], roll: f32, pitch: f32) -> Option<f32> {
    level_field(mag, roll, pitch).map(|[xh, yh, _]| wrap_pi((-yh).atan2(xh)))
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
