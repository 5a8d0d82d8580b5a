//! `rovpilot analyze` as a script sees it: the JSON contract with the
//! inertia sweep and disturbance rejection, and `analyze compare`.

use std::process::Command;

use serde_json::Value;

fn rovpilot(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rovpilot"))
        .args(args)
        .output()
        .expect("run rovpilot")
}

fn json(args: &[&str]) -> Value {
    let o = rovpilot(args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

#[test]
fn analyze_json_has_the_contract_and_the_robustness_studies() {
    let v = json(&[
        "analyze", "--plant", "tf", "--kp", "260", "--ki", "70", "--json",
    ]);
    for k in [
        "tp_s",
        "ts2_s",
        "ts5_s",
        "overshoot_pct",
        "rise_s",
        "ss_error",
        "peak_effort_pwm",
        "itae",
        "ise",
        "iae",
        "gain_margin_db",
        "phase_margin_deg",
        "poles",
    ] {
        assert!(v.get(k).is_some(), "no {k}");
    }
    let sweep = v["inertia_sweep"].as_array().unwrap();
    let scales: Vec<f64> = sweep
        .iter()
        .map(|p| p["inertia_scale"].as_f64().unwrap())
        .collect();
    assert_eq!(scales, [0.5, 1.0, 1.5]);
    assert_eq!(sweep[1]["overshoot_pct"], v["overshoot_pct"]);
    let d = &v["disturbance"];
    assert_eq!(d["disturbance_pwm"].as_f64(), Some(20.0));
    assert!(d["peak_deviation_rad"].as_f64().unwrap() > 0.0);
    assert!(d["final_error_rad"].as_f64().unwrap() < 1e-3);
}

#[test]
fn compare_lists_the_paper_controllers_in_order() {
    let v = json(&["analyze", "compare", "--json"]);
    let names: Vec<&str> = v["controllers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["Root-locus", "LQR", "GA", "MPA"]);
    let v = json(&[
        "analyze",
        "compare",
        "--pi",
        "A=300/76.9",
        "--pi",
        "B=100/10",
        "--json",
    ]);
    let c = v["controllers"].as_array().unwrap();
    assert_eq!(c.len(), 2);
    assert!(c[0]["itae"].as_f64().unwrap() < c[1]["itae"].as_f64().unwrap());
    // ARMAX has a zero: the LQR of Annex A is left out, with the reason.
    let o = rovpilot(&["analyze", "compare", "--plant", "armax"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && text.contains("LQR left out"),
        "{text}"
    );
    let o = rovpilot(&["analyze", "compare", "--pi", "GA=260"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected NAME=KP/KI"));
}

#[test]
fn analyze_depth_compares_ardusubs_defaults_with_the_scaled_ones() {
    let v = json(&["analyze", "depth", "--json", "--psc", "soft=1/4/5/3"]);
    let c = v["controllers"].as_array().unwrap();
    let names: Vec<&str> = c.iter().map(|x| x["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "ArduSub's defaults",
            "rovpilot's defaults",
            "soft",
            "stacked LQI, depth row"
        ]
    );
    let hold = |i: usize| c[i]["figures"]["hold_dev_m"].as_f64().unwrap();
    // A BlueROV2's acceleration gains cannot hold this vehicle; the scaled
    // ones hold it within 5 cm under a 1 N change.
    assert!(hold(1) < 0.05, "{v}");
    assert!(hold(0) > 10.0 * hold(1), "{v}");
    assert_eq!(c[2]["gains"]["vel_p"].as_f64(), Some(4.0));
    // Seeded: the same figures again.
    assert_eq!(
        json(&["analyze", "depth", "--json"])["controllers"][1],
        c[1]
    );
    // A malformed controller is named.
    let o = rovpilot(&["analyze", "depth", "--psc", "bad=1/2/x/4"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--psc `bad=1/2/x/4`"));
}

#[test]
fn analyze_depth_flies_the_same_benchmark_through_the_daemon() {
    let v = json(&[
        "--log-level",
        "warn",
        "analyze",
        "depth",
        "--json",
        "--daemon",
    ]);
    let offline = v["controllers"].as_array().unwrap();
    let daemon = v["through_the_daemon"].as_array().unwrap();
    assert_eq!(daemon.len(), offline.len(), "{v}");
    let f = |r: &Value, k: &str| r[k].as_f64().unwrap();
    let (theirs, ours) = (&daemon[0], &daemon[1]);
    assert_eq!(ours["name"], "rovpilot's defaults");
    // Through the daemon as offline: the scaled gains hold within 5 cm and
    // capture without bounce; a BlueROV2's cannot hold this vehicle; the
    // reported depth within 5 cm of the truth.
    assert!(
        f(ours, "hold_dev_m") < 0.05 && f(ours, "bounce_m") < 0.02,
        "{ours}"
    );
    assert!(
        f(theirs, "hold_dev_m") > 10.0 * f(ours, "hold_dev_m"),
        "{v}"
    );
    assert!(f(ours, "est_err_m") < 0.05, "{ours}");
    let off = &offline[1]["figures"];
    assert!(
        (f(ours, "hold_dev_m") / f(off, "hold_dev_m")).ln().abs() < 2f64.ln(),
        "daemon {ours} against offline {off}"
    );
    // Deterministic: the same flight again.
    let again = json(&[
        "--log-level",
        "warn",
        "analyze",
        "depth",
        "--json",
        "--daemon",
    ]);
    assert_eq!(again["through_the_daemon"], v["through_the_daemon"]);
}

#[test]
fn analyze_depth_coupled_flies_surge_steps_and_yaw_turns_in_alt_hold() {
    let v = json(&[
        "--log-level",
        "warn",
        "analyze",
        "depth",
        "--json",
        "--coupled",
    ]);
    let rows = v["coupled"].as_array().unwrap();
    assert_eq!(
        rows.len(),
        v["controllers"].as_array().unwrap().len(),
        "{v}"
    );
    let f = |r: &Value, k: &str| r[k].as_f64().unwrap();
    for r in rows {
        // Full stick drives the rear thrusters to their limits; the mixer
        // keeps the heading's share, so the heading holds within a degree
        // and the depth within 5 cm; the turns turn it, the depth holds.
        assert!(f(r, "surge_rear_peak_pwm") >= 390.0, "{r}");
        assert!(f(r, "surge_heading_max_deg") < 1.0, "{r}");
        assert!(f(r, "surge_depth_max_m") < 0.05, "{r}");
        assert!(f(r, "turns_yaw_deg") > 90.0, "{r}");
        assert!(f(r, "turns_depth_max_m") < 0.05, "{r}");
    }
    let lqi = rows
        .iter()
        .find(|r| r["name"] == "stacked LQI, depth row")
        .unwrap();
    let ours = rows
        .iter()
        .find(|r| r["name"] == "rovpilot's defaults")
        .unwrap();
    // The LQI row chatters less on the vertical thruster here too.
    assert!(
        f(lqi, "vertical_tv_pwm") < f(ours, "vertical_tv_pwm"),
        "{lqi} {ours}"
    );
}
