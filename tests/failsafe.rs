//! The pilot-input failsafe through the real daemon (`rovpilot run --sitl`,
//! a ground station on real UDP): a station with no joystick (a browser, a
//! script) arms five times in one run, sends no MANUAL_CONTROL, and each
//! arming is disarmed after FS_PILOT_TIMEOUT. Before, only the first was:
//! the failsafe's latch stayed set from one arming to the next.

mod common;

use std::time::{Duration, Instant};

use common::gcs::Gcs;

#[test]
fn every_arming_without_pilot_input_is_disarmed() {
    let dir = common::temp_dir("failsafe-armings");
    std::fs::write(dir.join("p.parm"), "FS_PILOT_TIMEOUT 1.0\n").unwrap();
    let port = common::free_udp_port();
    let gcs = format!("udpin:127.0.0.1:{port}");
    let _d = common::Daemon::start(
        &[
            "--log-level",
            "warn",
            "run",
            "--sitl",
            "--gcs",
            &gcs,
            "--params",
            "p.parm",
            "--log",
            "off",
            "--web",
            "off",
        ],
        &dir,
    );
    let mut g = Gcs::open(port);
    use mavlink::dialects::ardupilotmega::MavCmd;
    for n in 1..=5 {
        // Armed when the vehicle acknowledges it (the HEARTBEAT that also
        // says so may be read while the command waits for its answer).
        let t0 = Instant::now();
        let armed_at = loop {
            let r =
                g.c.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]);
            if matches!(r, Ok(0)) {
                break Instant::now();
            }
            assert!(t0.elapsed() < Duration::from_secs(10), "arming {n}: {r:?}");
            g.pump(Duration::from_millis(100), |_| false);
        };
        let lost = |g: &Gcs| {
            g.texts
                .iter()
                .filter(|t| *t == "Pilot input lost: disarming")
                .count()
        };
        let disarmed = g.pump(Duration::from_secs(4), |g| lost(g) == n);
        let after = armed_at.elapsed();
        assert!(disarmed, "arming {n} stayed armed: {:?}", g.texts);
        // FS_PILOT_TIMEOUT, 1 s after the arming (and before the next
        // failsafe check, 100 ms later, plus the link).
        assert!(
            after >= Duration::from_millis(950) && after < Duration::from_millis(1500),
            "arming {n} disarmed after {after:?}"
        );
        assert!(g.pump(Duration::from_secs(2), |g| !g.armed), "still armed");
    }
}
