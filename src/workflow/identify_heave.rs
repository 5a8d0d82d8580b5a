//! The heave model fitted to a dive's log: `rovpilot identify --axis heave`.
//!
//! In: a `.tlog` (the board's SERVO_OUTPUT_RAW and SCALED_PRESSURE2, as
//! the daemon records them), the water's specific gravity, the span and the
//! validation share. Out: the [`HeaveFit`], written as JSON where asked
//! (what `rovpilot analyze depth --heave` flies the depth benchmark on).
//! The maths is [`crate::ident::heave`]'s.

use std::path::Path;

use super::identify::{io, IdentifyError};
use crate::ident::heave::{self, HeaveFit, HeaveRecord};
use crate::mav::Frame;

/// What to fit, from what.
#[derive(Debug, Clone)]
pub struct HeaveSettings<'a> {
    pub log: &'a Path,
    /// BARO_SPEC_GRAV of the water the dive was in (1.0 fresh, 1.024 sea).
    pub spec_grav: f64,
    pub validation_fraction: f64,
    pub from_s: Option<f64>,
    pub to_s: Option<f64>,
    /// Write the fit as JSON here.
    pub out: Option<&'a Path>,
}

/// Reads the dive, cuts the span, fits, writes the fit if asked.
pub fn identify_heave(s: &HeaveSettings) -> Result<HeaveFit, IdentifyError> {
    let path = s.log.display().to_string();
    let bytes = std::fs::read(s.log).map_err(io(s.log))?;
    let mut frames: Vec<(u64, Frame)> = Vec::new();
    crate::tlog::for_each(&bytes, |t, f| frames.push((t, f)));
    let rec = heave::from_tlog(&frames, s.spec_grav).map_err(|err| IdentifyError::Log {
        path: path.clone(),
        err,
    })?;
    let n = rec.depth_m.len();
    let at = |t: Option<f64>, default: usize| match t {
        None => Ok(default),
        Some(t) if t.is_finite() && t >= 0.0 => Ok(((t / rec.dt_s) as usize).min(n)),
        Some(t) => Err(IdentifyError::Time(t)),
    };
    let (i0, i1) = (at(s.from_s, 0)?, at(s.to_s, n)?);
    if i1 <= i0 {
        return Err(IdentifyError::Span(n as f64 * rec.dt_s));
    }
    let cut = HeaveRecord {
        dt_s: rec.dt_s,
        up_pwm: rec.up_pwm[i0..i1].to_vec(),
        depth_m: rec.depth_m[i0..i1].to_vec(),
    };
    let fit = heave::fit(&cut, s.validation_fraction)?;
    if let Some(out) = s.out {
        let text = serde_json::to_string_pretty(&fit).unwrap_or_default();
        std::fs::write(out, text + "\n").map_err(io(out))?;
    }
    Ok(fit)
}

/// Why a heave model file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum HeaveFileError {
    #[error("{path}: {err}")]
    Io {
        path: String,
        #[source]
        err: std::io::Error,
    },
    #[error("{path}:{line}:{column}: not a heave model (`rovpilot identify --axis heave --out` writes one): {what}")]
    Parse {
        path: String,
        line: usize,
        column: usize,
        what: String,
    },
    #[error("{path}: {what}")]
    Values { path: String, what: String },
}

/// A fit written by [`identify_heave`], checked.
pub fn load_heave(path: &Path) -> Result<HeaveFit, HeaveFileError> {
    let p = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|err| HeaveFileError::Io {
        path: p.clone(),
        err,
    })?;
    let fit: HeaveFit = serde_json::from_str(&text).map_err(|e| HeaveFileError::Parse {
        path: p.clone(),
        line: e.line(),
        column: e.column(),
        what: e.to_string(),
    })?;
    let s = &fit.spec;
    let positive = [s.mass_kg, s.thruster.n_per_pwm, s.thruster.max_pwm];
    let non_negative = [
        s.added_mass_kg + s.mass_kg,
        s.drag_lin_n_s_m,
        s.drag_quad_n_s2_m2,
        s.thruster.tau_s,
        s.thruster.dead_zone_pwm,
    ];
    if positive.iter().any(|v| !(v.is_finite() && *v > 0.0))
        || non_negative.iter().any(|v| !(v.is_finite() && *v >= 0.0))
        || !fit.buoyancy_n.is_finite()
        || s.drag_lin_n_s_m + s.drag_quad_n_s2_m2 <= 0.0
    {
        return Err(HeaveFileError::Values {
            path: p,
            what: format!(
                "the model's values are out of range: {s:?}, buoyancy {}",
                fit.buoyancy_n
            ),
        });
    }
    Ok(fit)
}

/// The plant the depth benchmark and designs fly: the heave model fitted
/// to a dive (`identify --axis heave --out FILE`), or the model's defaults.
pub fn load_plant(
    path: Option<&Path>,
) -> Result<crate::control::depth_sim::HeavePlant, HeaveFileError> {
    Ok(match path {
        Some(p) => {
            let fit = load_heave(p)?;
            crate::control::depth_sim::HeavePlant {
                spec: fit.spec,
                trim_buoyancy_n: fit.buoyancy_n,
            }
        }
        None => crate::control::depth_sim::HeavePlant::default(),
    })
}
