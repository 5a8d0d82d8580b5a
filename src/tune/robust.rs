//! Robustness of PI gains, pure maths: the paper's +-50 % inertia study
//! (figures 15 and 21), the rejection of a constant disturbance torque, and
//! the side-by-side comparison of several controllers in the layout of the
//! paper's table 6 (with table 7's margins).
//!
//! In: a plant, gains, simulation settings. Out: step figures per case.

use crate::control::metrics::StepMetrics;
use crate::control::sim::simulate;
pub use crate::control::sim::SimSettings;
use crate::control::PiConfig;
use crate::model::lti::PlantError;
use crate::model::plants::PlantSpec;

use super::lqr;

/// The inertia scales of the paper's robustness study.
pub const PAPER_INERTIA_SCALES: [f64; 3] = [0.5, 1.0, 1.5];

/// One point of the inertia sweep.
#[derive(Debug, Clone, serde::Serialize)]
pub struct InertiaPoint {
    pub inertia_scale: f64,
    #[serde(flatten)]
    pub metrics: StepMetrics,
}

/// The step figures of `cfg` on `plant` with its inertia (the `s^2`
/// coefficient) multiplied by each of `scales`.
pub fn inertia_sweep(
    plant: &PlantSpec,
    cfg: &PiConfig,
    sim: &SimSettings,
    scales: &[f64],
) -> Result<Vec<InertiaPoint>, PlantError> {
    scales
        .iter()
        .map(|&k| {
            let p = PlantSpec {
                inertia_scale: plant.inertia_scale * k,
                ..plant.clone()
            };
            let r = sim.step(&p, cfg)?;
            Ok(InertiaPoint {
                inertia_scale: k,
                metrics: r.metrics(),
            })
        })
        .collect()
}

/// How the loop holds a heading against a constant disturbance torque that
/// starts at t = 0.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Rejection {
    /// The disturbance, as equivalent differential PWM.
    pub disturbance_pwm: f64,
    /// Largest heading error it causes, rad.
    pub peak_deviation_rad: f64,
    /// When that error peaks.
    pub t_peak_s: f64,
    /// Time after which the error stays within 5 % of its peak (null: never
    /// within the horizon).
    pub recovery5_s: Option<f64>,
    /// Heading error at the end of the horizon, rad (the integrator makes it
    /// zero).
    pub final_error_rad: f64,
    /// Largest |control effort|, PWM.
    pub peak_effort_pwm: f64,
}

/// Holds heading 0 with `cfg` while `disturbance_pwm` pushes.
pub fn disturbance_rejection(
    plant: &PlantSpec,
    cfg: &PiConfig,
    sim: &SimSettings,
    disturbance_pwm: f64,
) -> Result<Rejection, PlantError> {
    let r = simulate(plant, cfg, 0.0, disturbance_pwm, sim.dt_s, sim.horizon_s)?;
    let (mut peak, mut t_peak) = (0.0f64, 0.0);
    for (t, y) in r.t_s.iter().zip(&r.yaw_rad) {
        if y.abs() > peak {
            peak = y.abs();
            t_peak = *t;
        }
    }
    let band = 0.05 * peak;
    let last_out = r.yaw_rad.iter().rposition(|y| y.abs() > band);
    let recovery5_s = match last_out {
        None => Some(0.0),
        Some(i) if i + 1 < r.t_s.len() => Some(r.t_s[i + 1]),
        Some(_) => None,
    };
    Ok(Rejection {
        disturbance_pwm,
        peak_deviation_rad: peak,
        t_peak_s: t_peak,
        recovery5_s,
        final_error_rad: r.yaw_rad.last().copied().unwrap_or(0.0).abs(),
        peak_effort_pwm: r.u_pwm.iter().fold(0.0f64, |m, u| m.max(u.abs())),
    })
}

/// A controller in a comparison.
#[derive(Debug, Clone, PartialEq)]
pub enum Controller {
    Pi {
        name: String,
        kp: f64,
        ki: f64,
    },
    /// The Annex A LQR servo with these weights.
    Lqr {
        name: String,
        q_yaw: f64,
        q_rate: f64,
        r: f64,
    },
}

impl Controller {
    pub fn name(&self) -> &str {
        match self {
            Controller::Pi { name, .. } | Controller::Lqr { name, .. } => name,
        }
    }

    /// The paper's four: root locus, LQR, GA and MPA (table 6's columns).
    pub fn paper() -> Vec<Controller> {
        let pi = |name: &str, kp, ki| Controller::Pi {
            name: name.into(),
            kp,
            ki,
        };
        vec![
            pi("Root-locus", 230.0, 90.0),
            Controller::Lqr {
                name: "LQR".into(),
                q_yaw: 240.0,
                q_rate: 0.1,
                r: 1e-3,
            },
            pi("GA", 260.0, 70.0),
            pi("MPA", 300.0, 82.0),
        ]
    }
}

/// One column of the comparison.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Column {
    pub name: String,
    /// `kp`, `ki` (PI) or `k`, `n_bar` (LQR).
    pub gains: serde_json::Value,
    #[serde(flatten)]
    pub metrics: StepMetrics,
    /// Loop-gain margins (PI only).
    pub gain_margin_db: Option<f64>,
    pub phase_margin_deg: Option<f64>,
    /// Margins of the closed loop read as a loop gain (the paper's table 7).
    pub cl_gain_margin_db: Option<f64>,
    pub cl_phase_margin_deg: Option<f64>,
    /// Overshoot at 0.5x and 1.5x inertia (PI only).
    pub overshoot_inertia_half_pct: Option<f64>,
    pub overshoot_inertia_1_5_pct: Option<f64>,
}

/// Why a comparison column could not be made.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error(transparent)]
    Plant(#[from] PlantError),
    #[error("{name}: {err}")]
    Lqr { name: String, err: lqr::LqrError },
}

/// Figures of each controller on `plant`, in order.
pub fn compare(
    plant: &PlantSpec,
    controllers: &[Controller],
    sim: &SimSettings,
    limit_pwm: f32,
) -> Result<Vec<Column>, CompareError> {
    let tf = plant.transfer_function();
    controllers
        .iter()
        .map(|c| match c {
            Controller::Pi { name, kp, ki } => {
                let cfg = PiConfig {
                    kp: *kp as f32,
                    ki: *ki as f32,
                    imax_pwm: limit_pwm,
                    limit_pwm,
                };
                let m = sim.step(plant, &cfg)?;
                let an = super::analyze(&tf, *kp, *ki);
                let sweep = inertia_sweep(plant, &cfg, sim, &[0.5, 1.5])?;
                Ok(Column {
                    name: name.clone(),
                    gains: serde_json::json!({ "kp": kp, "ki": ki }),
                    metrics: m.metrics(),
                    gain_margin_db: an.gain_margin_db,
                    phase_margin_deg: an.phase_margin_deg,
                    cl_gain_margin_db: an.cl_gain_margin_db,
                    cl_phase_margin_deg: an.cl_phase_margin_deg,
                    overshoot_inertia_half_pct: Some(sweep[0].metrics.overshoot_pct),
                    overshoot_inertia_1_5_pct: Some(sweep[1].metrics.overshoot_pct),
                })
            }
            Controller::Lqr {
                name,
                q_yaw,
                q_rate,
                r,
            } => {
                let err = |err| CompareError::Lqr {
                    name: name.clone(),
                    err,
                };
                let d = lqr::design(&tf, *q_yaw, *q_rate, *r).map_err(err)?;
                let m = lqr::step_metrics(&d, &tf, sim.step_rad, sim.dt_s, sim.horizon_s)?;
                Ok(Column {
                    name: name.clone(),
                    gains: serde_json::json!({ "k": d.k, "n_bar": d.n_bar }),
                    metrics: m,
                    gain_margin_db: None,
                    phase_margin_deg: None,
                    cl_gain_margin_db: None,
                    cl_phase_margin_deg: None,
                    overshoot_inertia_half_pct: None,
                    overshoot_inertia_1_5_pct: None,
                })
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inertia_sweep_matches_single_runs_and_orders_the_overshoot() {
        let plant = PlantSpec::default();
        let cfg = PiConfig::paper_ga();
        let sim = SimSettings::default();
        let sweep = inertia_sweep(&plant, &cfg, &sim, &PAPER_INERTIA_SCALES).unwrap();
        let one = crate::control::sim::simulate_step(&plant, &cfg, 0.5, 0.02, 30.0)
            .unwrap()
            .metrics();
        assert_eq!(sweep[1].metrics, one);
        // More inertia, more overshoot (docs/design.md: 5.5 %, 19.6 %, 30.3 %).
        let os: Vec<f64> = sweep.iter().map(|p| p.metrics.overshoot_pct).collect();
        assert!(os[0] < os[1] && os[1] < os[2], "{os:?}");
        assert!((os[1] - 19.6).abs() < 0.1, "{os:?}");
    }

    #[test]
    fn a_constant_disturbance_is_rejected_to_zero_error() {
        let plant = PlantSpec::default();
        let sim = SimSettings {
            horizon_s: 60.0,
            ..SimSettings::default()
        };
        let r = disturbance_rejection(&plant, &PiConfig::paper_ga(), &sim, 20.0).unwrap();
        // Without control, 20 PWM would hold the vehicle 0.6 rad off (DC
        // gain b0 / a0 = 0.0298 rad/PWM); with PI the error peaks small and
        // returns to zero.
        assert!(
            r.peak_deviation_rad > 0.01 && r.peak_deviation_rad < 0.2,
            "{r:?}"
        );
        assert!(r.final_error_rad < 1e-3, "{r:?}");
        assert!(
            r.recovery5_s.is_some_and(|t| t > r.t_peak_s && t < 60.0),
            "{r:?}"
        );
        // The integrator ends up holding the disturbance: effort ~ 20 PWM.
        assert!(r.peak_effort_pwm >= 19.0, "{r:?}");
        // Doubling the disturbance doubles the deviation (a linear loop).
        let r2 = disturbance_rejection(&plant, &PiConfig::paper_ga(), &sim, 40.0).unwrap();
        assert!((r2.peak_deviation_rad / r.peak_deviation_rad - 2.0).abs() < 1e-6);
    }

    #[test]
    fn the_paper_comparison_has_its_four_columns() {
        let cols = compare(
            &PlantSpec::default(),
            &Controller::paper(),
            &SimSettings::default(),
            400.0,
        )
        .unwrap();
        let names: Vec<&str> = cols.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["Root-locus", "LQR", "GA", "MPA"]);
        // docs/design.md's table 6 figures on equation 18.
        let ga = &cols[2].metrics;
        assert!((ga.tp_s - 1.86).abs() < 0.011 && (ga.overshoot_pct - 19.6).abs() < 0.1);
        let lqr = &cols[1].metrics;
        assert!((lqr.overshoot_pct - 1.74).abs() < 0.05, "{lqr:?}");
        assert!(cols[1].gain_margin_db.is_none() && cols[2].phase_margin_deg.is_some());
    }
}
