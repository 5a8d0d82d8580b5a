//! The board firmware's depth sensor driver in the emulated ATmega2560, with
//! the datasheet model of the MS5837 (Bar30 or Bar02) on its I2C bus beside
//! the MPU-9250: what a user would check. The readings (SCALED_PRESSURE2)
//! are the water's pressure and temperature as the vehicle dives, at 25 Hz,
//! for either part; the driver's longest step is measured. A PROM with a bad
//! CRC, a sensor missing at boot, one unplugged and plugged back: each is
//! said in a STATUSTEXT and in SYS_STATUS's pressure bits, and no made-up
//! reading is ever sent.
//!
//! `ROVBOARD_ELF=path` runs another build of the firmware.

use std::path::PathBuf;

mod common;

use mavlink::dialects::ardupilotmega::*;
use rovpilot::mav::{Encoder, Splitter};
use rovpilot::sitl::board::BoardConfig;
use rovpilot::sitl::firmware::{FirmwareBoard, FirmwareConfig};
use rovpilot::sitl::ms5837::conversion::Variant;

use MavSysStatusSensor as S;

fn elf() -> PathBuf {
    std::env::var_os("ROVBOARD_ELF")
        .map(PathBuf::from)
        .unwrap_or_else(common::firmware_elf)
}

/// One SCALED_PRESSURE2 as it left the board: (t us, Pa, cdegC), with the
/// true pressure and temperature when its pressure conversion ended.
struct Reading {
    t_us: u64,
    pa: f64,
    temp_cdeg: i16,
    time_boot_ms: u32,
}

struct Rig {
    b: FirmwareBoard,
    split: Splitter,
    enc: Encoder,
    /// The vertical thruster's pulse (1500 neutral).
    vertical_pwm: u16,
    readings: Vec<Reading>,
    /// (t us, true Pa, true degC) every 10 ms.
    truth: Vec<(u64, f64, f64)>,
    /// SYS_STATUS: (t us, present, enabled, health).
    status: Vec<(u64, S, S, S)>,
    texts: Vec<(u64, String)>,
    dep_max: Vec<i32>,
}

impl Rig {
    fn new(board: BoardConfig, variant: Variant) -> Rig {
        let mut cfg = FirmwareConfig::new(elf(), board);
        cfg.depth_variant = variant;
        Rig {
            b: FirmwareBoard::new(&cfg).unwrap(),
            split: Splitter::new(),
            enc: Encoder::new(1, 1),
            vertical_pwm: 1500,
            readings: Vec::new(),
            truth: Vec::new(),
            status: Vec::new(),
            texts: Vec::new(),
            dep_max: Vec::new(),
        }
    }

    fn now(&self) -> u64 {
        self.b.time_us()
    }

    /// Runs `us` of emulated time in 10 ms steps, commanding the thrusters
    /// every 20 ms as the vehicle does.
    fn run(&mut self, us: u64) {
        let end = self.now() + us;
        while self.now() < end {
            if self.now() % 20_000 < 10_000 {
                let f = self.enc.encode(&MavMessage::RC_CHANNELS_OVERRIDE(
                    RC_CHANNELS_OVERRIDE_DATA {
                        chan1_raw: 1500,
                        chan2_raw: 1500,
                        chan3_raw: self.vertical_pwm,
                        chan4_raw: 1100,
                        target_system: 1,
                        target_component: 158,
                        ..Default::default()
                    },
                ));
                self.b.send(f.bytes());
            }
            self.b.run_for_us(10_000).unwrap();
            let w = self.b.water();
            self.truth
                .push((self.b.time_us(), w.pressure_pa(), w.temperature_c()));
            for (t, byte) in self.b.take_tx() {
                let (readings, status, texts, dep) = (
                    &mut self.readings,
                    &mut self.status,
                    &mut self.texts,
                    &mut self.dep_max,
                );
                self.split.push(&[byte], |f| match f.decode() {
                    Ok(MavMessage::SCALED_PRESSURE2(p)) => readings.push(Reading {
                        t_us: t,
                        pa: p.press_abs as f64 * 100.0,
                        temp_cdeg: p.temperature,
                        time_boot_ms: p.time_boot_ms,
                    }),
                    Ok(MavMessage::SYS_STATUS(s)) => status.push((
                        t,
                        s.onboard_control_sensors_present,
                        s.onboard_control_sensors_enabled,
                        s.onboard_control_sensors_health,
                    )),
                    Ok(MavMessage::STATUSTEXT(s)) => {
                        texts.push((t, s.text.to_str().unwrap_or("").to_string()))
                    }
                    Ok(MavMessage::NAMED_VALUE_INT(v))
                        if v.name.to_str().unwrap_or("").starts_with("DEP_MAX") =>
                    {
                        dep.push(v.value)
                    }
                    _ => {}
                });
            }
        }
    }

    /// The truth nearest `t_us`.
    fn truth_at(&self, t_us: u64) -> (f64, f64) {
        let i = self.truth.partition_point(|s| s.0 < t_us);
        let s = self.truth[i.min(self.truth.len() - 1)];
        (s.1, s.2)
    }

    fn said(&self, after_us: u64, what: &str) -> Option<u64> {
        self.texts
            .iter()
            .find(|(t, s)| *t >= after_us && s.contains(what))
            .map(|(t, _)| *t)
    }

    fn last_status_after(&self, t_us: u64) -> (S, S, S) {
        let s = self
            .status
            .iter()
            .rfind(|s| s.0 >= t_us)
            .unwrap_or_else(|| panic!("a SYS_STATUS after {t_us} us"));
        (s.1, s.2, s.3)
    }
}

/// Dives on the vertical thruster and compares every reading with the
/// water at the time its pressure conversion ended (the board's clock
/// started with the emulation).
fn dive_and_compare(variant: Variant, resolution_pa: f64) {
    let board = BoardConfig {
        baro_noise_pa: 0.0,
        ..Default::default()
    };
    let mut r = Rig::new(board, variant);
    r.run(2_000_000);
    let part = if variant == Variant::Ba30 {
        "Bar30"
    } else {
        "Bar02"
    };
    assert!(
        r.said(0, &format!("depth: {part}")).is_some(),
        "{:?}",
        r.texts
    );
    let dive_from = r.now();
    r.vertical_pwm = 1200;
    r.run(8_000_000);
    let depth_m = r.b.water().depth_m();
    assert!(depth_m > 0.5, "dived {depth_m} m");
    let got: Vec<&Reading> = r.readings.iter().filter(|x| x.t_us >= dive_from).collect();
    let hz = got.len() as f64 / 8.0;
    assert!((23.0..=25.5).contains(&hz), "{hz} readings a second");
    let mut worst_pa: f64 = 0.0;
    let mut worst_cdeg: i32 = 0;
    for x in &got {
        let (pa, temp_c) = r.truth_at(x.time_boot_ms as u64 * 1000);
        worst_pa = worst_pa.max((x.pa - pa).abs());
        worst_cdeg = worst_cdeg.max((x.temp_cdeg as i32 - (temp_c * 100.0).round() as i32).abs());
    }
    // The truth is sampled every 10 ms, the vehicle sinks up to 0.2 m/s
    // (20 Pa in 10 ms), and a count is the part's resolution.
    eprintln!(
        "{part}: {} readings at {hz:.1} Hz to {depth_m:.2} m; worst pressure error {worst_pa:.0} Pa, temperature {worst_cdeg} cdegC",
        got.len()
    );
    assert!(worst_pa <= 25.0 + resolution_pa, "worst {worst_pa} Pa");
    assert!(worst_cdeg <= 2, "worst {worst_cdeg} cdegC");
    let (present, enabled, health) = r.last_status_after(dive_from);
    let baro = S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE;
    assert!(present.contains(baro) && enabled.contains(baro) && health.contains(baro));
    // The driver's longest step, against the loop's longest pass (2.7 ms).
    let worst_cycles = *r.dep_max.iter().max().expect("DEP_MAX reported");
    eprintln!(
        "{part}: the depth driver's longest step {worst_cycles} CPU cycles ({:.0} us)",
        worst_cycles as f64 / 16.0
    );
    assert!(
        worst_cycles > 0 && worst_cycles < 2_700 * 16,
        "{worst_cycles}"
    );
}

#[test]
fn the_firmware_reads_a_bar30_as_the_vehicle_dives() {
    dive_and_compare(Variant::Ba30, 10.0);
}

#[test]
fn the_firmware_reads_a_bar02_as_the_vehicle_dives() {
    dive_and_compare(Variant::Ba02, 1.0);
}

#[test]
fn a_bad_prom_a_missing_sensor_and_an_unplugged_one_are_reported() {
    let baro = S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE;
    // A PROM whose CRC fails: found, never read as numbers.
    let mut r = Rig::new(BoardConfig::default(), Variant::Ba30);
    r.b.depth_sensor().as_mut().unwrap().corrupt_prom();
    r.run(3_000_000);
    assert!(r.said(0, "depth: PROM CRC bad").is_some(), "{:?}", r.texts);
    assert!(r.readings.is_empty(), "a reading from a bad PROM");
    let (present, enabled, health) = r.last_status_after(0);
    assert!(present.contains(baro) && enabled.contains(baro) && !health.contains(baro));

    // Missing at boot: said, enabled but not present; plugged in, found.
    let board = BoardConfig {
        depth_sensor: false,
        ..Default::default()
    };
    let mut r = Rig::new(board, Variant::Ba30);
    r.run(3_000_000);
    assert!(
        r.said(0, "depth: no sensor at 0x76").is_some(),
        "{:?}",
        r.texts
    );
    assert!(r.readings.is_empty());
    let (present, enabled, health) = r.last_status_after(0);
    assert!(!present.contains(baro) && enabled.contains(baro) && !health.contains(baro));
    *r.b.depth_sensor() = Some(rovpilot::sitl::ms5837::Ms5837::new(Variant::Ba30));
    let plugged = r.now();
    r.run(3_000_000);
    let found = r
        .said(plugged, "depth: Bar30")
        .expect("found once plugged in");
    eprintln!(
        "plugged in: found after {:.2} s",
        (found - plugged) as f64 / 1e6
    );
    assert!(found - plugged < 1_500_000);
    assert!(r.readings.iter().any(|x| x.t_us > found));

    // Unplugged while running: said within half a second, readings stop.
    *r.b.depth_sensor() = None;
    let pulled = r.now();
    r.run(3_000_000);
    let lost = r
        .said(pulled, "depth: no sensor at 0x76")
        .expect("the loss said");
    eprintln!(
        "unplugged: said after {:.2} s",
        (lost - pulled) as f64 / 1e6
    );
    assert!(lost - pulled < 500_000);
    assert!(r.readings.iter().all(|x| x.t_us < pulled + 100_000));
    let (present, _, health) = r.last_status_after(lost);
    assert!(!present.contains(baro) && !health.contains(baro));
}

/// The daemon with `b` as its board (real time, on a pseudo-terminal) and
/// a ground station with its joystick centred.
fn daemon_with(b: FirmwareBoard, name: &str) -> (common::Daemon, common::gcs::Gcs) {
    use rovpilot::sitl::firmware::{run_pty, Pacing};
    let dir = common::temp_dir(name);
    let link = dir.join("board-tty");
    let link2 = link.clone();
    std::thread::spawn(move || run_pty(b, Some(link2), Pacing::default(), None, true));
    let udp = common::free_udp_port();
    let d = common::start_with_board(&dir, &link, udp, &[]);
    let mut g = common::gcs::Gcs::open(udp);
    g.sticks = Some([0, 0, 500, 0]);
    (d, g)
}

const ALT_HOLD: u32 = 2;

#[test]
fn the_daemon_holds_depth_on_the_emulated_board() {
    use std::time::Duration;
    let b = FirmwareBoard::new(&FirmwareConfig::new(elf(), BoardConfig::default())).unwrap();
    let (_d, mut g) = daemon_with(b, "depth-daemon");
    g.arm();
    let entered = g.pump(Duration::from_secs(10), |g| {
        g.mode == Some(ALT_HOLD) || {
            g.set_mode(ALT_HOLD);
            false
        }
    });
    assert!(entered, "ALT_HOLD refused: {:?}", g.texts);
    // Down on the stick for 5 s, then centred: held where it stopped.
    g.sticks = Some([0, 0, 150, 0]);
    g.pump(Duration::from_secs(5), |_| false);
    g.sticks = Some([0, 0, 500, 0]);
    g.pump(Duration::from_secs(4), |_| false);
    let (mut reported, mut truth) = (Vec::new(), Vec::new());
    g.pump(Duration::from_secs(5), |g| {
        if let (Some(a), Some(t)) = (g.alt_m, g.true_alt_m) {
            reported.push(a);
            truth.push(t);
        }
        false
    });
    assert!(g.mode == Some(ALT_HOLD) && g.armed, "{:?}", g.texts);
    let spread = |v: &[f32]| {
        let (lo, hi) = v
            .iter()
            .fold((f32::MAX, f32::MIN), |(l, h), x| (l.min(*x), h.max(*x)));
        hi - lo
    };
    let worst_est = reported
        .iter()
        .zip(&truth)
        .map(|(a, t)| (a - t).abs())
        .fold(0.0f32, f32::max);
    eprintln!(
        "emulated board, ALT_HOLD: held at {:.2} m, true depth spread {:.3} m over 5 s, reported vs true within {worst_est:.3} m",
        -truth.last().unwrap(),
        spread(&truth)
    );
    assert!(*truth.last().unwrap() < -0.3, "dived: {:?}", truth.last());
    assert!(spread(&truth) < 0.1, "held: {}", spread(&truth));
    // VFR_HUD and SIM_STATE arrive at different moments (5 cm of sinking
    // at the most between them).
    assert!(worst_est < 0.08, "estimate {worst_est}");
}

#[test]
fn the_daemon_refuses_alt_hold_saying_what_the_board_found() {
    use std::time::Duration;
    // A PROM whose CRC fails: the board's text relayed, "Depth sensor
    // error."; none at all: "Depth sensor is not connected.", as ArduSub.
    let mut bad = FirmwareBoard::new(&FirmwareConfig::new(elf(), BoardConfig::default())).unwrap();
    bad.depth_sensor().as_mut().unwrap().corrupt_prom();
    let none = FirmwareBoard::new(&FirmwareConfig::new(
        elf(),
        BoardConfig {
            depth_sensor: false,
            ..Default::default()
        },
    ))
    .unwrap();
    // The board repeats a broken sensor's text every 5 s, for a station
    // that connects after its boot; a missing one it says once, at boot.
    for (b, board_says, vehicle_says) in [
        (bad, Some("depth: PROM CRC bad"), "Depth sensor error."),
        (none, None, "Depth sensor is not connected."),
    ] {
        let (_d, mut g) = daemon_with(b, "depth-refused");
        // The board's SYS_STATUS comes once a second.
        g.pump(Duration::from_secs(3), |_| false);
        // Sent without waiting for its ack (which would read the texts
        // away), as a ground station's mode menu does.
        let set_mode = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: 1,
            target_component: 1,
            command: MavCmd::MAV_CMD_DO_SET_MODE,
            param1: 1.0,
            param2: ALT_HOLD as f32,
            ..Default::default()
        });
        g.c.send(&set_mode).unwrap();
        let refused = g.pump(Duration::from_secs(3), |g| {
            g.texts.iter().any(|t| t.contains(vehicle_says))
        });
        assert!(refused, "{vehicle_says}: {:?}", g.texts);
        assert_ne!(g.mode, Some(ALT_HOLD));
        if let Some(board_says) = board_says {
            let told = g.pump(Duration::from_secs(8), |g| {
                g.texts.iter().any(|t| t.contains(board_says))
            });
            assert!(told, "{board_says}: {:?}", g.texts);
        }
    }
}
