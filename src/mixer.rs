//! Thruster mixing (pure maths): surge, yaw and heave demands in, three PWM
//! pulses out, for the vehicle's layout of two rear thrusters (port, starboard)
//! and one vertical thruster.
//!
//! Yaw is differential: the port thruster gets `surge + yaw`, the starboard one
//! `surge - yaw`. When the sum would saturate, surge gives way so that the
//! commanded yaw is kept (heading authority first, as ArduSub's mixer does).
//! Demands are offsets from neutral in PWM microseconds; `yaw_pwm` is the
//! paper's differential input `pwm_yaw`.

/// Neutral pulse of every thruster.
pub const NEUTRAL_PWM: u16 = 1500;

/// What the pilot or a controller asks of the thrusters, as offsets from neutral.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Demand {
    /// Forward thrust, both rear thrusters together, PWM offset.
    pub surge_pwm: f32,
    /// Differential thrust (positive turns to starboard, yaw increasing), PWM offset.
    pub yaw_pwm: f32,
    /// Vertical thrust (positive up, as ArduSub's throttle), PWM offset.
    pub heave_pwm: f32,
}

/// Output limits and directions (from MOT_* parameters).
#[derive(Debug, Clone, Copy)]
pub struct MixerLimits {
    pub pwm_min: u16,
    pub pwm_max: u16,
    /// +1 or -1 per thruster: port rear, starboard rear, vertical.
    pub direction: [f32; 3],
}

impl Default for MixerLimits {
    fn default() -> Self {
        MixerLimits {
            pwm_min: 1100,
            pwm_max: 1900,
            direction: [1.0; 3],
        }
    }
}

/// Pulses for the three thrusters: port rear, starboard rear, vertical.
pub type Outputs = [u16; 3];

/// All thrusters at neutral.
pub const NEUTRAL: Outputs = [NEUTRAL_PWM; 3];

/// Mixes a demand into pulses within the limits. Non-finite demands give neutral.
pub fn mix(d: Demand, lim: &MixerLimits) -> Outputs {
    if ![d.surge_pwm, d.yaw_pwm, d.heave_pwm]
        .iter()
        .all(|v| v.is_finite())
    {
        return NEUTRAL;
    }
    // Symmetric authority: the smaller of the two sides of neutral.
    let span = (lim.pwm_max.saturating_sub(NEUTRAL_PWM))
        .min(NEUTRAL_PWM.saturating_sub(lim.pwm_min)) as f32;
    let yaw = d.yaw_pwm.clamp(-span, span);
    let room = span - yaw.abs();
    let surge = d.surge_pwm.clamp(-room, room);
    let heave = d.heave_pwm.clamp(-span, span);
    let out = |v: f32, dir: f32| -> u16 {
        let dir = if dir < 0.0 { -1.0 } else { 1.0 };
        let p = NEUTRAL_PWM as f32 + dir * v;
        p.round().clamp(lim.pwm_min as f32, lim.pwm_max as f32) as u16
    };
    [
        out(surge + yaw, lim.direction[0]),
        out(surge - yaw, lim.direction[1]),
        out(heave, lim.direction[2]),
    ]
}

/// The differential PWM a set of pulses applies (the plant's input), undoing
/// the thruster directions.
pub fn differential_pwm(o: &Outputs, lim: &MixerLimits) -> f32 {
    let d = |i: usize| {
        let dir = if lim.direction[i] < 0.0 { -1.0 } else { 1.0 };
        dir * (o[i] as f32 - NEUTRAL_PWM as f32)
    };
    (d(0) - d(1)) / 2.0
}

/// The vertical thruster's offset a set of pulses applies, undoing its
/// direction (positive up).
pub fn heave_pwm(o: &Outputs, lim: &MixerLimits) -> f32 {
    let dir = if lim.direction[2] < 0.0 { -1.0 } else { 1.0 };
    dir * (o[2] as f32 - NEUTRAL_PWM as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_is_differential_and_surge_common() {
        let lim = MixerLimits::default();
        let o = mix(
            Demand {
                surge_pwm: 100.0,
                yaw_pwm: 50.0,
                heave_pwm: -20.0,
            },
            &lim,
        );
        assert_eq!(o, [1650, 1550, 1480]);
        assert_eq!(differential_pwm(&o, &lim), 50.0);
    }

    #[test]
    fn saturation_keeps_yaw_authority() {
        let lim = MixerLimits::default();
        let o = mix(
            Demand {
                surge_pwm: 400.0,
                yaw_pwm: 300.0,
                heave_pwm: 0.0,
            },
            &lim,
        );
        assert_eq!(o, [1900, 1300, 1500]);
        assert_eq!(differential_pwm(&o, &lim), 300.0);
    }

    #[test]
    fn reversed_thruster_and_bad_input() {
        let lim = MixerLimits {
            direction: [-1.0, 1.0, 1.0],
            ..Default::default()
        };
        let o = mix(
            Demand {
                yaw_pwm: 100.0,
                ..Default::default()
            },
            &lim,
        );
        assert_eq!(o[0], 1400);
        assert_eq!(differential_pwm(&o, &lim), 100.0);
        let nan = Demand {
            yaw_pwm: f32::NAN,
            ..Default::default()
        };
        assert_eq!(mix(nan, &lim), NEUTRAL);
    }
}
