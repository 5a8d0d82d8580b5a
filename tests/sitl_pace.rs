//! `rovpilot run --sitl --speed`: the built-in board at N times real time,
//! and in lock-step (`max`), where every IMU sample is answered by a thruster
//! command before the next one goes out, read back from the daemon's `.tlog`.

mod common;

use std::time::Duration;

use common::{free_udp_port, temp_dir, Daemon};

/// Frames of the board (SCALED_IMU) and of the vehicle's thruster commands
/// (RC_CHANNELS_OVERRIDE), in the order the `.tlog` recorded them.
fn imu_and_commands(dir: &std::path::Path) -> Vec<u32> {
    let tlog = common::find_tlog(&dir.join("logs"));
    rovpilot::tlog::read(&tlog)
        .unwrap()
        .into_iter()
        .map(|(_, f)| f.msg_id())
        .filter(|id| *id == 26 || *id == 70)
        .collect()
}

fn run_for(speed: &str, secs: f64, name: &str) -> (Vec<u32>, std::path::PathBuf) {
    let dir = temp_dir(name);
    let port = free_udp_port().to_string();
    let gcs = format!("udpout:127.0.0.1:{port}");
    let mut d = Daemon::start(
        &[
            "--log-level",
            "warn",
            "run",
            "--sitl",
            "--speed",
            speed,
            "--gcs",
            &gcs,
            "--params",
            "p.parm",
            "--log",
            "logs",
        ],
        &dir,
    );
    std::thread::sleep(Duration::from_secs_f64(secs));
    assert!(d.alive(), "the daemon stopped");
    // SIGTERM-free stop: the tlog is flushed every second, so what was
    // recorded before the last flush is on disk.
    drop(d);
    (imu_and_commands(&dir), dir)
}

#[test]
fn lock_step_answers_every_sample_before_the_next() {
    let (ids, _) = run_for("max", 2.5, "pace-max");
    let samples = ids.iter().filter(|i| **i == 26).count();
    // At least 20x real time over the flushed part (a second or more).
    assert!(samples > 1_000, "only {samples} samples");
    // Strictly alternating: sample, answer, sample, answer...
    let start = ids.iter().position(|i| *i == 26).unwrap();
    for (k, w) in ids[start..].windows(2).enumerate() {
        assert_ne!(w[0], w[1], "two {} in a row at {k}", w[0]);
    }
}

#[test]
fn times_n_runs_n_times_faster_than_real_time() {
    let (ids, _) = run_for("8", 3.0, "pace-8");
    let samples = ids.iter().filter(|i| **i == 26).count() as f64;
    // Flushed: between 2 and 3 s of wall time at 8 x 50 Hz, so 800..1200;
    // well above what real time (50 Hz: at most 150) could give.
    assert!(
        (600.0..=1_300.0).contains(&samples),
        "{samples} samples in about 2-3 s at 8x"
    );
}

#[test]
fn a_separate_board_refuses_lock_step_with_a_reason() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rovpilot"))
        .args(["sitl", "--link", "pty", "--speed", "max"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("run --sitl --speed max"), "{err}");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rovpilot"))
        .args(["run", "--sitl", "--speed", "-3"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected max or a number"));
}
