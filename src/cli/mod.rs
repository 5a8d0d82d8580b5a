//! The binary's command line: [`args`] (what can be typed) and
//! [`commands`] (what each subcommand does). Not part of the library.

pub mod args;
pub mod autotune;
pub mod commands;
pub mod design;
pub mod ident;
pub mod plots;
