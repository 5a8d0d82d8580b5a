//! `rovpilot identify --axis heave` on the daemon's `.tlog` of a dive: a
//! pilot in MANUAL on the built-in SITL (seeded throttle levels every 3 s,
//! kept between 0.4 and 5 m by watching VFR_HUD's depth), the heave model
//! the SITL was built from recovered, written for `analyze depth --heave`,
//! whose benchmark then flies on it; a file that is not one is refused
//! naming it.

mod common;

use std::time::Duration;

use common::gcs::Gcs;
use common::rovpilot;
use serde_json::Value;

#[test]
fn a_dive_identifies_the_heave_model_and_the_depth_benchmark_flies_on_it() {
    let dir = common::temp_dir("identify-heave");
    let udp = common::free_udp_port();
    let gcs = format!("udpin:127.0.0.1:{udp}");
    let d = common::Daemon::start(
        &[
            "--log-level",
            "warn",
            "run",
            "--sitl",
            "--speed",
            "5",
            "--gcs",
            &gcs,
            "--params",
            "p.parm",
            "--log",
            "logs",
        ],
        &dir,
    );
    let mut g = Gcs::open(udp);
    g.sticks = Some([0, 0, 500, 0]);
    g.arm();
    // Throttle levels (500 centred): down hard to up hard.
    let levels = [80i16, 200, 320, 420, 500, 580, 700];
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let mut z = 80i16;
    for _ in 0..70 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let depth = -g.alt_m.unwrap_or(0.0);
        z = levels[(x % levels.len() as u64) as usize];
        if depth < 0.4 && z > 420 {
            z = 200;
        }
        if depth > 5.0 && z < 580 {
            z = 700;
        }
        g.sticks = Some([0, 0, z, 0]);
        g.pump(Duration::from_millis(600), |_| false);
    }
    assert!(
        g.armed,
        "disarmed during the dive: {:?} (last z {z})",
        g.texts
    );
    // The tlog is flushed every second.
    g.pump(Duration::from_millis(1500), |_| false);
    drop(d);
    let tlog = common::find_tlog(&dir.join("logs"));
    let tlog = tlog.to_str().unwrap();
    let o = rovpilot(
        &["identify", "--axis", "heave", tlog, "--out", "heave.json"],
        &dir,
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{}{out}",
        String::from_utf8_lossy(&o.stderr)
    );
    eprint!("{out}");
    let o = rovpilot(&["identify", "--axis", "heave", tlog, "--json"], &dir);
    let fit: Value = serde_json::from_slice(&o.stdout).unwrap();
    // The SITL's heave: 1.68 + 1.0 kg, 0.2 N up, 0.2 m/s at full thrust down.
    let inertia =
        fit["spec"]["mass_kg"].as_f64().unwrap() + fit["spec"]["added_mass_kg"].as_f64().unwrap();
    assert!((inertia - 2.68).abs() < 0.25, "inertia {inertia}: {fit}");
    assert!(
        (fit["buoyancy_n"].as_f64().unwrap() - 0.2).abs() < 0.06,
        "{fit}"
    );
    assert!(fit["fit_10s_pct"].as_f64().unwrap() > 85.0, "{fit}");
    // The paper's 0.2 m/s down at full thrust, as the summary says it.
    let top: f64 = out
        .split("full thrust down: ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no top speed in {out}"));
    assert!((top - 0.2).abs() < 0.01, "{top} m/s: {out}");

    let o = rovpilot(
        &["analyze", "depth", "--heave", "heave.json", "--json"],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bench: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!((bench["inertia_kg"].as_f64().unwrap() - inertia).abs() < 1e-9);
    let ours = &bench["controllers"][1]["figures"];
    eprintln!("the depth benchmark on the identified model: {bench}");
    assert!(ours["hold_dev_m"].as_f64().unwrap() < 0.05, "{ours}");

    // A file that is not a heave model is refused, named.
    std::fs::write(dir.join("bad.json"), "{\"spec\": 3}\n").unwrap();
    let o = rovpilot(&["analyze", "depth", "--heave", "bad.json"], &dir);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("bad.json:1:"), "{err}");
}
