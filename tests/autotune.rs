//! `rovpilot autotune` against `rovpilot run --sitl` (equation 18 at 60x):
//! experiment, identification, constrained GA, lock-step SITL verification,
//! then the gains set on the vehicle (echoed, on disk) only when confirmed,
//! and put back with `--restore`.

mod common;

use std::io::Write;
use std::process::{Command, Stdio};

use serde_json::Value;

fn gains_on_disk(dir: &std::path::Path) -> (f64, f64) {
    let text = std::fs::read_to_string(dir.join("p.parm")).unwrap_or_default();
    let get = |name: &str| {
        text.lines()
            .find_map(|l| {
                let mut w = l.split_whitespace();
                (w.next() == Some(name))
                    .then(|| w.next()?.parse::<f64>().ok())
                    .flatten()
            })
            .unwrap_or(f64::NAN)
    };
    (get("YAW_KP"), get("YAW_KI"))
}

#[test]
fn autotune_meets_the_requirements_sets_on_confirmation_and_restores() {
    let dir = common::temp_dir("autotune");
    let port = common::free_tcp_port();
    // autotune identifies from its own client's log, which needs the
    // board's frames (on the board's clock, at 60x): the endpoint forwards them.
    let gcs = format!("tcpin:127.0.0.1:{port},board=forward");
    let _d = common::Daemon::start(
        &[
            "--log-level",
            "warn",
            "run",
            "--sitl",
            "--speed",
            "60",
            "--plant",
            "tf",
            "--gyro-noise",
            "0",
            "--gcs",
            &gcs,
            "--params",
            "p.parm",
        ],
        &dir,
    );
    assert!(common::wait_tcp(port));
    let url = format!("tcp:127.0.0.1:{port}");
    let args = |report: &str| {
        vec![
            "--log-level".to_string(),
            "warn".into(),
            "autotune".into(),
            "--connect".into(),
            url.clone(),
            "--signal".into(),
            "prbs".into(),
            "--period".into(),
            "0.05".into(),
            "--duration".into(),
            "15".into(),
            "--arm".into(),
            "--report".into(),
            report.into(),
        ]
    };
    // Not confirmed: nothing set.
    let mut child = Command::new(env!("CARGO_BIN_EXE_rovpilot"))
        .args(args("first"))
        .current_dir(&dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(b"n\n").unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("not set (not confirmed)"));
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("first/report.json")).unwrap())
            .unwrap();
    assert_eq!(r["requirements_met"], true);
    let v = &r["verification"];
    assert!(v["tp_s"].as_f64().unwrap() <= 3.0);
    assert!(v["overshoot_pct"].as_f64().unwrap() <= 20.0);
    assert!(v["ts2_s"].as_f64().unwrap() < 5.0);
    for f in [
        "steps.svg",
        "bode.svg",
        "model.plant",
        "report.txt",
        "experiment.tlog",
    ] {
        assert!(dir.join("first").join(f).exists(), "no {f}");
    }
    assert!(!dir.join("first/restore.parm").exists());
    let (kp0, ki0) = gains_on_disk(&dir);
    assert!(kp0.is_nan() || (kp0 == 260.0 && ki0 == 70.0), "{kp0} {ki0}");

    // --yes: set, echoed, on disk; the old gains kept.
    let o = Command::new(env!("CARGO_BIN_EXE_rovpilot"))
        .args(args("second"))
        .arg("--yes")
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("second/report.json")).unwrap())
            .unwrap();
    let (kp, ki) = gains_on_disk(&dir);
    assert!(
        (kp - r["tuned"]["kp"].as_f64().unwrap()).abs() < 0.06,
        "{kp} vs {}",
        r["tuned"]["kp"]
    );
    assert!(
        (ki - r["tuned"]["ki"].as_f64().unwrap()).abs() < 0.006,
        "{ki}"
    );
    assert!(kp != 260.0 || ki != 70.0);
    let restore = std::fs::read_to_string(dir.join("second/restore.parm")).unwrap();
    assert!(
        restore.contains("YAW_KP 260") && restore.contains("YAW_KI 70"),
        "{restore}"
    );

    // --restore puts them back.
    let o = Command::new(env!("CARGO_BIN_EXE_rovpilot"))
        .args([
            "autotune",
            "--restore",
            "second/restore.parm",
            "--connect",
            &url,
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(gains_on_disk(&dir), (260.0, 70.0));
}
