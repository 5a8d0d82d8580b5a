//! The board firmware (`firmware/build/rovboard.elf`) in an emulated
//! ATmega2560, free-running (no daemon): boot to the first HEARTBEAT,
//! WHO_AM_I answered, SCALED_IMU at 50 Hz over 60 s of emulated time with no
//! CRC errors or sequence gaps, commands measured on the pins, zero thrust
//! 500 ms after they stop, a missing MPU reported, and every STATUSTEXT's
//! text followed by zeros only.

use std::time::Instant;

mod common;

use common::{board_command, firmware_elf};
use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;
use rovpilot::mav::{Frame, Splitter};
use rovpilot::sitl::board::BoardConfig;
use rovpilot::sitl::firmware::{FirmwareBoard, FirmwareConfig};

/// Runs `us` of emulated time, returning the frames sent with their end times.
fn run(b: &mut FirmwareBoard, split: &mut Splitter, us: u64) -> Vec<(u64, Frame)> {
    b.run_for_us(us).unwrap();
    let mut out = Vec::new();
    for (t, byte) in b.take_tx() {
        split.push(&[byte], |f| out.push((t, f)));
    }
    out
}

fn command(p: [u16; 4]) -> Vec<u8> {
    board_command((1, 1), p)
}

#[test]
fn firmware_boots_streams_the_imu_at_50_hz_and_drives_its_pins() {
    let mut b =
        FirmwareBoard::new(&FirmwareConfig::new(firmware_elf(), BoardConfig::default())).unwrap();
    let mut split = Splitter::new();
    let wall = Instant::now();
    // Boot: the first HEARTBEAT, and the IMU checked.
    let mut first_hb = None;
    let mut frames = Vec::new();
    while b.time_us() < 2_000_000 {
        for (t, f) in run(&mut b, &mut split, 10_000) {
            if f.msg_id() == HEARTBEAT_DATA::ID && first_hb.is_none() {
                first_hb = Some(t);
            }
            frames.push((t, f));
        }
    }
    let hb_us = first_hb.expect("a HEARTBEAT within 2 s");
    let who = b.mpu().unwrap().who_am_i_reads;
    let texts: Vec<String> = frames
        .iter()
        .filter_map(|(_, f)| match f.decode() {
            Ok(MavMessage::STATUSTEXT(s)) => s.text.to_str().ok().map(|s| s.to_string()),
            _ => None,
        })
        .collect();
    eprintln!("boot: first HEARTBEAT at {hb_us} us; WHO_AM_I read {who} times; texts {texts:?}");
    // Each STATUSTEXT on the wire, byte by byte: its text (payload bytes
    // 1..51, after the severity) is the string, then zeros only (MAVLink 2
    // may trim the zeros off the frame's end).
    let mut n_texts = 0;
    for (_, f) in frames
        .iter()
        .filter(|(_, f)| f.msg_id() == STATUSTEXT_DATA::ID)
    {
        let mut field = [0u8; 50];
        let p = f.payload();
        let n = p.len().saturating_sub(1).min(50);
        field[..n].copy_from_slice(&p[1..1 + n]);
        let end = field.iter().position(|&b| b == 0).unwrap_or(50);
        assert!(
            field[end..].iter().all(|&b| b == 0),
            "bytes after the text: {:?}",
            String::from_utf8_lossy(&field)
        );
        n_texts += 1;
    }
    assert!(n_texts >= 2, "{n_texts} STATUSTEXTs");
    assert!(who >= 1, "WHO_AM_I never read");
    assert!(
        texts.iter().any(|t| t.starts_with("rovboard ")),
        "{texts:?}"
    );
    assert!(texts.iter().any(|t| t.contains("MPU-9250 OK")), "{texts:?}");
    // POWER_STATUS at 2 Hz from the supply pin (12.0 V through the 4:1 divider).
    let power: Vec<POWER_STATUS_DATA> = frames
        .iter()
        .filter_map(|(_, f)| match f.decode() {
            Ok(MavMessage::POWER_STATUS(p)) if f.comp_id() == 158 => Some(p),
            _ => None,
        })
        .collect();
    eprintln!(
        "POWER_STATUS in 2 s: {} (last {:?})",
        power.len(),
        power.last()
    );
    assert!((3..=5).contains(&power.len()), "{}", power.len());
    let last = power.last().unwrap();
    assert!((last.Vservo as i32 - 12_000).abs() <= 60, "{}", last.Vservo);
    let imu: Vec<_> = frames
        .iter()
        .filter(|(_, f)| f.msg_id() == SCALED_IMU_DATA::ID)
        .collect();
    assert!(!imu.is_empty(), "no SCALED_IMU in 2 s");

    // 60 s of emulated time: the rate, CRC errors (frames the splitter threw
    // away), sequence gaps. The splitter only yields frames whose CRC checks.
    let start_us = b.time_us();
    let mut split = Splitter::new();
    let mut stamps = Vec::new();
    let mut seq: Option<u8> = None;
    let (mut gaps, mut frames_n, mut bytes) = (0u32, 0u32, 0u64);
    let mut cyc_max = 0i32;
    // The window opens wherever the line is: the bytes before its first
    // whole frame are the tail of one, not garbage.
    let mut lead_in: Option<u64> = None;
    while b.time_us() < start_us + 60_000_000 {
        b.run_for_us(100_000).unwrap();
        let tx = b.take_tx();
        bytes += tx.len() as u64;
        for (t, byte) in tx {
            split.push(&[byte], |f| {
                if let Some(s) = seq {
                    if f.seq() != s.wrapping_add(1) {
                        gaps += 1;
                    }
                }
                seq = Some(f.seq());
                frames_n += 1;
                if f.msg_id() == SCALED_IMU_DATA::ID {
                    stamps.push(t);
                }
                if let Ok(MavMessage::NAMED_VALUE_INT(v)) = f.decode() {
                    if v.name.starts_with(b"CYC_MAX") {
                        cyc_max = cyc_max.max(v.value);
                    }
                }
            });
            if frames_n > 0 && lead_in.is_none() {
                lead_in = Some(split.stats.garbage_bytes);
            }
        }
    }
    let span_s = (b.time_us() - start_us) as f64 * 1e-6;
    let rate_hz = stamps.len() as f64 / span_s;
    let link_pct = bytes as f64 / span_s / 11_520.0 * 100.0;
    let bad = split.stats;
    eprintln!(
        "60 s: {} SCALED_IMU = {rate_hz:.3} Hz, {frames_n} frames, {gaps} sequence gaps, splitter {bad:?}; \
         link up {link_pct:.1} % of 115200 8N1; worst control cycle {cyc_max} CPU cycles; wall {:?}",
        stamps.len(),
        wall.elapsed()
    );
    assert!((rate_hz - 50.0).abs() <= 0.5, "{rate_hz} Hz");
    assert_eq!(gaps, 0);
    let lead_in = lead_in.unwrap_or(0);
    assert!(lead_in <= 280, "{lead_in} bytes before the first frame");
    assert_eq!((bad.crc_errors, bad.garbage_bytes), (0, lead_in));

    // Commands beyond the range are clamped: 1000 -> 1100 us, 2000 -> 1900 us.
    let cmd = command([1000, 2000, 1000, 2000]);
    let mut last_cmd_us = 0;
    for _ in 0..50 {
        last_cmd_us = b.time_us();
        b.send(&cmd);
        b.run_for_us(20_000).unwrap();
    }
    b.take_pulses();
    b.run_for_us(100_000).unwrap();
    let p = b.outputs_us();
    eprintln!("pulses for 1000/2000/1000/2000: {p:?}");
    for (ch, want) in [(0, 1100.0), (1, 1900.0), (2, 1100.0), (3, 1900.0)] {
        let w = p[ch].expect("a pulse");
        assert!((w - want).abs() <= 2.0, "channel {}: {w} us", ch + 1);
    }
    // Commands stop: zero thrust on the pins 500 ms after the last one (the
    // H-bridges' PWM stopped, pins low, both inputs low).
    let mut first_zero = None;
    for _ in 0..700 {
        b.run_for_us(1_000).unwrap();
        if first_zero.is_none() && b.outputs_us()[0] == Some(1500.0) {
            first_zero = Some(b.time_us());
        }
    }
    let after_ms =
        (first_zero.expect("zero after the commands stopped") - last_cmd_us) as f64 / 1000.0;
    let levels = b.pin_levels();
    eprintln!(
        "zero on the pins {after_ms:.1} ms after the last command (pins {levels:?}); lights stay {:?}",
        b.outputs_us()[3]
    );
    assert!((500.0..=510.0).contains(&after_ms), "{after_ms} ms");
    for ch in 0..3 {
        assert_eq!(b.outputs_us()[ch], Some(1500.0));
    }
    assert!(
        levels[..3].iter().chain(&levels[4..]).all(|l| !l),
        "{levels:?}"
    );
}

#[test]
fn a_missing_mpu_is_reported_and_no_samples_are_made_up() {
    let mut cfg = FirmwareConfig::new(firmware_elf(), BoardConfig::default());
    cfg.mpu_present = false;
    let mut b = FirmwareBoard::new(&cfg).unwrap();
    let mut split = Splitter::new();
    let frames = run(&mut b, &mut split, 3_000_000);
    let mut texts = Vec::new();
    let mut health = None;
    let mut imu = 0;
    for (_, f) in &frames {
        match f.decode() {
            Ok(MavMessage::STATUSTEXT(s)) => texts.push(s.text.to_str().unwrap_or("").to_string()),
            Ok(MavMessage::SYS_STATUS(s)) => {
                health = Some((
                    s.onboard_control_sensors_present,
                    s.onboard_control_sensors_health,
                ))
            }
            Ok(MavMessage::SCALED_IMU(_)) => imu += 1,
            _ => {}
        }
    }
    eprintln!("no MPU: texts {texts:?}, SYS_STATUS present/health {health:?}, {imu} SCALED_IMU");
    assert!(texts.iter().any(|t| t.contains("no MPU-9250")), "{texts:?}");
    let (_, h) = health.expect("SYS_STATUS");
    assert!(!h.contains(MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_GYRO));
    assert_eq!(imu, 0);
}

#[test]
fn only_the_vehicle_drives_the_pins() {
    let mut b =
        FirmwareBoard::new(&FirmwareConfig::new(firmware_elf(), BoardConfig::default())).unwrap();
    let mut split = Splitter::new();
    run(&mut b, &mut split, 1_500_000);
    // A ground station (255/190) and another component of the vehicle's
    // system (1/191) address the board itself: the pins stay neutral and
    // the refusals are counted.
    for from in [(255, 190), (1, 191)] {
        for _ in 0..25 {
            b.send(&board_command(from, [1900, 1100, 1900, 1500]));
            b.run_for_us(20_000).unwrap();
        }
        b.take_pulses();
        b.run_for_us(60_000).unwrap();
        for (ch, w) in b.outputs_us().iter().take(3).enumerate() {
            let w = w.expect("a pulse");
            assert!(
                (w - 1500.0).abs() <= 2.0,
                "{from:?} moved channel {}: {w} us",
                ch + 1
            );
        }
    }
    let frames = run(&mut b, &mut split, 1_100_000);
    let refused = frames
        .iter()
        .filter_map(|(_, f)| match f.decode() {
            Ok(MavMessage::NAMED_VALUE_INT(v)) if v.name.starts_with(b"CMD_RFSD") => Some(v.value),
            _ => None,
        })
        .max();
    assert_eq!(refused, Some(50), "the board counts what it refused");
    // The vehicle's own command still drives them.
    for _ in 0..10 {
        b.send(&command([1900, 1100, 1500, 1500]));
        b.run_for_us(20_000).unwrap();
    }
    b.take_pulses();
    b.run_for_us(60_000).unwrap();
    assert!((b.outputs_us()[0].unwrap() - 1900.0).abs() <= 2.0);
}
