//! Scenario runs in lock-step through the whole daemon (board link over a
//! pseudo-terminal, control in the daemon): the paper's 0.5 rad step with the
//! GA and root-locus gains on the tf and armax plants. Every rerun gives the
//! same figures (over a Unix socket too), and they agree with the offline
//! simulation within 2 %. The default link (in-process, through the daemon's
//! hub) gives the pty's figures, sample for sample, with steps, a disturbance
//! and stick input; a link a scenario cannot take is refused by name.

mod common;

use std::path::Path;

use serde_json::Value;

use common::rovpilot;

/// `rovpilot sitl --scenario FILE --out OUT` with more flags.
fn scenario(file: &Path, out: &Path, flags: &[&str], dir: &Path) -> std::process::Output {
    let (file, out) = (file.display().to_string(), out.display().to_string());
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

fn scenario_json(file: &Path, out: &Path, link: &str) -> Value {
    let o = scenario(
        file,
        out,
        &["--report", "--json", "--link", link],
        out.parent().unwrap(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

#[test]
fn paper_steps_are_deterministic_and_match_the_offline_simulation() {
    let dir = common::temp_dir("scenario");
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, kp, ki) in [
        ("paper-step-ga", "260", "70"),
        ("paper-step-rl", "230", "90"),
    ] {
        let text =
            std::fs::read_to_string(repo.join(format!("scripts/scenarios/{name}.scn"))).unwrap();
        for plant in ["tf", "armax"] {
            let file = dir.join(format!("{name}-{plant}.scn"));
            std::fs::write(&file, text.replace("plant tf", &format!("plant {plant}"))).unwrap();
            let a = scenario_json(&file, &dir.join(format!("{name}-{plant}-a")), "pty");
            let b = scenario_json(&file, &dir.join(format!("{name}-{plant}-b")), "pty");
            assert_eq!(a["steps"], b["steps"], "{name} {plant}: reruns differ");
            // The transport does not change a lock-step run either.
            let c = scenario_json(&file, &dir.join(format!("{name}-{plant}-c")), "unix");
            assert_eq!(a["steps"], c["steps"], "{name} {plant}: unix run differs");
            // A board that sends ATTITUDE instead of SCALED_IMU.
            let att = dir.join(format!("{name}-{plant}-att.scn"));
            std::fs::write(
                &att,
                format!(
                    "{}\nboard_sends attitude\n",
                    std::fs::read_to_string(&file).unwrap()
                ),
            )
            .unwrap();
            let d = scenario_json(&att, &dir.join(format!("{name}-{plant}-d")), "unix");
            assert!(dir.join(format!("{name}-{plant}-a/run.csv")).exists());
            let o = rovpilot(
                &[
                    "analyze", "--plant", plant, "--kp", kp, "--ki", ki, "--json",
                ],
                &dir,
            );
            let sim: Value = serde_json::from_slice(&o.stdout).unwrap();
            for (run, what) in [(&a, "imu"), (&d, "attitude")] {
                let step = &run["steps"][0];
                for k in ["tp_s", "ts2_s", "ts5_s", "overshoot_pct"] {
                    let (got, want) = (step[k].as_f64().unwrap(), sim[k].as_f64().unwrap());
                    assert!(
                        (got - want).abs() <= 0.02 * want.abs(),
                        "{name} on {plant} ({what}): {k} {got} vs offline {want}"
                    );
                }
            }
            let sim_s = a["sim_seconds"].as_f64().unwrap();
            let wall_s = a["wall_seconds"].as_f64().unwrap();
            assert!(sim_s >= 16.0 && wall_s < sim_s, "not faster than real time");
        }
    }
}

#[test]
fn checks_fail_by_name_and_write_junit() {
    let dir = common::temp_dir("scenario-check");
    let file = dir.join("strict.scn");
    std::fs::write(
        &file,
        "plant tf\nparam YAW_INPUT_TC 0\nduration 8\nat 0.5 mode GUIDED\nat 1 step 0.5\ncheck overshoot_pct < 5\ncheck tp_s < 3\n",
    )
    .unwrap();
    let junit = dir.join("report.xml");
    let junit_s = junit.display().to_string();
    let o = scenario(
        &file,
        &dir.join("out"),
        &["--check", "--junit", &junit_s],
        &dir,
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("overshoot_pct") && !err.contains("tp_s ="),
        "{err}"
    );
    let x = std::fs::read_to_string(&junit).unwrap();
    assert!(x.contains("tests=\"2\" failures=\"1\""), "{x}");
    // A broken file names its line.
    std::fs::write(&file, "plant tf\nat 1 mode AUTO\n").unwrap();
    let o = rovpilot(&["sitl", "--scenario", &file.display().to_string()], &dir);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("strict.scn:2:"));
}

/// Steps, a disturbance and stick input (in STABILIZE, where the stick turns
/// the heading target).
const MIXED: &str = "plant tf\nseed 2\nduration 60\nat 0.5 mode GUIDED\nat 1 step 0.5\n\
    at 15 disturbance 40\nat 15 step -0.5\nat 30 mode STABILIZE\nat 30 stick 0.4\n\
    at 32.5 stick 0\nat 40 mode GUIDED\nat 45 step 1.0\ncheck no_failsafe\n";

/// A report without its wall time, which is the only figure allowed to differ.
fn figures(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("wall_seconds");
    v
}

#[test]
fn the_default_in_process_link_gives_the_pty_links_figures() {
    let dir = common::temp_dir("scenario-links");
    let file = dir.join("mixed.scn");
    std::fs::write(&file, MIXED).unwrap();
    let o = scenario(&file, &dir.join("default"), &["--report", "--json"], &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let default: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    let pty = scenario_json(&file, &dir.join("pty"), "pty");
    assert_eq!(default["steps"].as_array().unwrap().len(), 3);
    assert_eq!(default["failsafes"], Value::Array(vec![]));
    assert_eq!(figures(default.clone()), figures(pty), "default vs pty");
    // Sample for sample, too.
    let csv = |d: &str| std::fs::read_to_string(dir.join(d).join("run.csv")).unwrap();
    assert_eq!(csv("default"), csv("pty"));
    // The stick did move the vehicle: without it the second step's figures change.
    let still = dir.join("still.scn");
    std::fs::write(&still, MIXED.replace("at 30 stick 0.4\n", "")).unwrap();
    let s = scenario_json(&still, &dir.join("still"), "hub");
    assert_ne!(
        s["steps"][1], default["steps"][1],
        "the stick had no effect"
    );
    assert_eq!(s["steps"][0], default["steps"][0]);
    // A link a scenario cannot take is refused by name.
    let o = scenario(&file, &dir.join("bad"), &["--link", "serial"], &dir);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--link `serial`") && err.contains("hub"),
        "{err}"
    );
}

/// ArduSub's AltitudeHold autotest as a scenario: its depth criteria pass,
/// over the in-process link and a pty alike, and a stricter one fails.
#[test]
fn the_depth_hold_scenario_passes_and_its_criteria_can_fail() {
    let dir = common::temp_dir("scenario-depth");
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = repo.join("scripts/scenarios/depth-hold.scn");
    let o = scenario(&file, &dir.join("default"), &["--check"], &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let pty = scenario_json(&file, &dir.join("pty"), "pty");
    assert_eq!(pty["failures"], Value::Array(vec![]), "{pty}");
    // The run went to depth and the vehicle reported it.
    let csv = std::fs::read_to_string(dir.join("pty/run.csv")).unwrap();
    let deepest = csv
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(7)?.parse::<f64>().ok())
        .fold(0.0, f64::max);
    assert!(deepest > 1.8, "{deepest}");
    let strict = dir.join("strict.scn");
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&strict, text + "check depth_hold_m < 0.001 from 19 to 35\n").unwrap();
    let o = scenario(&strict, &dir.join("strict"), &["--check"], &dir);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("depth_hold_m"));
}
