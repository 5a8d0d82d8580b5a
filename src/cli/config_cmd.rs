//! `rovpilot config`: a complete commented example file, generated from
//! `run`'s own options (so it lists every key, always), and the check of a
//! file, saying what it sets and where the state goes (binary only).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

use super::args::{Cmd, ConfigCmd};
use super::config::{self, Found};

/// Example values of the options that have no default.
const EXAMPLES: &[(&str, &str)] = &[
    (
        "gcs",
        r#"["udpout:127.0.0.1:14550", "tcpin:127.0.0.1:5760"]"#,
    ),
    ("signing_key", r#""signing.key""#),
    ("board", r#""serial:/dev/rovboard:115200""#),
    ("data_dir", r#""/var/lib/rovpilot""#),
    ("params", r#""/var/lib/rovpilot/rovpilot.parm""#),
    ("status", r#""/run/rovpilot/status.json""#),
    ("web", r#""127.0.0.1:6040""#),
    ("thruster_lag", r#""on""#),
    ("quadratic_drag", "0.05"),
    ("speed", r#""1""#),
    ("sitl_reverse", "[]"),
    ("web_origins", r#"["http://192.168.2.1:8080"]"#),
    ("web_hosts", r#"["topside.local"]"#),
];

pub fn config(cmd: ConfigCmd) -> anyhow::Result<()> {
    match cmd {
        ConfigCmd::Example => print!("{}", example()),
        ConfigCmd::Check { file } => check(file.as_deref())?,
    }
    Ok(())
}

/// The example file: every key of `run`, commented out, at its default
/// (or an example value, said so), with its help text.
pub fn example() -> String {
    let run = config::run_command();
    let mut out = String::from(
        "# rovpilot's config file: every option of `rovpilot run`, as `key = value`.\n\
         # Read from --config FILE, else the first of ./rovpilot.toml,\n\
         # $XDG_CONFIG_HOME/rovpilot/rovpilot.toml (~/.config/rovpilot/) and\n\
         # /etc/rovpilot/rovpilot.toml. A flag on the command line wins over its key.\n\
         # Relative paths are taken from this file's folder.\n\
         # Check a file with `rovpilot config check FILE`.\n",
    );
    for arg in run.get_arguments() {
        let key = arg.get_id().as_str();
        if !config::keys(&run).iter().any(|k| k == key) {
            continue;
        }
        out.push('\n');
        let help = arg
            .get_long_help()
            .or(arg.get_help())
            .map(|h| h.to_string())
            .unwrap_or_default();
        for line in wrap(&help, 76) {
            out.push_str(&format!("# {line}\n"));
        }
        let possible: Vec<String> = arg
            .get_possible_values()
            .iter()
            .map(|v| v.get_name().to_string())
            .collect();
        if !possible.is_empty() && !matches!(arg.get_action(), clap::ArgAction::SetTrue) {
            out.push_str(&format!("# One of: {}.\n", possible.join(", ")));
        }
        let defaults: Vec<String> = arg
            .get_default_values()
            .iter()
            .map(|v| toml_value(&v.to_string_lossy()))
            .collect();
        let value = match (arg.get_action(), defaults.as_slice()) {
            (clap::ArgAction::SetTrue, _) => "false".to_string(),
            (_, [one]) => one.clone(),
            _ => match EXAMPLES.iter().find(|(k, _)| *k == key) {
                Some((_, v)) => {
                    out.push_str("# (no default; an example:)\n");
                    v.to_string()
                }
                None => format!(
                    "\"{}\"",
                    arg.get_value_names()
                        .map_or("VALUE".into(), |n| n.join(" "))
                ),
            },
        };
        out.push_str(&format!("#{key} = {value}\n"));
    }
    out
}

/// A default as TOML: a number or a boolean bare, anything else quoted.
fn toml_value(s: &str) -> String {
    if s.parse::<f64>().is_ok() || matches!(s, "true" | "false") {
        s.to_string()
    } else {
        format!("{s:?}")
    }
}

fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    for para in text.split('\n') {
        let mut line = String::new();
        for word in para.split_whitespace() {
            if !line.is_empty() && line.len() + 1 + word.len() > width {
                lines.push(std::mem::take(&mut line));
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
        lines.push(line);
    }
    lines
}

/// `config check`: the file's settings, and where the daemon would keep its state.
fn check(file: Option<&Path>) -> anyhow::Result<()> {
    let found = config::find(file, false);
    let Some(path) = found.path() else {
        println!("{}: `run` starts on its defaults", found.describe());
        return report(&Found::Off);
    };
    let settings = config::load(path)?;
    println!(
        "{}: {} key(s), all accepted",
        path.display(),
        settings.len()
    );
    for s in &settings {
        println!("  line {:>3}: {}", s.line, s.key);
    }
    report(&found)
}

/// Where `run` with this config (and no flags) keeps its state.
fn report(found: &Found) -> anyhow::Result<()> {
    let a = run_args(found)?;
    let cfg = super::commands::run_config(&a)?;
    println!("parameters: {}", cfg.params_path.display());
    match &cfg.log_dir {
        Some(d) => println!("logs:       {}", d.display()),
        None => println!("logs:       off"),
    }
    Ok(())
}

/// `run`'s arguments with `found`'s settings and no flags.
fn run_args(found: &Found) -> anyhow::Result<super::args::RunArgs> {
    let mut argv = vec!["rovpilot".into(), "run".into()];
    match found.path() {
        Some(p) => {
            argv.push("--config".into());
            argv.push(p.as_os_str().to_owned());
        }
        None => argv.push("--no-config".into()),
    }
    let (cli, _) = config::parse_cli(argv)?;
    match cli.cmd {
        Cmd::Run(a) => Ok(a),
        _ => bail!("not a run command line"),
    }
}

/// The parameter file `run` would use from this folder: the config's, or
/// the data folder's.
pub fn run_params_path() -> anyhow::Result<PathBuf> {
    let found = config::find(None, false);
    let a = run_args(&found)?;
    Ok(super::commands::run_config(&a)
        .context("finding the parameter file (give --params)")?
        .params_path)
}
