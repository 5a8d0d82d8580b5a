//! Identification of the heave model from a dive's log (pure maths apart
//! from reading frames): the vehicle's inertia with its added mass, its net
//! buoyancy and its linear and quadratic drag, in [`crate::model::heave`]'s
//! equation `(m + m_a) dw/dt = -T - B - d_lin w - d_quad w|w|` (w down, T the
//! vertical thruster's force up after the paper's thruster model, B up).
//!
//! The thruster is the paper's (its own identification, equations 13-15),
//! so the equation is linear in the four unknowns: the depth's speed and
//! acceleration come from Savitzky-Golay slopes of the depth, the thrust
//! from the pulses through the thruster model, and least squares (drags
//! kept at zero or above) gives the rest. Samples at the surface, where the
//! surface holds the vehicle, and at the bottom are left out. The fit is
//! judged as the yaw model's is: the fitted model simulated over the last
//! part of the record from its first depth, its fit percentage there.
//!
//! In: frames of a `.tlog` (the board's SERVO_OUTPUT_RAW `servo3_raw`, the
//! vertical thruster, positive up; its SCALED_PRESSURE2; the board's clock
//! where the board's frames are there), or a [`HeaveRecord`]. Out:
//! [`HeaveFit`].

use mavlink::dialects::ardupilotmega::MavMessage;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::validate::fit_pct;
use super::IdentError;
use crate::mav::{Frame, BOARD_COMP_ID};
use crate::model::heave::{Heave, HeaveSpec};
use crate::model::thruster::ThrusterSpec;
use crate::sensors::depth::pa_per_m;

/// The record's grid: the depth sensor's rate (25 Hz).
pub const HEAVE_DT_S: f64 = 0.04;

/// Half the Savitzky-Golay window, samples (0.24 s each side).
const SG_HALF: usize = 6;

/// Depth within this of the shallowest counts as at the surface, m.
const SURFACE_BAND_M: f64 = 0.05;

/// Depth within this of the bottom counts as on it, m; resting there this
/// long says there is one, s.
const BOTTOM_BAND_M: f64 = 0.03;
const BOTTOM_REST_S: f64 = 1.0;

/// The bottom, if the dive rested on it: the deepest depth, held within
/// [`BOTTOM_BAND_M`] for [`BOTTOM_REST_S`] at a stretch (a vehicle in open
/// water never stops exactly at its deepest point for long).
fn bottom(depth_m: &[f64], dt_s: f64) -> Option<f64> {
    let deepest = depth_m.iter().copied().fold(f64::MIN, f64::max);
    let need = (BOTTOM_REST_S / dt_s).ceil() as usize;
    let mut run = 0usize;
    for d in depth_m {
        run = if *d > deepest - 0.01 { run + 1 } else { 0 };
        if run >= need {
            return Some(deepest);
        }
    }
    None
}

/// The prediction horizon of [`HeaveFit::fit_10s_pct`], s.
pub const PREDICTION_S: f64 = 10.0;

/// A dive on a uniform grid.
#[derive(Debug, Clone, PartialEq)]
pub struct HeaveRecord {
    pub dt_s: f64,
    /// The vertical thruster's pulse offset over each period, us (positive up).
    pub up_pwm: Vec<f64>,
    /// Depth below the shallowest reading, m (positive down).
    pub depth_m: Vec<f64>,
}

/// What the fit found.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct HeaveFit {
    /// The model (its thruster the paper's; its dry mass the paper's, the
    /// rest of the inertia its added mass).
    pub spec: HeaveSpec,
    /// Net buoyancy, N (positive floats).
    pub buoyancy_n: f64,
    /// The fitted model's fit on the validation part, percent: simulated
    /// from its first state to its end, and restarted from the measured
    /// state every [`PREDICTION_S`] (depth integrates: a small error in the
    /// buoyancy drifts the whole run apart).
    pub fit_pct: f64,
    pub fit_10s_pct: f64,
    /// The whole run's RMS depth error there, m.
    pub rmse_m: f64,
    /// Samples the regression used, and the record's length.
    pub samples_used: usize,
    pub samples: usize,
}

impl HeaveFit {
    /// Full thrust down's steady speed, m/s.
    pub fn top_speed_down_m_s(&self) -> f64 {
        let f = -self.spec.static_thrust_up_n(-self.spec.thruster.max_pwm) - self.buoyancy_n;
        self.spec.steady_speed_down_m_s(f)
    }

    /// A few lines for the terminal.
    pub fn summary(&self) -> String {
        format!(
            "heave: inertia {:.2} kg (dry {:.2} + added {:.2}), net buoyancy {:+.3} N, drag {:.2} N s/m + {:.1} N s^2/m^2\n\
             full thrust down: {:.3} m/s steady\n\
             fit on the last part: {:.1} % simulated through ({:.3} m RMS), {:.1} % {PREDICTION_S} s ahead; {} of {} samples used (the rest at the surface or the ends)\n",
            self.spec.inertia_kg(),
            self.spec.mass_kg,
            self.spec.added_mass_kg,
            self.buoyancy_n,
            self.spec.drag_lin_n_s_m,
            self.spec.drag_quad_n_s2_m2,
            self.top_speed_down_m_s(),
            self.fit_pct,
            self.rmse_m,
            self.fit_10s_pct,
            self.samples_used,
            self.samples
        )
    }
}

/// The dive in a `.tlog`'s frames (stamps in us). `spec_grav` is the
/// water's specific gravity (BARO_SPEC_GRAV).
pub fn from_tlog(frames: &[(u64, Frame)], spec_grav: f64) -> Result<HeaveRecord, IdentError> {
    // The board's own frames where the log has them, on its clock.
    let board = frames.iter().any(|(_, f)| f.comp_id() == BOARD_COMP_ID);
    let (mut u, mut p) = (Vec::new(), Vec::new());
    for (t_us, f) in frames {
        if board && f.comp_id() != BOARD_COMP_ID {
            continue;
        }
        match f.decode() {
            Ok(MavMessage::SERVO_OUTPUT_RAW(s)) => {
                let t = if board {
                    s.time_usec as f64
                } else {
                    *t_us as f64
                } * 1e-6;
                if s.servo3_raw != 0 {
                    u.push((t, s.servo3_raw as f64 - 1500.0));
                }
            }
            Ok(MavMessage::SCALED_PRESSURE2(s)) if s.press_abs.is_finite() => {
                let t = if board {
                    s.time_boot_ms as f64 * 1e-3
                } else {
                    *t_us as f64 * 1e-6
                };
                p.push((t, s.press_abs as f64 * 100.0));
            }
            _ => {}
        }
    }
    if u.is_empty() || p.len() < 10 {
        return Err(IdentError::NoData(
            "a heave fit needs the vertical thruster's SERVO_OUTPUT_RAW and the depth sensor's SCALED_PRESSURE2".into(),
        ));
    }
    if !(spec_grav.is_finite() && spec_grav > 0.5) {
        return Err(IdentError::NoData(format!("specific gravity {spec_grav}")));
    }
    let pa_per_m = pa_per_m(spec_grav);
    let shallowest = p.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
    let depth: Vec<(f64, f64)> = p
        .iter()
        .map(|(t, pa)| (*t, (pa - shallowest) / pa_per_m))
        .collect();
    let rec = super::data::resample(&u, &depth, HEAVE_DT_S)?;
    Ok(HeaveRecord {
        dt_s: rec.dt_s,
        up_pwm: rec.u_pwm,
        depth_m: rec.yaw_rad,
    })
}

/// The least-squares slope of `y` over `SG_HALF` samples each side (a
/// quadratic Savitzky-Golay filter's first derivative); NaN at the ends.
fn sg_slope(y: &[f64], dt_s: f64) -> Vec<f64> {
    let h = SG_HALF as isize;
    let den: f64 = (-h..=h).map(|j| (j * j) as f64).sum::<f64>() * dt_s;
    (0..y.len() as isize)
        .map(|k| {
            if k < h || k + h >= y.len() as isize {
                return f64::NAN;
            }
            (-h..=h)
                .map(|j| j as f64 * y[(k + j) as usize])
                .sum::<f64>()
                / den
        })
        .collect()
}

/// The thruster's force up over the record, N (the paper's model: dead
/// zone, gain, limits, first-order lag).
fn thrust_up_n(thruster: &ThrusterSpec, up_pwm: &[f64], dt_s: f64) -> Vec<f64> {
    let mut now = 0.0;
    up_pwm
        .iter()
        .map(|u| {
            let before = now;
            now = thruster.lag(now, thruster.static_n(*u), dt_s);
            0.5 * (before + now)
        })
        .collect()
}

/// Fits the heave model to `rec`, the last `validation_fraction` of it held
/// out for the fit percentage.
pub fn fit(rec: &HeaveRecord, validation_fraction: f64) -> Result<HeaveFit, IdentError> {
    let n = rec.depth_m.len();
    if n < 8 * SG_HALF || rec.up_pwm.len() != n {
        return Err(IdentError::TooShort(n));
    }
    let vf = if validation_fraction.is_finite() {
        validation_fraction.clamp(0.0, 0.9)
    } else {
        1.0 / 3.0
    };
    let n_est = ((1.0 - vf) * n as f64) as usize;
    let base = HeaveSpec::default();
    let thrust = thrust_up_n(&base.thruster, &rec.up_pwm, rec.dt_s);
    let w = sg_slope(&rec.depth_m, rec.dt_s);
    let a = sg_slope(&w, rec.dt_s);
    let bottom_m = bottom(&rec.depth_m, rec.dt_s);
    let free_water = |d: f64| d > SURFACE_BAND_M && bottom_m.is_none_or(|b| d < b - BOTTOM_BAND_M);
    let rows: Vec<usize> = (0..n_est)
        .filter(|&k| {
            // The slopes' windows must not reach the surface or the bottom.
            a[k].is_finite()
                && rec.depth_m[k.saturating_sub(2 * SG_HALF)..(k + 2 * SG_HALF).min(n)]
                    .iter()
                    .all(|d| free_water(*d))
        })
        .collect();
    if rows.len() < 50 {
        return Err(IdentError::NoData(format!(
            "only {} samples away from the surface: the dive must go deeper than {SURFACE_BAND_M} m and move",
            rows.len()
        )));
    }
    // -T = M a + B + d_lin w + d_quad w|w|, with the drags kept >= 0.
    let mut free = [true; 4];
    let theta = loop {
        let cols: Vec<usize> = (0..4).filter(|&c| free[c]).collect();
        let x = DMatrix::from_fn(rows.len(), cols.len(), |r, c| {
            let k = rows[r];
            match cols[c] {
                0 => a[k],
                1 => 1.0,
                2 => w[k],
                _ => w[k] * w[k].abs(),
            }
        });
        let y = DVector::from_iterator(rows.len(), rows.iter().map(|&k| -thrust[k]));
        let sol = x
            .clone()
            .svd(true, true)
            .solve(&y, 1e-12)
            .map_err(|_| IdentError::Singular)?;
        let mut theta = [0.0; 4];
        for (c, v) in cols.iter().zip(sol.iter()) {
            theta[*c] = *v;
        }
        match (2..4).find(|&c| free[c] && theta[c] < 0.0) {
            Some(c) => free[c] = false,
            None => break theta,
        }
    };
    let [inertia, buoyancy_n, d_lin, d_quad] = theta;
    if !(inertia.is_finite() && inertia > 0.0) {
        return Err(IdentError::Unstable);
    }
    let spec = HeaveSpec {
        added_mass_kg: inertia - base.mass_kg,
        drag_lin_n_s_m: d_lin,
        drag_quad_n_s2_m2: d_quad,
        ..base
    };
    // The fitted model over the validation part: from its first state
    // through, and restarted every PREDICTION_S.
    let k0 = n_est.min(n - 1);
    let simulate = |restart: usize| -> Vec<f64> {
        let mut h = Heave::new(spec, rec.depth_m[k0]);
        let mut sim = Vec::with_capacity(n - k0);
        for k in k0..n {
            if (k - k0).is_multiple_of(restart) {
                let speed = if w[k].is_finite() { w[k] } else { 0.0 };
                h = Heave::moving(spec, rec.depth_m[k], speed, thrust[k]);
            }
            sim.push(h.depth_m());
            h.step(
                rec.up_pwm[k],
                buoyancy_n,
                bottom_m.unwrap_or(f64::INFINITY),
                rec.dt_s,
            );
        }
        sim
    };
    let through = simulate(n);
    let ahead = simulate(((PREDICTION_S / rec.dt_s) as usize).max(1));
    let meas = &rec.depth_m[k0..];
    let rmse_m = (meas
        .iter()
        .zip(&through)
        .map(|(m, s)| (m - s).powi(2))
        .sum::<f64>()
        / meas.len() as f64)
        .sqrt();
    Ok(HeaveFit {
        spec,
        buoyancy_n,
        fit_pct: fit_pct(meas, &through),
        fit_10s_pct: fit_pct(meas, &ahead),
        rmse_m,
        samples_used: rows.len(),
        samples: n,
    })
}
