//! Linear plant models of the yaw axis and their exact discretisation
//! (pure maths, no I/O).
//!
//! A model is a transfer function from differential thruster PWM to yaw in rad
//! (the paper's identified models, equations 18 and 20 of
//! `shared/paper/yaw-rov-paper.txt`). It is realised in controllable canonical
//! form and stepped with a zero-order hold through the matrix exponential, so
//! a step's result does not depend on how time is cut into steps.

use nalgebra::{DMatrix, DVector};

/// Why a model could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlantError {
    #[error("the denominator must have degree 1 or more with a non-zero leading coefficient")]
    BadDenominator,
    #[error("the model must be strictly proper (numerator degree below the denominator's)")]
    NotStrictlyProper,
    #[error("coefficients must be finite")]
    NotFinite,
    #[error("the step must be positive and finite, got {0} s")]
    BadStep(f64),
    #[error("the model is too fast for a {dt_s} s step (|A dt| reaches {norm:.3e}; at most 1e6)")]
    TooStiff { dt_s: f64, norm: f64 },
}

/// A continuous transfer function, coefficients highest power of s first.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TransferFunction {
    pub num: Vec<f64>,
    pub den: Vec<f64>,
}

impl TransferFunction {
    /// Equation 18: the transfer-function model identified from pool data,
    /// `0.01394 / (s^2 + 2.08 s + 0.4681)`, PWM to rad.
    pub fn paper_tf() -> TransferFunction {
        TransferFunction {
            num: vec![0.01394],
            den: vec![1.0, 2.08, 0.4681],
        }
    }

    /// Equation 20: the ARMAX model's deterministic part,
    /// `(6.653e-5 s + 0.01068) / (s^2 + 1.563 s + 0.3512)`.
    pub fn paper_armax() -> TransferFunction {
        TransferFunction {
            num: vec![6.653e-5, 0.01068],
            den: vec![1.0, 1.563, 0.3512],
        }
    }

    /// Steady-state gain (value at s = 0).
    pub fn dc_gain(&self) -> f64 {
        self.num.last().copied().unwrap_or(0.0) / self.den.last().copied().unwrap_or(f64::NAN)
    }
}

/// A continuous state-space realisation `x' = A x + B u`, `y = C x`.
#[derive(Debug, Clone)]
pub struct StateSpace {
    pub a: DMatrix<f64>,
    pub b: DVector<f64>,
    pub c: DVector<f64>,
}

impl StateSpace {
    /// Controllable canonical form of a strictly proper transfer function.
    pub fn from_tf(tf: &TransferFunction) -> Result<StateSpace, PlantError> {
        let all = tf.num.iter().chain(tf.den.iter());
        if !all.clone().all(|v| v.is_finite()) {
            return Err(PlantError::NotFinite);
        }
        let lead = *tf.den.first().ok_or(PlantError::BadDenominator)?;
        if tf.den.len() < 2 || lead == 0.0 {
            return Err(PlantError::BadDenominator);
        }
        let n = tf.den.len() - 1;
        // Strip leading zeros of the numerator.
        let num: Vec<f64> = tf.num.iter().copied().skip_while(|v| *v == 0.0).collect();
        if num.len() > n {
            return Err(PlantError::NotStrictlyProper);
        }
        let den: Vec<f64> = tf.den.iter().map(|v| v / lead).collect();
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n - 1 {
            a[(i, i + 1)] = 1.0;
        }
        for j in 0..n {
            // den = [1, a_{n-1}, ..., a_0]; last row is -a_0 .. -a_{n-1}.
            a[(n - 1, j)] = -den[n - j];
        }
        let mut b = DVector::zeros(n);
        b[n - 1] = 1.0;
        let mut c = DVector::zeros(n);
        for (k, v) in num.iter().rev().enumerate() {
            c[k] = v / lead;
        }
        Ok(StateSpace { a, b, c })
    }

    pub fn order(&self) -> usize {
        self.b.len()
    }
}

/// A plant stepped exactly with a zero-order hold of its input.
#[derive(Debug, Clone)]
pub struct DiscretePlant {
    /// The continuous model (kept for the output's derivative).
    pub ss: StateSpace,
    /// Step length.
    pub dt_s: f64,
    /// `exp(A dt)`.
    ad: DMatrix<f64>,
    /// `integral_0^dt exp(A t) dt B`.
    bd: DVector<f64>,
    /// State.
    x: DVector<f64>,
    /// Scratch for the next state, so a step allocates nothing.
    next: DVector<f64>,
}

impl DiscretePlant {
    pub fn new(ss: StateSpace, dt_s: f64) -> Result<DiscretePlant, PlantError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(PlantError::BadStep(dt_s));
        }
        let n = ss.order();
        // exp([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]].
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(&ss.a * dt_s));
        m.view_mut((0, n), (n, 1)).copy_from(&(&ss.b * dt_s));
        // nalgebra's exp() does not return for an enormous norm: a model
        // with poles at 1e49 rad/s is a typo, not a plant.
        let norm = m.amax();
        if !(norm.is_finite() && norm <= 1e6) {
            return Err(PlantError::TooStiff { dt_s, norm });
        }
        let e = m.exp();
        let ad = e.view((0, 0), (n, n)).into_owned();
        let bd = e.view((0, n), (n, 1)).column(0).into_owned();
        Ok(DiscretePlant {
            x: DVector::zeros(n),
            next: DVector::zeros(n),
            ss,
            dt_s,
            ad,
            bd,
        })
    }

    /// Advances one step with input `u` held over it.
    pub fn step(&mut self, u: f64) {
        let u = if u.is_finite() { u } else { 0.0 };
        // next = Ad x + Bd u, in place.
        self.next.copy_from(&self.bd);
        self.next.gemv(1.0, &self.ad, &self.x, u);
        std::mem::swap(&mut self.x, &mut self.next);
    }

    /// The hold's exact discretisation: `x[k+1] = Ad x[k] + Bd u[k]`.
    pub fn matrices(&self) -> (&DMatrix<f64>, &DVector<f64>) {
        (&self.ad, &self.bd)
    }

    /// Output y = C x.
    pub fn output(&self) -> f64 {
        self.ss.c.dot(&self.x)
    }

    /// Output derivative dy/dt = C (A x + B u) for input `u`.
    pub fn output_rate(&self, u: f64) -> f64 {
        self.ss.c.dot(&(&self.ss.a * &self.x + &self.ss.b * u))
    }

    pub fn reset(&mut self) {
        self.x.fill(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Analytic unit-step response of equation 18: two real poles p1, p2.
    fn eq18_step(t: f64) -> f64 {
        let (a1, a0, k) = (2.08f64, 0.4681f64, 0.01394f64);
        let disc = (a1 * a1 - 4.0 * a0).sqrt();
        let p1 = (-a1 + disc) / 2.0;
        let p2 = (-a1 - disc) / 2.0;
        k / a0 * (1.0 + (p2 * (p1 * t).exp() - p1 * (p2 * t).exp()) / (p1 - p2))
    }

    #[test]
    fn eq18_step_matches_analytic_for_any_step_size() {
        for dt in [0.001, 0.02, 0.1, 0.5] {
            let mut p = DiscretePlant::new(
                StateSpace::from_tf(&TransferFunction::paper_tf()).unwrap(),
                dt,
            )
            .unwrap();
            let steps = (10.0 / dt).round() as usize;
            for _ in 0..steps {
                p.step(1.0);
            }
            let t = steps as f64 * dt;
            assert!((p.output() - eq18_step(t)).abs() < 1e-9, "dt {dt}");
        }
    }

    #[test]
    fn dc_gain_is_reached() {
        let tf = TransferFunction::paper_armax();
        let mut p = DiscretePlant::new(StateSpace::from_tf(&tf).unwrap(), 0.05).unwrap();
        for _ in 0..4000 {
            p.step(100.0);
        }
        assert!((p.output() - 100.0 * tf.dc_gain()).abs() < 1e-6);
        assert!(p.output_rate(100.0).abs() < 1e-9);
    }

    #[test]
    fn bad_models_are_errors() {
        let bad = TransferFunction {
            num: vec![1.0, 0.0, 0.0],
            den: vec![1.0, 1.0],
        };
        assert_eq!(
            StateSpace::from_tf(&bad).unwrap_err(),
            PlantError::NotStrictlyProper
        );
        let bad = TransferFunction {
            num: vec![1.0],
            den: vec![0.0, 1.0],
        };
        assert_eq!(
            StateSpace::from_tf(&bad).unwrap_err(),
            PlantError::BadDenominator
        );
        let ss = StateSpace::from_tf(&TransferFunction::paper_tf()).unwrap();
        assert!(DiscretePlant::new(ss, 0.0).is_err());
    }
}
