//! Wall time of full tuning runs on the ARMAX model (equation 20), side by
//! side in one run: rovpilot's GA (table 4 settings) and MPA (table 5: 50
//! agents x 300 iterations) against the same algorithms in Python with
//! scipy's LTI simulation (`scripts/bench/tune_scipy.py`, from `.venv`, made
//! by `scripts/setup-venv.sh`). Both find the same optimum.
//!
//! `cargo bench --bench tune`

use std::process::Command;
use std::time::Instant;

use rovpilot::model::plants::{Model, PlantSpec};
use rovpilot::tune::{ga, mpa, CostConfig, Problem, Quiet, Tuner};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let plant = PlantSpec {
        model: Model::Armax,
        ..PlantSpec::default()
    };
    let problem = Problem::new(plant, CostConfig::default()).expect("default cost settings");
    let ga = ga::Ga::new(ga::GaConfig::default()).expect("table 4 settings");
    let mpa = mpa::Mpa::new(mpa::MpaConfig::default()).expect("table 5 settings");
    let mut ga_walls = Vec::new();
    let mut ga_last = None;
    for seed in 1..=7 {
        let t0 = Instant::now();
        let r = ga.tune(&problem, seed, &mut Quiet).expect("GA run");
        ga_walls.push(t0.elapsed().as_secs_f64());
        ga_last = Some(r);
    }
    let mut mpa_walls = Vec::new();
    let mut mpa_last = None;
    for seed in 1..=3 {
        let t0 = Instant::now();
        let r = mpa.tune(&problem, seed, &mut Quiet).expect("MPA run");
        mpa_walls.push(t0.elapsed().as_secs_f64());
        mpa_last = Some(r);
    }
    let (g, m) = (ga_last.unwrap(), mpa_last.unwrap());
    let ((g_kp, g_ki), (m_kp, m_ki)) = (g.gains.pi().unwrap(), m.gains.pi().unwrap());
    let (ga_s, mpa_s) = (median(ga_walls), median(mpa_walls));

    let root = env!("CARGO_MANIFEST_DIR");
    let py = Command::new(format!("{root}/.venv/bin/python"))
        .args([
            &format!("{root}/scripts/bench/tune_scipy.py"),
            "--plant",
            "armax",
        ])
        .output();
    let py: Option<serde_json::Value> = match py {
        Ok(o) if o.status.success() => serde_json::from_slice(&o.stdout).ok(),
        Ok(o) => {
            eprintln!(
                "tune_scipy.py failed: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            None
        }
        Err(e) => {
            eprintln!("no .venv python ({e}); run scripts/setup-venv.sh");
            None
        }
    };

    println!();
    println!("| run (ARMAX, ITAE) | kp | ki | cost | evaluations | wall time |");
    println!("| --- | ---: | ---: | ---: | ---: | ---: |");
    println!(
        "| rovpilot GA (median of 7 seeds) | {:.1} | {:.2} | {:.4} | {} | {:.1} ms |",
        g_kp,
        g_ki,
        g.cost,
        g.evaluations,
        ga_s * 1e3
    );
    println!(
        "| rovpilot MPA (median of 3 seeds) | {:.1} | {:.2} | {:.4} | {} | {:.0} ms |",
        m_kp,
        m_ki,
        m.cost,
        m.evaluations,
        mpa_s * 1e3
    );
    if let Some(py) = py {
        for (name, ours) in [("ga", ga_s), ("mpa", mpa_s)] {
            let r = &py[name];
            let wall = r["wall_s"].as_f64().unwrap_or(f64::NAN);
            println!(
                "| Python + scipy {} | {:.1} | {:.2} | {:.4} | {} | {:.1} s ({:.0}x slower) |",
                name.to_uppercase(),
                r["kp"].as_f64().unwrap_or(f64::NAN),
                r["ki"].as_f64().unwrap_or(f64::NAN),
                r["cost"].as_f64().unwrap_or(f64::NAN),
                r["evaluations"],
                wall,
                wall / ours
            );
        }
    }
}
