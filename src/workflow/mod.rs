//! The engineering workflows behind `rovpilot experiment`, `identify`,
//! `autotune` and `analyze compare`, as library functions: each takes a plain
//! settings struct (units in the field names, no command-line types) and
//! returns a structured result or its module's error. The binary builds the
//! settings from its arguments, calls these, and prints; tests call them
//! directly.
//!
//! - [`compare`]: several controllers side by side on one plant, in the
//!   layout of the paper's table 6 (pure maths, no I/O).
//! - [`identify`]: a model fitted to an experiment's `.tlog` or CSV (reads
//!   the log, writes the model and resampled-data files asked for);
//!   [`identify_heave`]: the heave model fitted to a dive's `.tlog` (and
//!   read back for the depth benchmark).
//! - [`experiment`]: an identification experiment driven as a ground station
//!   through [`crate::gcs_client`] (talks to a running daemon, may record a
//!   `.tlog`).
//! - [`calibrate`]: the compass calibration in the water, driven as a
//!   ground station (or from a recorded dive's `.tlog`).
//! - [`autotune`]: experiment, identification, constrained GA, lock-step SITL
//!   verification and, once confirmed, the gains on the vehicle, every stage
//!   in a report folder; [`autotune_depth`]: the same for ALT_HOLD (a
//!   dive, the heave model, the registry's method on the depth loop, the
//!   depth benchmark through the daemon, the law set).
//!
//! Printing and the confirmation prompt are not here: what a person would
//! see arrives as results, events ([`experiment::Note`],
//! [`autotune::Observer`]) or text the caller prints.
//!
//! Layer: a tool on top (it drives a running daemon through
//! [`crate::gcs_client`] and plays [`crate::scenario`]s); the maths it calls
//! ([`crate::ident`], [`crate::tune`], [`crate::plot`]) know nothing of it.

pub mod autotune;
pub mod autotune_depth;
pub mod calibrate;
pub mod compare;
pub mod experiment;
pub mod identify;
pub mod identify_heave;

/// `pass` or `fail`, as the report lines and model files say it.
pub(crate) fn pass_fail(b: bool) -> &'static str {
    if b {
        "pass"
    } else {
        "fail"
    }
}
