//! Offline closed-loop simulation of a heading step: the same PI controller
//! as the daemon's, a plant model stepped exactly (zero-order hold), and the
//! same sampling as the board link: at each sample the controller sees the
//! yaw and its output is held until the next sample. With an input time
//! constant the target reaches the PI through the vehicle's reference
//! shaping ([`super::shaping`], YAW_INPUT_TC), as a GUIDED step flies.

use super::metrics::{step_metrics, StepMetrics};
use super::pi::{Pi, PiConfig};
use super::shaping::TargetShaper;
use crate::model::lti::PlantError;
use crate::model::plants::PlantSpec;

/// How the closed loop is simulated for the figures.
#[derive(Debug, Clone, Copy)]
pub struct SimSettings {
    pub step_rad: f64,
    pub dt_s: f64,
    pub horizon_s: f64,
    /// The step's shaping, YAW_INPUT_TC, s (0: the paper's loop, unshaped).
    pub input_tc_s: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            step_rad: 0.5,
            dt_s: 0.02,
            horizon_s: 30.0,
            input_tc_s: 0.0,
        }
    }
}

impl SimSettings {
    /// The PI's step on `plant` as these settings describe it (size,
    /// sampling, horizon, shaping): what every figure, sweep and table
    /// driven by settings simulates.
    pub fn step(&self, plant: &PlantSpec, cfg: &PiConfig) -> Result<StepResponse, PlantError> {
        simulate_shaped_step(
            plant,
            cfg,
            self.input_tc_s,
            self.step_rad,
            self.dt_s,
            self.horizon_s,
        )
    }
}

/// A simulated run's time series.
#[derive(Debug, Clone, Default)]
pub struct StepResponse {
    pub t_s: Vec<f64>,
    /// Heading target, rad.
    pub target_rad: Vec<f64>,
    /// Yaw, rad.
    pub yaw_rad: Vec<f64>,
    /// Differential PWM applied from this sample to the next.
    pub u_pwm: Vec<f64>,
}

impl StepResponse {
    /// Figures of the step (which starts at t = 0 from yaw 0).
    pub fn metrics(&self) -> StepMetrics {
        let step = self.target_rad.last().copied().unwrap_or(0.0);
        step_metrics(&self.t_s, &self.yaw_rad, &self.u_pwm, 0.0, 0.0, step)
    }
}

/// Simulates a `step_rad` heading step at t = 0 for `duration_s`, sampling
/// every `dt_s`.
pub fn simulate_step(
    plant: &PlantSpec,
    cfg: &PiConfig,
    step_rad: f64,
    dt_s: f64,
    duration_s: f64,
) -> Result<StepResponse, PlantError> {
    simulate(plant, cfg, step_rad, 0.0, dt_s, duration_s)
}

/// [`simulate_step`] with the step shaped as YAW_INPUT_TC `input_tc_s`
/// shapes a commanded heading (0: the paper's loop, unshaped).
pub fn simulate_shaped_step(
    plant: &PlantSpec,
    cfg: &PiConfig,
    input_tc_s: f64,
    step_rad: f64,
    dt_s: f64,
    duration_s: f64,
) -> Result<StepResponse, PlantError> {
    run(plant, cfg, input_tc_s, step_rad, 0.0, dt_s, duration_s)
}

/// [`simulate_step`] with a constant disturbance torque, as the differential
/// PWM that would produce it, added to the plant's input from t = 0 (a step
/// of 0 rad with a disturbance is the disturbance-rejection test).
pub fn simulate(
    plant: &PlantSpec,
    cfg: &PiConfig,
    step_rad: f64,
    disturbance_pwm: f64,
    dt_s: f64,
    duration_s: f64,
) -> Result<StepResponse, PlantError> {
    run(plant, cfg, 0.0, step_rad, disturbance_pwm, dt_s, duration_s)
}

fn run(
    plant: &PlantSpec,
    cfg: &PiConfig,
    input_tc_s: f64,
    step_rad: f64,
    disturbance_pwm: f64,
    dt_s: f64,
    duration_s: f64,
) -> Result<StepResponse, PlantError> {
    let mut p = plant.build(dt_s, 1)?;
    let mut pi = Pi::new();
    // The target before the step was 0, where the vehicle is.
    let mut shaper = TargetShaper::default();
    let n = (duration_s / dt_s).round() as usize;
    let mut r = StepResponse::default();
    for k in 0..=n {
        let t = k as f64 * dt_s;
        let y = p.yaw_rad();
        // The loop was already running when the step came: every sample,
        // the first included, integrates its error over one period, as the
        // daemon's control cycle does.
        let target = shaper.follow(step_rad as f32, dt_s as f32, input_tc_s as f32);
        let u = pi.update(target, y as f32, dt_s as f32, cfg);
        r.t_s.push(t);
        r.target_rad.push(step_rad);
        r.yaw_rad.push(y);
        r.u_pwm.push(u as f64);
        p.step(u as f64 + disturbance_pwm);
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::lti::TransferFunction;
    use crate::model::plants::Model;

    #[test]
    fn first_order_plant_matches_the_discrete_pi_by_hand() {
        // Plant 1/(s + 1): checked against a hand-rolled recursion of the
        // same scheme (exact ZOH: x+ = e^-dt x + (1 - e^-dt) u).
        let tf = PlantSpec {
            model: Model::Custom(TransferFunction {
                num: vec![1.0],
                den: vec![1.0, 1.0],
            }),
            ..PlantSpec::default()
        };
        let cfg = PiConfig {
            kp: 0.5,
            ki: 0.2,
            imax_pwm: 1e9,
            limit_pwm: 1e9,
        };
        let dt = 0.01;
        let r = simulate_step(&tf, &cfg, 1.0, dt, 5.0).unwrap();
        let (a, b) = ((-dt).exp(), 1.0 - (-dt).exp());
        let (mut x, mut i) = (0.0f64, 0.0f64);
        for k in 0..r.t_s.len() {
            let e = 1.0 - x;
            i += 0.2 * e * dt;
            let u = 0.5 * e + i;
            assert!((r.yaw_rad[k] - x).abs() < 1e-5, "k {k}");
            assert!((r.u_pwm[k] - u).abs() < 1e-4);
            x = a * x + b * u;
        }
    }

    #[test]
    fn shaping_takes_the_overshoot_out_of_a_step_and_off_is_the_papers_loop() {
        let (plant, cfg) = (PlantSpec::default(), PiConfig::paper_ga());
        let paper = simulate_step(&plant, &cfg, 0.5, 0.02, 30.0).unwrap();
        let off = simulate_shaped_step(&plant, &cfg, 0.0, 0.5, 0.02, 30.0).unwrap();
        assert_eq!(paper.yaw_rad, off.yaw_rad);
        assert_eq!(paper.u_pwm, off.u_pwm);
        let on = simulate_shaped_step(&plant, &cfg, 0.9, 0.5, 0.02, 30.0).unwrap();
        let (mp, ms) = (paper.metrics(), on.metrics());
        assert!(mp.overshoot_pct > 5.0, "{mp:?}");
        assert!(ms.overshoot_pct < 1.0, "{ms:?}");
        assert!(ms.rise_s > mp.rise_s && ms.ss_error < 1e-3, "{ms:?}");
        // The first output is no longer kp times the whole step.
        assert!(on.u_pwm[0] < 0.05 * paper.u_pwm[0], "{}", on.u_pwm[0]);
        assert!(ms.peak_effort_pwm < mp.peak_effort_pwm);
    }

    #[test]
    fn ga_gains_on_equation_18_meet_the_papers_requirements() {
        let r = simulate_step(
            &PlantSpec::default(),
            &PiConfig::paper_ga(),
            0.5,
            0.02,
            30.0,
        )
        .unwrap();
        let m = r.metrics();
        assert!(
            m.tp_s <= 3.0 && m.overshoot_pct <= 25.0 && m.ts5_s < 6.0,
            "{m:?}"
        );
        assert!(m.ss_error < 1e-3);
        // The first output is kp times the step, plus one period of integral.
        assert!((r.u_pwm[0] - (130.0 + 70.0 * 0.5 * 0.02)).abs() < 1e-3);
        assert!(m.peak_effort_pwm >= 130.0);
        eprintln!("GA on eq 18: {m:?}");
    }
}
