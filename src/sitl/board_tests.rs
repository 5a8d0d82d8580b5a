//! The simulated board's own tests: commands, reports, the supply, seeds.

use super::*;
use mavlink::MessageData;

#[test]
fn attitude_board_reports_the_wrapped_heading() {
    let mut b = SitlBoard::new(BoardConfig {
        sensor: SensorOutput::Attitude,
        initial_yaw_rad: 3.0,
        gyro_noise_rad_s: 0.0,
        ..BoardConfig::default()
    })
    .unwrap();
    b.handle(&override_frame(1700, 1300));
    let mut last = None;
    for _ in 0..200 {
        for f in b.step() {
            b.handle(&override_frame(1700, 1300));
            if let Ok(MavMessage::ATTITUDE(a)) = f.decode() {
                last = Some(a);
            }
        }
    }
    let a = last.expect("ATTITUDE frames");
    let truth = wrap_pi(b.yaw_rad());
    assert!(b.yaw_rad() > std::f64::consts::PI, "the turn crossed pi");
    assert!((a.yaw as f64 - truth).abs() < 1e-6, "{} vs {truth}", a.yaw);
    assert!(a.yawspeed.abs() > 0.01);
}

fn override_frame(p: u16, s: u16) -> Frame {
    Encoder::new(1, 1).encode(&MavMessage::RC_CHANNELS_OVERRIDE(
        RC_CHANNELS_OVERRIDE_DATA {
            chan1_raw: p,
            chan2_raw: s,
            chan3_raw: 1500,
            target_system: 1,
            target_component: BOARD_COMP_ID,
            ..Default::default()
        },
    ))
}

#[test]
fn only_the_vehicle_drives_the_thrusters() {
    let mut b = SitlBoard::new(BoardConfig::default()).unwrap();
    // A ground station (255, 190) addressing the board itself.
    let from_gcs = Encoder::new(255, 190).encode(&MavMessage::RC_CHANNELS_OVERRIDE(
        RC_CHANNELS_OVERRIDE_DATA {
            chan1_raw: 1900,
            chan2_raw: 1100,
            target_system: 1,
            target_component: BOARD_COMP_ID,
            ..Default::default()
        },
    ));
    // Another component of the vehicle's own system is refused too.
    let from_other = Encoder::new(1, 191).encode(&from_gcs.decode().unwrap());
    for f in [&from_gcs, &from_other] {
        b.handle(f);
        b.step();
        assert_eq!(b.pulses(), NEUTRAL, "obeyed {}:{}", f.sys_id(), f.comp_id());
    }
    b.handle(&override_frame(1900, 1100));
    b.step();
    assert_eq!(b.pulses()[0], 1900, "the vehicle's own command");
}

#[test]
fn reports_turbidity_once_a_second() {
    let mut b = SitlBoard::new(BoardConfig::default()).unwrap();
    let mut mv = Vec::new();
    for _ in 0..(50 * 10) {
        for f in b.step() {
            if let Ok(MavMessage::NAMED_VALUE_INT(n)) = f.decode() {
                assert_eq!(n.name.to_str().unwrap(), "TURB_MV");
                mv.push(n.value);
            }
        }
    }
    assert_eq!(mv.len(), 10, "{mv:?}");
    assert!(mv.iter().all(|v| (3600..=4100).contains(v)), "{mv:?}");
    assert!(
        mv.windows(2).any(|w| w[0] != w[1]),
        "a varying signal: {mv:?}"
    );
}

#[test]
fn turns_when_commanded_and_goes_neutral_when_commands_stop() {
    let mut b = SitlBoard::new(BoardConfig::default()).unwrap();
    for _ in 0..100 {
        b.handle(&override_frame(1600, 1400));
        b.step();
    }
    assert_eq!(b.differential_pwm(), 100.0);
    let yaw = b.yaw_rad();
    assert!(yaw > 0.1, "{yaw}");
    for _ in 0..30 {
        b.step();
    }
    assert_eq!(b.pulses(), NEUTRAL);
}

#[test]
fn supply_sags_under_thrust_and_is_reported() {
    let mut b = SitlBoard::new(BoardConfig::default()).unwrap();
    let power = |frames: &[Frame]| {
        frames.iter().find_map(|f| match f.decode() {
            Ok(MavMessage::POWER_STATUS(p)) => Some(p.Vservo),
            _ => None,
        })
    };
    let frames: Vec<Frame> = (0..50).flat_map(|_| b.step()).collect();
    let n = frames
        .iter()
        .filter(|f| f.msg_id() == POWER_STATUS_DATA::ID)
        .count();
    assert_eq!(n, 2, "2 Hz");
    // At rest: 12 V less 0.3 A through 0.1 ohm.
    assert_eq!(power(&frames), Some(11_970));
    // Both rear thrusters at full offset: 20 A more, 2 V less.
    let mut seen = Vec::new();
    for _ in 0..50 {
        b.handle(&override_frame(1900, 1100));
        seen.extend(b.step());
    }
    assert!((b.supply_current_a() - 20.3).abs() < 1e-9);
    assert!((b.supply_v() - 9.97).abs() < 1e-9);
    assert_eq!(power(&seen), Some(9_970));
}

#[test]
fn same_seed_same_samples() {
    let run = || {
        let mut b = SitlBoard::new(BoardConfig::default()).unwrap();
        (0..20)
            .flat_map(|_| b.step())
            .map(|f| f.bytes().to_vec())
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

#[test]
fn sends_heartbeat_and_imu() {
    let mut b = SitlBoard::new(BoardConfig::default()).unwrap();
    let frames: Vec<Frame> = (0..50).flat_map(|_| b.step()).collect();
    let hb = frames
        .iter()
        .filter(|f| f.msg_id() == HEARTBEAT_DATA::ID)
        .count();
    let imu = frames
        .iter()
        .filter(|f| f.msg_id() == SCALED_IMU_DATA::ID)
        .count();
    assert_eq!((hb, imu), (1, 50));
    assert!(frames.iter().all(|f| f.comp_id() == BOARD_COMP_ID));
}
