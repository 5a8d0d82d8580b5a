//! What each subcommand does (binary only): start the daemon (stopped
//! cleanly by SIGTERM or Ctrl-C, at once by a second one) or the simulated
//! board, play a scenario, analyse gains, edit parameter files. Errors
//! become `anyhow` here, at the binary's edge.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context};

use super::args::{ListFormat, ParamsCmd, RunArgs, SitlArgs, PARAMS_FILE};
use super::config::Found;
use super::dirs;
use rovpilot::daemon::{self, BoardSpec, RunConfig};
use rovpilot::endpoint::EndpointSpec;
use rovpilot::params::file as param_file;
use rovpilot::recorder::LogPolicy;
use rovpilot::sitl::board::{BoardConfig, SitlBoard};
use rovpilot::sitl::Pace;
use rovpilot::web::guard::Access;
use rovpilot::web::WebConfig;

/// One thread runs every task: the daemon's work per frame is small, and
/// keeping the hub, the endpoints and the control loop on one thread avoids
/// cross-thread wake-ups on the IMU-to-thruster path. Parameter writes have a
/// thread of their own.
fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")
}

/// The daemon's settings from `run`'s arguments: every check `run` makes
/// before it starts (the config file's keys are checked with it too).
pub fn run_config(a: &RunArgs) -> anyhow::Result<RunConfig> {
    let board = match (a.sitl, a.board.as_deref()) {
        (true, _) | (false, Some("sitl")) => BoardSpec::Sitl(
            Box::new(a.sim.board_config()?),
            a.sim.speed.unwrap_or(Pace::Times(1.0)),
        ),
        (false, Some(url)) => {
            BoardSpec::Endpoint(url.parse().with_context(|| "--board".to_string())?)
        }
        (false, None) => BoardSpec::None,
    };
    let web = match a.web.as_deref() {
        None => Some(WebConfig::default_loopback()),
        Some(s) => WebConfig::parse(s)?,
    }
    .map(|w| -> anyhow::Result<WebConfig> {
        Ok(WebConfig {
            insecure: a.web_insecure,
            access: Access::new(&a.web_origins, &a.web_hosts).map_err(anyhow::Error::msg)?,
            ..w
        })
    })
    .transpose()?;
    let data_dir = || {
        a.data_dir.clone().or_else(dirs::data_dir).context(
            "no data folder: HOME and XDG_DATA_HOME are unset; give --data-dir (data_dir in the config)",
        )
    };
    let params_path = match &a.params {
        Some(p) => p.clone(),
        None => data_dir()?.join(PARAMS_FILE),
    };
    let log_dir = match a.log.as_str() {
        "off" => None,
        "on" => Some(data_dir()?.join("logs")),
        "" => bail!("--log: expected on, off or a folder"),
        dir => Some(PathBuf::from(dir)),
    };
    Ok(RunConfig {
        gcs: if a.gcs.is_empty() {
            daemon::default_gcs()
        } else {
            a.gcs.clone()
        },
        board,
        params_path,
        log_dir,
        log_policy: LogPolicy {
            per_arming: true,
            max_bytes: a.log_max_mb.saturating_mul(1_000_000),
            keep_days: a.log_keep_days,
        },
        status_path: a.status.clone(),
        // At least 1: its parser takes nothing less.
        stats_interval: Duration::from_secs(a.stats_interval),
        signing_key: a.signing_key.clone(),
        web,
    })
}

/// `rovpilot run`: the daemon, until SIGTERM or SIGINT; `config` says which
/// config file its settings came from.
pub fn run(a: RunArgs, config: Option<Found>) -> anyhow::Result<()> {
    if let Some(found) = &config {
        tracing::info!("{}", found.describe());
    }
    let cfg = run_config(&a)?;
    // The hub, the board's link and the built-in board run on this thread
    // (the runtime is current-thread), the web server and the writers on
    // threads of their own.
    let faster = matches!(&cfg.board, BoardSpec::Sitl(_, pace) if *pace != Pace::Times(1.0));
    raise_priority(if faster { 0 } else { a.rt_priority }, faster);
    runtime()?.block_on(async {
        let signals = Signals::new().context("listening for SIGTERM and SIGINT")?;
        // The hub polls its shutdown future on every turn of its loop: a
        // oneshot costs less to poll than the two signal streams.
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        tokio::spawn(async move {
            signals.first().await;
            let _ = stop_tx.send(());
        });
        daemon::run(cfg, async {
            let _ = stop_rx.await;
        })
        .await
        .map_err(anyhow::Error::from)
    })
}

/// Raises this thread ([`rovpilot::realtime`]) and says what it got.
fn raise_priority(rt_priority: u8, faster_than_real_time: bool) {
    use rovpilot::realtime::{raise, Priority};
    match raise(rt_priority) {
        Priority::Normal(_) if faster_than_real_time => tracing::info!(
            "control loop at the normal priority: the simulation runs faster than real time"
        ),
        p @ Priority::Normal(_) if rt_priority > 0 => tracing::warn!("control loop at {p}"),
        p => tracing::info!("control loop at {p}"),
    }
}

/// Exit status after a second signal cut the clean stop short (128 + SIGINT,
/// as a shell reports an interrupted command).
const EXIT_SECOND_SIGNAL: i32 = 130;

/// SIGTERM and SIGINT (Ctrl-C), listened for from start-up on so that none
/// is missed.
struct Signals {
    term: tokio::signal::unix::Signal,
    int: tokio::signal::unix::Signal,
}

impl Signals {
    fn new() -> std::io::Result<Signals> {
        use tokio::signal::unix::{signal, SignalKind};
        Ok(Signals {
            term: signal(SignalKind::terminate())?,
            int: signal(SignalKind::interrupt())?,
        })
    }

    /// The next SIGTERM or SIGINT, by name.
    async fn next(&mut self) -> &'static str {
        tokio::select! {
            _ = self.term.recv() => "SIGTERM",
            _ = self.int.recv() => "SIGINT",
        }
    }

    /// Completes on the first signal, which starts the daemon's clean stop;
    /// from then on a second signal ends the process at once.
    async fn first(mut self) {
        let name = self.next().await;
        tracing::info!("{name}: stopping cleanly (a second signal exits at once)");
        tokio::spawn(async move {
            let name = self.next().await;
            // Written here, not through the log's thread: the exit below
            // does not wait for that thread.
            eprintln!("rovpilot: {name} again: exiting now");
            std::process::exit(EXIT_SECOND_SIGNAL);
        });
    }
}

fn scenario(a: &SitlArgs, file: &std::path::Path) -> anyhow::Result<()> {
    use rovpilot::scenario::{run, Scenario};
    let scn = Scenario::load(file)?;
    let speed = match a.sim.speed {
        None | Some(Pace::LockStep) => None,
        Some(Pace::Times(x)) => Some(x),
    };
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("logs").join(format!("scenario-{name}")));
    let link: run::BoardLink = match a.link.as_deref() {
        None => run::BoardLink::default(),
        Some(l) => l.parse()?,
    };
    // On a terminal only (indicatif draws nothing otherwise).
    let bar = indicatif::ProgressBar::new(scn.duration_s.ceil() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} {bar:30} {pos}/{len} simulated s {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(name.clone());
    let shown = bar.clone();
    let progress = run::Progress::new(move |_, done, _| shown.set_position(done as u64));
    let out = run::run(
        &scn,
        &dir,
        run::RunOptions {
            speed,
            link,
            progress,
        },
    );
    bar.finish_and_clear();
    let out = out?;
    if a.report || !a.check {
        if a.json {
            println!("{}", serde_json::to_string(&out.report)?);
        } else {
            print!("{}", out.report.text());
            println!("recorded in {}", out.dir.display());
        }
    }
    if let Some(j) = &a.junit {
        std::fs::write(j, out.report.junit(&name)).with_context(|| j.display().to_string())?;
    }
    if a.check && !out.report.failures.is_empty() {
        let names: Vec<String> = out
            .report
            .failures
            .iter()
            .map(|f| match &f.reason {
                Some(r) => format!("{}: {r}", f.limit),
                None if f.step == 0 => format!("{} = {:.4} (needs {})", f.metric, f.value, f.limit),
                None => format!(
                    "step {}: {} = {:.4} (needs {})",
                    f.step, f.metric, f.value, f.limit
                ),
            })
            .collect();
        bail!("{} check(s) failed: {}", names.len(), names.join("; "));
    }
    Ok(())
}

pub fn sitl(a: SitlArgs) -> anyhow::Result<()> {
    if let Some(file) = a.scenario.clone() {
        return scenario(&a, &file);
    }
    let board = SitlBoard::new(a.sim.board_config()?)?;
    let pace = a.sim.speed.unwrap_or(Pace::Times(1.0));
    if pace == Pace::LockStep {
        bail!(
            "--speed max (lock-step) needs the daemon in the same process: \
             use `run --sitl --speed max` or `sitl --scenario`; here give N times real time"
        );
    }
    let link = a.link.as_deref().unwrap_or("pty");
    let faster = pace != Pace::Times(1.0);
    raise_priority(if faster { 0 } else { a.rt_priority }, faster);
    if let Some(elf) = &a.firmware {
        return firmware(
            elf,
            a.outputs,
            a.firmware_uart,
            a.sim.board_config()?,
            a.sim.depth_sensor,
            pace,
            link,
        );
    }
    runtime()?.block_on(async {
        if link == "pty" || link.starts_with("pty:") {
            let path = link.strip_prefix("pty:").map(PathBuf::from);
            tokio::select! {
                r = rovpilot::sitl::run_pty(board, path, pace) => r.map_err(anyhow::Error::from),
                _ = tokio::signal::ctrl_c() => Ok(()),
            }
        } else {
            let spec: EndpointSpec = link.parse().context("--link")?;
            tokio::select! {
                r = rovpilot::sitl::run_over_endpoint(board, spec, pace) => r.map_err(anyhow::Error::from),
                _ = tokio::signal::ctrl_c() => Ok(()),
            }
        }
    })
}

/// `rovpilot sitl --firmware ELF` in a build without the emulator.
#[cfg(not(feature = "emulator"))]
fn firmware(
    _elf: &std::path::Path,
    _outputs: super::args::OutputsArg,
    _uart: u8,
    _board: BoardConfig,
    _depth: super::args::DepthSensorArg,
    _pace: Pace,
    _link: &str,
) -> anyhow::Result<()> {
    bail!(
        "this rovpilot was built without the AVR emulator: `--firmware` needs the `emulator` \
         feature (its build needs libclang and libelf: scripts/setup-system.sh installs them); \
         build it with `cargo run --release --features emulator -- sitl --firmware ...`"
    )
}

/// `rovpilot sitl --firmware ELF`: the real firmware on a pty, in real time.
#[cfg(feature = "emulator")]
fn firmware(
    elf: &std::path::Path,
    outputs: super::args::OutputsArg,
    uart: u8,
    board: BoardConfig,
    depth: super::args::DepthSensorArg,
    pace: Pace,
    link: &str,
) -> anyhow::Result<()> {
    use super::args::{DepthSensorArg, OutputsArg};
    use rovpilot::sitl::firmware::{run_pty, FirmwareBoard, FirmwareConfig, OutputKind, Pacing};
    let Pace::Times(speed) = pace else {
        bail!("--firmware runs in real time or N times it (--speed N)");
    };
    if link != "pty" && !link.starts_with("pty:") {
        bail!("--firmware needs --link pty or pty:PATH (the board's serial line)");
    }
    let mut cfg = FirmwareConfig::new(elf, board);
    cfg.outputs = match outputs {
        OutputsArg::Hbridge => OutputKind::HBridge,
        OutputsArg::Pwmdir => OutputKind::PwmDir,
        OutputsArg::Esc => OutputKind::Esc,
    };
    cfg.link_uart = char::from(b'0' + uart);
    if depth == DepthSensorArg::Bar02 {
        cfg.depth_variant = rovpilot::sitl::ms5837::conversion::Variant::Ba02;
    }
    let b = FirmwareBoard::new(&cfg)?;
    let path = link.strip_prefix("pty:").map(PathBuf::from);
    let pacing = Pacing {
        speed,
        ..Pacing::default()
    };
    run_pty(b, path, pacing, None, false)?;
    Ok(())
}

pub fn params(cmd: ParamsCmd) -> anyhow::Result<()> {
    // The file `run` would use (its config's, or the data folder's).
    let file_of = |p: Option<PathBuf>| match p {
        Some(p) => Ok(p),
        None => super::config_cmd::run_params_path(),
    };
    match cmd {
        ParamsCmd::List { params, format } => {
            let params = file_of(params)?;
            let store = param_file::load(&params)?;
            if format == ListFormat::Markdown {
                println!("| name | value | range | units | description |");
                println!("| --- | --- | --- | --- | --- |");
            }
            for (d, v) in store.iter() {
                match format {
                    ListFormat::Markdown => println!(
                        "| `{}` | {} | {} .. {} | {} | {} |",
                        d.name,
                        v,
                        d.min,
                        d.max,
                        d.units,
                        d.description.replace('|', "\\|")
                    ),
                    ListFormat::Text => println!(
                        "{:<16} {:>10} {:>18} {:<10} {}",
                        d.name,
                        v,
                        format!("{} .. {}", d.min, d.max),
                        d.units,
                        d.description
                    ),
                }
            }
        }
        ParamsCmd::Reference => print!("{}", rovpilot::params::reference::reference_markdown()),
        ParamsCmd::Export { file, params } => {
            let params = file_of(params)?;
            let store = param_file::load(&params)?;
            param_file::save(&store, &file)?;
            println!("wrote {} parameters to {}", store.len(), file.display());
        }
        ParamsCmd::Import { file, params } => {
            let params = file_of(params)?;
            let mut store = param_file::load(&params)?;
            let text =
                std::fs::read_to_string(&file).with_context(|| file.display().to_string())?;
            let mut incoming = store.clone();
            let n = param_file::parse_into(&mut incoming, &text, &file)?;
            let changed = store
                .iter()
                .zip(incoming.iter())
                .filter(|(a, b)| a.1.to_bits() != b.1.to_bits())
                .count();
            store = incoming;
            param_file::save(&store, &params)?;
            println!(
                "imported {n} values from {} ({changed} changed) into {}",
                file.display(),
                params.display()
            );
        }
    }
    Ok(())
}
