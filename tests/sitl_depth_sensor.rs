//! `rovpilot run --sitl --depth-sensor none|bar02|bar30`: the built-in
//! board without a depth sensor: ALT_HOLD is refused
//! with ArduSub's words; with a Bar02 it holds as with the Bar30.

mod common;

use std::time::Duration;

use common::gcs::Gcs;

fn daemon(sensor: &str) -> (common::Daemon, Gcs) {
    let dir = common::temp_dir(&format!("sitl-depth-{sensor}"));
    let udp = common::free_udp_port();
    let d = common::Daemon::start(
        &[
            "--log-level",
            "warn",
            "run",
            "--sitl",
            "--speed",
            "5",
            "--depth-sensor",
            sensor,
            "--gcs",
            &format!("udpin:127.0.0.1:{udp}"),
            "--params",
            "p.parm",
        ],
        &dir,
    );
    (d, Gcs::open(udp))
}

#[test]
fn without_a_depth_sensor_alt_hold_is_refused_and_with_a_bar02_it_flies() {
    let (_d, mut g) = daemon("none");
    g.pump(Duration::from_secs(2), |_| false);
    assert_eq!(g.set_mode(2), 1, "ALT_HOLD: TEMPORARILY_REJECTED");
    g.pump(Duration::from_millis(500), |_| false);
    let said: Vec<String> = g.texts.iter().chain(&g.c.statustexts).cloned().collect();
    assert!(
        said.iter()
            .any(|t| t.contains("Depth sensor is not connected.")),
        "{said:?}"
    );
    drop(g);

    let (_d, mut g) = daemon("bar02");
    g.pump(Duration::from_secs(2), |_| false);
    g.sticks = Some([0, 0, 500, 0]);
    g.arm();
    assert_eq!(g.set_mode(2), 0, "ALT_HOLD accepted: {:?}", g.texts);
    g.pump(Duration::from_secs(2), |_| false);
    let (est, truth) = (g.alt_m.unwrap(), g.true_alt_m.unwrap());
    assert!((est - truth).abs() < 0.05, "{est} vs {truth}");

    let o = common::rovpilot(
        &["run", "--sitl", "--depth-sensor", "bar100"],
        &std::env::temp_dir(),
    );
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("bar30"));
}
