//! System identification from the vehicle's own logs (the paper's sections
//! 3.2 to 5), pure maths apart from what [`data`] reads.
//!
//! In: a [`data::Record`] (input PWM and yaw on a uniform grid). Out: an
//! [`Identified`] model: a continuous transfer function (`tf`, as equation
//! 18), or ARX / ARMAX fits converted to continuous ones (as equation 20 was),
//! with the fit percentage on held-out data and the residual tests.
//! [`fit`] holds the estimators, [`convert`] the discrete-to-continuous step,
//! [`validate`] the tests. [`heave`] fits the heave model from a dive.

pub mod convert;
pub mod data;
pub mod fit;
pub mod heave;
#[cfg(test)]
mod heave_tests;
pub mod signal;
pub mod validate;

use crate::model::lti::TransferFunction;
use data::Record;

/// Why a model could not be identified.
#[derive(Debug, thiserror::Error)]
pub enum IdentError {
    #[error("{0}")]
    NoData(String),
    #[error("{path}:{line}: {what}")]
    Csv {
        path: String,
        line: usize,
        what: String,
    },
    #[error("only {0} samples: too few for the model's orders")]
    TooShort(usize),
    #[error("the least-squares problem is singular (does the input move?)")]
    Singular,
    #[error("the fit left the stable models")]
    Unstable,
    #[error("conversion to continuous time: {0}")]
    Convert(String),
    #[error("{0}")]
    Orders(String),
}

/// Which model structure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Continuous transfer function, output-error fit (MATLAB's `tfest`).
    Tf,
    Arx,
    Armax,
}

/// Orders and data split.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Poles.
    pub na: usize,
    /// Input coefficients (discrete models); `tf`: zeros + 1.
    pub nb: usize,
    /// Noise coefficients (ARMAX).
    pub nc: usize,
    /// Input delay in samples (>= 1).
    pub nk: usize,
    /// Share of the record, at its end, kept for validation.
    pub validation_fraction: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            na: 2,
            nb: 1,
            nc: 1,
            nk: 1,
            validation_fraction: 1.0 / 3.0,
        }
    }
}

/// The identified model and its validation (field names are the JSON
/// contract of `rovpilot identify --json`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Identified {
    pub model: Kind,
    /// Continuous numerator and denominator, highest power first (monic den).
    pub num: Vec<f64>,
    pub den: Vec<f64>,
    /// Continuous poles (re, im).
    pub poles: Vec<(f64, f64)>,
    /// Steady-state yaw per PWM, rad/PWM.
    pub dc_gain: f64,
    /// Fit of the simulated output on the validation segment, percent.
    pub fit_pct: f64,
    pub acf_pass: bool,
    pub ccf_pass: bool,
    /// The residual tests in full.
    pub residuals: validate::Whiteness,
    /// The discrete model (ARX / ARMAX; `tf`: its discrete start).
    pub discrete_a: Vec<f64>,
    pub discrete_b: Vec<f64>,
    pub discrete_c: Vec<f64>,
    /// Input delay beyond the sample's own, s (not in `num`/`den`).
    pub delay_s: f64,
    pub dt_s: f64,
    pub samples: usize,
    pub estimation_samples: usize,
    /// The model as `--plant` takes it.
    pub plant: String,
}

fn monic(tf: TransferFunction) -> TransferFunction {
    let k = tf.den[0];
    TransferFunction {
        num: tf.num.iter().map(|c| c / k).collect(),
        den: tf.den.iter().map(|c| c / k).collect(),
    }
}

/// `tf:NUM/DEN` for `--plant`.
pub fn plant_string(tf: &TransferFunction) -> String {
    let j = |v: &[f64]| {
        v.iter()
            .map(|c| format!("{c:.6e}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    format!("tf:{}/{}", j(&tf.num), j(&tf.den))
}

/// Fits `kind` to `rec` and validates it on the record's last part.
pub fn identify(rec: &Record, kind: Kind, o: &Options) -> Result<Identified, IdentError> {
    if o.na == 0 || o.nb == 0 || o.nk == 0 || o.nb > o.na || o.na > 6 || o.nc > 6 {
        return Err(IdentError::Orders(format!(
            "orders na {} nb {} nk {}: need 1 <= nb <= na <= 6, nk >= 1, nc <= 6",
            o.na, o.nb, o.nk
        )));
    }
    if !(o.validation_fraction > 0.0 && o.validation_fraction < 0.9) {
        return Err(IdentError::Orders(
            "the validation share must be within 0..0.9".into(),
        ));
    }
    let n = rec.u_pwm.len();
    let n_est = ((1.0 - o.validation_fraction) * n as f64) as usize;
    let (u, y) = (&rec.u_pwm, &rec.yaw_rad);
    let (ue, ye) = (&u[..n_est], &y[..n_est]);
    let dt = rec.dt_s;
    let (tf, disc, sim, resid) = match kind {
        Kind::Tf => {
            // A discrete start (ARMAX, consistent under coloured noise; else
            // Steiglitz-McBride), converted, then the continuous fit.
            let (oe, start) = [
                fit::armax(ue, ye, o.na, o.na, 1, 1),
                fit::output_error(ue, ye, o.na, o.na, 1),
            ]
            .into_iter()
            .filter_map(|m| m.ok())
            .find_map(|m| {
                let tf = convert::d2c(&m.a, &m.b, dt).ok()?;
                let tf = monic(tf);
                let stable = crate::model::poly::roots(&tf.den)
                    .iter()
                    .all(|r| r.re < 0.0);
                stable.then_some((m, tf))
            })
            .ok_or(IdentError::Unstable)?;
            let zeros = o.nb - 1;
            let init = TransferFunction {
                num: start.num[start.num.len() - (zeros + 1)..].to_vec(),
                den: start.den.clone(),
            };
            let tf = fit::continuous_tf(ue, ye, dt, &init)?;
            let sim = fit::simulate_tf(&tf, u, dt).ok_or(IdentError::Unstable)?;
            let resid: Vec<f64> = y.iter().zip(&sim).map(|(a, b)| a - b).collect();
            (tf, oe, sim, resid)
        }
        Kind::Arx | Kind::Armax => {
            let m = if kind == Kind::Arx {
                fit::arx(ue, ye, o.na, o.nb, o.nk)?
            } else {
                fit::armax(ue, ye, o.na, o.nb, o.nc, o.nk)?
            };
            let tf = monic(convert::d2c(&m.a, &m.b, dt)?);
            let sim = fit::simulate(&m, u);
            let resid = fit::prediction_errors(&m, u, y);
            (tf, m, sim, resid)
        }
    };
    // The residual tests check the model structure, on the data it was fitted
    // to (Ljung, System Identification, 16.6; past the first samples, where
    // the filters start from rest); the fit checks it on data it has not seen.
    let warm = (50 * (o.na + o.nb + o.nc)).min(n_est / 10);
    let residuals = validate::whiteness(&u[warm..n_est], &resid[warm..n_est]);
    let val = n_est..n;
    let poles = crate::model::poly::roots(&tf.den)
        .iter()
        .map(|c| (c.re, c.im))
        .collect();
    Ok(Identified {
        model: kind,
        dc_gain: tf.num.last().copied().unwrap_or(0.0) / tf.den.last().copied().unwrap_or(f64::NAN),
        poles,
        fit_pct: validate::fit_pct(&y[val.clone()], &sim[val]),
        acf_pass: residuals.acf_pass,
        ccf_pass: residuals.ccf_pass,
        residuals,
        discrete_a: disc.a,
        discrete_b: disc.b,
        discrete_c: disc.c,
        delay_s: (disc.nk.saturating_sub(1)) as f64 * dt,
        dt_s: dt,
        samples: n,
        estimation_samples: n_est,
        plant: plant_string(&tf),
        num: tf.num,
        den: tf.den,
    })
}

#[cfg(test)]
mod ident_tests;
