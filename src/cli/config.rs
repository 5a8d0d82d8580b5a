//! The config file (binary only): `rovpilot run`'s options as TOML, found by
//! a fixed lookup, checked key by key before the daemon starts, and merged
//! under the command line (a flag given there wins).
//!
//! In: the process's arguments, the environment (`XDG_CONFIG_HOME`,
//! `HOME`), the file. Out: the parsed [`Cli`], with a note of which file was
//! read, or an error naming the file, the line, the key and what it accepts.
//!
//! Each key is a `run` flag's long name with `_` for `-` (`log_max_mb` is
//! `--log-max-mb`), so every option can be set there and a new flag is a new
//! key with nothing to add here. A value is given to clap exactly as the
//! flag's would be, with the same parser: the file and the command line
//! accept the same values and refuse them with the same reasons. Relative
//! paths are relative to the file's folder.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use clap::parser::ValueSource;
use clap::{ArgAction, CommandFactory, FromArgMatches, ValueHint};

use super::args::{Cli, Cmd, RunArgs};
use super::dirs;

/// Why a config file was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{path}: {err}")]
    Read { path: PathBuf, err: std::io::Error },
    #[error("{path}:{line}: {msg}")]
    At {
        path: PathBuf,
        line: usize,
        msg: String,
    },
    #[error("{path}: {msg}")]
    File { path: PathBuf, msg: String },
}

/// Arguments no file sets: they choose the file, or are clap's own.
const NOT_KEYS: &[&str] = &["config", "no_config", "help", "version", "verbose"];

/// Where a config file was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Found {
    /// `--config FILE`.
    Named(PathBuf),
    /// The first of the lookup that exists.
    Lookup(PathBuf),
    /// None of the lookup exists.
    None(Vec<PathBuf>),
    /// `--no-config`.
    Off,
}

impl Found {
    pub fn path(&self) -> Option<&Path> {
        match self {
            Found::Named(p) | Found::Lookup(p) => Some(p),
            _ => None,
        }
    }

    /// What the daemon logs at start.
    pub fn describe(&self) -> String {
        match self {
            Found::Named(p) | Found::Lookup(p) => format!("config from {}", p.display()),
            Found::Off => "no config file (--no-config)".into(),
            Found::None(looked) => format!(
                "no config file (looked for {})",
                looked
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// The lookup, in order: `./rovpilot.toml`, the user's config folder,
/// `/etc/rovpilot/`.
pub fn lookup() -> Vec<PathBuf> {
    let mut out = vec![PathBuf::from("./rovpilot.toml")];
    if let Some(d) = dirs::config_home() {
        out.push(d.join("rovpilot").join("rovpilot.toml"));
    }
    out.push(PathBuf::from("/etc/rovpilot/rovpilot.toml"));
    out
}

/// Which file `run` reads, given its `--config` and `--no-config`.
pub fn find(named: Option<&Path>, off: bool) -> Found {
    if off {
        return Found::Off;
    }
    if let Some(p) = named {
        return Found::Named(p.to_path_buf());
    }
    let looked = lookup();
    match looked.iter().find(|p| p.is_file()) {
        Some(p) => Found::Lookup(p.clone()),
        None => Found::None(looked),
    }
}

/// One key of the file, as the flag's arguments.
#[derive(Debug, Clone)]
pub struct Setting {
    pub key: String,
    pub line: usize,
    /// Its arg id in clap (the key itself).
    pub id: String,
    /// `--flag=value`, once per value.
    pub args: Vec<OsString>,
}

/// Parses the command line, with the config file's settings under it.
pub fn parse_cli(argv: Vec<OsString>) -> Result<(Cli, Option<Found>), ConfigError> {
    let matches = Cli::command().get_matches_from(argv.clone());
    let Some(run) = matches.subcommand_matches("run") else {
        let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
        return Ok((cli, None));
    };
    let found = find(
        run.get_one::<PathBuf>("config").map(PathBuf::as_path),
        run.get_flag("no_config"),
    );
    let Some(path) = found.path() else {
        let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
        return Ok((cli, Some(found)));
    };
    let settings = load(path)?;
    // A flag on the command line wins over the file's key (and over the
    // key it conflicts with: `--sitl` there drops the file's `board`).
    let on_line = |id: &str| run.value_source(id) == Some(ValueSource::CommandLine);
    let mut full = argv;
    for s in &settings {
        let beaten = on_line(&s.id)
            || (s.id == "board" && on_line("sitl"))
            || (s.id == "sitl" && on_line("board"));
        if !beaten {
            full.extend(s.args.iter().cloned());
        }
    }
    let matches = Cli::command()
        .try_get_matches_from(full)
        .map_err(|e| file_error(path, &e))?;
    let cli = Cli::from_arg_matches(&matches).map_err(|e| file_error(path, &e))?;
    Ok((cli, Some(found)))
}

/// Reads and checks a config file: every key known, every value accepted
/// by its flag's parser and the daemon's own checks.
pub fn load(path: &Path) -> Result<Vec<Setting>, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|err| ConfigError::Read {
        path: path.to_path_buf(),
        err,
    })?;
    let base = path.parent().unwrap_or(Path::new(""));
    let settings = settings(&text, base).map_err(|(line, msg)| ConfigError::At {
        path: path.to_path_buf(),
        line,
        msg,
    })?;
    if check_together(&settings).is_ok() {
        return Ok(settings);
    }
    // The first key that fails with those above it: a value is refused at
    // its own line, a key that contradicts an earlier one at the later one's.
    for i in 0..settings.len() {
        check_together(&settings[..=i]).map_err(|msg| ConfigError::At {
            path: path.to_path_buf(),
            line: settings[i].line,
            msg: format!("{}: {msg}", settings[i].key),
        })?;
    }
    Ok(settings)
}

/// The keys of `text` as flags (pure but for clap's tables); `base` is the
/// folder relative paths are taken from. Errors are `(line, message)`.
pub fn settings(text: &str, base: &Path) -> Result<Vec<Setting>, (usize, String)> {
    let spans = toml::de::DeTable::parse(text).map_err(|e| {
        let line = e.span().map_or(1, |s| line_of(text, s.start));
        (line, e.message().trim().to_string())
    })?;
    let values: toml::Table = toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(1, |s| line_of(text, s.start));
        (line, e.message().trim().to_string())
    })?;
    let run = run_command();
    let mut out = Vec::new();
    for (key, _) in spans.get_ref().iter() {
        let name = key.get_ref().to_string();
        let line = line_of(text, key.span().start);
        let arg = run
            .get_arguments()
            .find(|a| a.get_id().as_str() == name && !NOT_KEYS.contains(&name.as_str()))
            .ok_or_else(|| (line, unknown_key(&name, &run)))?;
        let Some(value) = values.get(&name) else {
            continue;
        };
        let args = flag_args(arg, value, base).map_err(|m| (line, format!("{name}: {m}")))?;
        out.push(Setting {
            key: name.clone(),
            line,
            id: name,
            args,
        });
    }
    out.sort_by_key(|s| s.line);
    Ok(out)
}

/// `run`'s command with the global flags (`--log-level`) in it.
pub fn run_command() -> clap::Command {
    let mut cli = Cli::command();
    cli.build();
    cli.find_subcommand("run").cloned().unwrap_or_default()
}

/// The keys a file may hold, in the order `run --help` lists them.
pub fn keys(run: &clap::Command) -> Vec<String> {
    run.get_arguments()
        .map(|a| a.get_id().to_string())
        .filter(|k| !NOT_KEYS.contains(&k.as_str()))
        .collect()
}

fn unknown_key(name: &str, run: &clap::Command) -> String {
    let keys = keys(run);
    let near = keys
        .iter()
        .map(|k| (edit_distance(k, name), k))
        .filter(|(d, _)| *d <= 2)
        .min();
    let hint = near.map_or(String::new(), |(_, k)| format!(" (did you mean {k:?}?)"));
    format!(
        "unknown key {name:?}{hint}; the keys are the `run` options: {}",
        keys.join(", ")
    )
}

/// The flag's arguments for a TOML value, by the flag's kind.
fn flag_args(arg: &clap::Arg, value: &toml::Value, base: &Path) -> Result<Vec<OsString>, String> {
    let long = arg.get_long().unwrap_or_default();
    let one = |v: &toml::Value| -> Result<OsString, String> {
        let text = match v {
            toml::Value::String(s) => s.clone(),
            toml::Value::Integer(i) => i.to_string(),
            toml::Value::Float(f) => f.to_string(),
            toml::Value::Boolean(b) => b.to_string(),
            _ => return Err(format!("expected a string or a number, got {}", kind(v))),
        };
        let text = relative_to(arg, &text, base);
        Ok(OsString::from(format!("--{long}={text}")))
    };
    match arg.get_action() {
        ArgAction::SetTrue => match value {
            toml::Value::Boolean(true) => Ok(vec![OsString::from(format!("--{long}"))]),
            toml::Value::Boolean(false) => Ok(Vec::new()),
            v => Err(format!("expected true or false, got {}", kind(v))),
        },
        ArgAction::Append => match value {
            toml::Value::Array(items) => items.iter().map(one).collect(),
            v => Ok(vec![one(v)?]),
        },
        _ => match value {
            toml::Value::Array(_) => Err("takes one value, not a list".into()),
            v => Ok(vec![one(v)?]),
        },
    }
}

/// A path value taken from the file's folder, as written relative to it;
/// `on`/`off` of `log` and absolute paths as they are.
fn relative_to(arg: &clap::Arg, text: &str, base: &Path) -> String {
    let is_path = matches!(
        arg.get_value_hint(),
        ValueHint::FilePath | ValueHint::DirPath
    );
    if !is_path || matches!(text, "on" | "off") || Path::new(text).is_absolute() {
        return text.to_string();
    }
    if base.as_os_str().is_empty() {
        return text.to_string();
    }
    base.join(text).display().to_string()
}

fn kind(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "a list",
        toml::Value::Table(_) => "a table",
    }
}

/// Settings on an otherwise default command line: clap's parsers, then the
/// checks `run` makes before it starts.
fn check_together(settings: &[Setting]) -> Result<(), String> {
    let mut argv = vec![OsString::from("rovpilot"), OsString::from("run")];
    argv.extend(settings.iter().flat_map(|s| s.args.iter().cloned()));
    let m = Cli::command()
        .try_get_matches_from(argv)
        .map_err(|e| clap_reason(&e))?;
    let cli = Cli::from_arg_matches(&m).map_err(|e| clap_reason(&e))?;
    let Cmd::Run(a) = cli.cmd else {
        return Ok(());
    };
    check_run(&a).map_err(|e| format!("{e:#}"))
}

/// What `run` checks of its arguments before it starts (the same code),
/// and the simulated board's settings even when the board is a real one.
pub fn check_run(a: &RunArgs) -> anyhow::Result<()> {
    a.sim.board_config()?;
    super::commands::run_config(a).map(drop)
}

/// clap's error as one line: its first, without `error: `.
fn clap_reason(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let mut lines = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("Usage:") && !l.starts_with("For more"));
    let first = lines
        .next()
        .unwrap_or("invalid")
        .trim_start_matches("error: ");
    // clap puts the accepted values on a line of their own.
    let rest: Vec<&str> = lines.filter(|l| l.starts_with('[')).collect();
    if rest.is_empty() {
        first.to_string()
    } else {
        format!("{first} {}", rest.join(" "))
    }
}

fn file_error(path: &Path, e: &clap::Error) -> ConfigError {
    ConfigError::File {
        path: path.to_path_buf(),
        msg: clap_reason(e),
    }
}

/// The 1-based line of byte `offset` in `text`.
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Levenshtein distance, for "did you mean".
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_distances() {
        assert_eq!(line_of("a\nb\nc", 0), 1);
        assert_eq!(line_of("a\nb\nc", 2), 2);
        assert_eq!(line_of("a\nb\nc", 99), 3);
        assert_eq!(edit_distance("plant", "plnat"), 2);
        assert_eq!(edit_distance("gcs", "gcs"), 0);
    }

    #[test]
    fn every_run_option_is_a_key_and_values_become_flags() {
        let run = run_command();
        let keys = keys(&run);
        for k in [
            "board",
            "gcs",
            "web",
            "log",
            "log_max_mb",
            "data_dir",
            "log_level",
            "plant",
        ] {
            assert!(keys.iter().any(|x| x == k), "{k} missing from {keys:?}");
        }
        assert!(!keys.iter().any(|x| x == "config" || x == "help"));
        let s = settings(
            "gcs = [\"udpin:0.0.0.0:14550\", \"tcpin:127.0.0.1:5760\"]\nsitl = true\nparams = \"p.parm\"\nlog = \"off\"\ngyro_bias = -0.01\n",
            Path::new("/etc/rovpilot"),
        )
        .unwrap();
        let flat: Vec<String> = s
            .iter()
            .flat_map(|s| s.args.iter().map(|a| a.to_string_lossy().into_owned()))
            .collect();
        assert_eq!(
            flat,
            [
                "--gcs=udpin:0.0.0.0:14550",
                "--gcs=tcpin:127.0.0.1:5760",
                "--sitl",
                "--params=/etc/rovpilot/p.parm",
                "--log=off",
                "--gyro-bias=-0.01"
            ]
        );
    }

    #[test]
    fn wrong_kinds_are_refused_at_their_line() {
        let base = Path::new("");
        let err = |t: &str| settings(t, base).unwrap_err();
        assert_eq!(err("\nsitl = 1\n").0, 2);
        assert!(err("sitl = 1").1.contains("expected true or false"));
        assert!(err("board = [\"a\"]").1.contains("takes one value"));
        assert!(err("[web]\nport = 1")
            .1
            .contains("web: expected a string or a number, got a table"));
        assert!(err("[sim]\nplant = \"tf\"")
            .1
            .contains("unknown key \"sim\""));
        assert!(err("web = { addr = \"x\" }").1.contains("got a table"));
    }
}
