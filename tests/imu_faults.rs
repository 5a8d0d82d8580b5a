//! The board firmware against the IMU's faults, in the emulated ATmega2560
//! with the datasheet model of the MPU-9250 on its bus: what a user would
//! check after each one. A brown-out of the IMU (its registers back at
//! power-on: +-250 deg/s, bypass off): the reported rate is the plant's,
//! the compass not frozen. The IMU unplugged and plugged back, or missing
//! at boot and plugged in: reported unhealthy, found again. SDA held low:
//! the bus clocked free, and how long that takes. A NACK in a burst: no
//! sample lost. The AK8963 silent, or overflowed by a magnet: its health
//! bit off, its field no longer sent. An MPU-9255 accepted, an MPU-6500
//! run without compass.
//!
//! `ROVBOARD_ELF=path` runs another build of the firmware (an older one,
//! to show which of these it fails).

use std::path::PathBuf;

mod common;

use mavlink::dialects::ardupilotmega::*;
use rovpilot::mav::{Encoder, Splitter};
use rovpilot::sitl::board::BoardConfig;
use rovpilot::sitl::firmware::{FirmwareBoard, FirmwareConfig};
use rovpilot::sitl::mpu9250::{Mpu9250, WHO_AM_I_6500, WHO_AM_I_9255};

use MavSysStatusSensor as S;

fn elf() -> PathBuf {
    std::env::var_os("ROVBOARD_ELF")
        .map(PathBuf::from)
        .unwrap_or_else(common::firmware_elf)
}

/// What the board said, with emulated times (us).
#[derive(Default)]
struct Seen {
    /// SCALED_IMU: (t, zgyro mrad/s, mag mgauss).
    imu: Vec<(u64, i16, [i16; 3])>,
    /// The chip's true yaw rate (its last input sample), every 10 ms.
    truth: Vec<(u64, i16)>,
    /// SYS_STATUS: (t, present, enabled, health, errors_count4).
    status: Vec<(u64, S, S, S, u16)>,
    texts: Vec<(u64, String)>,
    /// NAMED_VALUE_INT: (t, name, value).
    named: Vec<(u64, String, i32)>,
}

struct Rig {
    b: FirmwareBoard,
    split: Splitter,
    seen: Seen,
    /// The thrusters' command, sent every 20 ms (the board holds neutral
    /// 500 ms after the last).
    cmd: [u16; 4],
}

impl Rig {
    fn new(chip: Option<Mpu9250>) -> Rig {
        let cfg = FirmwareConfig::new(elf(), BoardConfig::default());
        let mut b = FirmwareBoard::new(&cfg).unwrap();
        if let (Some(c), Some(m)) = (chip, b.mpu()) {
            *m = c;
        }
        Rig {
            b,
            split: Splitter::new(),
            seen: Seen::default(),
            cmd: [1500, 1500, 1500, 1100],
        }
    }

    fn mpu(&mut self) -> &mut Mpu9250 {
        self.b.mpu().unwrap()
    }

    fn now(&self) -> u64 {
        self.b.time_us()
    }

    /// Runs `us` of emulated time in 10 ms steps.
    fn run(&mut self, us: u64) {
        let end = self.now() + us;
        let mut enc = Encoder::new(1, 1);
        while self.now() < end {
            if self.now() % 20_000 < 10_000 {
                let f = enc.encode(&MavMessage::RC_CHANNELS_OVERRIDE(
                    RC_CHANNELS_OVERRIDE_DATA {
                        chan1_raw: self.cmd[0],
                        chan2_raw: self.cmd[1],
                        chan3_raw: self.cmd[2],
                        chan4_raw: self.cmd[3],
                        target_system: 1,
                        target_component: 158,
                        ..Default::default()
                    },
                ));
                self.b.send(f.bytes());
            }
            self.b.run_for_us(10_000).unwrap();
            let t = self.now();
            let truth = self.b.mpu().map_or(0, |m| m.last_input.zgyro);
            self.seen.truth.push((t, truth));
            let seen = &mut self.seen;
            for (t, byte) in self.b.take_tx() {
                self.split.push(&[byte], |f| match f.decode() {
                    Ok(MavMessage::SCALED_IMU(s)) => {
                        seen.imu.push((t, s.zgyro, [s.xmag, s.ymag, s.zmag]))
                    }
                    Ok(MavMessage::SYS_STATUS(s)) => seen.status.push((
                        t,
                        s.onboard_control_sensors_present,
                        s.onboard_control_sensors_enabled,
                        s.onboard_control_sensors_health,
                        s.errors_count4,
                    )),
                    Ok(MavMessage::STATUSTEXT(s)) => seen
                        .texts
                        .push((t, s.text.to_str().unwrap_or("").to_string())),
                    Ok(MavMessage::NAMED_VALUE_INT(v)) => {
                        let n = v.name.to_str().unwrap_or("").to_string();
                        seen.named
                            .push((t, n.trim_end_matches('\0').to_string(), v.value))
                    }
                    _ => {}
                });
            }
        }
    }

    /// Boots (the IMU's checks and bias), then turns for `turn_us`.
    fn boot_and_turn(&mut self, turn_us: u64) {
        self.run(1_500_000);
        self.cmd = [1560, 1440, 1500, 1100];
        self.run(turn_us);
    }

    fn texts_after(&self, t: u64) -> Vec<(u64, String)> {
        self.seen
            .texts
            .iter()
            .filter(|(at, _)| *at >= t)
            .cloned()
            .collect()
    }

    fn last_status(&self) -> (S, S, S, u16) {
        let s = self.seen.status.last().expect("SYS_STATUS");
        (s.1, s.2, s.3, s.4)
    }

    /// The first SYS_STATUS at or after `t` whose health `pred` accepts.
    fn status_when(&self, t: u64, pred: impl Fn(S) -> bool) -> Option<u64> {
        self.seen
            .status
            .iter()
            .find(|s| s.0 >= t && pred(s.3))
            .map(|s| s.0)
    }

    /// Mean reported and true yaw rate (mrad/s) over `from..to`.
    fn rates(&self, from: u64, to: u64) -> (f64, f64) {
        let mean = |v: Vec<f64>| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let rep = self
            .seen
            .imu
            .iter()
            .filter(|s| (from..to).contains(&s.0))
            .map(|s| s.1 as f64)
            .collect();
        // The sample leaves the board about 5 ms after its read; the chip's
        // filter lags 10 ms: the truth 15 ms before.
        let tru = self
            .seen
            .truth
            .iter()
            .filter(|s| (from.saturating_sub(15_000)..to.saturating_sub(15_000)).contains(&s.0))
            .map(|s| s.1 as f64)
            .collect();
        (mean(rep), mean(tru))
    }

    fn mags(&self, from: u64, to: u64) -> Vec<[i16; 3]> {
        self.seen
            .imu
            .iter()
            .filter(|s| (from..to).contains(&s.0))
            .map(|s| s.2)
            .collect()
    }

    fn samples(&self, from: u64, to: u64) -> Vec<u64> {
        self.seen
            .imu
            .iter()
            .map(|s| s.0)
            .filter(|t| (from..to).contains(t))
            .collect()
    }
}

fn motion() -> S {
    S::MAV_SYS_STATUS_SENSOR_3D_GYRO | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL
}

fn mag() -> S {
    S::MAV_SYS_STATUS_SENSOR_3D_MAG
}

/// The rate is right when within 3 % (and 5 mrad/s).
fn rate_ok((rep, tru): (f64, f64)) -> bool {
    (rep - tru).abs() <= 0.03 * tru.abs() + 5.0
}

#[test]
fn after_an_imu_brown_out_the_rate_is_true_and_the_compass_turns() {
    let mut r = Rig::new(None);
    r.boot_and_turn(4_000_000);
    let t = r.now();
    let before = r.rates(t - 1_000_000, t);
    eprintln!(
        "before: reported {:.1} mrad/s, true {:.1}",
        before.0, before.1
    );
    assert!(before.1.abs() > 100.0, "the plant turns: {before:?}");
    assert!(rate_ok(before), "{before:?}");
    let mag_before = r.mags(t - 1_000_000, t);
    assert!(
        mag_before.windows(2).any(|w| w[0] != w[1]),
        "the compass turns"
    );

    r.mpu().power_cycle();
    let fault = r.now();
    r.run(3_000_000);
    let texts = r.texts_after(fault);
    eprintln!("after the brown-out: {texts:?}");
    // Caught and set up again within a second, and said so.
    let caught = texts
        .iter()
        .find(|(_, s)| s.contains("reset itself"))
        .map(|(at, _)| at - fault);
    let back = texts
        .iter()
        .find(|(_, s)| s.contains("OK, magnetometer OK"))
        .map(|(at, _)| at - fault);
    eprintln!("brown-out caught after {caught:?} us, healthy again after {back:?} us");
    let end = r.now();
    for ms in [100, 300, 600, 1000, 2000] {
        let a = fault + ms * 1000;
        eprintln!(
            "{ms} ms after: (reported, true) rate {:?}",
            r.rates(a, a + 200_000)
        );
    }
    let after = r.rates(fault + 1_000_000, end);
    assert!(
        rate_ok(after),
        "reported {:.1} mrad/s, true {:.1}",
        after.0,
        after.1
    );
    let m = r.mags(end - 1_000_000, end);
    assert!(
        m.windows(2).any(|w| w[0] != w[1]),
        "the compass is frozen: {:?}",
        &m[..3]
    );
    assert!(m.iter().all(|v| *v != [0, 0, 0]), "no field");
    assert!(caught.is_some_and(|c| c <= 1_000_000), "{texts:?}");
    let (_, _, h, _) = r.last_status();
    assert!(h.contains(motion() | mag()), "{h:?}");
}

#[test]
fn an_unplugged_imu_is_reported_and_found_again() {
    let mut r = Rig::new(None);
    r.boot_and_turn(1_000_000);
    r.mpu().power_off();
    let off = r.now();
    r.run(2_000_000);
    let gone = r.status_when(off, |h| !h.intersects(motion()));
    eprintln!(
        "unplugged: unhealthy in SYS_STATUS after {:?} us; texts {:?}",
        gone.map(|t| t - off),
        r.texts_after(off)
    );
    assert!(r
        .texts_after(off)
        .iter()
        .any(|(_, s)| s.contains("no MPU-9250")));
    assert!(gone.is_some_and(|t| t - off <= 1_200_000), "still healthy");
    assert!(
        r.samples(off + 200_000, r.now()).is_empty(),
        "samples made up"
    );
    // Probing for it costs the loop little: the worst upkeep pass and the
    // cycles started late while it is missing.
    let named = |r: &Rig, name: &str| {
        r.seen
            .named
            .iter()
            .filter(|n| n.0 > off && n.1 == name)
            .map(|n| n.2)
            .max()
    };
    let (svc, late) = (named(&r, "IMU_SVC"), named(&r, "LATE"));
    eprintln!("while missing: worst upkeep pass {svc:?} CPU cycles, LATE {late:?}");
    assert!(
        svc.is_some_and(|c| c < 16_000),
        "a probe pass over 1 ms: {svc:?}"
    );
    r.mpu().power_on();
    let on = r.now();
    r.run(3_000_000);
    let first = r.samples(on, r.now()).first().copied();
    eprintln!(
        "plugged back: first sample after {:?} us, texts {:?}",
        first.map(|t| t - on),
        r.texts_after(on)
    );
    assert!(
        first.is_some_and(|t| t - on <= 1_500_000),
        "not found again"
    );
    let (p, _, h, _) = r.last_status();
    assert!(
        p.contains(motion()) && h.contains(motion() | mag()),
        "{p:?} {h:?}"
    );
    assert!(rate_ok(r.rates(r.now() - 1_000_000, r.now())));
}

#[test]
fn an_imu_missing_at_boot_is_found_when_plugged_in() {
    let mut r = Rig::new(None);
    r.mpu().power_off();
    r.run(2_000_000);
    assert!(r
        .texts_after(0)
        .iter()
        .any(|(_, s)| s.contains("no MPU-9250")));
    assert!(r.seen.imu.is_empty());
    r.mpu().power_on();
    let on = r.now();
    r.run(3_000_000);
    let first = r.samples(on, r.now()).first().copied();
    eprintln!(
        "plugged in after boot: first sample after {:?} us, texts {:?}",
        first.map(|t| t - on),
        r.texts_after(on)
    );
    assert!(first.is_some_and(|t| t - on <= 2_500_000), "never found");
    let (_, _, h, _) = r.last_status();
    assert!(h.contains(motion()), "{h:?}");
}

#[test]
fn sda_held_low_is_clocked_free() {
    let mut r = Rig::new(None);
    r.boot_and_turn(1_000_000);
    r.mpu().hold_sda(9);
    let held = r.now();
    r.run(2_000_000);
    let texts = r.texts_after(held);
    let gap = r
        .samples(held - 100_000, r.now())
        .windows(2)
        .map(|w| w[1] - w[0])
        .max()
        .unwrap_or(u64::MAX);
    let first_after = r.samples(held + 1, r.now()).first().map(|t| t - held);
    let clocks = r.mpu().recovery_clocks;
    let svc = r
        .seen
        .named
        .iter()
        .filter(|n| n.1 == "IMU_SVC")
        .map(|n| n.2)
        .max();
    eprintln!(
        "SDA held: longest gap between samples {gap} us, first sample after {first_after:?} us, \
         {clocks} SCL clocks, worst IMU upkeep pass {svc:?} CPU cycles; texts {texts:?}"
    );
    assert!(!r.mpu().holds_bus(), "the bus is still held");
    assert!(gap <= 200_000, "{gap} us without samples");
    assert!(
        texts.iter().any(|(_, s)| s.contains("bus hung")),
        "{texts:?}"
    );
    let (_, _, h, _) = r.last_status();
    assert!(h.contains(motion() | mag()), "{h:?}");
}

#[test]
fn a_nack_in_a_burst_loses_no_sample() {
    let mut r = Rig::new(None);
    r.boot_and_turn(500_000);
    let start = r.now();
    for _ in 0..10 {
        // The register byte of the next transfer NACKed.
        r.mpu().nack_next_transfer_at(1);
        r.run(100_000);
    }
    let end = r.now();
    let n = r.samples(start, end).len();
    let errors = r.last_status().3;
    eprintln!(
        "10 NACKs in 1 s: {n} samples, errors_count4 {errors}, nacks given {}",
        r.mpu().nacks
    );
    assert!(n >= 49, "{n} samples in 1 s");
    assert!(errors >= 1, "not counted");
    assert!(r
        .seen
        .status
        .iter()
        .filter(|s| s.0 >= start)
        .all(|s| s.3.contains(motion())));
}

#[test]
fn a_silent_magnetometer_is_flagged_and_its_field_not_sent() {
    let mut r = Rig::new(None);
    r.boot_and_turn(1_000_000);
    r.mpu().ak_silent = true;
    let quiet = r.now();
    r.run(2_000_000);
    let flagged = r.status_when(quiet, |h| !h.contains(mag()));
    eprintln!(
        "AK8963 silent: mag unhealthy after {:?} us; texts {:?}",
        flagged.map(|t| t - quiet),
        r.texts_after(quiet)
    );
    assert!(
        flagged.is_some_and(|t| t - quiet <= 1_200_000),
        "still healthy"
    );
    assert!(r
        .texts_after(quiet)
        .iter()
        .any(|(_, s)| s.contains("magnetometer")));
    let m = r.mags(r.now() - 500_000, r.now());
    assert!(
        m.iter().all(|v| *v == [0, 0, 0]),
        "a stale field sent: {:?}",
        &m[..2]
    );
    r.mpu().ak_silent = false;
    let back = r.now();
    r.run(2_500_000);
    let ok = r.status_when(back, |h| h.contains(mag()));
    eprintln!("AK8963 back: healthy after {:?} us", ok.map(|t| t - back));
    assert!(ok.is_some(), "never healthy again");
}

#[test]
fn a_magnet_that_overflows_the_magnetometer_is_flagged() {
    let mut r = Rig::new(None);
    r.boot_and_turn(1_000_000);
    r.mpu().extra_field_mgauss = [40_000.0, 20_000.0, 0.0];
    let at = r.now();
    r.run(1_500_000);
    let flagged = r.status_when(at, |h| !h.contains(mag()));
    eprintln!(
        "HOFL: mag unhealthy after {:?} us; texts {:?}",
        flagged.map(|t| t - at),
        r.texts_after(at)
    );
    assert!(
        flagged.is_some(),
        "an overflowed magnetometer still healthy"
    );
    r.mpu().extra_field_mgauss = [0.0; 3];
    r.run(2_500_000);
    let (_, _, h, _) = r.last_status();
    assert!(h.contains(mag()), "{h:?}");
}

#[test]
fn an_mpu_9255_is_accepted_and_an_mpu_6500_runs_without_compass() {
    let mut r = Rig::new(Some(Mpu9250::with_who_am_i(WHO_AM_I_9255)));
    r.run(2_000_000);
    eprintln!("MPU-9255: {:?}", r.texts_after(0));
    assert!(!r.seen.imu.is_empty(), "no samples from an MPU-9255");
    assert!(r.last_status().2.contains(motion() | mag()));

    let mut r = Rig::new(Some(Mpu9250::with_who_am_i(WHO_AM_I_6500)));
    r.run(2_000_000);
    let texts = r.texts_after(0);
    eprintln!("MPU-6500: {texts:?}");
    assert!(!r.seen.imu.is_empty(), "no samples from an MPU-6500");
    assert!(texts
        .iter()
        .any(|(_, s)| s.contains("MPU-6500") && s.contains("no compass")));
    let (p, e, h, _) = r.last_status();
    assert!(
        h.contains(motion()) && !p.contains(mag()) && !e.contains(mag()),
        "{p:?} {e:?} {h:?}"
    );
    assert!(r.seen.imu.iter().all(|s| s.2 == [0, 0, 0]));
}

#[test]
fn steady_state_timings() {
    let mut r = Rig::new(None);
    r.boot_and_turn(10_000_000);
    let max = |name: &str| {
        r.seen
            .named
            .iter()
            .filter(|n| n.0 > 2_000_000 && n.1 == name)
            .map(|n| n.2)
            .max()
    };
    let (imu, cyc, svc) = (max("IMU_MAX"), max("CYC_MAX"), max("IMU_SVC"));
    eprintln!("10 s turning: worst IMU read {imu:?}, control cycle {cyc:?}, IMU upkeep pass {svc:?} CPU cycles");
    // The read stays well inside the 20 ms period (320,000 cycles).
    assert!(imu.is_some_and(|c| c < 32_000), "{imu:?}");
    let n = r.samples(2_000_000, r.now()).len();
    assert!(
        n as f64 >= 49.5 * (r.now() - 2_000_000) as f64 * 1e-6,
        "{n}"
    );
}

#[test]
fn the_firmware_reads_the_simulated_distortion_set_by_name() {
    let mut r = Rig::new(None);
    // Booted (the IMU's checks and bias) and still.
    r.run(2_500_000);
    let mean_x = |m: &[[i16; 3]]| m.iter().map(|v| v[0] as f64).sum::<f64>() / m.len() as f64;
    let at = r.now();
    let clean = mean_x(&r.mags(at - 500_000, at));
    // The vehicle hands the world SIM_MAG1_OFS_X: the board reads the field
    // less it, through its own I2C reads of the emulated AK8963.
    let set = Encoder::new(1, 1).encode(&MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 130.0,
        target_system: 1,
        target_component: 158,
        param_id: "SIM_MAG1_OFS_X".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    r.b.apply_sim_param(&set);
    r.run(1_000_000);
    let at2 = r.now();
    let distorted = mean_x(&r.mags(at2 - 500_000, at2));
    eprintln!(
        "firmware's x field: clean {clean:.1}, with SIM_MAG1_OFS_X 130: {distorted:.1} mGauss"
    );
    assert!(
        (clean - distorted - 130.0).abs() < 6.0,
        "{clean} -> {distorted}"
    );
}
