//! `rovpilot tune --apply URL` against a running daemon: the chosen gains are
//! set as YAW_KP / YAW_KI, confirmed by their echoes and on disk; a gain the
//! vehicle refuses is an error that carries the vehicle's reason.

mod common;

use std::process::Command;
use std::time::Duration;

use common::*;

#[test]
fn tune_applies_gains_and_reports_refusals() {
    let dir = temp_dir("apply");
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
    let o = Command::new(env!("CARGO_BIN_EXE_rovpilot"))
        .args([
            "tune",
            "--method",
            "root-locus",
            "--wn",
            "1.75",
            "--apply",
            &url,
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("echo confirmed"));
    let parm = std::fs::read_to_string(dir.join("p.parm")).unwrap();
    assert!(
        parm.lines()
            .any(|l| l.split_whitespace().eq(["YAW_KP", "250"])),
        "{parm}"
    );
    assert!(parm.contains("YAW_KI           112.98"), "{parm}");
    let o = Command::new(env!("CARGO_BIN_EXE_rovpilot"))
        .args([
            "tune",
            "--method",
            "root-locus",
            "--kp-set",
            "2500",
            "--apply",
            &url,
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("YAW_KP") && err.contains("0..2000"), "{err}");
}
