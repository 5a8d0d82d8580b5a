//! The binary's command line: [`args`] (what can be typed; `analyze
//! benchmark`'s in [`args_bench`]) and what each
//! subcommand does: [`commands`] (run, sitl, scenarios, params), [`design`]
//! (analyze, compare, tune), [`plots`], [`ident`] (experiment, identify),
//! [`autotune`]. Not part of the library.

pub mod args;
pub mod args_bench;
pub mod args_ident;
pub mod autotune;
pub mod commands;
pub mod design;
pub mod ident;
pub mod plots;
