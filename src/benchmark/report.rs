//! The benchmark as text (pure formatting) and as a figure.
//!
//! In: a [`Benchmark`]. Out: a Markdown table, a JSON document, or an SVG/PNG
//! of each controller's 90 deg step and bounce-back on the first model at
//! nominal inertia (through [`crate::plot`]).

use std::path::Path;

use super::{Benchmark, Case};
use crate::plot::{render, Panel, PlotError, Series, Style};

fn f(v: f64, digits: usize) -> String {
    if v.is_finite() {
        // + 0.0: an empty sum is -0.0, printed as 0.
        format!("{:.digits$}", v + 0.0)
    } else {
        "-".into()
    }
}

/// One Markdown table, a row per controller and plant case.
pub fn markdown(b: &Benchmark) -> String {
    let mut s = String::from(
        "| plant | inertia | controller | station RMS deg | station p95 deg \
         | 30° rise s | 30° OS % | 30° ts2 s | 90° rise s | 90° OS % | 90° ts2 s \
         | bounce-back deg | release settle s | drift deg | drift max err deg \
         | effort RMS PWM | effort TV PWM | saturated s |\n",
    );
    s += "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for r in &b.rows {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.model,
            r.inertia_scale,
            r.controller,
            f(r.station_rms_deg, 2),
            f(r.station_p95_deg, 2),
            f(r.step30_rise_s, 2),
            f(r.step30_overshoot_pct, 1),
            f(r.step30_ts2_s, 2),
            f(r.step90_rise_s, 2),
            f(r.step90_overshoot_pct, 1),
            f(r.step90_ts2_s, 2),
            f(r.bounce_back_deg, 2),
            f(r.release_settle_s, 2),
            f(r.drift_deg, 2),
            f(r.drift_max_err_deg, 2),
            f(r.effort_rms_pwm, 1),
            f(r.effort_tv_pwm, 0),
            f(r.saturation_s, 2),
        );
    }
    for n in &b.notes {
        s += &format!("\n{n}.\n");
    }
    s
}

/// The rows and the controllers' parameters as one JSON document (NaN, a
/// figure that could not be measured, is written as null).
pub fn json(b: &Benchmark) -> String {
    let v = serde_json::json!({
        "seed": b.settings_seed,
        "controllers": b.controllers.iter().map(|(m, cs)| serde_json::json!({
            "model": m, "controllers": cs,
        })).collect::<Vec<_>>(),
        "rows": b.rows,
        "notes": b.notes,
    });
    serde_json::to_string_pretty(&v).unwrap_or_default()
}

/// The figure: 90 deg steps, and the heading after the stick release
/// (relative to the heading at the release).
pub fn plot(b: &Benchmark, path: &Path, title: &str) -> Result<(), PlotError> {
    // from_s: drawn from then on, relative to the heading then.
    let panel = |case: Case, caption: &str, y_label: &str, from_s: Option<f64>| Panel {
        caption: caption.to_string(),
        x_label: "time, s".into(),
        y_label: y_label.into(),
        series: b
            .traces
            .iter()
            .filter(|t| t.case == case)
            .enumerate()
            .map(|(i, t)| Series {
                name: t.controller.clone(),
                points: {
                    let from = from_s.unwrap_or(f64::NEG_INFINITY);
                    let y0 = from_s
                        .and_then(|f| t.points.iter().find(|(x, _)| *x >= f - 1e-9))
                        .map_or(0.0, |p| p.1);
                    t.points
                        .iter()
                        .filter(|(x, _)| *x >= from - 1e-9)
                        .map(|(x, y)| (*x, y - y0))
                        .collect()
                },
                style: Style::Line,
                color: i,
            })
            .collect(),
        ..Panel::default()
    };
    render(
        path,
        title,
        &[
            panel(
                Case::Step90,
                "90 deg heading step at 2 s (GUIDED)",
                "heading, deg",
                None,
            ),
            panel(
                Case::Bounce,
                "after a full-rate yaw (2..5 s on the stick) is released at 5 s (STABILIZE)",
                "heading - heading at release, deg",
                Some(super::scenarios::BOUNCE_STICK_S.1),
            ),
        ],
    )
}
