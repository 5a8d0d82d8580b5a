//! Property tests (proptest) for what outside input reaches: the PI
//! controller, the attitude estimator, the parameter store and the frame
//! splitter. Each holds for every generated case, not only the chosen ones.

use mavlink::dialects::ardupilotmega::*;
use proptest::prelude::*;
use rovpilot::control::{Pi, PiConfig};
use rovpilot::mav::{Encoder, Splitter};
use rovpilot::params::{ParamStore, PARAMS};
use rovpilot::sensors::estimator::{wrap_pi, Estimator, EstimatorConfig, ImuSample};

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        -1e6f32..1e6f32,
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(0.0f32),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// The controller's output is always finite and within the limit,
    /// whatever it is fed, and NaN anywhere gives 0.
    #[test]
    fn pi_output_is_bounded(
        steps in prop::collection::vec((any_f32(), any_f32(), 0.0f32..1.0f32), 1..50),
        kp in 0.0f32..2000.0, ki in 0.0f32..2000.0, limit in 10.0f32..400.0,
    ) {
        let cfg = PiConfig { kp, ki, imax_pwm: limit, limit_pwm: limit };
        let mut pi = Pi::new();
        for (target, yaw, dt) in steps {
            let u = pi.update(target, yaw, dt, &cfg);
            prop_assert!(u.is_finite() && u.abs() <= limit, "u = {u}");
            if !(target.is_finite() && yaw.is_finite()) {
                prop_assert_eq!(u, 0.0);
            }
            prop_assert!(pi.integral_pwm().abs() <= limit);
        }
    }

    /// Wrapping lands in (-pi, pi] and keeps the angle modulo a turn.
    #[test]
    fn wrap_is_in_range(a in -1e4f32..1e4f32) {
        let w = wrap_pi(a);
        prop_assert!(w > -std::f32::consts::PI - 1e-6 && w <= std::f32::consts::PI + 1e-6);
        let turns = (a - w) / std::f32::consts::TAU;
        prop_assert!((turns - turns.round()).abs() < 1e-3, "{a} -> {w}");
    }

    /// The estimator stays finite with a wrapped heading for any finite
    /// samples in any order of time.
    #[test]
    fn estimator_outputs_are_finite(
        samples in prop::collection::vec(
            (0u64..10_000_000, prop::array::uniform3(-30.0f32..30.0), prop::array::uniform3(-2000.0f32..2000.0),
             prop::array::uniform3(-600.0f32..600.0)), 1..60),
    ) {
        let mut e = Estimator::new(EstimatorConfig::default());
        for (t, g, a, m) in samples {
            if let Some(att) = e.update(&ImuSample { time_us: t, gyro_rad_s: g, accel: a, mag: m }) {
                for v in [att.roll_rad, att.pitch_rad, att.yaw_rad, att.yaw_rate_rad_s] {
                    prop_assert!(v.is_finite(), "{att:?}");
                }
                prop_assert!(att.yaw_rad.abs() <= std::f32::consts::PI + 1e-5);
            }
        }
    }

    /// A set either stores a value the table accepts, or changes nothing.
    #[test]
    fn param_set_stores_valid_values_or_nothing(index in 0usize..PARAMS.len(), value in any_f32()) {
        let mut s = ParamStore::default();
        let name = PARAMS[index].name;
        let before = s.get(name).unwrap();
        match s.set(name, value) {
            Ok(_) => {
                let v = s.get(name).unwrap();
                prop_assert!(v.is_finite() && v >= PARAMS[index].min && v <= PARAMS[index].max);
            }
            Err(_) => prop_assert_eq!(s.get(name).unwrap(), before),
        }
    }

    /// Arbitrary bytes never break the splitter, and a good frame after
    /// noise without start bytes is found whole.
    #[test]
    fn splitter_survives_noise(
        noise in prop::collection::vec(any::<u8>(), 0..600),
        chunk in 1usize..64,
    ) {
        let mut enc = Encoder::new(1, 1);
        let good = enc.encode(&MavMessage::ATTITUDE(ATTITUDE_DATA { yaw: 1.25, ..Default::default() }));
        let mut s = Splitter::new();
        s.push(&noise, |_| {});
        let clean: Vec<u8> = noise.iter().copied().filter(|b| *b != 0xFD && *b != 0xFE).collect();
        let mut s2 = Splitter::new();
        let mut bytes = clean.clone();
        bytes.extend_from_slice(good.bytes());
        let mut found = Vec::new();
        for c in bytes.chunks(chunk) {
            s2.push(c, |f| found.push(f));
        }
        prop_assert!(found.iter().any(|f| f.bytes() == good.bytes()), "lost after {} bytes", clean.len());
    }
}
