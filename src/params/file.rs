//! The `.parm` file: `NAME VALUE` per line, as MAVProxy's `param save` and
//! ArduPilot write it (a comma is accepted as separator, `#` starts a comment).
//!
//! Reading checks every line against the table and names the file and line of
//! anything wrong. Writing is atomic and durable: a temporary file in the same
//! folder, fsync, rename over the old file, fsync of the folder.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::{ParamError, ParamStore};

/// What went wrong with a parameter file.
#[derive(Debug, thiserror::Error)]
pub enum ParamFileError {
    #[error("{path}: {err}")]
    Io { path: PathBuf, err: std::io::Error },
    #[error("{path}:{line}: {what}")]
    Line {
        path: PathBuf,
        line: usize,
        what: String,
    },
    #[error("{path}:{line}: {err}")]
    Value {
        path: PathBuf,
        line: usize,
        err: ParamError,
    },
}

/// Reads `.parm` text as `(name, value)` pairs in file order, naming the
/// file and line of anything that is not `NAME VALUE`. Names are not checked
/// against the table: a file for another vehicle reads as it is.
pub fn parse_pairs<'t>(text: &'t str, path: &Path) -> Result<Vec<ParmLine<'t>>, ParamFileError> {
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut parts = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty());
        let (Some(name), Some(value), None) = (parts.next(), parts.next(), parts.next()) else {
            return Err(ParamFileError::Line {
                path: path.to_path_buf(),
                line: line_no,
                what: format!("expected `NAME VALUE`, found `{line}`"),
            });
        };
        let value: f32 = value.parse().map_err(|_| ParamFileError::Line {
            path: path.to_path_buf(),
            line: line_no,
            what: format!("`{value}` is not a number"),
        })?;
        out.push(ParmLine {
            line: line_no,
            name,
            value,
        });
    }
    Ok(out)
}

/// One `NAME VALUE` line of a `.parm` file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParmLine<'t> {
    /// 1-based line number, for messages.
    pub line: usize,
    pub name: &'t str,
    pub value: f32,
}

/// Parses `.parm` text into `store`. Unknown names are an error, so a typo
/// never silently leaves a parameter at its default.
pub fn parse_into(
    store: &mut ParamStore,
    text: &str,
    path: &Path,
) -> Result<usize, ParamFileError> {
    let lines = parse_pairs(text, path)?;
    for l in &lines {
        store
            .set(l.name, l.value)
            .map_err(|e| ParamFileError::Value {
                path: path.to_path_buf(),
                line: l.line,
                err: e,
            })?;
    }
    Ok(lines.len())
}

/// Loads a file over the defaults. A missing file gives the defaults.
pub fn load(path: &Path) -> Result<ParamStore, ParamFileError> {
    let mut store = ParamStore::default();
    match fs::read_to_string(path) {
        Ok(text) => {
            parse_into(&mut store, &text, path)?;
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => {
            return Err(ParamFileError::Io {
                path: path.to_path_buf(),
                err: e,
            })
        }
    }
    Ok(store)
}

/// The file's text for a store: every parameter, in table order.
pub fn render(store: &ParamStore) -> String {
    render_pairs(
        "rovpilot parameters (NAME VALUE), MAVProxy `param load` reads this",
        store.iter().map(|(def, v)| (def.name, v)),
        16,
    )
}

/// `.parm` text for some `(name, value)` pairs under a `#` comment line,
/// names padded to `name_width` columns (16 lines values up as MAVProxy does).
pub fn render_pairs<'a>(
    comment: &str,
    pairs: impl IntoIterator<Item = (&'a str, f32)>,
    name_width: usize,
) -> String {
    let mut s = format!("# {comment}\n");
    for (name, v) in pairs {
        s.push_str(&format!("{name:<name_width$} {}\n", fmt_value(v)));
    }
    s
}

fn fmt_value(v: f32) -> String {
    if v.fract() == 0.0 && v.abs() < 1e7 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}

/// Writes the store atomically and durably; when this returns Ok, a power cut
/// leaves either the old file or the new one, never a mix.
pub fn save(store: &ParamStore, path: &Path) -> Result<(), ParamFileError> {
    let io = |e| ParamFileError::Io {
        path: path.to_path_buf(),
        err: e,
    };
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    fs::create_dir_all(dir).map_err(io)?;
    let tmp = path.with_extension("parm.tmp");
    {
        let mut f = fs::File::create(&tmp).map_err(io)?;
        f.write_all(render(store).as_bytes()).map_err(io)?;
        f.sync_all().map_err(io)?;
    }
    fs::rename(&tmp, path).map_err(io)?;
    fs::File::open(dir).and_then(|d| d.sync_all()).map_err(io)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_text() {
        let mut s = ParamStore::default();
        s.set("JS_GAIN_DEFAULT", 0.75).unwrap();
        s.set("MOT_1_DIRECTION", -1.0).unwrap();
        let mut back = ParamStore::default();
        parse_into(&mut back, &render(&s), Path::new("x.parm")).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn accepts_mavproxy_and_mission_planner_styles() {
        let mut s = ParamStore::default();
        let n = parse_into(
            &mut s,
            "# saved\nJS_GAIN_DEFAULT       0.25\nMOT_PWM_MIN,1200\n\n",
            Path::new("a.parm"),
        )
        .unwrap();
        assert_eq!(n, 2);
        assert_eq!(s.get("MOT_PWM_MIN"), Some(1200.0));
    }

    #[test]
    fn errors_name_the_file_and_line() {
        let mut s = ParamStore::default();
        let e = parse_into(
            &mut s,
            "MOT_PWM_MIN 1200\nJS_GAIN_DEFAULT abc\n",
            Path::new("p.parm"),
        )
        .unwrap_err();
        assert_eq!(e.to_string(), "p.parm:2: `abc` is not a number");
        let e = parse_into(&mut s, "\nBOGUS 1\n", Path::new("p.parm")).unwrap_err();
        assert_eq!(e.to_string(), "p.parm:2: unknown parameter BOGUS");
        let e = parse_into(&mut s, "MOT_PWM_MIN 99999\n", Path::new("p.parm")).unwrap_err();
        assert!(e
            .to_string()
            .starts_with("p.parm:1: MOT_PWM_MIN: 99999 is outside"));
    }

    #[test]
    fn shipped_defaults_file_matches_the_table() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("params/defaults.parm");
        let text = fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            render(&ParamStore::default()),
            "regenerate with `rovpilot params export params/defaults.parm --params /nonexistent`"
        );
    }

    #[test]
    fn save_then_load() {
        let dir = std::env::temp_dir().join(format!("rovpilot-params-{}", std::process::id()));
        let path = dir.join("t.parm");
        let mut s = ParamStore::default();
        s.set("MOT_PWM_MAX", 1800.0).unwrap();
        save(&s, &path).unwrap();
        assert_eq!(load(&path).unwrap(), s);
        fs::remove_dir_all(dir).ok();
    }
}
