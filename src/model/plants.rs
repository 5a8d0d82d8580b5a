//! The plant models the simulated board can fly, and the effects common to
//! them (pure maths, no I/O). Equations refer to `shared/paper/yaw-rov-paper.txt`.
//!
//! - `first-principles`: equation 11, `Iz psi'' + b psi' = 2 l F_diff`, with
//!   the thruster of equations 13 to 15 (`F = k_t pwm / (tau s + 1)`), from
//!   physical parameters. Without the lag it is `2 l k_t / (Iz s^2 + b s)`,
//!   the form of equation 17; equation 17's printed gain 0.0632 is
//!   `2 * 0.10 * 0.006 / 0.019` (the paper used l = 0.10 m there), while the
//!   table's l = 0.11 m gives 0.0695. Its pole 17.37 is `b / Iz`.
//! - `tf`: equation 18, identified from PWM to yaw.
//! - `armax`: equation 20 plus a coloured disturbance `C(q)/A(q) e` on the
//!   output, with `A` the discretised denominator of equation 20 and
//!   `C(q) = 1 + c1 q^-1` (the paper does not print its C; c1 defaults to
//!   -0.5), `e` white and seeded.
//!
//! The identified models already contain the thrusters' response (they were
//! fitted from PWM to yaw), so the thruster lag is off for them by default:
//! adding it double-counts it.
//!
//! Common effects: thruster dead zone (pulses within it of neutral give no
//! thrust) and saturation, the tether's winding torque (a torsion spring on the
//! accumulated yaw), a disturbance torque (as equivalent PWM), an inertia
//! scale (the paper's +-50 % study). Linear effects keep the model linear and
//! its exact zero-order-hold discretisation; quadratic drag (first-principles
//! only) makes it nonlinear and it is then integrated with RK4 sub-steps.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::lti::{DiscretePlant, PlantError, StateSpace, TransferFunction};

/// Physical parameters of the first-principles model (table 1, section 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Physical {
    /// Yaw moment of inertia, kg m^2 (0.019 measured, 0.02 from CAD).
    pub iz_kgm2: f64,
    /// Linear yaw drag, N m s/rad (equation 16).
    pub b_nms: f64,
    /// Distance from the centre of mass to each rear thruster, m.
    pub arm_m: f64,
    /// Thrust per PWM step, N/PWM (equation 15).
    pub thrust_n_per_pwm: f64,
    /// Thruster time constant, s (equation 14).
    pub tau_s: f64,
}

impl Default for Physical {
    fn default() -> Self {
        Physical {
            iz_kgm2: 0.019,
            b_nms: 0.33,
            arm_m: 0.11,
            thrust_n_per_pwm: 0.006,
            tau_s: 0.3,
        }
    }
}

/// Which model.
#[derive(Debug, Clone, PartialEq)]
pub enum Model {
    FirstPrinciples,
    Tf,
    Armax,
    /// Any strictly proper transfer function from differential PWM to yaw.
    Custom(TransferFunction),
}

impl Model {
    /// The model in a file's text: the first line that is neither blank nor a
    /// `#` comment (as `rovpilot identify --out` writes). Errors name
    /// `file` and the line.
    pub fn from_file_text(text: &str, file: &str) -> Result<Model, String> {
        let (i, line) = text
            .lines()
            .enumerate()
            .find(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
            .ok_or_else(|| format!("{file}: no model in the file"))?;
        line.trim()
            .parse::<Model>()
            .map_err(|e| format!("{file}:{}: {e}", i + 1))
    }
}

impl std::str::FromStr for Model {
    type Err = String;
    /// `first-principles`, `tf`, `armax`, or `tf:NUM/DEN` with comma-separated
    /// coefficients, highest power first (`tf:0.01394/1,2.08,0.4681`).
    fn from_str(s: &str) -> Result<Model, String> {
        match s {
            "first-principles" | "fp" => Ok(Model::FirstPrinciples),
            "tf" => Ok(Model::Tf),
            "armax" => Ok(Model::Armax),
            _ => {
                let bad = || {
                    format!(
                        "unknown plant `{s}`: expected first-principles, tf, armax or tf:NUM/DEN"
                    )
                };
                let body = s.strip_prefix("tf:").ok_or_else(bad)?;
                let (n, d) = body.split_once('/').ok_or_else(bad)?;
                let parse = |x: &str| -> Result<Vec<f64>, String> {
                    x.split(',')
                        .map(|c| {
                            c.trim()
                                .parse::<f64>()
                                .map_err(|_| format!("`{c}` in `{s}` is not a number"))
                        })
                        .collect()
                };
                let tf = TransferFunction {
                    num: parse(n)?,
                    den: parse(d)?,
                };
                StateSpace::from_tf(&tf).map_err(|e| format!("`{s}`: {e}"))?;
                Ok(Model::Custom(tf))
            }
        }
    }
}

/// A plant and its effects.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantSpec {
    pub model: Model,
    pub physical: Physical,
    /// Thruster lag of equation 14; `None`: on for first-principles, off otherwise.
    pub thruster_lag: Option<bool>,
    /// Multiplies the inertia (1.0 nominal; 0.5 and 1.5 for the paper's study).
    pub inertia_scale: f64,
    /// Tether torsion stiffness, in the model's input units: PWM of
    /// differential thrust per rad of accumulated yaw.
    pub tether_pwm_per_rad: f64,
    /// Thruster dead zone around neutral, PWM.
    pub dead_zone_pwm: f64,
    /// Quadratic drag coefficient, N m s^2/rad^2, replacing the linear one
    /// (first-principles only).
    pub quadratic_drag: Option<f64>,
    /// ARMAX noise: standard deviation of `e`, rad (0 = off).
    pub noise_sd_rad: f64,
    /// ARMAX noise: the C polynomial's q^-1 coefficient.
    pub noise_c1: f64,
}

impl Default for PlantSpec {
    fn default() -> Self {
        PlantSpec {
            model: Model::Tf,
            physical: Physical::default(),
            thruster_lag: None,
            inertia_scale: 1.0,
            tether_pwm_per_rad: 0.0,
            dead_zone_pwm: 0.0,
            quadratic_drag: None,
            noise_sd_rad: 0.0,
            noise_c1: -0.5,
        }
    }
}

impl PlantSpec {
    pub fn lag_on(&self) -> bool {
        self.thruster_lag
            .unwrap_or(matches!(self.model, Model::FirstPrinciples))
    }

    /// The linear part as a transfer function from differential PWM to yaw,
    /// with inertia scale, tether spring and thruster lag folded in.
    pub fn transfer_function(&self) -> TransferFunction {
        let p = &self.physical;
        let (num, mut den) = match &self.model {
            Model::FirstPrinciples => (
                vec![2.0 * p.arm_m * p.thrust_n_per_pwm],
                vec![p.iz_kgm2, p.b_nms, 0.0],
            ),
            Model::Tf => {
                let t = TransferFunction::paper_tf();
                (t.num, t.den)
            }
            Model::Armax => {
                let t = TransferFunction::paper_armax();
                (t.num, t.den)
            }
            Model::Custom(t) => (t.num.clone(), t.den.clone()),
        };
        // den = [I, b, k] (per unit input): inertia on s^2, tether adds to k.
        let n = den.len();
        den[0] *= self.inertia_scale;
        // A spring of s PWM/rad is a torque gain * s: in the model's units the
        // constant term grows by num_dc * s.
        let gain = *num.last().unwrap_or(&0.0);
        den[n - 1] += gain * self.tether_pwm_per_rad;
        let (num, den) = if self.lag_on() {
            (num, super::poly::mul(&den, &[p.tau_s, 1.0]))
        } else {
            (num, den)
        };
        TransferFunction { num, den }
    }

    /// Checks the numbers before a plant is built.
    pub fn validate(&self) -> Result<(), PlantError> {
        let p = &self.physical;
        let all = [
            p.iz_kgm2,
            p.b_nms,
            p.arm_m,
            p.thrust_n_per_pwm,
            p.tau_s,
            self.inertia_scale,
            self.tether_pwm_per_rad,
            self.dead_zone_pwm,
            self.noise_sd_rad,
            self.noise_c1,
            self.quadratic_drag.unwrap_or(0.0),
        ];
        if !all.iter().all(|v| v.is_finite()) {
            return Err(PlantError::NotFinite);
        }
        if p.iz_kgm2 <= 0.0
            || self.inertia_scale <= 0.0
            || p.tau_s <= 0.0
            || self.dead_zone_pwm < 0.0
            || self.noise_sd_rad < 0.0
        {
            return Err(PlantError::BadDenominator);
        }
        Ok(())
    }

    /// Builds the plant for a sample period.
    pub fn build(&self, dt_s: f64, seed: u64) -> Result<Plant, PlantError> {
        self.validate()?;
        let core = match (&self.model, self.quadratic_drag) {
            (Model::FirstPrinciples, Some(c)) => Core::Nonlinear(Nonlinear::new(self, c, dt_s)?),
            _ => Core::Linear(DiscretePlant::new(
                StateSpace::from_tf(&self.transfer_function())?,
                dt_s,
            )?),
        };
        let noise = (matches!(self.model, Model::Armax) && self.noise_sd_rad > 0.0).then(|| {
            // The noise shares the plant's A(q) (the ARMAX structure), with the
            // tether and inertia folded in; eq 20's own for other orders.
            let den = Some(self.transfer_function().den)
                .filter(|d| d.len() == 3)
                .unwrap_or_else(|| TransferFunction::paper_armax().den);
            // A(q) from the continuous poles mapped by z = exp(s dt).
            let (a1, a0) = (den[1] / den[0], den[2] / den[0]);
            let disc = (a1 * a1 - 4.0 * a0).max(0.0).sqrt();
            let (z1, z2) = (
                (((-a1 + disc) / 2.0) * dt_s).exp(),
                (((-a1 - disc) / 2.0) * dt_s).exp(),
            );
            ColouredNoise {
                a: [-(z1 + z2), z1 * z2],
                c1: self.noise_c1,
                sd: self.noise_sd_rad,
                rng: ChaCha8Rng::seed_from_u64(seed ^ 0xA5A5_5A5A),
                v: [0.0; 2],
                e_prev: 0.0,
            }
        });
        Ok(Plant {
            core,
            dead_zone_pwm: self.dead_zone_pwm,
            noise,
            noise_now: 0.0,
        })
    }
}

/// Output disturbance `v = C(q)/A(q) e`.
#[derive(Debug, Clone)]
struct ColouredNoise {
    /// A(q) = 1 + a[0] q^-1 + a[1] q^-2.
    a: [f64; 2],
    c1: f64,
    sd: f64,
    rng: ChaCha8Rng,
    /// v(k-1), v(k-2).
    v: [f64; 2],
    e_prev: f64,
}

impl ColouredNoise {
    fn next(&mut self) -> f64 {
        let e = Normal::new(0.0, self.sd)
            .map(|n| n.sample(&mut self.rng))
            .unwrap_or(0.0);
        let v = -self.a[0] * self.v[0] - self.a[1] * self.v[1] + e + self.c1 * self.e_prev;
        self.v = [v, self.v[0]];
        self.e_prev = e;
        v
    }
}

/// First-principles model with quadratic drag: states yaw, rate, thrust.
#[derive(Debug, Clone)]
struct Nonlinear {
    p: Physical,
    inertia: f64,
    drag: f64,
    spring_nm_per_rad: f64,
    lag: bool,
    dt_s: f64,
    x: [f64; 3],
}

impl Nonlinear {
    fn new(s: &PlantSpec, drag: f64, dt_s: f64) -> Result<Nonlinear, PlantError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(PlantError::BadStep(dt_s));
        }
        let p = s.physical;
        Ok(Nonlinear {
            p,
            inertia: p.iz_kgm2 * s.inertia_scale,
            drag,
            spring_nm_per_rad: s.tether_pwm_per_rad * 2.0 * p.arm_m * p.thrust_n_per_pwm,
            lag: s.lag_on(),
            dt_s,
            x: [0.0; 3],
        })
    }

    fn deriv(&self, x: [f64; 3], u: f64) -> [f64; 3] {
        let f_cmd = self.p.thrust_n_per_pwm * u;
        let f = if self.lag { x[2] } else { f_cmd };
        let torque =
            2.0 * self.p.arm_m * f - self.drag * x[1] * x[1].abs() - self.spring_nm_per_rad * x[0];
        [
            x[1],
            torque / self.inertia,
            if self.lag {
                (f_cmd - x[2]) / self.p.tau_s
            } else {
                0.0
            },
        ]
    }

    fn step(&mut self, u: f64) {
        let n = 20;
        let h = self.dt_s / n as f64;
        for _ in 0..n {
            let add = |x: [f64; 3], k: [f64; 3], s: f64| {
                [x[0] + s * k[0], x[1] + s * k[1], x[2] + s * k[2]]
            };
            let k1 = self.deriv(self.x, u);
            let k2 = self.deriv(add(self.x, k1, h / 2.0), u);
            let k3 = self.deriv(add(self.x, k2, h / 2.0), u);
            let k4 = self.deriv(add(self.x, k3, h), u);
            for i in 0..3 {
                self.x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
}

#[derive(Debug, Clone)]
enum Core {
    Linear(DiscretePlant),
    Nonlinear(Nonlinear),
}

/// A plant ready to step.
#[derive(Debug, Clone)]
pub struct Plant {
    core: Core,
    dead_zone_pwm: f64,
    noise: Option<ColouredNoise>,
    /// The noise on the output after the last step.
    noise_now: f64,
}

impl Plant {
    /// The input the thrusters really apply: nothing inside the dead zone.
    pub fn effective_input(&self, u_pwm: f64) -> f64 {
        if !u_pwm.is_finite() || u_pwm.abs() <= self.dead_zone_pwm {
            0.0
        } else {
            u_pwm - self.dead_zone_pwm * u_pwm.signum()
        }
    }

    /// Advances one sample with `u_pwm` held.
    pub fn step(&mut self, u_pwm: f64) {
        let u = self.effective_input(u_pwm);
        match &mut self.core {
            Core::Linear(p) => p.step(u),
            Core::Nonlinear(p) => p.step(u),
        }
        if let Some(n) = self.noise.as_mut() {
            self.noise_now = n.next();
        }
    }

    /// Yaw, rad (accumulated), including the coloured disturbance.
    pub fn yaw_rad(&self) -> f64 {
        let y = match &self.core {
            Core::Linear(p) => p.output(),
            Core::Nonlinear(p) => p.x[0],
        };
        y + self.noise_now
    }

    /// Yaw rate, rad/s, of the deterministic part.
    pub fn yaw_rate_rad_s(&self, u_pwm: f64) -> f64 {
        let u = self.effective_input(u_pwm);
        match &self.core {
            Core::Linear(p) => p.output_rate(u),
            Core::Nonlinear(p) => p.x[1],
        }
    }
}

#[cfg(test)]
#[path = "plants_tests.rs"]
mod tests;
