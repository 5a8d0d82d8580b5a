//! The `rovpilot` binary: parses the command line, sets up logging, and calls
//! into the library. Errors end here, as one line naming what went wrong.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context};
use clap::{Args, Parser, Subcommand};

use rovpilot::daemon::{self, BoardSpec, RunConfig};
use rovpilot::endpoint::EndpointSpec;
use rovpilot::params::file as param_file;
use rovpilot::sitl::board::{BoardConfig, SitlBoard};
use rovpilot::sitl::models::{Model, Physical, PlantSpec};

/// Default home of the parameter file, relative to the working directory.
const DEFAULT_PARAMS: &str = "params/rovpilot.parm";

#[derive(Parser)]
#[command(
    name = "rovpilot",
    version,
    about = "Topside MAVLink autopilot for small tethered ROVs (ArduSub-compatible)"
)]
struct Cli {
    /// Log filter (tracing's RUST_LOG syntax), e.g. `info` or `rovpilot=debug`.
    #[arg(long, global = true, default_value = "info")]
    log_level: String,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run the daemon: route MAVLink between the board and ground stations and
    /// present the vehicle as an ArduSub submarine.
    Run(RunArgs),
    /// Run the simulated board as its own process, on a pseudo-terminal or an endpoint.
    Sitl(SitlArgs),
    /// Simulate a heading step through a plant with given PI gains and print its figures.
    Analyze(AnalyzeArgs),
    /// Read or write the parameter file offline.
    Params {
        #[command(subcommand)]
        cmd: ParamsCmd,
    },
}

#[derive(Args)]
struct RunArgs {
    /// Ground-station endpoint (repeatable). Default: udpout:127.0.0.1:14550 and tcpin:127.0.0.1:5760.
    #[arg(long = "gcs", value_name = "URL")]
    gcs: Vec<EndpointSpec>,
    /// Board endpoint (serial:/dev/ttyUSB0:115200, udpin:..., ...), or `sitl` for the built-in one.
    #[arg(long, value_name = "URL", conflicts_with = "sitl")]
    board: Option<String>,
    /// Use the built-in simulated board (same as --board sitl).
    #[arg(long)]
    sitl: bool,
    /// Parameter file.
    #[arg(long, value_name = "FILE", default_value = DEFAULT_PARAMS)]
    params: PathBuf,
    /// Record every frame to DIR/rovpilot-YYYYmmdd-HHMMSS.tlog.
    #[arg(long, value_name = "DIR")]
    log: Option<PathBuf>,
    /// Rewrite FILE every second with per-link counters (JSON).
    #[arg(long, value_name = "FILE")]
    status: Option<PathBuf>,
    /// Seconds between link-counter log lines.
    #[arg(long, value_name = "S", default_value_t = 60)]
    stats_interval: u64,
    #[command(flatten)]
    sim: SimArgs,
}

/// The plant model and its effects (for the simulated board and `analyze`).
#[derive(Args, Clone)]
struct PlantArgs {
    /// Plant: first-principles (eq 11), tf (eq 18), armax (eq 20), or tf:NUM/DEN.
    #[arg(long, value_name = "MODEL", default_value = "tf")]
    plant: Model,
    /// Thruster lag of equation 14: on or off (default: on for first-principles only).
    #[arg(long, value_name = "on|off")]
    thruster_lag: Option<OnOff>,
    /// Inertia scale (the paper's robustness study uses 0.5 and 1.5).
    #[arg(long, value_name = "X", default_value_t = 1.0)]
    inertia_scale: f64,
    /// Tether torsion spring, PWM of differential thrust per rad of accumulated yaw.
    #[arg(long, value_name = "PWM/RAD", default_value_t = 0.0)]
    tether: f64,
    /// Thruster dead zone around neutral, PWM.
    #[arg(long, value_name = "PWM", default_value_t = 0.0)]
    dead_zone: f64,
    /// Quadratic yaw drag instead of linear, N m s^2/rad^2 (first-principles only).
    #[arg(long, value_name = "C")]
    quadratic_drag: Option<f64>,
    /// ARMAX coloured disturbance: standard deviation of the white input e, rad.
    #[arg(long, value_name = "RAD", default_value_t = 0.0)]
    noise: f64,
    /// First-principles: yaw inertia, kg m^2.
    #[arg(long, default_value_t = 0.019)]
    iz: f64,
    /// First-principles: linear yaw drag, N m s/rad.
    #[arg(long, default_value_t = 0.33)]
    b_yaw: f64,
    /// First-principles: thruster moment arm, m.
    #[arg(long, default_value_t = 0.11)]
    arm: f64,
    /// First-principles: thrust per PWM, N.
    #[arg(long, default_value_t = 0.006)]
    thrust_gain: f64,
    /// First-principles: thruster time constant, s.
    #[arg(long, default_value_t = 0.3)]
    tau: f64,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum OnOff {
    On,
    Off,
}

impl PlantArgs {
    fn spec(&self) -> anyhow::Result<PlantSpec> {
        if self.quadratic_drag.is_some() && self.plant != Model::FirstPrinciples {
            bail!("--quadratic-drag applies to --plant first-principles only");
        }
        let spec = PlantSpec {
            model: self.plant.clone(),
            physical: Physical {
                iz_kgm2: self.iz,
                b_nms: self.b_yaw,
                arm_m: self.arm,
                thrust_n_per_pwm: self.thrust_gain,
                tau_s: self.tau,
            },
            thruster_lag: self.thruster_lag.map(|o| matches!(o, OnOff::On)),
            inertia_scale: self.inertia_scale,
            tether_pwm_per_rad: self.tether,
            dead_zone_pwm: self.dead_zone,
            quadratic_drag: self.quadratic_drag,
            noise_sd_rad: self.noise,
            ..PlantSpec::default()
        };
        spec.validate().context("plant settings")?;
        Ok(spec)
    }
}

#[derive(Args, Clone)]
struct SimArgs {
    #[command(flatten)]
    plant: PlantArgs,
    /// Gyro bias at start, rad/s.
    #[arg(
        long,
        value_name = "RAD/S",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    gyro_bias: f64,
    /// Random walk of the gyro bias, rad/s per sqrt(s).
    #[arg(long, value_name = "X", default_value_t = 0.0)]
    gyro_bias_walk: f64,
    /// MAVLink system id of the vehicle the simulated board belongs to
    /// (`rovpilot sitl`; with `run --sitl` it follows SYSID_THISMAV).
    #[arg(long, value_name = "ID", default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..))]
    sysid: u8,
    /// Seed of the simulated sensors' noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Simulated IMU sample rate, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    imu_rate: f64,
    /// Heading at start, degrees.
    #[arg(long, value_name = "DEG", default_value_t = 0.0)]
    initial_heading: f64,
    /// A constant disturbance torque on the simulated vehicle, as equivalent differential PWM.
    #[arg(
        long,
        value_name = "PWM",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    disturbance_pwm: f64,
}

impl SimArgs {
    fn board_config(&self) -> anyhow::Result<BoardConfig> {
        if !(self.imu_rate.is_finite() && (1.0..=1000.0).contains(&self.imu_rate)) {
            bail!(
                "--imu-rate must be between 1 and 1000 Hz, got {}",
                self.imu_rate
            );
        }
        if !self.initial_heading.is_finite() {
            bail!("--initial-heading must be a finite number of degrees");
        }
        if !(self.disturbance_pwm.is_finite() && self.disturbance_pwm.abs() <= 400.0) {
            bail!("--disturbance-pwm must be within -400..400");
        }
        Ok(BoardConfig {
            seed: self.seed,
            imu_rate_hz: self.imu_rate,
            initial_yaw_rad: self.initial_heading.to_radians(),
            disturbance_pwm: self.disturbance_pwm,
            plant: self.plant.spec()?,
            gyro_bias_rad_s: self.gyro_bias,
            gyro_bias_walk: self.gyro_bias_walk,
            sys_id: self.sysid,
            ..BoardConfig::default()
        })
    }
}

#[derive(Args)]
struct AnalyzeArgs {
    #[command(flatten)]
    plant: PlantArgs,
    /// Proportional gain, PWM/rad.
    #[arg(long, default_value_t = 260.0)]
    kp: f32,
    /// Integral gain, PWM/rad/s.
    #[arg(long, default_value_t = 70.0)]
    ki: f32,
    /// Step size, rad.
    #[arg(long, default_value_t = 0.5)]
    step: f64,
    /// Sample period, s (the board's IMU period).
    #[arg(long, default_value_t = 0.02)]
    dt: f64,
    /// Simulated time, s.
    #[arg(long, default_value_t = 30.0)]
    horizon: f64,
    /// Differential PWM limit (THR_LIMIT).
    #[arg(long, default_value_t = 400.0)]
    limit: f32,
    /// Integrator limit (YAW_IMAX).
    #[arg(long, default_value_t = 200.0)]
    imax: f32,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct SitlArgs {
    /// `pty` (prints the device), `pty:PATH` (also symlinks PATH to it), or an endpoint URL.
    #[arg(long, value_name = "LINK", default_value = "pty")]
    link: String,
    /// Play a scenario file through the whole daemon (in this process) instead.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// With --scenario: `max` (lock-step, as fast as possible) or N times real time.
    #[arg(long, default_value = "max")]
    speed: String,
    /// With --scenario: print each step's figures.
    #[arg(long)]
    report: bool,
    /// With --scenario --report: one JSON object.
    #[arg(long)]
    json: bool,
    /// With --scenario: exit non-zero if a `check` fails, naming it.
    #[arg(long)]
    check: bool,
    /// With --scenario: write a JUnit XML report to FILE.
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// With --scenario: folder for the .tlog, run.csv and params (default logs/scenario-NAME).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    #[command(flatten)]
    sim: SimArgs,
}

#[derive(Subcommand)]
enum ParamsCmd {
    /// Print every parameter: value, range, units, description (Markdown table).
    List {
        #[arg(long, value_name = "FILE", default_value = DEFAULT_PARAMS)]
        params: PathBuf,
    },
    /// Write the current parameters (defaults where the file has none) to FILE.
    Export {
        file: PathBuf,
        #[arg(long, value_name = "FILE", default_value = DEFAULT_PARAMS)]
        params: PathBuf,
    },
    /// Check FILE and merge its values into the parameter file.
    Import {
        file: PathBuf,
        #[arg(long, value_name = "FILE", default_value = DEFAULT_PARAMS)]
        params: PathBuf,
    },
}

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
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_new(&cli.log_level)
                .with_context(|| format!("--log-level {}", cli.log_level))?,
        )
        .with_writer(std::io::stderr)
        .init();
    match cli.cmd {
        Cmd::Run(a) => run(a),
        Cmd::Sitl(a) => sitl(a),
        Cmd::Analyze(a) => analyze(a),
        Cmd::Params { cmd } => params(cmd),
    }
}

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

fn run(a: RunArgs) -> anyhow::Result<()> {
    let board = match (a.sitl, a.board.as_deref()) {
        (true, _) | (false, Some("sitl")) => BoardSpec::Sitl(Box::new(a.sim.board_config()?)),
        (false, Some(url)) => {
            BoardSpec::Endpoint(url.parse().with_context(|| "--board".to_string())?)
        }
        (false, None) => BoardSpec::None,
    };
    let cfg = RunConfig {
        gcs: if a.gcs.is_empty() {
            daemon::default_gcs()
        } else {
            a.gcs
        },
        board,
        params_path: a.params,
        log_dir: a.log,
        status_path: a.status,
        stats_interval: Duration::from_secs(a.stats_interval.max(1)),
    };
    runtime()?.block_on(async {
        tokio::select! {
            r = daemon::run(cfg) => r.map_err(anyhow::Error::from),
            _ = tokio::signal::ctrl_c() => Ok(()),
        }
    })
}

fn scenario(a: &SitlArgs, file: &std::path::Path) -> anyhow::Result<()> {
    use rovpilot::scenario::{run, Scenario};
    let scn = Scenario::load(file)?;
    let speed = match a.speed.as_str() {
        "max" => None,
        s => match s.parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => Some(v),
            _ => bail!("--speed {s}: expected max or a positive number"),
        },
    };
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("logs").join(format!("scenario-{name}")));
    let out = run::run(&scn, &dir, speed)?;
    if a.report || !a.check {
        if a.json {
            println!("{}", serde_json::to_string(&out.report)?);
        } else {
            print!("{}", out.report.text());
            println!("recorded in {}", out.dir.display());
        }
    }
    if let Some(j) = &a.junit {
        std::fs::write(j, out.report.junit(&name, &scn.checks, scn.no_failsafe))
            .with_context(|| j.display().to_string())?;
    }
    if a.check && !out.report.failures.is_empty() {
        let names: Vec<String> = out
            .report
            .failures
            .iter()
            .map(|f| {
                format!(
                    "step {}: {} = {:.4} (needs {})",
                    f.step, f.metric, f.value, f.limit
                )
            })
            .collect();
        bail!("{} check(s) failed: {}", names.len(), names.join("; "));
    }
    Ok(())
}

fn sitl(a: SitlArgs) -> anyhow::Result<()> {
    if let Some(file) = a.scenario.clone() {
        return scenario(&a, &file);
    }
    let board = SitlBoard::new(a.sim.board_config()?)?;
    runtime()?.block_on(async {
        if a.link == "pty" || a.link.starts_with("pty:") {
            let path = a.link.strip_prefix("pty:").map(PathBuf::from);
            tokio::select! {
                r = rovpilot::sitl::run_pty(board, path) => r.map_err(anyhow::Error::from),
                _ = tokio::signal::ctrl_c() => Ok(()),
            }
        } else {
            let spec: EndpointSpec = a.link.parse().context("--link")?;
            tokio::select! {
                r = rovpilot::sitl::run_over_endpoint(board, spec) => r.map_err(anyhow::Error::from),
                _ = tokio::signal::ctrl_c() => Ok(()),
            }
        }
    })
}

fn analyze(a: AnalyzeArgs) -> anyhow::Result<()> {
    use rovpilot::control::{sim::simulate_step, PiConfig};
    let plant = a.plant.spec()?;
    for (name, v) in [
        ("--kp", a.kp),
        ("--ki", a.ki),
        ("--limit", a.limit),
        ("--imax", a.imax),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("{name} must be a finite number >= 0, got {v}");
        }
    }
    if !(a.dt.is_finite()
        && a.dt > 0.0
        && a.horizon.is_finite()
        && a.horizon > a.dt
        && a.horizon / a.dt <= 1e7)
    {
        bail!("--dt and --horizon must be positive with horizon/dt at most 1e7");
    }
    if !(a.step.is_finite() && a.step != 0.0) {
        bail!("--step must be a non-zero number of radians");
    }
    let cfg = PiConfig {
        kp: a.kp,
        ki: a.ki,
        imax_pwm: a.imax,
        limit_pwm: a.limit,
    };
    let m = simulate_step(&plant, &cfg, a.step, a.dt, a.horizon)?.metrics();
    if a.json {
        println!("{}", serde_json::to_string(&m)?);
    } else {
        let tf = plant.transfer_function();
        println!(
            "plant {:?}: linear part num {:?} den {:?}; kp {} ki {}; step {} rad",
            plant.model, tf.num, tf.den, a.kp, a.ki, a.step
        );
        println!("  peak time        {:.3} s", m.tp_s);
        println!("  settling (2 %)   {:.3} s", m.ts2_s);
        println!("  settling (5 %)   {:.3} s", m.ts5_s);
        println!("  overshoot        {:.2} %", m.overshoot_pct);
        println!("  rise (10-90 %)   {:.3} s", m.rise_s);
        println!("  steady error     {:.2e} rad", m.ss_error);
        println!("  peak effort      {:.1} PWM", m.peak_effort_pwm);
        println!("  ITAE {:.4}  ISE {:.4}  IAE {:.4}", m.itae, m.ise, m.iae);
    }
    Ok(())
}

fn params(cmd: ParamsCmd) -> anyhow::Result<()> {
    match cmd {
        ParamsCmd::List { params } => {
            let store = param_file::load(&params)?;
            println!("| name | value | range | units | description |");
            println!("| --- | --- | --- | --- | --- |");
            for (d, v) in store.iter() {
                println!(
                    "| `{}` | {} | {} .. {} | {} | {} |",
                    d.name, v, d.min, d.max, d.units, d.description
                );
            }
        }
        ParamsCmd::Export { file, params } => {
            let store = param_file::load(&params)?;
            param_file::save(&store, &file)?;
            println!("wrote {} parameters to {}", store.len(), file.display());
        }
        ParamsCmd::Import { file, params } => {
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
