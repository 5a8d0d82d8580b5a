//! ArduSub's indicators: the NAMED_VALUE_FLOATs its `send_info` sends in
//! the EXTENDED_STATUS stream (2 Hz by default), with its names, order and
//! scaling, which Cockpit's Submarine widgets and QGroundControl's ArduSub
//! pages show: the camera mount's tilt and pan, the tether's turns, both
//! lights, the pilot gain, the input hold, the roll/pitch mode and the
//! rangefinder target.
//!
//! Owns the tether turn counter (quarter turns of the heading, as ArduSub's
//! `update_turn_counter`). In: the joystick state, the heading each control
//! cycle. Out: the messages.

use mavlink::dialects::ardupilotmega::*;

use super::buttons::{servo_norm, LIGHTS_MAX_PWM, LIGHTS_MIN_PWM};
use super::Vehicle;

/// Quarter turns of the vehicle since start, counted as ArduSub counts
/// them: the heading's quadrant (0-90, 90-180, 180-270, 270-360 deg), one
/// up for each step clockwise into the next, one down for each back.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TurnCounter {
    last: Option<u8>,
    pub quarter_turns: i32,
}

impl TurnCounter {
    /// The heading now (rad, any wrap).
    pub fn update(&mut self, yaw_rad: f32) {
        if !yaw_rad.is_finite() {
            return;
        }
        let turn = yaw_rad.rem_euclid(std::f32::consts::TAU);
        let q = ((turn / std::f32::consts::FRAC_PI_2) as u8).min(3);
        if let Some(last) = self.last {
            match (q + 4 - last) % 4 {
                1 => self.quarter_turns += 1,
                3 => self.quarter_turns -= 1,
                // Half a turn between two samples: no way to tell which
                // way (ArduSub counts nothing either).
                _ => {}
            }
        }
        self.last = Some(q);
    }

    /// Whole and part turns (TetherTrn).
    pub fn turns(&self) -> f32 {
        self.quarter_turns as f32 / 4.0
    }
}

/// ArduSub's "no rangefinder target" (SURFTRAK's invalid target, -1 cm).
const NO_RF_TARGET_M: f32 = -0.01;

/// A lights channel's pulse as ArduSub reports it: 0 off, 1 full.
fn lights_level(pwm: u16) -> f32 {
    (pwm.saturating_sub(LIGHTS_MIN_PWM)) as f32 / (LIGHTS_MAX_PWM - LIGHTS_MIN_PWM) as f32
}

impl Vehicle {
    /// The indicators, in the order ArduSub sends them.
    pub(super) fn indicators(&self, now_us: u64) -> Vec<MavMessage> {
        let m = &self.js.mount;
        let values = [
            ("CamTilt", 1.0 - (servo_norm(m.tilt_pwm) / 2.0 + 0.5)),
            ("CamPan", 1.0 - (servo_norm(m.pan_pwm) / 2.0 + 0.5)),
            ("TetherTrn", self.turns.turns()),
            ("Lights1", lights_level(self.js.lights_pwm)),
            ("Lights2", lights_level(self.js.lights2_pwm)),
            ("PilotGain", self.js.gain(&self.params)),
            ("InputHold", f32::from(u8::from(self.js.holding()))),
            // rovpilot has no roll/pitch trim mode (its board has no roll
            // or pitch actuator).
            ("RollPitch", 0.0),
            ("RFTarget", NO_RF_TARGET_M),
        ];
        let time_boot_ms = (now_us / 1000) as u32;
        values
            .into_iter()
            .map(|(name, value)| {
                MavMessage::NAMED_VALUE_FLOAT(NAMED_VALUE_FLOAT_DATA {
                    time_boot_ms,
                    name: name.into(),
                    value,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    #[test]
    fn turns_count_quarters_both_ways_across_north() {
        let mut t = TurnCounter::default();
        // Two full turns clockwise in 10 deg steps, from 5 deg.
        for i in 0..=72 {
            t.update((5.0 + 10.0 * i as f32).to_radians());
        }
        assert_eq!(t.quarter_turns, 8);
        assert_eq!(t.turns(), 2.0);
        // Back three quarters, through north, with a wrapped yaw (-pi..pi).
        for i in 0..=27 {
            let deg: f32 = 5.0 - 10.0 * i as f32;
            t.update(crate::model::wrap_pi(deg.to_radians()));
        }
        assert_eq!(t.quarter_turns, 5);
        // A jump of half a turn (95 -> 275 deg) counts nothing; a NaN is
        // ignored.
        t.update(95f32.to_radians() + PI);
        t.update(f32::NAN);
        assert_eq!(t.quarter_turns, 5);
    }

    #[test]
    fn lights_levels_span_zero_to_one() {
        assert_eq!(lights_level(1100), 0.0);
        assert_eq!(lights_level(1500), 0.5);
        assert_eq!(lights_level(1900), 1.0);
        assert_eq!(lights_level(0), 0.0);
    }
}
