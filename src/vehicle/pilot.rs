//! Pilot input: MANUAL_CONTROL (QGroundControl, MAVSDK, joysticks) and, as
//! ArduSub also accepts, RC_CHANNELS_OVERRIDE from a ground station (MAVProxy's
//! `rc` command): channel 3 throttle (heave), 4 yaw, 5 forward (surge).
//! Both become one normalised stick state; the pilot gain and thruster
//! authority are applied when the demand is taken. MANUAL_CONTROL's button
//! bits go to [`super::buttons`], whose actions (arm, disarm, modes) are
//! carried out here, and whose input hold shapes the sticks.

use crate::params::Param;
use mavlink::dialects::ardupilotmega::*;

use super::buttons::Action;
use super::Vehicle;
use crate::mixer::{self, Demand};

/// Stick positions, each in -1..1 (heave: positive up).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sticks {
    pub surge: f32,
    pub yaw: f32,
    pub heave: f32,
}

/// An RC channel's pulse as a stick position; 0 and 65535 mean "no change".
fn rc_axis(pwm: u16, old: f32) -> f32 {
    if pwm == 0 || pwm == u16::MAX {
        old
    } else {
        ((pwm as f32 - 1500.0) / 400.0).clamp(-1.0, 1.0)
    }
}

impl Vehicle {
    pub(super) fn handle_manual_control(&mut self, mc: &MANUAL_CONTROL_DATA, now_us: u64) {
        let axis = |v: i16| (v as f32 / 1000.0).clamp(-1.0, 1.0);
        let raw = Sticks {
            surge: axis(mc.x),
            yaw: axis(mc.r),
            heave: ((mc.z as f32 - 500.0) / 500.0).clamp(-1.0, 1.0),
        };
        // buttons2 (16-31) is a MAVLink 2 extension with no enable bit of
        // its own: absent, it reads 0, as ArduSub takes it.
        let bits = u32::from(mc.buttons) | (u32::from(mc.buttons2) << 16);
        let actions = self.js.update(bits, raw, self.armed, &self.params);
        // The mount moves for the time since the last frame, as the buttons
        // of this one hold it.
        if let Some(last) = self.last_pilot_us {
            self.js.move_mount(now_us.saturating_sub(last) as f32 / 1e6);
        }
        self.last_pilot_us = Some(now_us);
        for a in actions {
            self.button_action(a, now_us);
        }
        self.sticks = self.js.shape(raw);
    }

    /// Carries out what a gamepad button asked for.
    fn button_action(&mut self, a: Action, now_us: u64) {
        match a {
            Action::Arm => {
                self.set_armed(true, false, now_us);
            }
            Action::Disarm => {
                self.set_armed(false, true, now_us);
            }
            Action::Mode(n) => {
                self.try_set_mode(n, now_us);
            }
            Action::Say(text) => self.status_text(MavSeverity::MAV_SEVERITY_INFO, &text),
        }
    }

    pub(super) fn handle_rc_override(&mut self, o: &RC_CHANNELS_OVERRIDE_DATA, now_us: u64) {
        let s = self.sticks;
        self.sticks = Sticks {
            heave: rc_axis(o.chan3_raw, s.heave),
            yaw: rc_axis(o.chan4_raw, s.yaw),
            surge: rc_axis(o.chan5_raw, s.surge),
        };
        self.last_pilot_us = Some(now_us);
    }

    /// Whether the pilot's last input is younger than FS_PILOT_TIMEOUT.
    pub(super) fn pilot_fresh(&self, now_us: u64) -> bool {
        let timeout_us = (self.params.value(Param::FS_PILOT_TIMEOUT) * 1e6) as u64;
        self.last_pilot_us
            .is_some_and(|t| now_us.saturating_sub(t) <= timeout_us)
    }

    /// The pilot's demand now: neutral when the input is older than FS_PILOT_TIMEOUT.
    pub(super) fn pilot_demand(&self, now_us: u64) -> Demand {
        if !self.pilot_fresh(now_us) {
            return Demand::default();
        }
        let lim = self.mixer_limits();
        let span = (lim.pwm_max.saturating_sub(mixer::NEUTRAL_PWM))
            .min(mixer::NEUTRAL_PWM.saturating_sub(lim.pwm_min)) as f32;
        let k = self.js.gain(&self.params) * span;
        Demand {
            surge_pwm: self.sticks.surge * k,
            yaw_pwm: self.sticks.yaw * k,
            heave_pwm: self.sticks.heave * k * self.params.value(Param::JS_THR_GAIN),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rc_channels_map_to_sticks() {
        assert_eq!(rc_axis(1900, 0.3), 1.0);
        assert_eq!(rc_axis(1300, 0.3), -0.5);
        assert_eq!(rc_axis(0, 0.3), 0.3);
        assert_eq!(rc_axis(u16::MAX, -0.2), -0.2);
        assert_eq!(rc_axis(2500, 0.0), 1.0);
    }
}
