//! Simulated seconds per wall second, side by side in one run:
//! - the plant alone (equation 18, exact ZOH step);
//! - the simulated board (plant, MPU-9250 model, frames encoded);
//! - a closed-loop heading-hold scenario in lock-step through the whole
//!   daemon (board link over a pseudo-terminal, every sample and thruster
//!   command encoded, sent, routed and decoded as MAVLink).
//!
//! `cargo bench --bench sitl_speed`

use std::time::Instant;

use rovpilot::scenario::{run, Scenario};
use rovpilot::sitl::board::{BoardConfig, SitlBoard};
use rovpilot::sitl::models::PlantSpec;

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
        "plant tf\nduration 120\nat 0.5 mode GUIDED\nat 1 step 0.5\nat 30 step -0.5\nat 60 step 1.0\nat 90 step -1.0\n",
        "bench.scn",
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("rovpilot-sitl-bench-{}", std::process::id()));
    let out = run::run(&scn, &dir, None).unwrap();
    let daemon_x = out.report.sim_seconds / out.report.wall_seconds;
    let _ = std::fs::remove_dir_all(&dir);

    println!();
    println!("| what | simulated s per wall s (50 Hz samples) |");
    println!("| --- | ---: |");
    println!("| plant alone (eq 18, exact ZOH) | {plant_x:.0} |");
    println!("| simulated board (plant + IMU model + frames) | {board_x:.0} |");
    println!(
        "| closed loop through the daemon, lock-step over a pty ({:.0} s in {:.2} s) | {daemon_x:.0} |",
        out.report.sim_seconds, out.report.wall_seconds
    );
}
