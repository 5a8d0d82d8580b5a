//! `rovpilot autotune --axis depth` against `rovpilot run --sitl --speed 5`:
//! a dive of seeded throttle steps in MANUAL, the heave model identified
//! from this client's own log, the GA on the depth loop, the design and the
//! current gains flown through the daemon in lock-step SITL, the law set
//! (echoed, on disk) and put back with `--restore`.

mod common;

use serde_json::Value;

fn on_disk(dir: &std::path::Path, name: &str) -> f64 {
    let text = std::fs::read_to_string(dir.join("p.parm")).unwrap_or_default();
    common::parm_value(&text, name).unwrap_or(f64::NAN)
}

#[test]
fn a_dive_identifies_tunes_verifies_and_sets_alt_holds_gains() {
    let dir = common::temp_dir("autotune-depth");
    let port = common::free_tcp_port();
    let gcs = format!("tcpin:127.0.0.1:{port},board=forward");
    let _d = common::Daemon::start(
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
        ],
        &dir,
    );
    assert!(common::wait_tcp(port));
    let url = format!("tcp:127.0.0.1:{port}");
    let before = on_disk(&dir, "PSC_ACCZ_P");
    let o = common::rovpilot(
        &[
            "--log-level",
            "warn",
            "autotune",
            "--axis",
            "depth",
            "--connect",
            &url,
            "--step",
            "0.6",
            "--duration",
            "42",
            "--arm",
            "--yes",
            "--population",
            "9",
            "--iterations",
            "8",
            "--report",
            "rep",
        ],
        &dir,
    );
    let out = String::from_utf8_lossy(&o.stdout);
    eprint!("{out}");
    assert!(
        o.status.success(),
        "{}{out}",
        String::from_utf8_lossy(&o.stderr)
    );
    for stage in [
        "1. dive",
        "2. heave identified",
        "3. ga",
        "4. through the daemon",
        "5. set",
    ] {
        assert!(out.contains(stage), "{stage}: {out}");
    }
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("rep/report.json")).unwrap())
            .unwrap();
    let h = &report["heave"]["spec"];
    let inertia = h["mass_kg"].as_f64().unwrap() + h["added_mass_kg"].as_f64().unwrap();
    assert!((inertia - 2.68).abs() < 0.3, "inertia {inertia}: {report}");
    assert_eq!(report["requirements_met"], true);
    let tuned = &report["verification"][1];
    assert!(tuned["hold_dev_m"].as_f64().unwrap() <= 0.05, "{tuned}");
    // The law on the vehicle, as designed.
    let params = report["design"]["params"].as_array().unwrap();
    let want = params
        .iter()
        .find(|p| p[0] == "PSC_ACCZ_P")
        .and_then(|p| p[1].as_f64())
        .unwrap();
    assert!(
        common::eventually(std::time::Duration::from_secs(5), || {
            (on_disk(&dir, "PSC_ACCZ_P") - want).abs() < 1e-3 * want
        }),
        "PSC_ACCZ_P {} vs {want}",
        on_disk(&dir, "PSC_ACCZ_P")
    );
    let o = common::rovpilot(
        &[
            "autotune",
            "--restore",
            "rep/restore.parm",
            "--connect",
            &url,
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let back = on_disk(&dir, "PSC_ACCZ_P");
    assert!(
        back == before || (before.is_nan() && back == 10.0),
        "{back} vs {before}"
    );
}
