//! ArduSub's indicators through the vehicle, on [`super::msgs_tests`]'s rig
//! (the simulated board in lock-step): streamed at 2 Hz with ArduSub's
//! names and values, moved by the gamepad's buttons of ArduSub's default
//! layout, the pilot gain scaling the thrust, and the tether's turns.

use std::collections::HashMap;

use mavlink::dialects::ardupilotmega::*;

use super::msgs_tests::Rig;

/// The default layout's buttons (BTNn_FUNCTION defaults, as ArduSub's).
const MOUNT_CENTER: u32 = 7;
const INPUT_HOLD: u32 = 8;
const TILT_DOWN: u32 = 9;
const TILT_UP: u32 = 10;
const GAIN_INC: u32 = 11;
const GAIN_DEC: u32 = 12;
const LIGHTS_DIMMER: u32 = 13;
const LIGHTS_BRIGHTER: u32 = 14;

impl Rig {
    /// The last value of each indicator, and how many of `name` came since
    /// `from` (an index into `seen`).
    fn indicators(&self, from: usize) -> (HashMap<String, f32>, Vec<String>) {
        let mut last = HashMap::new();
        let mut order = Vec::new();
        for m in &self.seen[from..] {
            if let MavMessage::NAMED_VALUE_FLOAT(n) = m {
                let name = n.name.to_str().unwrap_or("").to_string();
                order.push(name.clone());
                last.insert(name, n.value);
            }
        }
        (last, order)
    }

    /// `s` seconds of MANUAL_CONTROL at 25 Hz with `buttons` held and the
    /// yaw stick at `r`.
    fn hold_buttons(&mut self, s: f64, buttons: u32, r: i16) {
        for i in 0..(s * 50.0).round() as usize {
            if i % 2 == 0 {
                self.send(MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
                    target: 1,
                    r,
                    z: 500,
                    buttons: (buttons & 0xffff) as u16,
                    buttons2: (buttons >> 16) as u16,
                    ..Default::default()
                }));
            }
            self.step();
        }
    }

    fn press(&mut self, button: u32) {
        self.hold_buttons(0.1, 1 << button, 0);
        self.hold_buttons(0.1, 0, 0);
    }

    /// The port and starboard pulses of the last thruster command.
    fn rear_pulses(&self) -> (u16, u16) {
        self.seen
            .iter()
            .rev()
            .find_map(|m| match m {
                MavMessage::RC_CHANNELS_OVERRIDE(o) => Some((o.chan1_raw, o.chan2_raw)),
                _ => None,
            })
            .expect("a thruster command")
    }
}

fn get(v: &HashMap<String, f32>, name: &str) -> f32 {
    *v.get(name).unwrap_or_else(|| panic!("no {name} in {v:?}"))
}

#[test]
fn indicators_stream_at_2_hz_with_ardusubs_names_and_values() {
    let mut r = Rig::default();
    r.run_s(0.5);
    let from = r.seen.len();
    r.run_s(4.0);
    let (v, order) = r.indicators(from);
    let gains = order.iter().filter(|n| *n == "PilotGain").count();
    assert!((7..=9).contains(&gains), "{gains} PilotGain in 4 s");
    assert_eq!(
        &order[..9],
        [
            "CamTilt",
            "CamPan",
            "TetherTrn",
            "Lights1",
            "Lights2",
            "PilotGain",
            "InputHold",
            "RollPitch",
            "RFTarget"
        ]
    );
    assert_eq!(get(&v, "CamTilt"), 0.5);
    assert_eq!(get(&v, "CamPan"), 0.5);
    assert_eq!(get(&v, "TetherTrn"), 0.0);
    assert_eq!(get(&v, "Lights1"), 0.0);
    assert_eq!(get(&v, "Lights2"), 0.0);
    // JS_GAIN_DEFAULT.
    assert_eq!(get(&v, "PilotGain"), 0.5);
    assert_eq!(get(&v, "InputHold"), 0.0);
    assert!(get(&v, "RFTarget") < 0.0, "no rangefinder target");
}

#[test]
fn the_default_buttons_move_the_indicators_and_the_gain_scales_thrust() {
    let mut r = Rig::default();
    r.run_s(1.0);
    assert_eq!(r.arm(), MavResult::MAV_RESULT_ACCEPTED);
    // Full right yaw in MANUAL at the default gain, then one step up
    // (JS_GAIN_MIN 0.25 .. JS_GAIN_MAX 1.0 in 4 steps: 0.25 a step).
    r.hold_buttons(0.5, 0, 1000);
    let (p0, s0) = r.rear_pulses();
    r.hold_buttons(0.1, 1 << GAIN_INC, 1000);
    r.hold_buttons(0.5, 0, 1000);
    let (p1, s1) = r.rear_pulses();
    let (v, _) = r.indicators(0);
    assert_eq!(get(&v, "PilotGain"), 0.75);
    assert!(
        r.texts().iter().any(|t| t == "#Gain is 75%"),
        "{:?}",
        r.texts()
    );
    let d0 = p0 as f32 - s0 as f32;
    let d1 = p1 as f32 - s1 as f32;
    assert!(d0 > 0.0, "{p0} {s0}");
    assert!(
        (d1 / d0 - 1.5).abs() < 0.02,
        "thrust {d0} -> {d1}: not x1.5"
    );
    r.press(GAIN_DEC);
    r.press(GAIN_DEC);
    r.run_s(0.6);
    assert_eq!(get(&r.indicators(0).0, "PilotGain"), 0.25);

    // Lights: two steps brighter of JS_LIGHTS_STEPS 8, one dimmer.
    r.press(LIGHTS_BRIGHTER);
    r.press(LIGHTS_BRIGHTER);
    r.run_s(0.6);
    assert_eq!(get(&r.indicators(0).0, "Lights1"), 0.25);
    r.press(LIGHTS_DIMMER);
    r.run_s(0.6);
    assert_eq!(get(&r.indicators(0).0, "Lights1"), 0.125);

    // The mount moves while tilt is held (the whole range in 4 s), stops
    // at its end, and mount-center brings it back.
    r.hold_buttons(1.0, 1 << TILT_UP, 0);
    r.run_s(0.6);
    let up = get(&r.indicators(0).0, "CamTilt");
    assert!((up - 0.25).abs() < 0.03, "CamTilt after 1 s up: {up}");
    r.hold_buttons(6.0, 1 << TILT_DOWN, 0);
    r.run_s(0.6);
    assert_eq!(get(&r.indicators(0).0, "CamTilt"), 1.0);
    r.press(MOUNT_CENTER);
    r.run_s(0.6);
    assert_eq!(get(&r.indicators(0).0, "CamTilt"), 0.5);

    // Input hold: engaged with the surge stick out, reported.
    for _ in 0..5 {
        r.send(MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
            target: 1,
            x: 600,
            z: 500,
            ..Default::default()
        }));
        r.step();
    }
    r.send(MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        target: 1,
        x: 600,
        z: 500,
        buttons: 1 << INPUT_HOLD,
        ..Default::default()
    }));
    r.hold_buttons(0.6, 0, 0);
    assert_eq!(get(&r.indicators(0).0, "InputHold"), 1.0);
}

#[test]
fn tether_turns_follow_the_heading() {
    let mut p = crate::params::ParamStore::default();
    p.set("JS_GAIN_DEFAULT", 1.0).unwrap();
    let mut r = Rig::new(p, crate::sitl::board::BoardConfig::default());
    r.run_s(1.0);
    assert_eq!(r.arm(), MavResult::MAV_RESULT_ACCEPTED);
    // Turn left at full stick and count the quarter turns the ATTITUDE
    // stream shows.
    let from = r.seen.len();
    r.hold_buttons(60.0, 0, -1000);
    let yaws: Vec<f32> = r.seen[from..]
        .iter()
        .filter_map(|m| match m {
            MavMessage::ATTITUDE(a) => Some(a.yaw),
            _ => None,
        })
        .collect();
    let mut turned = 0.0f32;
    for w in yaws.windows(2) {
        turned += crate::model::wrap_pi(w[1] - w[0]);
    }
    r.run_s(0.6);
    let trn = get(&r.indicators(0).0, "TetherTrn");
    assert!(turned < -std::f32::consts::TAU, "turned only {turned} rad");
    let quarters = turned / std::f32::consts::FRAC_PI_2;
    assert!(
        (trn * 4.0 - quarters).abs() <= 1.0,
        "TetherTrn {trn} for {quarters:.2} quarter turns"
    );
}
