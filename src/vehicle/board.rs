//! The vehicle's side of the board link: what the board sends (SCALED_IMU
//! or ATTITUDE, which run the control cycle; POWER_STATUS, the payload's
//! NAMED_VALUE_INT, STATUSTEXT, SYS_STATUS's sensor health, the depth
//! sensor's SCALED_PRESSURE2) and what it is
//! sent (the thruster pulses as RC_CHANNELS_OVERRIDE, addressed to the
//! board that spoke first), with the board's liveness and the mixer's
//! limits from the parameters.
//!
//! In: board frames with the daemon's time. Out: the estimator's samples,
//! control cycles, RC_CHANNELS_OVERRIDE frames.

use mavlink::dialects::ardupilotmega::*;

use super::{payload, Vehicle};
use crate::mav::Frame;
use crate::mixer::{MixerLimits, NEUTRAL};
use crate::params::Param;
use crate::sensors::estimator::Attitude;

impl Vehicle {
    pub(super) fn board_timeout_us(&self) -> u64 {
        self.params.value(Param::BRD_TIMEOUT_MS) as u64 * 1000
    }

    /// True when the board's attitude samples are recent enough to act on.
    pub fn attitude_fresh(&self, now_us: u64) -> bool {
        self.last_sample_us
            .is_some_and(|t| now_us.saturating_sub(t) <= self.board_timeout_us())
            && self.estimator.attitude().is_some()
    }

    pub(super) fn board_alive(&self, now_us: u64) -> bool {
        self.last_board_us
            .is_some_and(|t| now_us.saturating_sub(t) <= self.board_timeout_us())
    }

    pub(super) fn mixer_limits(&self) -> MixerLimits {
        let p = &self.params;
        MixerLimits {
            pwm_min: p.value(Param::MOT_PWM_MIN) as u16,
            pwm_max: p.value(Param::MOT_PWM_MAX) as u16,
            direction: [
                p.value(Param::MOT_1_DIRECTION),
                p.value(Param::MOT_2_DIRECTION),
                p.value(Param::MOT_3_DIRECTION),
            ],
        }
    }

    /// A frame from the board: its IMU or attitude runs the control cycle;
    /// its supply, payload, status texts and sensor health are kept.
    pub(super) fn handle_board_frame(&mut self, frame: &Frame, now_us: u64) {
        self.last_board_us = Some(now_us);
        if self.board_id.is_none() {
            self.board_id = Some((frame.sys_id(), frame.comp_id()));
        }
        self.hand_sim_params();
        let sample = match frame.decode() {
            Ok(MavMessage::SCALED_IMU(m)) => {
                self.board_imu = Some(m.clone());
                self.corrected_sample(&m)
            }
            Ok(MavMessage::SCALED_PRESSURE2(m)) => {
                self.on_board_pressure(&m, now_us);
                return;
            }
            Ok(MavMessage::SIM_STATE(st)) => {
                self.on_sim_state(st);
                return;
            }
            Ok(MavMessage::ATTITUDE(a)) => {
                let att = Attitude {
                    time_us: a.time_boot_ms as u64 * 1000,
                    roll_rad: a.roll,
                    pitch_rad: a.pitch,
                    yaw_rad: a.yaw,
                    roll_rate_rad_s: a.rollspeed,
                    pitch_rate_rad_s: a.pitchspeed,
                    yaw_rate_rad_s: a.yawspeed,
                };
                if [a.roll, a.pitch, a.yaw].iter().all(|v| v.is_finite()) {
                    self.estimator.set(att);
                    self.depth_step_without_imu(att.time_us);
                    self.on_sample(now_us);
                }
                return;
            }
            Ok(MavMessage::POWER_STATUS(p)) => {
                if p.flags
                    .contains(MavPowerStatus::MAV_POWER_STATUS_SERVO_VALID)
                {
                    self.supply = Some((p.Vservo, now_us));
                }
                return;
            }
            Ok(MavMessage::NAMED_VALUE_INT(n)) => {
                self.on_board_named_int(&n, now_us);
                return;
            }
            Ok(MavMessage::STATUSTEXT(t)) => {
                self.relay_board_text(&t);
                return;
            }
            Ok(MavMessage::SYS_STATUS(st)) => {
                let mag = MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_MAG;
                let claimed =
                    st.onboard_control_sensors_present | st.onboard_control_sensors_enabled;
                self.board_mag_unhealthy =
                    claimed.contains(mag) && !st.onboard_control_sensors_health.contains(mag);
                self.on_board_baro_health(&st);
                return;
            }
            _ => return,
        };
        let mut sample = sample;
        self.board_has_mag |= sample.mag.iter().any(|v| *v != 0.0);
        if self.board_mag_unhealthy {
            // A zero field is "no magnetometer" to the estimator.
            sample.mag = [0.0; 3];
        }
        self.estimator.config = self.estimator_config();
        if let Some(att) = self.estimator.update(&sample) {
            self.depth_imu_step(&sample, &att);
            self.report_mag_use();
            self.calibration_sample(now_us);
            self.on_sample(now_us);
        }
    }

    /// The control cycle: runs on every new attitude sample and sends the
    /// thruster command in the same call.
    pub(super) fn on_sample(&mut self, now_us: u64) {
        self.last_sample_us = Some(now_us);
        if let Some(a) = self.estimator.attitude() {
            self.turns.update(a.yaw_rad);
            self.cycles.record(now_us, a.time_us);
        }
        self.run_control(now_us);
    }

    /// How the control cycles have come since start.
    pub fn cycle_stats(&self) -> &super::cycles::CycleStats {
        &self.cycles
    }

    /// The status was written: the next window of the gaps begins.
    pub fn next_cycle_window(&mut self) {
        self.cycles.next_window();
    }

    /// The board's latest turbidity reading, if it has sent one.
    pub fn turbidity(&self) -> Option<payload::Turbidity> {
        self.payload.turbidity
    }

    /// Sets the thrusters neutral and sends that to the board now (the daemon
    /// is stopping); returns false when no board has been heard from.
    pub fn stop_thrusters(&mut self, now_us: u64) -> bool {
        self.outputs = NEUTRAL;
        self.send_outputs(now_us);
        self.board_id.is_some()
    }

    /// Sends the current pulses to the board as RC_CHANNELS_OVERRIDE.
    pub(super) fn send_outputs(&mut self, now_us: u64) {
        let Some((bs, bc)) = self.board_id else {
            return;
        };
        let [p, s, v] = self.outputs;
        self.send(&MavMessage::RC_CHANNELS_OVERRIDE(
            RC_CHANNELS_OVERRIDE_DATA {
                chan1_raw: p,
                chan2_raw: s,
                chan3_raw: v,
                // The lights (JS_LIGHTS_STEPS, the lights buttons).
                chan4_raw: self.js.lights_pwm,
                target_system: bs,
                target_component: bc,
                ..Default::default()
            },
        ));
        self.last_output_us = Some(now_us);
    }
}
