//! GUIDED (4): the heading is set by scripts, MAV_CMD_CONDITION_YAW (a step
//! or a slew at a rate) and SET_ATTITUDE_TARGET (answered with
//! ATTITUDE_TARGET); the pilot's sticks are ignored.

use mavlink::dialects::ardupilotmega::*;

use super::{Cycle, EnterCtx, FlightMode, Mode, ModeInfo};
use crate::mixer::Demand;
use crate::model::wrap_pi;
use crate::vehicle::Vehicle;

pub static INFO: ModeInfo = ModeInfo {
    number: 4,
    name: "GUIDED",
    requires_attitude: true,
    holds_heading: true,
    uses_pilot: false,
    auto: true,
    guided: true,
    make: || Box::new(Guided),
};

struct Guided;

impl FlightMode for Guided {
    fn enter(&mut self, ctx: &mut EnterCtx<'_>) -> Result<(), String> {
        super::engage_heading(ctx);
        Ok(())
    }

    fn run(&mut self, c: &mut Cycle<'_>) -> Demand {
        let Some(a) = c.attitude else {
            return Demand::default();
        };
        c.hold.slew(c.dt_s);
        Demand {
            yaw_pwm: c
                .hold
                .control(a.yaw_rad, a.yaw_rate_rad_s, c.dt_s, c.params),
            ..Demand::default()
        }
    }
}

impl Vehicle {
    /// MAV_CMD_CONDITION_YAW in GUIDED: param1 target (deg), param2 rate
    /// (deg/s, 0 = an immediate step), param3 direction (-1 ccw, 1 cw, 0
    /// shortest), param4 0 absolute / 1 relative.
    pub(in crate::vehicle) fn condition_yaw(&mut self, p: [f32; 7]) -> MavResult {
        if self.mode != Mode::GUIDED {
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
    pub(in crate::vehicle) fn set_attitude_target(
        &mut self,
        s: &SET_ATTITUDE_TARGET_DATA,
        now_us: u64,
    ) {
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
        if self.mode != Mode::GUIDED {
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
