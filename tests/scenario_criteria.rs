//! The heading benchmark's figures as scenario criteria, through the real
//! binary (`rovpilot sitl --scenario`, lock-step through the whole daemon):
//! tried as a new user would, a scenario with a stick burst and a
//! disturbance but no heading step fails its `check overshoot_pct < 25`,
//! naming the criterion and why, in the error and in the JUnit report (it
//! used to pass with a report listing only `no failsafe`); bounce-back,
//! release settling and the window figures pass on the same run, and a
//! window with no samples fails saying so.

mod common;

use std::path::Path;

use common::rovpilot;

const BURST: &str = "# a stick burst and a disturbance, no heading step\n\
    plant tf\nseed 4\nduration 40\nat 1 mode STABILIZE\nat 3 stick 1\nat 6 stick 0\n\
    at 15 disturbance 40\n";

fn run(dir: &Path, name: &str, checks: &str, flags: &[&str]) -> std::process::Output {
    let file = dir.join(format!("{name}.scn"));
    std::fs::write(&file, format!("{BURST}{checks}")).unwrap();
    let (file, out) = (
        file.display().to_string(),
        dir.join(name).display().to_string(),
    );
    let mut args = vec![
        "--log-level",
        "warn",
        "sitl",
        "--scenario",
        &file,
        "--out",
        &out,
    ];
    args.extend_from_slice(flags);
    rovpilot(&args, dir)
}

#[test]
fn a_criterion_that_applies_to_nothing_fails_naming_itself_and_why() {
    let dir = common::temp_dir("criteria-nothing");
    let junit = dir.join("report.xml");
    let junit_s = junit.display().to_string();
    let o = run(
        &dir,
        "user",
        "check overshoot_pct < 25\ncheck no_failsafe\n",
        &["--check", "--junit", &junit_s],
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("overshoot_pct < 25: applies to nothing: no heading step was commanded"),
        "{err}"
    );
    let x = std::fs::read_to_string(&junit).unwrap();
    assert!(x.contains("tests=\"2\" failures=\"1\""), "{x}");
    assert!(x.contains("name=\"overshoot_pct &lt; 25\""), "{x}");
    assert!(x.contains("applies to nothing"), "{x}");
    assert!(x.contains("name=\"no failsafe\"/>"), "{x}");

    // A release metric with no release in its window, and a window past the
    // run's end, fail the same way.
    let o = run(
        &dir,
        "late",
        "check bounce_back_deg < 2 from 20\ncheck heading_rms_deg < 3 from 50 to 60\n",
        &["--check"],
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no yaw stick release in 20..inf s"), "{err}");
    assert!(err.contains("no samples in 50..60 s"), "{err}");
}

#[test]
fn bounce_back_settling_and_window_figures_are_criteria() {
    let dir = common::temp_dir("criteria-pass");
    let junit = dir.join("report.xml");
    let junit_s = junit.display().to_string();
    let checks = "check bounce_back_deg < 2\ncheck release_settle_s < 3\n\
        check heading_rms_deg < 3 from 8 to 15\ncheck heading_max_deg < 10 from 15 to 40\n\
        check saturation_s < 1 from 8 to 40\ncheck effort_rms_pwm < 150 from 8 to 40\n\
        check effort_tv_pwm > 0 from 8 to 40\ncheck drift_deg < 1 from 8 to 15\n";
    let o = run(
        &dir,
        "pass",
        checks,
        &["--check", "--report", "--json", "--junit", &junit_s],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &v["releases"][0];
    let bb = r["bounce_back_deg"].as_f64().unwrap();
    println!("release: {r}");
    assert!(bb < 2.0 && r["t_s"].as_f64().unwrap() > 5.9, "{r}");
    let x = std::fs::read_to_string(&junit).unwrap();
    assert!(x.contains("tests=\"8\" failures=\"0\""), "{x}");
    assert!(x.contains("release 1 bounce_back_deg &lt; 2"), "{x}");
    // The disturbance shows in the window after it, not in the one before.
    let o = run(
        &dir,
        "strict",
        "check heading_max_deg < 1 from 15 to 40\n",
        &["--check"],
    );
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("heading_max_deg = "));
}
