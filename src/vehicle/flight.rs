//! The control cycle and what shapes it: arming and mode changes. The modes
//! themselves are units in [`super::modes`]; this runs the current one.
//!
//! In: attitude samples (each runs one cycle), arming and mode requests.
//! Out: thruster pulses sent to the board in the same call as the sample that
//! caused them.

use mavlink::dialects::ardupilotmega::*;

use super::modes::{Cycle, EnterCtx, Mode, Requests};
use super::Vehicle;
use crate::mixer::{self, NEUTRAL};
use crate::params::Param;

impl Vehicle {
    /// One control cycle, on a new attitude sample.
    pub(super) fn run_control(&mut self, now_us: u64) {
        let att = self.estimator.attitude();
        let mut req = Requests::default();
        let demand = match (self.armed, att) {
            (false, Some(a)) => {
                // Disarmed: the heading follows the vehicle, ready for arming.
                self.hold.latch(a.yaw_rad);
                self.hold.reset_controllers();
                self.hold.last_sample_us = Some(a.time_us);
                None
            }
            (false, None) => None,
            (true, None) if self.mode.requires_attitude() => None,
            (true, att) => {
                let dt_s = match att {
                    Some(a) if self.mode.requires_attitude() => self.hold.advance(a.time_us),
                    _ => 0.0,
                };
                let fresh = self.pilot_fresh(now_us);
                let depth = self.depth_status(now_us);
                let mut cycle = Cycle {
                    now_us,
                    attitude: att,
                    dt_s,
                    pilot: self.pilot_demand(now_us),
                    yaw_stick: if fresh { self.sticks.yaw } else { 0.0 },
                    heave_stick: if fresh { self.sticks.heave } else { 0.0 },
                    depth,
                    params: &self.params,
                    hold: &mut self.hold,
                    requests: &mut req,
                };
                Some(self.active.run(&mut cycle))
            }
        };
        let lim = self.mixer_limits();
        self.outputs = match (req.raw_outputs, demand) {
            (Some(raw), Some(_)) => raw.map(|p| p.clamp(lim.pwm_min, lim.pwm_max)),
            (None, Some(d)) => mixer::mix(d, &lim),
            _ => NEUTRAL,
        };
        if let Some(p) = self.motor_cal_outputs(now_us) {
            self.outputs = p;
        }
        self.send_outputs(now_us);
        self.apply_requests(req, now_us);
    }

    /// Carries out what the mode asked for in its cycle.
    fn apply_requests(&mut self, req: Requests, now_us: u64) {
        for (sev, text) in req.texts {
            self.status_text(sev, &text);
        }
        for (p, value) in req.set_params {
            self.set_param_as_gcs(p, value);
        }
        if let Some((m, sev, text)) = req.switch_to {
            self.status_text(sev, &text);
            if self.enter_mode(m).is_err() {
                self.enter_manual();
            }
        }
        if let Some(back) = req.finished {
            if self.enter_mode(back).is_err() || !self.attitude_fresh(now_us) {
                self.enter_manual();
            }
            self.set_armed(false, true, now_us);
        }
    }

    /// Sets a parameter exactly as a ground station's PARAM_SET would:
    /// checked, persisted, echoed once on disk.
    pub(super) fn set_param_as_gcs(&mut self, p: Param, value: f32) {
        let mut id = [0u8; 16];
        let name = p.name().as_bytes();
        id[..name.len()].copy_from_slice(name);
        self.handle_param_set(&PARAM_SET_DATA {
            param_value: value,
            target_system: self.sys_id(),
            target_component: super::AUTOPILOT_COMP_ID,
            param_id: id.into(),
            param_type: p.def().kind.mav_type(),
        });
    }

    /// Arms or disarms; returns the ack result.
    pub fn set_armed(&mut self, arm: bool, force: bool, now_us: u64) -> MavResult {
        if arm == self.armed {
            return MavResult::MAV_RESULT_ACCEPTED;
        }
        if arm {
            if let Some(why) = self.params_problem.clone() {
                self.status_text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "PreArm: parameter file is broken:",
                );
                self.status_text(MavSeverity::MAV_SEVERITY_CRITICAL, &why);
                return MavResult::MAV_RESULT_FAILED;
            }
        }
        // The same checks SYS_STATUS's pre-arm bit reports (the broken file,
        // refused even when forced, is handled above).
        if arm && !force {
            if let Some(why) = self.prearm_failure(now_us) {
                self.status_text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    &format!("PreArm: {why}"),
                );
                return MavResult::MAV_RESULT_FAILED;
            }
        }
        self.armed = arm;
        self.armed_at_us = Some(now_us);
        if arm {
            // Each arming starts the pilot and GCS failsafes afresh: a latch
            // left from the last arming (tripped, then disarmed) must not
            // keep them from acting on this one.
            self.fs.pilot = false;
            self.fs.gcs = false;
        } else {
            self.js.clear_hold();
        }
        if let Some(a) = self.estimator.attitude() {
            self.hold.latch(a.yaw_rad);
        }
        self.hold.reset_controllers();
        self.status_text(
            MavSeverity::MAV_SEVERITY_INFO,
            if arm { "Armed" } else { "Disarmed" },
        );
        self.run_control(now_us);
        self.send_heartbeat();
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Enters the mode with ArduSub number `n`, or says why not.
    pub fn try_set_mode(&mut self, n: u32, now_us: u64) -> MavResult {
        let Some(m) = Mode::from_number(n) else {
            let name = super::modes::name_of(n).unwrap_or("unknown");
            let text = format!("{name} ({n}) not available, still {}", self.mode.name());
            self.status_text(MavSeverity::MAV_SEVERITY_WARNING, &text);
            // ArduSub's own reason for the modes this vehicle cannot fly.
            // (ArduSub acks these FAILED; rovpilot has always said DENIED,
            // and scripts written for it test that.)
            if let Some(why) = super::modes::refusal(n) {
                self.status_text(MavSeverity::MAV_SEVERITY_WARNING, why);
            }
            return MavResult::MAV_RESULT_DENIED;
        };
        if m.requires_attitude() && !self.attitude_fresh(now_us) {
            let text = format!(
                "{} needs a fresh attitude, still {}",
                m.name(),
                self.mode.name()
            );
            self.status_text(MavSeverity::MAV_SEVERITY_WARNING, &text);
            return MavResult::MAV_RESULT_TEMPORARILY_REJECTED;
        }
        match self.enter_mode(m) {
            Ok(()) => MavResult::MAV_RESULT_ACCEPTED,
            Err(why) => {
                let text = format!("{}: {why}, still {}", m.name(), self.mode.name());
                self.status_text(MavSeverity::MAV_SEVERITY_WARNING, &text);
                MavResult::MAV_RESULT_TEMPORARILY_REJECTED
            }
        }
    }

    /// MANUAL, which never refuses: where the failsafes fall back to.
    pub(super) fn enter_manual(&mut self) {
        if let Err(why) = self.enter_mode(Mode::MANUAL) {
            // MANUAL's entry has no condition; should one ever be added,
            // the failsafe still says why it could not fall back.
            self.status_text(MavSeverity::MAV_SEVERITY_CRITICAL, &why);
        }
    }

    /// Switches to `m` if its `enter` agrees (ArduSub's order: the new mode's
    /// entry first, then the old mode's exit), and announces it.
    pub(super) fn enter_mode(&mut self, m: Mode) -> Result<(), String> {
        if m != self.mode {
            let mut unit = m.make();
            let lim = self.mixer_limits();
            let applied_yaw_pwm = mixer::differential_pwm(&self.outputs, &lim);
            let applied_heave_pwm = mixer::heave_pwm(&self.outputs, &lim);
            let mut ctx = EnterCtx {
                from: self.mode,
                armed: self.armed,
                attitude: self.estimator.attitude(),
                applied_yaw_pwm,
                applied_heave_pwm,
                depth: self.depth_status(self.last_sample_us.unwrap_or(0)),
                params: &self.params,
                hold: &mut self.hold,
            };
            unit.enter(&mut ctx)?;
            self.active.exit(&mut self.hold);
            self.active = unit;
            self.hold.slew = None;
            self.js.clear_hold();
            self.mode = m;
            self.status_text(
                MavSeverity::MAV_SEVERITY_INFO,
                &format!("Mode {}", m.name()),
            );
        }
        self.send_heartbeat();
        Ok(())
    }
}
