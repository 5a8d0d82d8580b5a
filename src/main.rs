//! The `rovpilot` binary: parses the command line, sets up logging, and hands
//! each subcommand to the library (see `src/cli/`). Errors end here, as one
//! line naming what went wrong.

mod cli;

use std::io::IsTerminal;

use cli::args::Cmd;
use cli::{autotune, commands, design, ident, plots};

fn main() -> std::process::ExitCode {
    match real_main() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rovpilot: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn real_main() -> anyhow::Result<()> {
    // The command line, with the config file's settings under it (`run`).
    let (cli, config) = cli::config::parse_cli(std::env::args_os().collect())?;
    let filter = cli.log_filter();
    // Lines go to stderr from a thread of their own (started here, before
    // any thread's priority is raised), so that writing the log never
    // waits on the control loop's thread; the guard writes out what is
    // left when main returns.
    let (log_writer, _log_guard) = tracing_appender::non_blocking(std::io::stderr());
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_new(&filter)
                .map_err(|e| anyhow::anyhow!("--log-level {filter}: {e}"))?,
        )
        .with_writer(log_writer)
        // Colour codes only for a person at a terminal, not in log files.
        .with_ansi(std::io::stderr().is_terminal())
        .init();
    // Tools that print and exit die quietly on a closed pipe (`| head`), as
    // Unix tools do; the daemon and a board process keep ignoring SIGPIPE so
    // a vanished TCP peer is an error, not the end of the process.
    let prints_and_exits = match &cli.cmd {
        Cmd::Run(_) => false,
        Cmd::Sitl(a) => a.scenario.is_some(),
        _ => true,
    };
    if prints_and_exits {
        // SAFETY: setting a signal's disposition to the default before any
        // other thread exists.
        unsafe {
            let _ = nix::sys::signal::signal(
                nix::sys::signal::Signal::SIGPIPE,
                nix::sys::signal::SigHandler::SigDfl,
            );
        }
    }
    match cli.cmd {
        Cmd::Run(a) => commands::run(a, config),
        Cmd::Sitl(a) => commands::sitl(a),
        Cmd::Analyze(a) => design::analyze(a),
        Cmd::Tune(a) => design::tune(a),
        Cmd::Plot(a) => plots::plot(a),
        Cmd::Experiment(a) => ident::experiment(a),
        Cmd::Identify(a) => ident::identify(a),
        Cmd::Autotune(a) => autotune::autotune(a),
        Cmd::Calibrate { cmd } => cli::calibrate::calibrate(cmd),
        Cmd::Params { cmd } => commands::params(cmd),
        Cmd::Config { cmd } => cli::config_cmd::config(cmd),
    }
}
