//! Why a tuner refused its settings or could not finish ([`TuneError`]),
//! and the checks every tuner's constructor runs on its settings.
//!
//! The bottom of `tune/`: it imports only the errors of the layers below
//! (the plant's, the Riccati solver's), so the cost, the tuner interface and
//! the tuners all use it without importing each other.

use super::riccati::LqrError;
use crate::model::lti::PlantError;

/// Why a tuner refused its settings or could not finish.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TuneError {
    /// A setting out of its range (nothing is clamped or adjusted).
    #[error("{name} must be {want}, got {got}")]
    BadSetting {
        name: &'static str,
        want: String,
        got: String,
    },
    #[error("the cost cannot be simulated on this plant: {0}")]
    Plant(#[from] PlantError),
    #[error(transparent)]
    Lqr(#[from] LqrError),
    /// Penalties need a search tuner; an analytic design cannot honour them.
    #[error("{0} cannot honour penalties (constraints); use a search tuner such as ga")]
    PenaltyUnsupported(&'static str),
    /// The heading's analytic designs work on its plant, not another loop's cost.
    #[error("{0} designs the heading loop on its plant; it cannot minimise the {1} cost")]
    CustomUnsupported(&'static str, &'static str),
    #[error("{0} found no candidate")]
    NoCandidate(&'static str),
}

/// `Ok` when `ok`, else [`TuneError::BadSetting`] naming the setting.
pub fn check(
    ok: bool,
    name: &'static str,
    want: impl Into<String>,
    got: impl std::fmt::Debug,
) -> Result<(), TuneError> {
    if ok {
        Ok(())
    } else {
        Err(TuneError::BadSetting {
            name,
            want: want.into(),
            got: format!("{got:?}"),
        })
    }
}

/// Lower below upper, both finite.
pub fn check_bounds(name: &'static str, b: (f64, f64)) -> Result<(), TuneError> {
    check(
        b.0.is_finite() && b.1.is_finite() && b.0 < b.1,
        name,
        "finite (lower, upper) with lower < upper",
        b,
    )
}
