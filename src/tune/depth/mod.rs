//! The depth loop's design (ALT_HOLD's controller): the registry's methods
//! on the heave axis ([`design`]: root locus, GA, MPA, LQR, robust, each
//! one entry beside its heading namesake in [`super::registry`]), and the
//! loop linearised at rest for its poles and margins ([`linear`]).
//!
//! In: a [`design::DepthProblem`] (the heave model, default or identified,
//! the gains a method keeps, the pilot's limits, a seed) and the method's
//! settings. Out: a [`design::DepthDesign`]: the law, the parameters that
//! hold it (`PSC_*` or `DEPTH_LQI_*`), the benchmark's figures on the
//! plant, its poles and margins. Pure: the benchmark is the offline flight
//! of [`crate::control::depth_sim`].

pub mod design;
pub mod linear;

#[cfg(test)]
#[path = "design_tests.rs"]
mod design_tests;

pub use design::{DepthDesign, DepthProblem};

/// A method's design of the depth loop (the registry's `depth` entry).
pub type DepthDesignFn = fn(
    &super::registry::DesignSettings,
    &DepthProblem,
    &mut dyn super::Observer,
) -> Result<DepthDesign, super::TuneError>;
