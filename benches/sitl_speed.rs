//! Simulated seconds per wall second, side by side in one run:
//! - the plant alone (equation 18, exact ZOH step);
//! - the simulated board (plant, MPU-9250 model, frames encoded);
//! - a closed-loop heading-hold scenario in lock-step through the whole
//!   daemon, called as a library (board link over a pseudo-terminal, over a
//!   Unix socket, and in-process through the hub; every sample and thruster
//!   command encoded, sent, routed and decoded as MAVLink), and with the
//!   board in the daemon's process (`run --sitl --speed max`);
//! - the whole command `rovpilot sitl --scenario FILE` as a subprocess, wall
//!   time from spawn to exit (process start, set-up, alignment, report and
//!   files included), for a 600 s scenario with steps, disturbances and stick
//!   input, over the default link and `--link pty` and `--link unix`, with
//!   whether each report's figures equal the default's.
//!
//! The binary is the one Cargo builds for this bench, `CARGO_BIN_EXE_rovpilot`
//! (with `cargo bench`, `target/release/rovpilot`).
//!
//! `cargo bench --bench sitl_speed`

use std::time::Instant;

use rovpilot::model::plants::PlantSpec;
use rovpilot::scenario::run::{self, BoardLink, RunOptions};
use rovpilot::scenario::Scenario;
use rovpilot::sitl::board::{BoardConfig, SitlBoard};

fn main() {
    let dt = 0.02;
    let mut plant = PlantSpec::default().build(dt, 1).unwrap();
    let n = 20_000_000u64;
    let t0 = Instant::now();
    for k in 0..n {
        plant.step(if k % 1000 < 500 { 100.0 } else { -100.0 });
    }
    let wall = t0.elapsed().as_secs_f64();
    std::hint::black_box(plant.yaw_rad());
    let plant_x = n as f64 * dt / wall;

    let mut board = SitlBoard::new(BoardConfig::default()).unwrap();
    let n = 2_000_000u64;
    let t0 = Instant::now();
    let mut bytes = 0usize;
    for _ in 0..n {
        for f in board.step() {
            bytes += f.bytes().len();
        }
    }
    let wall_b = t0.elapsed().as_secs_f64();
    std::hint::black_box(bytes);
    let board_x = n as f64 * dt / wall_b;

    let scn = Scenario::parse(
        "plant tf\nduration 600\nat 0.5 mode GUIDED\nat 1 step 0.5\nat 30 step -0.5\nat 60 step 1.0\nat 90 step -1.0\n",
        "bench.scn",
    )
    .unwrap();
    let through = |link: BoardLink| {
        let dir = std::env::temp_dir().join(format!(
            "rovpilot-sitl-bench-{}-{link:?}",
            std::process::id()
        ));
        let out = run::run(
            &scn,
            &dir,
            RunOptions {
                speed: None,
                link,
                ..RunOptions::default()
            },
        )
        .unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        (out.report.sim_seconds, out.report.wall_seconds)
    };
    let (pty_sim, pty_wall) = through(BoardLink::Pty);
    let (unix_sim, unix_wall) = through(BoardLink::Unix);
    let (lib_hub_sim, lib_hub_wall) = through(BoardLink::Hub);
    let (hub_sim, hub_wall) = in_process_lock_step();
    let commands: Vec<(&str, Command)> = ["hub", "pty", "unix"]
        .into_iter()
        .map(|l| (l, whole_command(l)))
        .collect();

    println!();
    println!("| what | simulated s per wall s (50 Hz samples) |");
    println!("| --- | ---: |");
    println!("| plant alone (eq 18, exact ZOH) | {plant_x:.0} |");
    println!("| simulated board (plant + IMU model + frames) | {board_x:.0} |");
    println!(
        "| closed loop through the daemon, lock-step, board over a pty ({pty_sim:.0} s in {pty_wall:.2} s) | {:.0} |",
        pty_sim / pty_wall
    );
    println!(
        "| closed loop through the daemon, lock-step, board over a Unix socket ({unix_sim:.0} s in {unix_wall:.2} s) | {:.0} |",
        unix_sim / unix_wall
    );
    println!(
        "| closed loop through the daemon, lock-step, board and ground station in-process through the hub ({lib_hub_sim:.0} s in {lib_hub_wall:.2} s) | {:.0} |",
        lib_hub_sim / lib_hub_wall
    );
    println!(
        "| `run --sitl --speed max`: in-process board, lock-step through the hub ({hub_sim:.0} s in {hub_wall:.2} s) | {:.0} |",
        hub_sim / hub_wall
    );

    println!();
    println!("`rovpilot sitl --scenario mixed.scn --report --json [--link L]`, 600 s with steps, disturbances and stick input; wall from spawn to exit, best of {RUNS}:");
    println!();
    println!("| link | simulated s | wall s | x real time | figures identical to the default's |");
    println!("| --- | ---: | ---: | ---: | --- |");
    let default = &commands[0].1.figures;
    for (link, c) in &commands {
        let name = if *link == "hub" {
            "default (in-process, `hub`)".to_string()
        } else {
            format!("`--link {link}`")
        };
        println!(
            "| {name} | {:.0} | {:.3} | {:.0} | {} |",
            c.sim_s,
            c.wall_s,
            c.sim_s / c.wall_s,
            if c.figures == *default { "yes" } else { "NO" }
        );
    }
}

/// A 600 s scenario with steps, disturbances and stick input (STABILIZE and
/// MANUAL).
const MIXED: &str = "plant tf\nseed 2\nduration 600\nat 0.5 mode GUIDED\nat 1 step 0.5\n\
    at 30 step -0.5\nat 60 disturbance 40\nat 60 step 1.0\nat 100 mode STABILIZE\n\
    at 100 stick 0.4\nat 102.5 stick 0\nat 110 mode GUIDED\nat 120 step -1.0\n\
    at 200 disturbance -30\nat 200 step 0.3\nat 300 mode MANUAL\nat 300 stick -0.2\n\
    at 301 stick 0\nat 305 mode GUIDED\nat 310 step -0.3\nat 400 disturbance 0\n\
    at 400 step 0.8\nat 500 step -0.8\ncheck no_failsafe\n";

/// Runs of each whole command; the fastest counts (the machine is shared).
const RUNS: usize = 3;

/// One link's whole-command figures.
struct Command {
    sim_s: f64,
    wall_s: f64,
    /// The report without its wall time.
    figures: serde_json::Value,
}

/// `rovpilot sitl --scenario mixed.scn --report --json --link LINK`, timed
/// from spawn to exit.
fn whole_command(link: &str) -> Command {
    let dir = std::env::temp_dir().join(format!(
        "rovpilot-sitl-bench-cmd-{}-{link}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("mixed.scn"), MIXED).unwrap();
    let mut best: Option<Command> = None;
    for k in 0..RUNS {
        let t0 = Instant::now();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_rovpilot"))
            .args(["--log-level", "error", "sitl", "--scenario", "mixed.scn"])
            .args(["--report", "--json", "--link", link, "--out"])
            .arg(format!("out-{k}"))
            .current_dir(&dir)
            .output()
            .unwrap();
        let wall_s = t0.elapsed().as_secs_f64();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut figures: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let sim_s = figures["sim_seconds"].as_f64().unwrap();
        figures.as_object_mut().unwrap().remove("wall_seconds");
        if let Some(b) = &best {
            assert_eq!(b.figures, figures, "--link {link}: reruns differ");
        }
        if best.as_ref().is_none_or(|b| wall_s < b.wall_s) {
            best = Some(Command {
                sim_s,
                wall_s,
                figures,
            });
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    best.unwrap()
}

/// `rovpilot run --sitl --speed max` for three seconds: simulated time from
/// the SCALED_IMU samples in its `.tlog`, wall time from the records' stamps.
fn in_process_lock_step() -> (f64, f64) {
    let dir = std::env::temp_dir().join(format!("rovpilot-sitl-bench-hub-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_rovpilot"))
        .args(["--log-level", "warn", "run", "--sitl", "--speed", "max"])
        .args([
            "--gcs",
            "udpout:127.0.0.1:9",
            "--params",
            "p.parm",
            "--log",
            "logs",
            "--no-config",
        ])
        .current_dir(&dir)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(3));
    let _ = child.kill();
    let _ = child.wait();
    let tlog = std::fs::read_dir(dir.join("logs"))
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "tlog"))
        .unwrap();
    let stamps: Vec<u64> = rovpilot::tlog::read(&tlog)
        .unwrap()
        .into_iter()
        .filter(|(_, f)| f.msg_id() == 26)
        .map(|(t, _)| t)
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    let wall = (stamps[stamps.len() - 1] - stamps[0]) as f64 * 1e-6;
    ((stamps.len() - 1) as f64 * 0.02, wall)
}
