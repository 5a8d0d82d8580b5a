//! The daemon flies the real board firmware: `rovpilot run --board
//! serial:PTY` against `rovboard.elf` in an emulated ATmega2560 (real time,
//! UART0 paced at 115200 8N1 on a pseudo-terminal), its pins driving the
//! plant. The paper's 0.5 rad GUIDED step with the GA gains against
//! `rovpilot analyze` on the same model, through each driver kind's build
//! (H-bridge, PWM/DIR, ESC); the link's use each way; the
//! IMU-sample-to-output latency; the pty unplugged and replugged in heading
//! hold; and a board without its MPU, whose heading hold the daemon refuses.

mod common;

use std::path::Path;
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use common::gcs::Gcs;
use common::*;
use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;
use rovpilot::sitl::board::BoardConfig;
use rovpilot::sitl::firmware::{
    run_pty, FirmwareBoard, FirmwareConfig, OutputKind, Pacing, PtyControl, Trace,
};

const STABILIZE: u32 = 0;
const GUIDED: u32 = 4;
const MANUAL: u32 = 19;
/// Microseconds one byte takes at 115200 8N1 as the 16 MHz Mega makes it
/// (UBRR 16 with U2X: 117,647 baud, 85 us a byte).
const BYTE_US: f64 = 10.0 * 8.0 * 17.0 / 16.0;

type Board = (JoinHandle<Trace>, mpsc::Sender<PtyControl>);

/// The emulation runs in real time: one flight at a time, so two do not
/// share the cores and fall behind.
static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    REAL_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

fn start_board(mpu_present: bool, link: &Path) -> Board {
    start_board_with(OutputKind::HBridge, mpu_present, link)
}

fn start_board_with(kind: OutputKind, mpu_present: bool, link: &Path) -> Board {
    let elf = firmware_for_outputs(kind.build_name());
    let mut cfg = FirmwareConfig::new(elf, BoardConfig::default());
    cfg.mpu_present = mpu_present;
    cfg.outputs = kind;
    let b = FirmwareBoard::new(&cfg).unwrap();
    let (tx, rx) = mpsc::channel();
    let link = link.to_path_buf();
    let h = std::thread::spawn(move || {
        run_pty(b, Some(link), Pacing::default(), Some(rx), true).unwrap()
    });
    (h, tx)
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// Sets YAW_INPUT_TC 0, arms, takes GUIDED, and after 2 s commands the paper's 0.5 rad step
/// (CONDITION_YAW 28.65 deg, relative); returns its instant, 8 s later.
fn guided_step(g: &mut Gcs) -> Instant {
    // The paper's loop: the step unshaped (the vehicle's default shapes it).
    assert_eq!(g.c.set_param("YAW_INPUT_TC", 0.0).ok(), Some(0.0));
    g.arm();
    assert_eq!(g.set_mode(GUIDED), 0, "GUIDED refused: {:?}", g.texts);
    g.pump(Duration::from_secs(2), |_| false);
    let step_at = Instant::now();
    let ack =
        g.c.command(MavCmd::MAV_CMD_CONDITION_YAW, [28.647_89, 0.0, 1.0, 1.0]);
    assert_eq!(ack.ok(), Some(0));
    g.pump(Duration::from_secs(8), |_| false);
    step_at
}

#[test]
fn the_daemon_flies_the_firmware_step_latency_and_unplug() {
    let _one = one_at_a_time();
    let dir = temp_dir("fw-loop");
    let link = dir.join("board-tty");
    let board = start_board(true, &link);
    let udp = free_udp_port();
    let _d = start_with_board(&dir, &link, udp, &[]);
    let mut g = Gcs::open(udp);
    let step_at = guided_step(&mut g);

    // Unplug in heading hold, then replug.
    assert_eq!(g.set_mode(STABILIZE), 0);
    g.texts.clear();
    board.1.send(PtyControl::Unplug).unwrap();
    let t = Instant::now();
    let told = g.pump(Duration::from_secs(3), |g| {
        g.mode == Some(MANUAL) && g.texts.iter().any(|s| s.starts_with("Board silent"))
    });
    assert!(told, "after unplug: mode {:?}, texts {:?}", g.mode, g.texts);
    let detect = t.elapsed();
    board.1.send(PtyControl::Replug).unwrap();
    let t = Instant::now();
    let back = g.pump(Duration::from_secs(5), |g| {
        g.mode == Some(STABILIZE) || {
            let _ = g.set_mode(STABILIZE);
            false
        }
    });
    assert!(back, "heading hold not back after replug: {:?}", g.texts);
    let resume = t.elapsed();
    board.1.send(PtyControl::Stop).unwrap();
    let tr = board.0.join().unwrap();
    eprintln!("unplug: told within {detect:?}; heading hold back {resume:?} after the replug");

    check_step(&tr, step_at, &dir, OutputKind::HBridge, 0.05, 3.0);
}

/// The GUIDED step in `tr` (commanded at `step_at`) against `rovpilot
/// analyze`, the link's use and the sample-to-output latency, for a board
/// with `kind` drivers: the peak time within `tp_frac` of analyze's, the
/// overshoot within `os_points`. Returns the peak time and overshoot.
fn check_step(
    tr: &Trace,
    step_at: Instant,
    dir: &Path,
    kind: OutputKind,
    tp_frac: f64,
    os_points: f64,
) -> (f64, f64) {
    // The step: the true heading from the plant, 8 s from the command.
    let t0_us = tr.start_us + (step_at - tr.wall_start.unwrap()).as_micros() as u64;
    let y0 = tr.yaw.iter().find(|(t, _)| *t >= t0_us).unwrap().1;
    let (t, y): (Vec<f64>, Vec<f64>) = tr
        .yaw
        .iter()
        .filter(|(t, _)| *t >= t0_us && *t <= t0_us + 8_000_000)
        .map(|(t, y)| ((*t - t0_us) as f64 * 1e-6, *y))
        .unzip();
    let u = vec![0.0; t.len()];
    let before: Vec<String> = tr
        .yaw
        .iter()
        .filter(|(t, _)| *t + 3_000_000 >= t0_us)
        .step_by(25)
        .map(|(t, yy)| format!("{:.1}:{:.3}", (*t as f64 - t0_us as f64) * 1e-6, yy - y0))
        .collect();
    eprintln!("yaw - y0 around the step: {}", before.join(" "));
    let outs: Vec<String> = tr
        .outputs
        .iter()
        .filter(|(t, _)| *t >= t0_us && *t <= t0_us + 8_000_000)
        .step_by(25)
        .map(|(t, o)| {
            let us = |v: Option<f64>| v.map_or(0, |v| v.round() as i32);
            format!(
                "{:.1}:{}/{}",
                (*t - t0_us) as f64 * 1e-6,
                us(o[0]),
                us(o[1])
            )
        })
        .collect();
    eprintln!("thrusters 1/2 after the step, us: {}", outs.join(" "));
    let m = rovpilot::control::metrics::step_metrics(&t, &y, &u, 0.0, y0, 0.5);
    let out = rovpilot(
        &[
            "analyze", "--plant", "tf", "--kp", "260", "--ki", "70", "--json",
        ],
        dir,
    );
    let a: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (tp_a, os_a) = (
        a["tp_s"].as_f64().unwrap(),
        a["overshoot_pct"].as_f64().unwrap(),
    );
    eprintln!(
        "{kind:?}: GUIDED 0.5 rad step through daemon + firmware: peak time {:.3} s, overshoot {:.1} %; analyze: {tp_a:.3} s, {os_a:.1} %",
        m.tp_s, m.overshoot_pct
    );

    // Link use over the step's 8 s, each way.
    let win = |v: &[rovpilot::sitl::firmware::Timed]| -> f64 {
        let b: usize = v
            .iter()
            .filter(|f| f.t_us >= t0_us && f.t_us < t0_us + 8_000_000)
            .map(|f| f.frame.bytes().len())
            .sum();
        b as f64 / 8.0 / 11_520.0 * 100.0
    };
    eprintln!(
        "link use at 115200 8N1: board to topside {:.1} %, topside to board {:.1} %",
        win(&tr.up),
        win(&tr.down)
    );

    // Sample-to-pulse latency: from the end of a SCALED_IMU frame on the
    // wire to the command's arrival in full, and to the first pulse that
    // starts after it (the timer takes a new width at its next period).
    let mut to_cmd = Vec::new();
    let mut to_pulse = Vec::new();
    // From the command in the board to the next pulse's start: the output
    // period's share (a saturated driver makes no pulse; those wait longer).
    let mut cmd_to_pulse = Vec::new();
    let mut cmd_wire = 0.0;
    let rises: Vec<u64> = tr
        .pulses
        .iter()
        .filter(|p| p.pin == 0)
        .map(|p| p.rise_cycle / 16)
        .collect();
    let imu: Vec<u64> = tr
        .up
        .iter()
        .filter(|f| f.frame.msg_id() == SCALED_IMU_DATA::ID)
        .map(|f| f.t_us)
        .collect();
    for f in tr
        .down
        .iter()
        .filter(|f| f.frame.msg_id() == RC_CHANNELS_OVERRIDE_DATA::ID)
    {
        if f.t_us < t0_us || f.t_us > t0_us + 8_000_000 {
            continue;
        }
        let Some(&s) = imu.iter().rev().find(|&&s| s <= f.t_us) else {
            continue;
        };
        cmd_wire = f.frame.bytes().len() as f64 * BYTE_US;
        let have = f.t_us as f64 + cmd_wire;
        to_cmd.push((have - s as f64) / 1000.0);
        if let Some(&r) = rises.iter().find(|&&r| r as f64 >= have) {
            to_pulse.push((r as f64 - s as f64) / 1000.0);
            cmd_to_pulse.push((r as f64 - have) / 1000.0);
        }
    }
    let (c50, c99) = (percentile(&mut to_cmd, 0.5), percentile(&mut to_cmd, 0.99));
    let (p50, p99) = (
        percentile(&mut to_pulse, 0.5),
        percentile(&mut to_pulse, 0.99),
    );
    let imu_wire = 36.0 * BYTE_US / 1000.0;
    // An ESC's pulse comes every 20 ms; a driver's PWM period is 1/490 s.
    let period_ms = if kind == OutputKind::Esc {
        20.0
    } else {
        1000.0 / 490.0
    };
    eprintln!(
        "{kind:?}: latency over {} cycles: sample sent -> command in the board p50 {c50:.2} ms p99 {c99:.2} ms \
         (floor: the command on the wire {:.2} ms); -> new pulse on the pin p50 {p50:.2} ms p99 {p99:.2} ms \
         (floor: the same plus up to one output period, {} ms); the sample itself is {imu_wire:.2} ms on the wire",
        to_cmd.len(),
        cmd_wire / 1000.0,
        format_args!("{period_ms:.2}")
    );
    let in_board = percentile(&mut cmd_to_pulse, 0.5);
    eprintln!("{kind:?}: command in the board -> next pulse p50 {in_board:.2} ms");
    assert!(
        in_board <= period_ms,
        "{kind:?}: {in_board} ms from the command to the pin"
    );
    assert!(
        (m.tp_s - tp_a).abs() <= tp_frac * tp_a,
        "peak time {} vs {tp_a}",
        m.tp_s
    );
    assert!(
        (m.overshoot_pct - os_a).abs() <= os_points,
        "overshoot {} vs {os_a}",
        m.overshoot_pct
    );
    // Real time held through the step (a daemon starting up may hold the
    // cores for a moment before it).
    let lag_us = tr
        .lags
        .iter()
        .filter(|(t, _)| *t >= t0_us && *t <= t0_us + 8_000_000)
        .map(|(_, l)| *l)
        .max()
        .unwrap_or(0);
    assert!(
        lag_us < 200_000,
        "emulation fell {lag_us} us behind during the step (worst of the run {} us)",
        tr.worst_lag_us
    );
    (m.tp_s, m.overshoot_pct)
}

/// A flight of the GUIDED step: the board of `kind` on a pty with `pacing`,
/// the daemon, a ground station that arms, takes GUIDED and commands
/// 0.5 rad; the trace after 8 s, the step's instant, and the daemon's folder
/// (its status.json still there).
fn fly_step(kind: OutputKind, pacing: Pacing, name: &str) -> (Trace, Instant, std::path::PathBuf) {
    let dir = temp_dir(name);
    let link = dir.join("board-tty");
    let elf = firmware_for_outputs(kind.build_name());
    let mut cfg = FirmwareConfig::new(elf, BoardConfig::default());
    cfg.outputs = kind;
    let b = FirmwareBoard::new(&cfg).unwrap();
    let (tx, rx) = mpsc::channel();
    let link2 = link.clone();
    let board =
        std::thread::spawn(move || run_pty(b, Some(link2), pacing, Some(rx), true).unwrap());
    let udp = free_udp_port();
    let d = start_with_board(&dir, &link, udp, &["--status", "status.json"]);
    let mut g = Gcs::open(udp);
    let step_at = guided_step(&mut g);
    tx.send(PtyControl::Stop).unwrap();
    let tr = board.join().unwrap();
    drop(d);
    (tr, step_at, dir)
}

#[test]
fn the_step_through_each_other_driver_kind() {
    let _one = one_at_a_time();
    for kind in [OutputKind::PwmDir, OutputKind::Esc] {
        let name = format!("fw-step-{}", kind.build_name());
        let (tr, step_at, dir) = fly_step(kind, Pacing::default(), &name);
        check_step(&tr, step_at, &dir, kind, 0.05, 3.0);
    }
}

/// A noisy tether: bytes corrupted each way at 1e-4 and 1e-3. No command the
/// line corrupted is applied (every output the board reports applying is
/// one the daemon sent, or zero), the step keeps its figures within 10 % of
/// the clean line's (flown first, in the same run; 15 % of its overshoot at
/// 1e-3), and both ends count the frames they threw away.
///
/// At 1e-3 the daemon's side of the line loses about 17 commands in 20 s,
/// and which ones depends on where its byte stream stands when the noise
/// strikes: the heartbeat the daemon sends on its own clock shifts it by a
/// frame from run to run. Two outcomes were seen: 20.3-20.9 % overshoot, and
/// 22.9 % when commands around the step are lost (peak 1.96 s).
#[test]
fn a_noisy_tether_never_drives_a_corrupted_command() {
    let _one = one_at_a_time();
    // The clean line first, in the same run: the reference.
    let (tr, step_at, dir) = fly_step(OutputKind::HBridge, Pacing::default(), "fw-clean");
    let (tp0, os0) = check_step(&tr, step_at, &dir, OutputKind::HBridge, 0.05, 3.0);
    for (rate, seed) in [(1e-4, 11), (1e-3, 12)] {
        let pacing = Pacing {
            corrupt_per_byte: rate,
            noise_seed: seed,
            ..Pacing::default()
        };
        let (tr, step_at, dir) = fly_step(OutputKind::HBridge, pacing, "fw-noise");
        // What the daemon sent each thruster, and what the pins carried.
        let sent: Vec<[u16; 3]> = tr
            .down
            .iter()
            .filter_map(|f| match f.frame.decode() {
                Ok(MavMessage::RC_CHANNELS_OVERRIDE(o)) => {
                    Some([o.chan1_raw, o.chan2_raw, o.chan3_raw])
                }
                _ => None,
            })
            .collect();
        // What the board applied, as it reports it (SERVO_OUTPUT_RAW each
        // cycle: the commands it took, 1500 at zero or in a dead time).
        let mut foreign = Vec::new();
        let mut applied_n = 0;
        for f in &tr.up {
            let Ok(MavMessage::SERVO_OUTPUT_RAW(o)) = f.frame.decode() else {
                continue;
            };
            applied_n += 1;
            for (ch, w) in [o.servo1_raw, o.servo2_raw, o.servo3_raw]
                .into_iter()
                .enumerate()
            {
                let known = w == 1500 || sent.iter().any(|c| c[ch].clamp(1100, 1900) == w);
                if !known {
                    foreign.push((f.t_us, ch, w));
                }
            }
        }
        let board_bad = tr
            .up
            .iter()
            .filter_map(|f| match f.frame.decode() {
                Ok(MavMessage::SYS_STATUS(s)) if f.frame.comp_id() == 158 => Some(s.errors_count1),
                _ => None,
            })
            .max()
            .unwrap_or(0);
        let daemon_bad = status_counter(&dir, "board", "crc_errors");
        eprintln!(
            "noise {rate:e} per byte: {} bytes corrupted up, {} down; the board threw away {board_bad} \
             frames, the daemon {daemon_bad}; {} of {applied_n} applied outputs not a sent command",
            tr.corrupted_up,
            tr.corrupted_down,
            foreign.len(),
        );
        assert!(
            foreign.is_empty(),
            "outputs nobody sent: {:?}",
            &foreign[..foreign.len().min(5)]
        );
        // At 1e-3 each way sees dozens of corrupted bytes, most in frames of
        // messages the receiver checks: both ends must have counted them.
        if rate >= 1e-3 {
            assert!(tr.corrupted_up > 0 && tr.corrupted_down > 0);
            assert!(
                board_bad > 0 && daemon_bad > 0,
                "board {board_bad}, daemon {daemon_bad}"
            );
        }
        let (os_points, os_frac) = if rate >= 1e-3 {
            (4.0, 0.15)
        } else {
            (3.0, 0.10)
        };
        let (tp, os) = check_step(&tr, step_at, &dir, OutputKind::HBridge, 0.10, os_points);
        eprintln!(
            "noise {rate:e}: peak {tp:.3} s, overshoot {os:.1} %; clean line {tp0:.3} s, {os0:.1} %"
        );
        // Within 10 % of the clean line's peak time, and its overshoot
        // within 10 % (15 % at 1e-3, above).
        assert!((tp - tp0).abs() <= 0.10 * tp0, "peak {tp} vs {tp0}");
        assert!((os - os0).abs() <= os_frac * os0, "overshoot {os} vs {os0}");
    }
}

#[test]
fn without_its_mpu_the_board_is_reported_and_heading_hold_refused() {
    let _one = one_at_a_time();
    let dir = temp_dir("fw-nompu");
    let link = dir.join("board-tty");
    let board = start_board(false, &link);
    let udp = free_udp_port();
    let _d = start_with_board(&dir, &link, udp, &[]);
    let mut g = Gcs::open(udp);
    g.pump(Duration::from_secs(1), |_| false);
    let r = u8::from(g.mode != Some(STABILIZE));
    let cmd = rovpilot::vehicle::commands::command_long(
        1,
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, STABILIZE as f32, 0.0, 0.0],
    );
    g.c.send(&cmd).unwrap();
    let refused = g.pump(Duration::from_secs(3), |g| {
        g.texts.iter().any(|t| t.contains("needs a fresh attitude"))
    });
    board.1.send(PtyControl::Stop).unwrap();
    let tr = board.0.join().unwrap();
    let board_texts: Vec<String> = tr
        .up
        .iter()
        .filter_map(|f| match f.frame.decode() {
            Ok(MavMessage::STATUSTEXT(s)) => Some(s.text.to_str().unwrap_or("").to_string()),
            _ => None,
        })
        .collect();
    eprintln!(
        "no MPU: not in STABILIZE before: {r}; daemon said {:?}; board said {board_texts:?}",
        g.texts
    );
    assert!(refused && r != 0, "{:?}", g.texts);
    assert_ne!(g.mode, Some(STABILIZE));
    assert!(
        board_texts.iter().any(|t| t.contains("no MPU-9250")),
        "{board_texts:?}"
    );
}
