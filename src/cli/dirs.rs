//! Where rovpilot keeps its state when nothing names a folder (binary only):
//! the XDG base directories, read from the environment.
//!
//! In: `XDG_DATA_HOME`, `XDG_CONFIG_HOME`, `HOME`. Out: folders. As the XDG
//! spec says, a relative `XDG_*` value is ignored.

use std::path::PathBuf;

/// `$XDG_DATA_HOME`, or `~/.local/share`.
pub fn data_home() -> Option<PathBuf> {
    xdg("XDG_DATA_HOME", ".local/share")
}

/// `$XDG_CONFIG_HOME`, or `~/.config`.
pub fn config_home() -> Option<PathBuf> {
    xdg("XDG_CONFIG_HOME", ".config")
}

/// rovpilot's data folder: `$XDG_DATA_HOME/rovpilot`.
pub fn data_dir() -> Option<PathBuf> {
    data_home().map(|d| d.join("rovpilot"))
}

fn xdg(var: &str, under_home: &str) -> Option<PathBuf> {
    let absolute = |v: std::ffi::OsString| Some(PathBuf::from(v)).filter(|p| p.is_absolute());
    std::env::var_os(var).and_then(absolute).or_else(|| {
        std::env::var_os("HOME")
            .and_then(absolute)
            .map(|h| h.join(under_home))
    })
}
