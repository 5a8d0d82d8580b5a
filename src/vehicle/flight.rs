//! The control cycle and what shapes it: arming, mode changes, and heading
//! hold (STABILIZE, GUIDED, SURFACE) around the paper's PI controller.
//!
//! In: attitude samples (each runs one cycle), pilot sticks, heading commands
//! (MAV_CMD_CONDITION_YAW, SET_ATTITUDE_TARGET). Out: thruster pulses sent to
//! the board in the same call as the sample that caused them.

use crate::params::Param;
use mavlink::dialects::ardupilotmega::*;

use super::modes::Mode;
use super::Vehicle;
use crate::control::pi::{PiConfig, YawPi};
use crate::mixer::{self, Demand, NEUTRAL};
use crate::model::wrap_pi;

/// After the yaw stick returns to centre, the heading is latched this much later.
pub const RELATCH_DELAY_US: u64 = 250_000;

/// Heading hold's state.
#[derive(Debug, Clone, Default)]
pub struct HeadingHold {
    /// Heading being held, rad, wrapped to (-pi, pi].
    pub target_rad: f32,
    /// GUIDED: signed angle still to turn and the rate to turn it at.
    slew: Option<(f32, f32)>,
    /// STABILIZE: the yaw stick was outside the dead zone at the last cycle.
    stick_active: bool,
    /// STABILIZE: board time the stick returned to centre.
    released_at_us: Option<u64>,
    /// The controller.
    pub pi: YawPi,
    /// Board time of the last control cycle.
    last_sample_us: Option<u64>,
}

impl HeadingHold {
    /// Holds `yaw` from now on.
    fn latch(&mut self, yaw_rad: f32) {
        self.target_rad = wrap_pi(yaw_rad);
        self.slew = None;
        self.stick_active = false;
        self.released_at_us = None;
    }
}

impl Vehicle {
    pub(super) fn pi_config(&self) -> PiConfig {
        let p = &self.params;
        PiConfig {
            kp: p.value(Param::YAW_KP),
            ki: p.value(Param::YAW_KI),
            imax_pwm: p.value(Param::YAW_IMAX),
            limit_pwm: p.value(Param::THR_LIMIT),
        }
    }

    /// One control cycle, on a new attitude sample.
    pub(super) fn run_control(&mut self, now_us: u64) {
        let att = self.estimator.attitude();
        let demand = match (self.armed, att) {
            (false, Some(a)) => {
                // Disarmed: the heading follows the vehicle, ready for arming.
                self.hold.latch(a.yaw_rad);
                self.hold.pi.reset();
                self.hold.last_sample_us = Some(a.time_us);
                None
            }
            (false, None) => None,
            (true, _) if self.mode == Mode::Manual => Some(self.pilot_demand(now_us)),
            (true, None) => None,
            (true, Some(a)) => Some(self.heading_cycle(a.time_us, a.yaw_rad, now_us)),
        };
        self.outputs = match demand {
            Some(d) => mixer::mix(d, &self.mixer_limits()),
            None => NEUTRAL,
        };
        self.send_outputs(now_us);
    }

    fn heading_cycle(&mut self, sample_us: u64, yaw_rad: f32, now_us: u64) -> Demand {
        let dt_s = match self.hold.last_sample_us {
            Some(t) if sample_us > t && sample_us - t <= 500_000 => (sample_us - t) as f32 * 1e-6,
            _ => 0.0,
        };
        self.hold.last_sample_us = Some(sample_us);
        let pilot = self.pilot_demand(now_us);
        let dz = self.params.value(Param::YAW_DZ);
        let rate_max = self.params.value(Param::YAW_RATE_MAX).to_radians();
        let stick = if self.pilot_fresh(now_us) {
            self.sticks.yaw
        } else {
            0.0
        };
        let h = &mut self.hold;
        match self.mode {
            Mode::Stabilize => {
                if stick.abs() > dz {
                    let s = (stick.abs() - dz) / (1.0 - dz).max(1e-3) * stick.signum();
                    let rate = s * rate_max;
                    h.target_rad = wrap_pi(h.target_rad + rate * dt_s);
                    h.stick_active = true;
                    h.released_at_us = None;
                } else if h.stick_active {
                    h.stick_active = false;
                    h.released_at_us = Some(sample_us);
                }
                if let Some(t) = h.released_at_us {
                    if sample_us.saturating_sub(t) >= RELATCH_DELAY_US {
                        h.latch(yaw_rad);
                    }
                }
            }
            Mode::Guided => {
                if let Some((remaining, rate)) = h.slew {
                    let step = (rate * dt_s).min(remaining.abs()) * remaining.signum();
                    h.target_rad = wrap_pi(h.target_rad + step);
                    let left = remaining - step;
                    h.slew = (left.abs() > 1e-6).then_some((left, rate));
                }
            }
            Mode::Surface | Mode::Manual => {}
        }
        let cfg = self.pi_config();
        let yaw_pwm = self
            .hold
            .pi
            .update(self.hold.target_rad, yaw_rad, dt_s, &cfg);
        match self.mode {
            Mode::Stabilize => Demand { yaw_pwm, ..pilot },
            Mode::Surface => Demand {
                surge_pwm: 0.0,
                yaw_pwm,
                heave_pwm: self.params.value(Param::SURF_PWM),
            },
            _ => Demand {
                yaw_pwm,
                ..Demand::default()
            },
        }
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
        let needs_attitude =
            self.params.value(Param::ARMING_CHECK) != 0.0 || self.mode.holds_heading();
        if arm && !force && needs_attitude && !self.attitude_fresh(now_us) {
            self.status_text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "PreArm: no fresh attitude from the board",
            );
            return MavResult::MAV_RESULT_FAILED;
        }
        self.armed = arm;
        self.armed_at_us = Some(now_us);
        if let Some(a) = self.estimator.attitude() {
            self.hold.latch(a.yaw_rad);
        }
        self.hold.pi.reset();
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
            return MavResult::MAV_RESULT_DENIED;
        };
        if m.holds_heading() && !self.attitude_fresh(now_us) {
            let text = format!(
                "{} needs a fresh attitude, still {}",
                m.name(),
                self.mode.name()
            );
            self.status_text(MavSeverity::MAV_SEVERITY_WARNING, &text);
            return MavResult::MAV_RESULT_TEMPORARILY_REJECTED;
        }
        self.enter_mode(m);
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Switches mode without a jump of the thrusters: from MANUAL the current
    /// heading is latched and the integrator preloaded with the yaw thrust
    /// being applied; between heading modes target and integrator carry over.
    pub(super) fn enter_mode(&mut self, m: Mode) {
        if m != self.mode {
            if m.holds_heading() && !self.mode.holds_heading() {
                if let Some(a) = self.estimator.attitude() {
                    self.hold.latch(a.yaw_rad);
                }
                let applied = mixer::differential_pwm(&self.outputs, &self.mixer_limits());
                let cfg = self.pi_config();
                self.hold
                    .pi
                    .preload(if self.armed { applied } else { 0.0 }, &cfg);
                self.hold.last_sample_us = self.estimator.attitude().map(|a| a.time_us);
            }
            self.hold.slew = None;
            self.mode = m;
            self.status_text(
                MavSeverity::MAV_SEVERITY_INFO,
                &format!("Mode {}", m.name()),
            );
        }
        self.send_heartbeat();
    }

    /// MAV_CMD_CONDITION_YAW in GUIDED: param1 target (deg), param2 rate
    /// (deg/s, 0 = an immediate step), param3 direction (-1 ccw, 1 cw, 0
    /// shortest), param4 0 absolute / 1 relative.
    pub(super) fn condition_yaw(&mut self, p: [f32; 7]) -> MavResult {
        if self.mode != Mode::Guided {
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "CONDITION_YAW needs GUIDED",
            );
            return MavResult::MAV_RESULT_DENIED;
        }
        let [angle, rate, dir, rel, ..] = p;
        let ok = angle.is_finite()
            && rate.is_finite()
            && rate >= 0.0
            && [-1.0, 0.0, 1.0].contains(&dir)
            && (rel == 0.0 || rel == 1.0)
            && (rel == 1.0 || (0.0..=360.0).contains(&angle));
        if !ok {
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "CONDITION_YAW: bad parameters",
            );
            return MavResult::MAV_RESULT_DENIED;
        }
        let mut delta = if rel == 1.0 {
            if dir == -1.0 {
                -angle.abs().to_radians()
            } else if dir == 1.0 {
                angle.abs().to_radians()
            } else {
                angle.to_radians()
            }
        } else {
            wrap_pi(angle.to_radians() - self.hold.target_rad)
        };
        if rel == 0.0 {
            if dir == 1.0 && delta < 0.0 {
                delta += std::f32::consts::TAU;
            } else if dir == -1.0 && delta > 0.0 {
                delta -= std::f32::consts::TAU;
            }
        }
        if rate == 0.0 {
            self.hold.target_rad = wrap_pi(self.hold.target_rad + delta);
            self.hold.slew = None;
        } else {
            self.hold.slew = Some((delta, rate.to_radians()));
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// SET_ATTITUDE_TARGET in GUIDED: the quaternion's yaw becomes the heading
    /// target; answered with ATTITUDE_TARGET.
    pub(super) fn set_attitude_target(&mut self, s: &SET_ATTITUDE_TARGET_DATA, now_us: u64) {
        if s.type_mask
            .contains(AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE)
        {
            return;
        }
        let [w, x, y, z] = s.q;
        let norm = (w * w + x * x + y * y + z * z).sqrt();
        if !norm.is_finite() || norm < 0.5 {
            self.rejected_frames += 1;
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "SET_ATTITUDE_TARGET: bad quaternion",
            );
            return;
        }
        if self.mode != Mode::Guided {
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "SET_ATTITUDE_TARGET needs GUIDED",
            );
            return;
        }
        let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
        self.hold.target_rad = wrap_pi(yaw);
        self.hold.slew = None;
        let (sh, ch) = (self.hold.target_rad / 2.0).sin_cos();
        self.send(&MavMessage::ATTITUDE_TARGET(ATTITUDE_TARGET_DATA {
            time_boot_ms: (now_us / 1000) as u32,
            q: [ch, 0.0, 0.0, sh],
            type_mask: AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                | AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
                | AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE,
            ..Default::default()
        }));
    }
}
