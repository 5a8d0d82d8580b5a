//! `rovpilot tune --axis depth`: the registry's methods on ALT_HOLD's loop
//! from the command line, their law as the vehicle's parameters, and
//! `--apply URL` setting them on a running daemon (echoes and the
//! parameter file checked).

mod common;

use std::process::Command;
use std::time::Duration;

use common::*;

fn tune(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rovpilot"))
        .args(["tune", "--axis", "depth"])
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn every_method_prints_its_law_as_parameters_with_the_benchmark() {
    for m in ["root-locus", "ga", "mpa", "lqr", "robust"] {
        let o = tune(&[
            "--method",
            m,
            "--population",
            "9",
            "--iterations",
            "6",
            "--json",
        ]);
        assert!(
            o.status.success(),
            "{m}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["method"], m);
        assert_eq!(v["axis"], "depth");
        let ctrl = v["params"]["DEPTH_CTRL"].as_f64().unwrap();
        let key = if ctrl == 1.0 {
            "DEPTH_LQI_P"
        } else {
            "PSC_ACCZ_P"
        };
        assert!(v["params"][key].as_f64().unwrap() > 0.0, "{v}");
        assert!(v["linear"]["stable"].as_bool().unwrap(), "{m}: {v}");
        let hold = v["figures"]["hold_dev_m"].as_f64().unwrap();
        assert!(hold > 0.0 && hold < 0.1, "{m}: {v}");
    }
    let o = tune(&["--method", "ga", "--runs", "2"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--seed"));
    let o = tune(&["--method", "lqr", "--q-climb=-1"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("q_climb"));
}

#[test]
fn apply_sets_the_designed_law_on_the_vehicle() {
    let dir = temp_dir("tune-depth");
    let tcp = free_tcp_port();
    let _d = Daemon::start(
        &[
            "run",
            "--sitl",
            "--gcs",
            &format!("tcpin:127.0.0.1:{tcp}"),
            "--params",
            "p.parm",
        ],
        &dir,
    );
    let url = format!("tcp:127.0.0.1:{tcp}");
    assert!(eventually(Duration::from_secs(10), || {
        std::net::TcpStream::connect(("127.0.0.1", tcp)).is_ok()
    }));
    let o = tune(&[
        "--method",
        "robust",
        "--population",
        "9",
        "--iterations",
        "4",
        "--json",
        "--apply",
        &url,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("echoes confirmed"));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let parm = std::fs::read_to_string(dir.join("p.parm")).unwrap();
    for name in ["PSC_ACCZ_P", "PSC_ACCZ_I"] {
        let want = v["params"][name].as_f64().unwrap();
        let got = parm_value(&parm, name).unwrap_or(f64::NAN);
        assert!(
            (got - want).abs() < 1e-3 * want.max(1.0),
            "{name} {got} vs {want}\n{parm}"
        );
    }
    let o = tune(&["--method", "lqr", "--apply", &url]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let parm = std::fs::read_to_string(dir.join("p.parm")).unwrap();
    assert_eq!(parm_value(&parm, "DEPTH_CTRL"), Some(1.0), "{parm}");
    assert!(parm_value(&parm, "DEPTH_LQI_P").is_some_and(|p| (p - 19835.8).abs() < 1.0));
}
