//! The heading benchmark through its real code path (every run through the
//! daemon by the scenario runner), reduced: eq 18 at nominal inertia, short
//! station and drift holds, a small search. What a user would check: the
//! same seed gives the same bytes, the controllers rank as the full table
//! in docs/heading-benchmark.md says, and bad input is refused clearly.

use std::path::PathBuf;
use std::process::Command;

use rovpilot::benchmark::{benchmark, report, Row, Settings};
use rovpilot::model::plants::Model;

fn reduced(tag: &str, tune: usize) -> Settings {
    Settings {
        models: vec![Model::Tf],
        inertia_scales: vec![1.0],
        seed: 1,
        station_s: 30.0,
        drift_s: 30.0,
        tune_candidates: tune,
        threads: 2,
        work_dir: std::env::temp_dir()
            .join(format!("rovpilot-bench-test-{tag}-{}", std::process::id())),
        progress: Default::default(),
    }
}

fn row<'a>(rows: &'a [Row], prefix: &str) -> &'a Row {
    rows.iter()
        .find(|r| r.controller.starts_with(prefix))
        .unwrap_or_else(|| panic!("no row {prefix}"))
}

#[test]
fn the_same_seed_gives_the_same_table_and_controllers_rank_as_measured() {
    let a = benchmark(&reduced("a", 0)).expect("benchmark");
    let b = benchmark(&reduced("b", 0)).expect("benchmark");
    assert_eq!(report::markdown(&a), report::markdown(&b));
    assert_eq!(report::json(&a), report::json(&b));
    assert_eq!(
        a.rows.len(),
        4,
        "PI 260/70 as the paper flies it and as the vehicle's default, robust PI, ArduSub defaults"
    );
    let ga = row(&a.rows, "PI 260/70 (paper GA)");
    let default = a
        .rows
        .iter()
        .find(|r| r.controller.ends_with("(default)"))
        .expect("the default's row");
    let robust = row(&a.rows, "PI 96.7");
    let sub = row(&a.rows, "ArduSub Sub defaults");
    // Every controller holds the heading under the disturbance profile;
    // the robust PI, whose hard 60 deg on the sampled loop at +50 %
    // inertia keeps its gains low, least tightly.
    for (r, limit) in [(ga, 4.0), (default, 4.0), (robust, 8.0), (sub, 4.0)] {
        assert!(
            r.station_rms_deg < limit,
            "{}: {}",
            r.controller,
            r.station_rms_deg
        );
        assert!(r.drift_deg.is_finite(), "{}", r.controller);
    }
    assert!(robust.station_rms_deg > ga.station_rms_deg);
    // The brake: the paper's PI stops a full-rate yaw within 2 deg;
    // ArduSub's own rule (zero rate 250 ms, then capture) bounces back.
    assert!(ga.bounce_back_deg < 2.0, "{}", ga.bounce_back_deg);
    assert!(sub.bounce_back_deg > 5.0, "{}", sub.bounce_back_deg);
    assert!(sub.bounce_back_deg > 4.0 * ga.bounce_back_deg);
    // The default's shaping only touches a commanded step: station keeping,
    // its effort, the release and the drift are the paper's loop's, to the
    // bit; the step loses its overshoot and is slower to rise.
    for (name, d, p) in [
        ("station", default.station_rms_deg, ga.station_rms_deg),
        ("effort RMS", default.effort_rms_pwm, ga.effort_rms_pwm),
        ("effort TV", default.effort_tv_pwm, ga.effort_tv_pwm),
        ("bounce-back", default.bounce_back_deg, ga.bounce_back_deg),
        ("drift", default.drift_deg, ga.drift_deg),
    ] {
        assert_eq!(d, p, "{name}");
    }
    assert!(ga.step30_overshoot_pct > 5.0, "{}", ga.step30_overshoot_pct);
    for (os, paper) in [
        (default.step30_overshoot_pct, ga.step30_overshoot_pct),
        (default.step90_overshoot_pct, ga.step90_overshoot_pct),
    ] {
        assert!(os < 0.5 * paper, "{os} against the paper's loop's {paper}");
    }
    assert!(default.step30_rise_s > ga.step30_rise_s);
    // The robust design trades speed for no overshoot.
    assert!(robust.step30_overshoot_pct < ga.step30_overshoot_pct);
    assert!(robust.step30_rise_s > ga.step30_rise_s);
    // The figure is written.
    let svg = std::env::temp_dir().join(format!("rovpilot-bench-{}.svg", std::process::id()));
    report::plot(&a, &svg, "test").expect("plot");
    let text = std::fs::read_to_string(&svg).expect("svg");
    assert!(text.contains("<svg") && text.contains("ArduSub"));
    let _ = std::fs::remove_file(svg);
}

#[test]
fn the_search_tunes_both_structures_reproducibly() {
    let a = benchmark(&reduced("c", 3)).expect("benchmark");
    let b = benchmark(&reduced("d", 3)).expect("benchmark");
    assert_eq!(report::json(&a), report::json(&b));
    let names: Vec<&str> = a.rows.iter().map(|r| r.controller.as_str()).collect();
    // The paper's, the default's, the robust and the Sub defaults' rows, each structure
    // searched free, and searched at no more effort than the paper's PI:
    // the PI's search keeps at least its start; the cascade's may find
    // nothing within the cap, and then says so.
    let capped = |n: &&str| n.ends_with("(searched, effort <= paper's)");
    let capped_cascade = names
        .iter()
        .any(|n| n.starts_with("ArduSub P") && capped(n));
    assert_eq!(names.len(), 7 + usize::from(capped_cascade), "{names:?}");
    assert!(names.iter().any(|n| n.starts_with("PI ") && capped(n)));
    assert!(
        capped_cascade
            || a.notes
                .iter()
                .any(|n| n.contains("no cascade of 3 candidates")),
        "{:?}",
        a.notes
    );
    assert!(names
        .iter()
        .any(|n| n.starts_with("PI ") && n.ends_with("(searched)")));
    assert!(names
        .iter()
        .any(|n| n.starts_with("ArduSub P") && n.ends_with("(searched)")));
    // The searched cascade keeps the default's hold and loses none of it.
    let tuned = a
        .rows
        .iter()
        .find(|r| r.controller.starts_with("ArduSub P"))
        .unwrap();
    assert!(tuned.station_rms_deg < 4.0, "{}", tuned.station_rms_deg);
}

fn rovpilot() -> Command {
    Command::new(PathBuf::from(env!("CARGO_BIN_EXE_rovpilot")))
}

#[test]
fn bad_benchmark_input_is_refused_with_a_reason() {
    for (args, want) in [
        (&["--plants", "nope"][..], "unknown plant"),
        (&["--inertia", "0"][..], "inertia scales"),
        (&["--drift-s", "5"][..], "drift duration"),
        (&["--threads", "0"][..], "threads"),
        (&["--plot", "x.txt"][..], "as .svg or .png"),
    ] {
        let out = rovpilot()
            .args(["analyze", "benchmark"])
            .args(args)
            .output()
            .expect("run rovpilot");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} was accepted");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn the_robust_rows_fly_the_robust_tuners_gains() {
    // The benchmark carries `tune --method robust`'s result per model (to
    // two decimals, as docs/design.md prints it) rather than rerunning the
    // 5 s design on every benchmark; this checks they agree.
    let runs: Vec<_> = [("tf", Model::Tf), ("armax", Model::Armax)]
        .into_iter()
        .map(|(name, model)| {
            let child = rovpilot()
                .args(["tune", "--method", "robust", "--plant", name, "--json"])
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::null())
                .spawn()
                .expect("run rovpilot tune");
            (model, child)
        })
        .collect();
    for (model, child) in runs {
        let out = child.wait_with_output().expect("tune output");
        assert!(out.status.success());
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let (kp, ki) = rovpilot::benchmark::search::robust_gains(&model).expect("gains");
        let (tkp, tki) = (v["kp"].as_f64().unwrap(), v["ki"].as_f64().unwrap());
        assert!(
            (tkp - kp as f64).abs() < 0.01,
            "{model:?}: kp {tkp} vs {kp}"
        );
        assert!(
            (tki - ki as f64).abs() < 0.01,
            "{model:?}: ki {tki} vs {ki}"
        );
    }
}
