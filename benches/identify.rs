//! `identify` on one hour of 50 Hz data: wall time and peak memory of each
//! model's fit, side by side, each in a process of its own that reads the
//! `.tlog`, extracts and resamples the data, fits and validates.
//!
//! The hour is written first as a daemon would record it: the simulated
//! board's SCALED_IMU (equation 20 with its coloured noise and a tether
//! spring) and, after each sample, a PRBS thruster command to the board.
//!
//! `cargo bench --bench identify`

use std::process::Command;
use std::time::Instant;

use mavlink::dialects::ardupilotmega::*;
use rovpilot::ident::{self, data, Kind, Options};
use rovpilot::mav::Encoder;
use rovpilot::model::plants::{Model, PlantSpec};
use rovpilot::sitl::board::{BoardConfig, SitlBoard, BOARD_COMP_ID};
use rovpilot::tlog::TlogWriter;

fn write_hour(path: &std::path::Path) {
    let mut board = SitlBoard::new(BoardConfig {
        plant: PlantSpec {
            model: Model::Armax,
            noise_sd_rad: 0.0005,
            tether_pwm_per_rad: 5.0,
            ..PlantSpec::default()
        },
        gyro_noise_rad_s: 0.0,
        ..BoardConfig::default()
    })
    .unwrap();
    let mut enc = Encoder::new(1, 1);
    let mut w = TlogWriter::create(path).unwrap();
    let mut sig = ident::signal::Excitation::new(ident::signal::Signal::Prbs, 60.0, 1.0, 1);
    let mut t_us = 1_700_000_000_000_000u64;
    for k in 0..180_000u64 {
        for f in board.step() {
            w.write(t_us, &f).unwrap();
        }
        let u = sig.at(k as f64 * 0.02);
        let cmd = enc.encode(&MavMessage::RC_CHANNELS_OVERRIDE(
            RC_CHANNELS_OVERRIDE_DATA {
                chan1_raw: (1500.0 + u) as u16,
                chan2_raw: (1500.0 - u) as u16,
                chan3_raw: 1500,
                target_system: 1,
                target_component: BOARD_COMP_ID,
                ..Default::default()
            },
        ));
        board.handle(&cmd);
        w.write(t_us + 500, &cmd).unwrap();
        t_us += 20_000;
    }
    w.flush().unwrap();
}

fn peak_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

/// In the child: one fit, then its figures as one JSON line.
fn child(model: &str, path: &str) {
    let t0 = Instant::now();
    let rec = data::from_tlog_file(std::path::Path::new(path), 0.02).unwrap();
    let (kind, nb) = match model {
        "tf" => (Kind::Tf, 1),
        "arx" => (Kind::Arx, 2),
        _ => (Kind::Armax, 2),
    };
    let id = ident::identify(
        &rec,
        kind,
        &Options {
            nb,
            ..Options::default()
        },
    )
    .unwrap();
    let wall = t0.elapsed().as_secs_f64();
    println!(
        "{}",
        serde_json::json!({"wall_s": wall, "peak_kb": peak_kb(), "samples": id.samples,
            "poles": id.poles, "dc_gain": id.dc_gain, "fit_pct": id.fit_pct,
            "acf_pass": id.acf_pass, "ccf_pass": id.ccf_pass})
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--child") {
        child(&args[i + 1], &args[i + 2]);
        return;
    }
    let path = std::env::temp_dir().join(format!(
        "rovpilot-identify-bench-{}.tlog",
        std::process::id()
    ));
    write_hour(&path);
    let size_mb = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0) as f64 / 1e6;
    let truth = PlantSpec {
        model: Model::Armax,
        tether_pwm_per_rad: 5.0,
        ..PlantSpec::default()
    }
    .transfer_function();
    println!();
    println!(
        "one hour at 50 Hz ({size_mb:.1} MB .tlog); truth: poles {:?}, DC gain {:.5}",
        rovpilot::model::poly::roots(&truth.den)
            .iter()
            .map(|c| c.re)
            .collect::<Vec<_>>(),
        truth.dc_gain()
    );
    println!("| model | wall time (read, extract, fit, validate) | peak memory | poles | DC gain | fit | ACF / CCF |");
    println!("| --- | ---: | ---: | --- | ---: | ---: | --- |");
    let me = std::env::current_exe().unwrap();
    for model in ["arx", "armax", "tf"] {
        let o = Command::new(&me)
            .args(["--child", model, path.to_str().unwrap()])
            .output()
            .unwrap();
        let v: serde_json::Value = match serde_json::from_slice(&o.stdout) {
            Ok(v) => v,
            Err(_) => {
                eprintln!("{model}: {}", String::from_utf8_lossy(&o.stderr));
                continue;
            }
        };
        let poles: Vec<f64> = v["poles"]
            .as_array()
            .map(|a| a.iter().filter_map(|p| p[0].as_f64()).collect())
            .unwrap_or_default();
        println!(
            "| {model} | {:.0} ms | {:.1} MB | {:.4?} | {:.5} | {:.1} % | {} / {} |",
            v["wall_s"].as_f64().unwrap_or(f64::NAN) * 1e3,
            v["peak_kb"].as_f64().unwrap_or(f64::NAN) / 1024.0,
            poles,
            v["dc_gain"].as_f64().unwrap_or(f64::NAN),
            v["fit_pct"].as_f64().unwrap_or(f64::NAN),
            if v["acf_pass"] == true {
                "pass"
            } else {
                "fail"
            },
            if v["ccf_pass"] == true {
                "pass"
            } else {
                "fail"
            },
        );
    }
    let _ = std::fs::remove_file(&path);
}
