//! The control loop's timing, quiet and loaded, side by side in one run:
//! for each board (the built-in SITL, a serial board: the SITL as its own
//! process on a pty, and the board's firmware in the emulated ATmega2560
//! on a pty), the daemon and the board's process at real-time priority 12
//! (as `rovpilot run` by default) and at the normal priority
//! (`--rt-priority 0`), each quiet and then with every core busy: two busy
//! processes per core at the normal priority and a build beside them (the
//! C compiler on a generated file, over and over).
//!
//! Reported per stretch: control cycles, board samples missed, the longest
//! gap between two cycles, gaps over 25 and 40 ms. Real time needs root or
//! CAP_SYS_NICE; without it the daemon says so and the "rt 12" rows are
//! the nice -10 fallback.
//!
//! `cargo bench --features emulator --bench control_load` (the emulated
//! board needs the feature and `scripts/build-firmware.sh`; without them its
//! rows are skipped). `ROVPILOT_LOAD_S` sets each stretch (default 20 s).

#[path = "../tests/common/load.rs"]
mod load;

use std::path::Path;
use std::time::Duration;

use load::{Board, Load, Rig, Window};

fn main() {
    let secs: u64 = std::env::var("ROVPILOT_LOAD_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let dir = std::env::temp_dir().join(format!("rovpilot-control-load-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let elf = Path::new(env!("CARGO_MANIFEST_DIR")).join("firmware/build/rovboard.elf");
    let emulator = cfg!(feature = "emulator") && elf.exists();
    println!(
        "| board | priority | load | cycles | missed | longest gap | gaps > 25 ms | gaps > 40 ms |"
    );
    println!("| --- | --- | --- | ---: | ---: | ---: | ---: | ---: |");
    let mut building = true;
    for board in [Board::BuiltIn, Board::Serial, Board::Emulated] {
        if board == Board::Emulated && !emulator {
            println!(
                "| {} | | | skipped: needs --features emulator and the firmware build | | | | |",
                board.name()
            );
            continue;
        }
        for rt in [12u8, 0] {
            let rig = Rig::start(board, &dir.join(format!("{board:?}-{rt}")), rt, Some(&elf));
            if !rig.wait_cycles(150, Duration::from_secs(30)) {
                println!(
                    "| {} | rt {rt} | | did not start: {} | | | | |",
                    board.name(),
                    rig.log().lines().last().unwrap_or("")
                );
                continue;
            }
            let prio = if rig.log().contains("real-time priority") {
                format!("SCHED_FIFO {rt}")
            } else if rt == 0 {
                "normal".to_string()
            } else {
                "nice -10 (no real time allowed)".to_string()
            };
            let quiet = rig.measure(Duration::from_secs(secs));
            row(board, &prio, "quiet", &quiet);
            let l = Load::start(&dir);
            building &= l.building;
            let loaded = rig.measure(Duration::from_secs(secs));
            drop(l);
            row(board, &prio, "loaded", &loaded);
        }
    }
    if !building {
        println!("\n(no C compiler: the load had no build beside the busy processes)");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn row(board: Board, prio: &str, load: &str, w: &Window) {
    println!(
        "| {} | {prio} | {load} | {} | {} | {:.1} ms | {} | {} |",
        board.name(),
        w.cycles,
        w.missed,
        w.longest_gap_ms,
        w.gaps_over_25ms,
        w.gaps_over_40ms
    );
}
