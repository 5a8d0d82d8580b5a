//! The paper's figures as data: step responses with control effort (its
//! figures 13, 17, 22), Bode plots with the margins marked (14, 20), GA gains
//! per cost function (19), the multi-parameter root-locus contour (12) and
//! the inertia sweep (15, 21). Each returns the panels [`super::chart`] draws.

use nalgebra::Complex;

use super::chart::{Panel, Series, Style};
use super::PlotError;
use crate::control::sim::StepResponse;
use crate::control::PiConfig;
use crate::model::plants::PlantSpec;
use crate::model::poly;
use crate::tune::robust::{Controller, SimSettings};
use crate::tune::{closed_loop, loop_gain, lqr, margins, root_locus};
use crate::tune::{Cost, Outcome};

fn pi_config(kp: f64, ki: f64, limit_pwm: f32) -> PiConfig {
    PiConfig {
        kp: kp as f32,
        ki: ki as f32,
        imax_pwm: limit_pwm,
        limit_pwm,
    }
}

fn label(c: &Controller) -> String {
    match c {
        Controller::Pi { name, kp, ki } => format!("{name} {kp}/{ki}"),
        Controller::Lqr { name, .. } => name.clone(),
    }
}

fn yaw_and_effort(title_y: &str, runs: &[(String, StepResponse)], step_rad: f64) -> Vec<Panel> {
    let t_end = runs
        .first()
        .and_then(|r| r.1.t_s.last())
        .copied()
        .unwrap_or(1.0);
    let mut yaw = Panel {
        caption: format!("(a) {title_y}"),
        x_label: "time (s)".into(),
        y_label: "yaw (rad)".into(),
        series: vec![Series {
            name: "reference".into(),
            points: vec![(0.0, step_rad), (t_end, step_rad)],
            style: Style::Dashed,
            color: 5,
        }],
        ..Panel::default()
    };
    let mut effort = Panel {
        caption: "(b) control effort".into(),
        x_label: "time (s)".into(),
        y_label: "differential PWM".into(),
        ..Panel::default()
    };
    for (i, (name, r)) in runs.iter().enumerate() {
        let zip = |v: &[f64]| r.t_s.iter().copied().zip(v.iter().copied()).collect();
        yaw.series.push(Series {
            name: name.clone(),
            points: zip(&r.yaw_rad),
            style: Style::Line,
            color: i,
        });
        effort.series.push(Series {
            name: name.clone(),
            points: zip(&r.u_pwm),
            style: Style::Line,
            color: i,
        });
    }
    vec![yaw, effort]
}

/// Step responses of `controllers` on `plant` (figures 13, 17, 22).
pub fn step_responses(
    plant: &PlantSpec,
    controllers: &[Controller],
    sim: &SimSettings,
    limit_pwm: f32,
) -> Result<Vec<Panel>, PlotError> {
    let tf = plant.transfer_function();
    let mut runs = Vec::new();
    for c in controllers {
        let r = match c {
            Controller::Pi { kp, ki, .. } => sim.step(plant, &pi_config(*kp, *ki, limit_pwm))?,
            Controller::Lqr {
                name,
                q_yaw,
                q_rate,
                r,
            } => {
                let d = lqr::design(&tf, *q_yaw, *q_rate, *r)
                    .map_err(|e| PlotError::Design(format!("{name}: {e}")))?;
                lqr::step_response(&d, &tf, sim.step_rad, sim.dt_s, sim.horizon_s)?
            }
        };
        runs.push((label(c), r));
    }
    Ok(yaw_and_effort("reference tracking", &runs, sim.step_rad))
}

/// The inertia study (figures 15, 21): one controller, the plant's inertia
/// scaled by each of `scales`.
pub fn inertia_sweep(
    plant: &PlantSpec,
    kp: f64,
    ki: f64,
    sim: &SimSettings,
    scales: &[f64],
    limit_pwm: f32,
) -> Result<Vec<Panel>, PlotError> {
    let mut runs = Vec::new();
    for &k in scales {
        let p = PlantSpec {
            inertia_scale: plant.inertia_scale * k,
            ..plant.clone()
        };
        let r = sim.step(&p, &pi_config(kp, ki, limit_pwm))?;
        runs.push((format!("inertia x{k}"), r));
    }
    Ok(yaw_and_effort(
        &format!("kp {kp}, ki {ki} with the inertia scaled"),
        &runs,
        sim.step_rad,
    ))
}

/// Magnitude (dB) and unwrapped phase (deg) of `l` at `ws` (rad/s).
fn frequency_response(l: &crate::model::lti::TransferFunction, ws: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (mut mag, mut ph) = (Vec::new(), Vec::new());
    let mut prev: Option<f64> = None;
    for &w in ws {
        let s = Complex::new(0.0, w);
        let h = poly::eval(&l.num, s) / poly::eval(&l.den, s);
        let mut p = h.im.atan2(h.re).to_degrees();
        if let Some(q) = prev {
            p += 360.0 * ((q - p) / 360.0).round();
        }
        prev = Some(p);
        mag.push(20.0 * h.norm().log10());
        ph.push(p);
    }
    (mag, ph)
}

/// Bode plots of each PI controller's loop gain C(s)G(s), with the gain
/// crossover and phase margin marked, and (dashed) of the closed loop, which
/// is what the paper's figures 14 and 20 and table 7 show.
pub fn bode(plant: &PlantSpec, controllers: &[Controller]) -> Vec<Panel> {
    let tf = plant.transfer_function();
    let n = 400;
    let ws: Vec<f64> = (0..=n)
        .map(|k| 10f64.powf(-2.0 + 4.0 * k as f64 / n as f64))
        .collect();
    let lx: Vec<f64> = ws.iter().map(|w| w.log10()).collect();
    let mut mag = Panel {
        caption: "(a) magnitude".into(),
        x_label: "frequency (rad/s)".into(),
        y_label: "dB".into(),
        log_x: true,
        ..Panel::default()
    };
    let mut phase = Panel {
        caption: "(b) phase".into(),
        x_label: "frequency (rad/s)".into(),
        y_label: "degrees".into(),
        log_x: true,
        ..Panel::default()
    };
    phase.series.push(Series {
        name: String::new(),
        points: vec![(lx[0], -180.0), (lx[n], -180.0)],
        style: Style::Dashed,
        color: 5,
    });
    // Colours follow the controller's place in the list, as in the other figures.
    let pis = controllers.iter().enumerate().filter_map(|(i, c)| match c {
        Controller::Pi { name, kp, ki } => Some((i, name, *kp, *ki)),
        Controller::Lqr { .. } => None,
    });
    for (i, name, kp, ki) in pis {
        let l = loop_gain(&tf, kp, ki);
        let m = margins::margins(&l);
        let (lm, lp) = frequency_response(&l, &ws);
        let (cm, cp) = frequency_response(&closed_loop(&tf, kp, ki), &ws);
        let gm = m
            .gain_margin_db
            .map_or("inf".to_string(), |g| format!("{g:.1} dB"));
        let pm = m
            .phase_margin_deg
            .map_or("none".to_string(), |p| format!("{p:.1}°"));
        let zip = |v: &[f64]| {
            lx.iter()
                .copied()
                .zip(v.iter().copied())
                .collect::<Vec<_>>()
        };
        mag.series.push(Series {
            name: format!("{name} {kp}/{ki} loop gain: GM {gm}, PM {pm}"),
            points: zip(&lm),
            style: Style::Line,
            color: i,
        });
        mag.series.push(Series {
            name: format!("{name} closed loop"),
            points: zip(&cm),
            style: Style::Dashed,
            color: i,
        });
        phase.series.push(Series {
            name: String::new(),
            points: zip(&lp),
            style: Style::Line,
            color: i,
        });
        phase.series.push(Series {
            name: String::new(),
            points: zip(&cp),
            style: Style::Dashed,
            color: i,
        });
        if let (Some(wc), Some(p)) = (m.gain_crossover_rad_s, m.phase_margin_deg) {
            mag.series.push(Series {
                name: String::new(),
                points: vec![(wc.log10(), 0.0)],
                style: Style::Marker,
                color: i,
            });
            phase.series.push(Series {
                name: format!("{name}: phase margin {p:.1}° at {wc:.2} rad/s"),
                points: vec![(wc.log10(), p - 180.0)],
                style: Style::Marker,
                color: i,
            });
        }
    }
    vec![mag, phase]
}

/// The PI gains each GA run found, one series per cost function (figure 19).
pub fn ga_scatter(runs: &[(Cost, Vec<Outcome>)]) -> Vec<Panel> {
    let series = runs
        .iter()
        .enumerate()
        .map(|(i, (cost, rs))| Series {
            name: format!("{} ({} runs)", format!("{cost:?}").to_uppercase(), rs.len()),
            points: rs.iter().filter_map(|r| r.gains.pi()).collect(),
            style: Style::Points,
            color: i,
        })
        .collect();
    vec![Panel {
        caption: "PI gains found by the GA for each cost function (the search bounds)".into(),
        x_label: "kp (PWM/rad)".into(),
        y_label: "ki (PWM/rad/s)".into(),
        x_range: Some((45.0, 305.0)),
        y_range: Some((-5.0, 205.0)),
        series,
        ..Panel::default()
    }]
}

/// The multi-parameter root-locus contour (figure 12): for each `kp`, the
/// upper closed-loop pole as `ki` runs over `0..=ki_max`, with the desired
/// pole of (`zeta`, `wn`) marked.
pub fn root_locus_contour(
    plant: &PlantSpec,
    kps: &[f64],
    ki_max: f64,
    zeta: f64,
    wn: f64,
) -> Vec<Panel> {
    let tf = plant.transfer_function();
    let mut series: Vec<Series> = kps
        .iter()
        .enumerate()
        .map(|(i, &kp)| {
            let points = (0..=400)
                .filter_map(|k| {
                    let ki = ki_max * k as f64 / 400.0;
                    poly::roots(&closed_loop(&tf, kp, ki).den)
                        .into_iter()
                        .filter(|p| p.im > 1e-9)
                        .min_by(|a, b| a.re.total_cmp(&b.re).reverse())
                        .map(|p| (p.re, p.im))
                })
                .collect();
            Series {
                name: format!("kp {kp}, ki 0..{ki_max}"),
                points,
                style: Style::Line,
                color: i,
            }
        })
        .collect();
    let target = (-zeta * wn, wn * (1.0 - zeta * zeta).max(0.0).sqrt());
    series.push(Series {
        name: format!(
            "desired pole: zeta {zeta:.3}, wn {wn:.2} ({:.1} % overshoot)",
            root_locus::overshoot_pct(zeta)
        ),
        points: vec![target],
        style: Style::Marker,
        color: 5,
    });
    vec![Panel {
        caption: "upper closed-loop pole of each kp as ki grows".into(),
        x_label: "real axis (1/s)".into(),
        y_label: "imaginary axis (rad/s)".into(),
        series,
        ..Panel::default()
    }]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series<'a>(p: &'a Panel, name: &str) -> &'a Series {
        p.series
            .iter()
            .find(|s| s.name.starts_with(name))
            .unwrap_or_else(|| panic!("no series {name}"))
    }

    #[test]
    fn step_figure_carries_the_simulated_responses() {
        let sim = SimSettings::default();
        let p = step_responses(&PlantSpec::default(), &Controller::paper(), &sim, 400.0).unwrap();
        assert_eq!(p.len(), 2);
        let ga = series(&p[0], "GA 260/70");
        let peak = ga.points.iter().fold(0.0f64, |m, q| m.max(q.1));
        // 19.6 % overshoot of 0.5 rad (docs/design.md, table 6).
        assert!((peak - 0.598).abs() < 0.001, "{peak}");
        let lqr_u = series(&p[1], "LQR");
        assert!(
            (lqr_u.points[0].1 - 246.0).abs() < 1.0,
            "{:?}",
            lqr_u.points[0]
        );
    }

    #[test]
    fn bode_marks_the_gain_crossover_where_the_loop_gain_is_one() {
        let list = [Controller::Pi {
            name: "GA".into(),
            kp: 260.0,
            ki: 70.0,
        }];
        let p = bode(&PlantSpec::default(), &list);
        let mark = p[0]
            .series
            .iter()
            .find(|s| s.style == Style::Marker)
            .expect("a crossover marker");
        let (lw, db) = mark.points[0];
        assert_eq!(db, 0.0);
        // The loop gain's own curve crosses 0 dB there.
        let l = &series(&p[0], "GA 260/70 loop gain").points;
        let i = l.iter().position(|q| q.1 < 0.0).unwrap();
        assert!(
            l[i - 1].0 <= lw && lw <= l[i].0,
            "{lw} not in [{}, {}]",
            l[i - 1].0,
            l[i].0
        );
        // Phase margin in the legend: 49.6 degrees (docs/design.md).
        assert!(series(&p[1], "GA: phase margin 49.6").style == Style::Marker);
    }

    #[test]
    fn root_locus_contour_of_230_passes_the_paper_design_region() {
        let p = root_locus_contour(&PlantSpec::default(), &[230.0], 200.0, 0.453, 1.75);
        let line = &p[0].series[0].points;
        let target = (-0.453 * 1.75, 1.75 * (1.0f64 - 0.453 * 0.453).sqrt());
        let nearest = line
            .iter()
            .map(|q| ((q.0 - target.0).powi(2) + (q.1 - target.1).powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min);
        // The paper's ki 90 on kp 230 lies "near, not on" the desired point.
        assert!(nearest < 0.1, "{nearest}");
        assert_eq!(p[0].series[1].style, Style::Marker);
    }
}
