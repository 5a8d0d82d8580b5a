//! The font plots are written with. plotters lays text out with ab_glyph,
//! which needs the font's bytes: the first of `ROVPILOT_FONT`, the usual
//! DejaVu/Liberation/Arial locations, or any `.ttf` under the system's font
//! folders, read once and registered as "sans-serif".

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::style::{register_font, FontStyle};

use super::PlotError;

const CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

const FOLDERS: &[&str] = &[
    "/usr/share/fonts",
    "/usr/local/share/fonts",
    "/Library/Fonts",
];

/// The first `.ttf` under `dir`, depth first, a few levels down.
fn any_ttf(dir: &Path, depth: u32) -> Option<PathBuf> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for p in &entries {
        if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("ttf")) {
            return Some(p.clone());
        }
    }
    if depth == 0 {
        return None;
    }
    entries
        .iter()
        .filter(|p| p.is_dir())
        .find_map(|p| any_ttf(p, depth - 1))
}

fn find() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("ROVPILOT_FONT") {
        return Some(PathBuf::from(p));
    }
    CANDIDATES
        .iter()
        .map(PathBuf::from)
        .find(|p| p.is_file())
        .or_else(|| FOLDERS.iter().find_map(|d| any_ttf(Path::new(d), 4)))
}

fn load() -> Result<PathBuf, String> {
    let path = find().ok_or_else(|| {
        "no TrueType font found for the plots' text: install one (e.g. fonts-dejavu-core) \
         or set ROVPILOT_FONT=/path/to/font.ttf"
            .to_string()
    })?;
    let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    // Registered once for the life of the process, so the bytes live as long.
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    register_font("sans-serif", FontStyle::Normal, bytes)
        .map_err(|_| format!("{}: not a TrueType font", path.display()))?;
    Ok(path)
}

/// Registers the font, once; later calls return the first outcome.
pub fn ensure() -> Result<&'static Path, PlotError> {
    static FONT: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    match FONT.get_or_init(load) {
        Ok(p) => Ok(p.as_path()),
        Err(e) => Err(PlotError::Font(e.clone())),
    }
}
