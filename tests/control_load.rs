//! 50 Hz held on a loaded computer: with every core busy (two busy
//! processes per core at the normal priority, and a build beside them),
//! the control loop misses no board sample and never waits 40 ms between
//! two cycles, for the built-in SITL vehicle, a serial board (the SITL as
//! its own process on a pty) and the board's firmware in the emulated
//! ATmega2560. The daemon and the board processes raise their threads to
//! real time (root or CAP_SYS_NICE, as CI runs; `src/realtime.rs`).
//! `cargo bench --features emulator --bench control_load` gives the same
//! figures quiet and loaded, at real time and the normal priority, side by
//! side.

mod common;

use std::time::Duration;

use common::load::{Board, Load, Rig};

#[test]
fn the_control_loop_holds_50_hz_with_every_core_busy() {
    let dir = common::temp_dir("control-load");
    let elf = common::firmware_elf();
    for board in [Board::BuiltIn, Board::Serial, Board::Emulated] {
        let rig = Rig::start(board, &dir.join(format!("{board:?}")), 12, Some(&elf));
        assert!(
            rig.wait_cycles(150, Duration::from_secs(20)),
            "{}: the loop never ran: {}",
            board.name(),
            rig.log()
        );
        let load = Load::start(&dir);
        let w = rig.measure(Duration::from_secs(10));
        drop(load);
        eprintln!(
            "{}: loaded (build {}): {} cycles, {} missed, longest gap {:.1} ms",
            board.name(),
            load_building(),
            w.cycles,
            w.missed,
            w.longest_gap_ms
        );
        let log = rig.log();
        assert!(
            log.contains("control loop at real-time priority"),
            "{}: the daemon could not raise its priority (needs root or CAP_SYS_NICE): {log}",
            board.name()
        );
        assert!(w.cycles >= 450, "{}: {w:?}", board.name());
        assert_eq!(w.missed, 0, "{}: {w:?}", board.name());
        assert_eq!(w.gaps_over_40ms, 0, "{}: {w:?}", board.name());
        assert!(w.longest_gap_ms < 40.0, "{}: {w:?}", board.name());
    }
}

fn load_building() -> &'static str {
    if std::process::Command::new("cc")
        .arg("--version")
        .output()
        .is_ok()
    {
        "on"
    } else {
        "off: no C compiler"
    }
}
