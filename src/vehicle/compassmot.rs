//! Compassmot, per thruster (MAV_CMD_PREFLIGHT_CALIBRATION param6 1,
//! MAVProxy's `compassmot`, `rovpilot calibrate motors`): while disarmed the
//! vehicle runs each thruster through its range in turn, reports
//! COMPASSMOT_STATUS at 2 Hz, and saves each thruster's compensation
//! (`COMPASS_PMOTn_*`, `COMPASS_PMOT_EN`) with a second COMMAND_ACK. Arming,
//! or a ground station's COMMAND_ACK (MAVProxy's stop), ends it unsaved.
//!
//! In: the board's raw samples, the time. Out: the pulses to drive (in
//! place of the control cycle's), COMPASSMOT_STATUS, parameter writes. The
//! fit is [`crate::sensors::motor_cal`]'s.

use mavlink::dialects::ardupilotmega::*;

use super::calibration::cmd;
use super::sensing::RawImu;
use super::Vehicle;
use crate::mixer::{Outputs, NEUTRAL_PWM};
use crate::params::Param;
use crate::sensors::mag::MagCorrection;
use crate::sensors::motor_cal::MotorCal;

#[derive(Debug)]
pub struct MotorRun {
    cal: MotorCal,
    requester: (u8, u8),
    next_status_us: u64,
}

impl MotorRun {
    pub(super) fn new(now_us: u64, requester: (u8, u8)) -> MotorRun {
        MotorRun {
            cal: MotorCal::new(now_us),
            requester,
            next_status_us: now_us,
        }
    }
}

impl Vehicle {
    /// The pulses the motor calibration drives now (`None`: it is not
    /// running, or the vehicle was armed, which ends it).
    pub(super) fn motor_cal_outputs(&mut self, now_us: u64) -> Option<Outputs> {
        if self.armed && self.cal.motor.is_some() {
            self.stop_motor_cal("armed");
        }
        let run = self.cal.motor.as_ref()?;
        let lim = self.mixer_limits();
        let span = (lim.pwm_max.saturating_sub(NEUTRAL_PWM))
            .min(NEUTRAL_PWM.saturating_sub(lim.pwm_min)) as f64;
        Some(run.cal.thrust(now_us).map(|f| {
            (NEUTRAL_PWM as f64 + f * span)
                .round()
                .clamp(lim.pwm_min as f64, lim.pwm_max as f64) as u16
        }))
    }

    /// Ends the motor calibration early (a ground station's stop, arming):
    /// thrusters neutral, nothing saved.
    pub(super) fn stop_motor_cal(&mut self, why: &str) {
        if let Some(run) = self.cal.motor.take() {
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("Compassmot stopped ({why}): nothing saved"),
            );
            self.send_ack(
                cmd::PREFLIGHT_CALIBRATION,
                MavResult::MAV_RESULT_CANCELLED,
                run.requester,
            );
        }
    }

    pub(super) fn motor_cal_sample(&mut self, raw: &RawImu, now_us: u64) {
        // The compass without its motor compensation: what the fit is of.
        let c = MagCorrection {
            per_motor_mgauss_a: [[0.0; 3]; 3],
            ..self.mag_correction()
        };
        let field = c.apply(raw.mag_mgauss, [0.0; 3]).map(|v| v as f64);
        let rate = (raw.gyro_rad_s[2] - self.params.value(Param::INS_GYROFFS_Z)) as f64;
        let strength = field.iter().map(|v| v * v).sum::<f64>().sqrt().max(1.0);
        let Some(run) = self.cal.motor.as_mut() else {
            return;
        };
        run.cal.push(
            now_us,
            raw.time_us,
            field,
            rate,
            raw.currents_a.map(|v| v as f64),
        );
        let mut status = None;
        if now_us >= run.next_status_us {
            run.next_status_us = now_us + 500_000;
            let (k, current, interference) = run.cal.latest;
            let thrust = run.cal.thrust(now_us)[k.min(2)];
            let per_amp = run.cal.per_amp()[k.min(2)].unwrap_or([0.0; 3]);
            let msg = MavMessage::COMPASSMOT_STATUS(COMPASSMOT_STATUS_DATA {
                current: current.abs() as f32,
                CompensationX: -per_amp[0] as f32,
                CompensationY: -per_amp[1] as f32,
                CompensationZ: -per_amp[2] as f32,
                throttle: (thrust.abs() * 1000.0) as u16,
                interference: (interference / strength * 100.0).min(100.0) as u16,
            });
            status = Some(msg);
        }
        let done = run.cal.done(now_us);
        if let Some(m) = status {
            self.send(&m);
        }
        if !done {
            return;
        }
        let Some(run) = self.cal.motor.take() else {
            return;
        };
        let per_amp = run.cal.per_amp();
        if per_amp.iter().any(|k| k.is_none()) {
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Compassmot failed: a thruster drew no current",
            );
            self.send_ack(
                cmd::PREFLIGHT_CALIBRATION,
                MavResult::MAV_RESULT_FAILED,
                run.requester,
            );
            return;
        }
        let k = per_amp.map(|k| k.unwrap_or([0.0; 3]).map(|v| -v as f32));
        self.save_params(&[
            (Param::COMPASS_PMOT1_X, k[0][0]),
            (Param::COMPASS_PMOT1_Y, k[0][1]),
            (Param::COMPASS_PMOT1_Z, k[0][2]),
            (Param::COMPASS_PMOT2_X, k[1][0]),
            (Param::COMPASS_PMOT2_Y, k[1][1]),
            (Param::COMPASS_PMOT2_Z, k[1][2]),
            (Param::COMPASS_PMOT3_X, k[2][0]),
            (Param::COMPASS_PMOT3_Y, k[2][1]),
            (Param::COMPASS_PMOT3_Z, k[2][2]),
            (Param::COMPASS_PMOT_EN, 1.0),
        ]);
        let norm = |v: [f32; 3]| v.iter().map(|x| x * x).sum::<f32>().sqrt();
        self.status_text(
            MavSeverity::MAV_SEVERITY_INFO,
            &format!(
                "Calibration successful: {:.1} {:.1} {:.1} mGauss/A",
                norm(k[0]),
                norm(k[1]),
                norm(k[2])
            ),
        );
        self.send_ack(
            cmd::PREFLIGHT_CALIBRATION,
            MavResult::MAV_RESULT_ACCEPTED,
            run.requester,
        );
    }
}
