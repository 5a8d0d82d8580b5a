//! The binary's command line: [`args`] (what can be typed; the design
//! commands' in [`args_design`], `analyze benchmark`'s in [`args_bench`],
//! identification's in [`args_ident`]) and what each
//! subcommand does: [`commands`] (run, sitl, scenarios, params), [`design`]
//! (analyze, compare, tune), [`depth`] (analyze depth), [`plots`], [`ident`] (experiment, identify),
//! [`autotune`], [`calibrate`]; the config file [`config`] (found, checked, merged
//! under the flags), [`config_cmd`] (its example and check) and the state
//! folders [`dirs`]. Not part of the library.

pub mod args;
pub mod args_bench;
pub mod args_design;
pub mod args_ident;
pub mod autotune;
pub mod calibrate;
pub mod commands;
pub mod config;
pub mod config_cmd;
pub mod depth;
pub mod design;
pub mod dirs;
pub mod ident;
pub mod plots;
pub mod tune_depth;
