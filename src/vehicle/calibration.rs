//! The calibrations a ground station starts, as ArduSub answers them:
//! MAV_CMD_PREFLIGHT_CALIBRATION's gyro (param1 1) and level (param5 2),
//! answered with one COMMAND_ACK once done (ACCEPTED, or FAILED with a
//! STATUSTEXT saying why), and the onboard compass calibration
//! (DO_START/ACCEPT/CANCEL_MAG_CAL) with MAG_CAL_PROGRESS and
//! MAG_CAL_REPORT. What they find is saved as parameters (echoed once on
//! disk) and applied at once.
//!
//! In: commands and the board's raw samples. Out: acks, progress and
//! reports, parameter writes. The fits are [`crate::sensors`]'s.

use mavlink::dialects::ardupilotmega::*;

use super::sensing::RawImu;
use super::Vehicle;
use crate::params::Param;
use crate::sensors::compass_cal::{CalLimits, CalStatus, CompassCal};

/// MAV_CMD numbers handled here.
pub mod cmd {
    pub const PREFLIGHT_CALIBRATION: u16 = 241;
    pub const DO_START_MAG_CAL: u16 = 42424;
    pub const DO_ACCEPT_MAG_CAL: u16 = 42425;
    pub const DO_CANCEL_MAG_CAL: u16 = 42426;
}

/// ArduPilot's device id of the board's AK8963 (I2C bus 0, address 0x0C,
/// device type AK8963): what a compass calibration writes to COMPASS_DEV_ID.
pub const BOARD_MAG_DEV_ID: f32 = 265_217.0;

/// Samples a gyro or level calibration averages (0.4 s at 50 Hz: answered
/// before a client's first retry at 0.5 s).
const STILL_SAMPLES: usize = 20;

/// Largest spread while still: accelerometer standard deviation (mg), gyro
/// standard deviation (rad/s), heading change by the compass (rad).
const STILL_ACCEL_SD_MG: f32 = 15.0;
const STILL_GYRO_SD_RAD_S: f32 = 0.02;
const STILL_TURN_RAD: f32 = 0.035;

/// Largest level trim, rad (ArduPilot's 10 degrees).
const MAX_TRIM_RAD: f32 = 0.1745;

/// Which averaging calibration runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Still {
    Gyro,
    Level,
}

#[derive(Debug)]
struct StillCal {
    kind: Still,
    requester: (u8, u8),
    samples: Vec<RawImu>,
}

#[derive(Debug)]
struct MagCal {
    cal: CompassCal,
    autosave: bool,
    saved: bool,
    next_progress_us: u64,
    next_report_us: u64,
    reports: u8,
}

/// The calibrations' state.
#[derive(Debug, Default)]
pub struct Calibrations {
    still: Option<StillCal>,
    mag: Option<MagCal>,
    pub(super) motor: Option<super::compassmot::MotorRun>,
    /// The last gyro calibration failed and none has passed since.
    pub gyro_failed: bool,
}

impl Calibrations {
    /// Whether the motor calibration is driving the thrusters.
    pub fn motor_running(&self) -> bool {
        self.motor.is_some()
    }
}

/// What a command asks of the calibrations.
pub enum Answer {
    /// Ack now with this result.
    Now(MavResult),
    /// The ack follows when the calibration ends.
    Later,
}

impl Vehicle {
    /// Answers the calibration commands; `None` for any other command.
    pub(super) fn calibration_command(
        &mut self,
        id: u16,
        p: [f32; 7],
        sender: (u8, u8),
        now_us: u64,
    ) -> Option<Answer> {
        if ![
            cmd::PREFLIGHT_CALIBRATION,
            cmd::DO_START_MAG_CAL,
            cmd::DO_ACCEPT_MAG_CAL,
            cmd::DO_CANCEL_MAG_CAL,
        ]
        .contains(&id)
        {
            return None;
        }
        if id == cmd::DO_CANCEL_MAG_CAL {
            self.cal.mag = None;
            return Some(Answer::Now(MavResult::MAV_RESULT_ACCEPTED));
        }
        if id == cmd::DO_ACCEPT_MAG_CAL {
            return Some(Answer::Now(self.accept_mag_cal()));
        }
        if self.armed {
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Disarm to allow calibration",
            );
            return Some(Answer::Now(MavResult::MAV_RESULT_FAILED));
        }
        if id == cmd::DO_START_MAG_CAL {
            let p = p.map(|v| if v.is_finite() { v } else { 0.0 });
            let mask = p[0] as u32;
            if mask != 0 && mask & 1 == 0 {
                // Only compass 0: the board's AK8963.
                return Some(Answer::Now(MavResult::MAV_RESULT_FAILED));
            }
            let limits = CalLimits {
                fitness_mgauss: self.params.value(Param::COMPASS_CAL_FIT) as f64,
                offsets_max_mgauss: self.params.value(Param::COMPASS_OFFS_MAX) as f64,
            };
            self.cal.mag = Some(MagCal {
                cal: CompassCal::new(limits, now_us, p[3] as f64, p[1] != 0.0),
                autosave: p[2] != 0.0,
                saved: false,
                next_progress_us: now_us,
                next_report_us: 0,
                reports: 0,
            });
            self.status_text(
                MavSeverity::MAV_SEVERITY_INFO,
                "Compass calibration started",
            );
            return Some(Answer::Now(MavResult::MAV_RESULT_ACCEPTED));
        }
        // PREFLIGHT_CALIBRATION: one kind per command, as ArduPilot.
        let kind = if p[0] == 1.0 {
            Some(Still::Gyro)
        } else if p[4] == 2.0 {
            Some(Still::Level)
        } else {
            None
        };
        let fresh = self.sense.raw.is_some() && self.attitude_fresh(now_us);
        if kind.is_none() && p[5] == 1.0 {
            // Compassmot: each thruster's field, the vehicle driving them.
            if !fresh {
                self.status_text(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "Calibration: no IMU samples from the board",
                );
                return Some(Answer::Now(MavResult::MAV_RESULT_FAILED));
            }
            self.cal.motor = Some(super::compassmot::MotorRun::new(now_us, sender));
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Compassmot: thrusters run one at a time for 42 s",
            );
            return Some(Answer::Now(MavResult::MAV_RESULT_ACCEPTED));
        }
        if kind.is_none() && p[2] == 1.0 {
            // The depth sensor's zero, here (ArduSub's baro calibration).
            return Some(Answer::Now(self.baro_calibrate()));
        }
        let Some(kind) = kind else {
            // Compass (param2: use DO_START_MAG_CAL), accelerometer: not
            // here.
            return Some(Answer::Now(MavResult::MAV_RESULT_UNSUPPORTED));
        };
        if !fresh {
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Calibration: no IMU samples from the board",
            );
            return Some(Answer::Now(MavResult::MAV_RESULT_FAILED));
        }
        match &self.cal.still {
            // A client's retry of the calibration running: one answer.
            Some(s) if s.kind == kind => {}
            _ => {
                self.cal.still = Some(StillCal {
                    kind,
                    requester: sender,
                    samples: Vec::with_capacity(STILL_SAMPLES),
                })
            }
        }
        Some(Answer::Later)
    }

    /// Feeds the running calibrations the sample just taken.
    pub(super) fn calibration_sample(&mut self, now_us: u64) {
        let Some(raw) = self.sense.raw else {
            return;
        };
        if let Some(s) = self.cal.still.as_mut() {
            s.samples.push(raw);
            if s.samples.len() >= STILL_SAMPLES {
                if let Some(s) = self.cal.still.take() {
                    self.finish_still(s);
                }
            }
        }
        if self.cal.mag.is_some() {
            self.mag_cal_sample(&raw, now_us);
        }
        if self.cal.motor.is_some() {
            self.motor_cal_sample(&raw, now_us);
        }
    }

    fn finish_still(&mut self, s: StillCal) {
        let n = s.samples.len() as f32;
        let mean = |f: &dyn Fn(&RawImu) -> [f32; 3]| -> [f32; 3] {
            let mut m = [0.0; 3];
            for r in &s.samples {
                for (acc, v) in m.iter_mut().zip(f(r)) {
                    *acc += v / n;
                }
            }
            m
        };
        let sd = |f: &dyn Fn(&RawImu) -> [f32; 3], m: [f32; 3]| -> f32 {
            let mut worst: f32 = 0.0;
            for (i, mean) in m.iter().enumerate() {
                let var = s
                    .samples
                    .iter()
                    .map(|r| (f(r)[i] - mean).powi(2))
                    .sum::<f32>()
                    / n;
                worst = worst.max(var.sqrt());
            }
            worst
        };
        let acc = |r: &RawImu| r.accel_mg;
        let gyr = |r: &RawImu| r.gyro_rad_s;
        let (acc_m, gyr_m) = (mean(&acc), mean(&gyr));
        // A steady turn looks like a bias to the gyro; the compass sees it.
        let mags: Vec<[f32; 3]> = s.samples.iter().map(|r| r.mag_mgauss).collect();
        let turn = self.mag_correction().turn_rad(&mags, acc_m);
        let (acc_sd, gyr_sd) = (sd(&acc, acc_m), sd(&gyr, gyr_m));
        let moving = if acc_sd > STILL_ACCEL_SD_MG {
            Some(format!("accel {acc_sd:.0} mg"))
        } else if gyr_sd > STILL_GYRO_SD_RAD_S {
            Some(format!("gyro {:.1} deg/s", gyr_sd.to_degrees()))
        } else if turn > STILL_TURN_RAD {
            Some(format!("turned {:.1} deg", turn.to_degrees()))
        } else {
            None
        };
        let cmd = cmd::PREFLIGHT_CALIBRATION;
        if let Some(why) = moving {
            if s.kind == Still::Gyro {
                self.cal.gyro_failed = true;
            }
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("Calibration failed: vehicle moving ({why})"),
            );
            self.send_ack(cmd, MavResult::MAV_RESULT_FAILED, s.requester);
            return;
        }
        match s.kind {
            Still::Gyro => {
                self.cal.gyro_failed = false;
                self.save_params(&[
                    (Param::INS_GYROFFS_X, gyr_m[0]),
                    (Param::INS_GYROFFS_Y, gyr_m[1]),
                    (Param::INS_GYROFFS_Z, gyr_m[2]),
                ]);
                self.status_text(
                    MavSeverity::MAV_SEVERITY_INFO,
                    &format!("Gyro calibrated: z {:.3} deg/s", gyr_m[2].to_degrees()),
                );
            }
            Still::Level => {
                let [ax, ay, az] = acc_m;
                let roll = (-ay).atan2(-az);
                let pitch = ax.atan2(ay.hypot(az));
                if roll.abs() > MAX_TRIM_RAD || pitch.abs() > MAX_TRIM_RAD {
                    self.status_text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "trim over maximum of 10 degrees",
                    );
                    self.send_ack(cmd, MavResult::MAV_RESULT_FAILED, s.requester);
                    return;
                }
                self.save_params(&[(Param::AHRS_TRIM_X, roll), (Param::AHRS_TRIM_Y, pitch)]);
                self.status_text(
                    MavSeverity::MAV_SEVERITY_INFO,
                    &format!(
                        "Trim OK: roll={:.2} pitch={:.2} yaw=0.00",
                        roll.to_degrees(),
                        pitch.to_degrees()
                    ),
                );
            }
        }
        self.send_ack(cmd, MavResult::MAV_RESULT_ACCEPTED, s.requester);
    }

    fn mag_cal_sample(&mut self, raw: &RawImu, now_us: u64) {
        let Some(m) = self.cal.mag.as_mut() else {
            return;
        };
        let f = raw.mag_mgauss.map(|v| v as f64);
        let down = raw.accel_mg.map(|v| -v as f64);
        m.cal.push(f, down, now_us);
        let status = m.cal.status();
        if status == CalStatus::Success && m.autosave && !m.saved {
            m.saved = true;
            self.save_mag_cal();
        }
        let Some(m) = self.cal.mag.as_mut() else {
            return;
        };
        if !status.finished() {
            if now_us >= m.next_progress_us {
                m.next_progress_us = now_us + 250_000;
                let msg = MavMessage::MAG_CAL_PROGRESS(MAG_CAL_PROGRESS_DATA {
                    compass_id: 0,
                    cal_mask: 1,
                    cal_status: mag_status(status),
                    attempt: m.cal.attempt(),
                    completion_pct: m.cal.completion_pct(),
                    completion_mask: m.cal.completion_mask(),
                    ..Default::default()
                });
                self.send(&msg);
            }
            return;
        }
        // Finished: the report once a second, five times, or until accepted
        // or cancelled.
        if m.reports < 5 && now_us >= m.next_report_us {
            m.reports += 1;
            m.next_report_us = now_us + 1_000_000;
            let r = m.cal.result().cloned();
            let saved = m.saved;
            if m.reports == 1 {
                let text = match (&r, status) {
                    (Some(r), CalStatus::Success) => {
                        format!("Compass calibrated: fitness {:.1} mGauss", r.fitness_mgauss)
                    }
                    _ => "Compass calibration failed: turn the vehicle through every orientation"
                        .to_string(),
                };
                self.status_text(MavSeverity::MAV_SEVERITY_INFO, &text);
            }
            let r = r.unwrap_or(crate::sensors::compass_cal::CalResult {
                offsets_mgauss: [0.0; 3],
                diag: [1.0; 3],
                offdiag: [0.0; 3],
                fitness_mgauss: f64::NAN,
                strength_mgauss: 0.0,
                inclination_deg: 0.0,
            });
            let f = |v: f64| v as f32;
            self.send(&MavMessage::MAG_CAL_REPORT(MAG_CAL_REPORT_DATA {
                fitness: f(r.fitness_mgauss),
                ofs_x: f(r.offsets_mgauss[0]),
                ofs_y: f(r.offsets_mgauss[1]),
                ofs_z: f(r.offsets_mgauss[2]),
                diag_x: f(r.diag[0]),
                diag_y: f(r.diag[1]),
                diag_z: f(r.diag[2]),
                offdiag_x: f(r.offdiag[0]),
                offdiag_y: f(r.offdiag[1]),
                offdiag_z: f(r.offdiag[2]),
                compass_id: 0,
                cal_mask: 1,
                cal_status: mag_status(status),
                autosaved: saved as u8,
                orientation_confidence: 1.0,
                scale_factor: 0.0,
                ..Default::default()
            }));
        }
    }

    /// DO_ACCEPT_MAG_CAL: saves a successful result not yet saved and ends
    /// the calibration.
    fn accept_mag_cal(&mut self) -> MavResult {
        let Some(m) = self.cal.mag.take() else {
            return MavResult::MAV_RESULT_FAILED;
        };
        if m.cal.status() != CalStatus::Success {
            return MavResult::MAV_RESULT_FAILED;
        }
        if !m.saved {
            self.cal.mag = Some(m);
            self.save_mag_cal();
            self.cal.mag = None;
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    fn save_mag_cal(&mut self) {
        let Some(r) = self.cal.mag.as_ref().and_then(|m| m.cal.result().cloned()) else {
            return;
        };
        let f = |v: f64| v as f32;
        self.save_params(&[
            (Param::COMPASS_OFS_X, f(r.offsets_mgauss[0])),
            (Param::COMPASS_OFS_Y, f(r.offsets_mgauss[1])),
            (Param::COMPASS_OFS_Z, f(r.offsets_mgauss[2])),
            (Param::COMPASS_DIA_X, f(r.diag[0])),
            (Param::COMPASS_DIA_Y, f(r.diag[1])),
            (Param::COMPASS_DIA_Z, f(r.diag[2])),
            (Param::COMPASS_ODI_X, f(r.offdiag[0])),
            (Param::COMPASS_ODI_Y, f(r.offdiag[1])),
            (Param::COMPASS_ODI_Z, f(r.offdiag[2])),
            (Param::COMPASS_FLD_STR, f(r.strength_mgauss)),
            (Param::COMPASS_FLD_INC, f(r.inclination_deg)),
            (Param::COMPASS_DEV_ID, BOARD_MAG_DEV_ID),
        ]);
        self.estimator.realign();
    }

    /// Sets parameters the vehicle found itself and has them written; each
    /// is echoed (PARAM_VALUE) once on disk, as a ground station's set is.
    /// A value outside its range is left as it was.
    pub(super) fn save_params(&mut self, values: &[(Param, f32)]) {
        if self.params_problem.is_some() {
            // Writing would overwrite the user's broken file with defaults.
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Param file broken, calibration not saved",
            );
            return;
        }
        let mut changed = Vec::with_capacity(values.len());
        for (p, v) in values {
            let old = self.params.value(*p);
            if let Ok((_, true)) = self.params.set(p.name(), *v) {
                changed.push((*p as usize, old, *v));
            }
        }
        self.write_and_echo(&changed);
    }
}

fn mag_status(s: CalStatus) -> MagCalStatus {
    match s {
        CalStatus::NotStarted => MagCalStatus::MAG_CAL_NOT_STARTED,
        CalStatus::WaitingToStart => MagCalStatus::MAG_CAL_WAITING_TO_START,
        CalStatus::RunningStepOne => MagCalStatus::MAG_CAL_RUNNING_STEP_ONE,
        CalStatus::RunningStepTwo => MagCalStatus::MAG_CAL_RUNNING_STEP_TWO,
        CalStatus::Success => MagCalStatus::MAG_CAL_SUCCESS,
        CalStatus::Failed => MagCalStatus::MAG_CAL_FAILED,
        CalStatus::BadOrientation => MagCalStatus::MAG_CAL_FAILED_ORIENTATION,
        CalStatus::BadRadius => MagCalStatus::MAG_CAL_FAILED_RADIUS,
    }
}
