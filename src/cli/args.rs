//! The command line (binary only): every subcommand's arguments, parsed by
//! clap, and their checks. Values are validated here, before any library
//! code runs, with messages that name the flag.

use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::{Args, Parser, Subcommand, ValueHint};

use rovpilot::endpoint::Endpoint;
use rovpilot::model::plants::{Model, Physical, PlantSpec};
use rovpilot::sitl::board::{BoardConfig, SensorOutput};
use rovpilot::sitl::Pace;

pub use super::args_bench::BenchmarkArgs;
pub use super::args_design::{
    AnalyzeArgs, AnalyzeCmd, CompareArgs, CostArg, FigureArg, FormatArg, PlotArgs, TuneArgs,
};
pub use super::args_ident::{AutotuneArgs, ExperimentArgs, IdentAxis, IdentModel, IdentifyArgs};

/// The parameter file's name in the data folder (`--data-dir`).
pub const PARAMS_FILE: &str = "rovpilot.parm";

#[derive(Parser)]
#[command(
    name = "rovpilot",
    version,
    about = "Topside MAVLink autopilot for small tethered ROVs (ArduSub-compatible)"
)]
pub struct Cli {
    /// Log filter (tracing's RUST_LOG syntax), e.g. `info` or `rovpilot=debug`.
    /// Default: `info`, or `warn` for the commands that run a daemon inside
    /// themselves and print results (`analyze benchmark`, `sitl --scenario`,
    /// `autotune`), unless -v is given.
    #[arg(long, global = true)]
    pub log_level: Option<String>,
    /// More of the log: -v is `info` for every command, -vv `debug`.
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
    #[command(subcommand)]
    pub cmd: Cmd,
}

impl Cli {
    /// The log filter: `--log-level` as given, else what -v asks, else the
    /// command's own default.
    pub fn log_filter(&self) -> String {
        if let Some(l) = &self.log_level {
            return l.clone();
        }
        match self.verbose {
            0 if self.cmd.runs_a_daemon_inside() => "warn".into(),
            0 | 1 => "info".into(),
            2 => "debug".into(),
            _ => "trace".into(),
        }
    }
}

impl Cmd {
    /// Whether the command plays a daemon in this process and prints what it
    /// found, so the daemon's own log is noise unless asked for.
    pub fn runs_a_daemon_inside(&self) -> bool {
        match self {
            Cmd::Analyze(a) => matches!(a.cmd, Some(super::args_design::AnalyzeCmd::Benchmark(_))),
            Cmd::Sitl(a) => a.scenario.is_some(),
            Cmd::Autotune(_) => true,
            _ => false,
        }
    }
}

#[derive(Subcommand)]
pub enum Cmd {
    /// Run the daemon: route MAVLink between the board and ground stations and
    /// present the vehicle as an ArduSub submarine.
    Run(RunArgs),
    /// Run the simulated board as its own process, on a pseudo-terminal or an endpoint.
    Sitl(SitlArgs),
    /// Simulate a heading step through a plant with given PI gains and print its
    /// figures, margins, inertia sweep and disturbance rejection; `analyze compare`
    /// puts several controllers side by side (the paper's table 6).
    #[command(args_conflicts_with_subcommands = true)]
    Analyze(AnalyzeArgs),
    /// Design a controller for a plant: root locus (section 6), GA (section 8), MPA (section 10), LQR (Annex A), or a robust PI (margins at every inertia from -50 % to +50 %).
    Tune(TuneArgs),
    /// Draw the paper's figures as SVG or PNG: step responses, Bode plots,
    /// GA gains per cost, the root-locus contour, the inertia sweep.
    Plot(PlotArgs),
    /// Run an identification experiment through a running vehicle (MANUAL,
    /// doublet or PRBS of differential PWM), as a ground station on URL.
    Experiment(ExperimentArgs),
    /// Fit a yaw model (tf, ARX, ARMAX) to a .tlog or CSV, and validate it.
    Identify(IdentifyArgs),
    /// Experiment, identify (ARMAX), tune (GA with margin and robustness
    /// constraints), verify in SITL, then set the gains on the vehicle once
    /// confirmed; `--restore FILE` puts the previous gains back.
    Autotune(AutotuneArgs),
    /// Calibrate a running vehicle's sensors as a ground station: `compass`,
    /// in the water by turning on its own thrusters (or from a recorded
    /// dive); `motors`, each thruster's field on the compass.
    Calibrate {
        #[command(subcommand)]
        cmd: super::calibrate::CalibrateCmd,
    },
    /// Read or write the parameter file offline.
    Params {
        #[command(subcommand)]
        cmd: ParamsCmd,
    },
    /// The config file: print a complete commented example, or check one.
    Config {
        #[command(subcommand)]
        cmd: ConfigCmd,
    },
}

#[derive(Subcommand)]
pub enum ConfigCmd {
    /// Print a complete config file: every `run` option, commented out at its default.
    Example,
    /// Check a config file (default: the one `run` would read) and say what it sets.
    Check {
        /// The file; default: the lookup `run` makes (./rovpilot.toml, the
        /// user's config folder, /etc/rovpilot/).
        file: Option<PathBuf>,
    },
}

#[derive(Args, Clone)]
pub struct RunArgs {
    /// Config file (TOML): any option of `run` as `key = value`, the flag's name with
    /// `_` for `-`; flags given here win. Default: ./rovpilot.toml, then
    /// $XDG_CONFIG_HOME/rovpilot/rovpilot.toml, then /etc/rovpilot/rovpilot.toml.
    #[arg(long, value_name = "FILE", value_hint = ValueHint::FilePath)]
    pub config: Option<PathBuf>,
    /// Read no config file.
    #[arg(long, conflicts_with = "config")]
    pub no_config: bool,
    /// Ground-station endpoint (repeatable). Default: udpout:127.0.0.1:14550 and tcpin:127.0.0.1:5760.
    /// Options after commas: sign=off|optional|required, trusted (takes SETUP_SIGNING),
    /// as in tcpin:127.0.0.1:5760,sign=required.
    #[arg(long = "gcs", value_name = "URL")]
    pub gcs: Vec<Endpoint>,
    /// MAVLink 2 signing key file: 64 hex digits or a passphrase (its SHA-256 is the key,
    /// as in MAVProxy and QGroundControl). Default: signing.key beside the parameter file, if present.
    #[arg(long, value_name = "FILE", value_hint = ValueHint::FilePath)]
    pub signing_key: Option<PathBuf>,
    /// Board endpoint (serial:/dev/ttyUSB0:115200, udpin:..., ...), or `sitl` for the built-in one.
    #[arg(long, value_name = "URL", conflicts_with = "sitl", value_parser = parse_board)]
    pub board: Option<String>,
    /// Use the built-in simulated board (same as --board sitl).
    #[arg(long)]
    pub sitl: bool,
    /// Where the parameter file, the signing key and the logs live by default.
    /// Default: $XDG_DATA_HOME/rovpilot (~/.local/share/rovpilot).
    #[arg(long, value_name = "DIR", value_hint = ValueHint::DirPath)]
    pub data_dir: Option<PathBuf>,
    /// Parameter file. Default: rovpilot.parm in the data folder.
    #[arg(long, value_name = "FILE", value_hint = ValueHint::FilePath)]
    pub params: Option<PathBuf>,
    /// Record every frame to .tlog files (a new one per start and per arming): `on`
    /// (into logs/ in the data folder), `off`, or a folder.
    #[arg(long, value_name = "on|off|DIR", default_value = "on", value_hint = ValueHint::DirPath)]
    pub log: String,
    /// Size cap of the log folder's recordings, MB (the oldest deleted first; 0: none).
    #[arg(long, value_name = "MB", default_value_t = 1000)]
    pub log_max_mb: u64,
    /// Delete recordings older than this many days (0: keep them whatever their age).
    #[arg(long, value_name = "DAYS", default_value_t = 0)]
    pub log_keep_days: u32,
    /// Rewrite FILE every second with per-link counters (JSON).
    #[arg(long, value_name = "FILE", value_hint = ValueHint::FilePath)]
    pub status: Option<PathBuf>,
    /// Seconds between link-counter log lines.
    #[arg(long, value_name = "S", default_value_t = 60, value_parser = clap::value_parser!(u64).range(1..))]
    pub stats_interval: u64,
    /// The web page and mavlink2rest API (Cockpit): ADDR:PORT or PORT (loopback), options
    /// after commas as on --gcs (sign=..., trusted), or off. Default: 127.0.0.1:6040, skipped
    /// with a warning when that port is taken.
    #[arg(long, value_name = "ADDR|off", value_parser = parse_web)]
    pub web: Option<String>,
    /// Let --web listen beyond loopback while nothing is signed.
    #[arg(long)]
    pub web_insecure: bool,
    /// Web pages allowed to command the vehicle through --web besides rovpilot's own, by
    /// origin (http://HOST:PORT, as the browser names it): a Cockpit served elsewhere.
    /// Comma-separated or repeated; * allows any page (warned of). Pages not listed may
    /// read but not command, and get no CORS headers (docs/web.md).
    #[arg(long, value_name = "ORIGIN", value_delimiter = ',')]
    pub web_origins: Vec<String>,
    /// Host names --web answers to besides IP addresses and localhost (rov.local), so a
    /// page under any other name (DNS rebinding) is refused.
    #[arg(long, value_name = "NAME", value_delimiter = ',')]
    pub web_hosts: Vec<String>,
    /// SCHED_FIFO priority of the control loop's thread (hub, board link, built-in board),
    /// 1-99, where the system allows it (root, CAP_SYS_NICE, LimitRTPRIO), else nice -10;
    /// 0 leaves it at the normal priority. Not raised while the built-in board runs
    /// faster than real time.
    #[arg(long, value_name = "N", default_value_t = rovpilot::realtime::DEFAULT_RT_PRIORITY,
          value_parser = clap::value_parser!(u8).range(0..=99))]
    pub rt_priority: u8,
    #[command(flatten)]
    pub sim: SimArgs,
}

/// `--board`: `sitl` or an endpoint URL, checked as the daemon will read it.
fn parse_board(s: &str) -> Result<String, String> {
    if s != "sitl" {
        s.parse::<Endpoint>().map_err(|e| e.to_string())?;
    }
    Ok(s.to_string())
}

/// `--web`: checked as the daemon will read it.
fn parse_web(s: &str) -> Result<String, String> {
    rovpilot::web::WebConfig::parse(s).map_err(|e| e.to_string())?;
    Ok(s.to_string())
}

/// The plant model and its effects (for the simulated board and `analyze`).
#[derive(Args, Clone)]
pub struct PlantArgs {
    /// Plant: first-principles (eq 11), tf (eq 18), armax (eq 20), tf:NUM/DEN, or a file holding one (identify --out).
    #[arg(long, value_name = "MODEL", default_value = "tf", value_parser = parse_model)]
    pub plant: Model,
    /// Thruster lag of equation 14: on or off (default: on for first-principles only).
    #[arg(long, value_name = "on|off")]
    pub thruster_lag: Option<OnOff>,
    /// Inertia scale (the paper's robustness study uses 0.5 and 1.5).
    #[arg(long, value_name = "X", default_value_t = 1.0)]
    pub inertia_scale: f64,
    /// Tether torsion spring, PWM of differential thrust per rad of accumulated yaw.
    #[arg(long, value_name = "PWM/RAD", default_value_t = 0.0)]
    pub tether: f64,
    /// Thruster dead zone around neutral, PWM.
    #[arg(long, value_name = "PWM", default_value_t = 0.0)]
    pub dead_zone: f64,
    /// Quadratic yaw drag instead of linear, N m s^2/rad^2 (first-principles only).
    #[arg(long, value_name = "C")]
    pub quadratic_drag: Option<f64>,
    /// ARMAX coloured disturbance: standard deviation of the white input e, rad.
    #[arg(long, value_name = "RAD", default_value_t = 0.0)]
    pub noise: f64,
    /// First-principles: yaw inertia, kg m^2.
    #[arg(long, default_value_t = 0.019)]
    pub iz: f64,
    /// First-principles: linear yaw drag, N m s/rad.
    #[arg(long, default_value_t = 0.33)]
    pub b_yaw: f64,
    /// First-principles: thruster moment arm, m.
    #[arg(long, default_value_t = 0.11)]
    pub arm: f64,
    /// First-principles: thrust per PWM, N.
    #[arg(long, default_value_t = 0.006)]
    pub thrust_gain: f64,
    /// First-principles: thruster time constant, s.
    #[arg(long, default_value_t = 0.3)]
    pub tau: f64,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

impl PlantArgs {
    pub fn spec(&self) -> anyhow::Result<PlantSpec> {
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
pub struct SimArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    /// Gyro bias at start, rad/s.
    #[arg(
        long,
        value_name = "RAD/S",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub gyro_bias: f64,
    /// Standard deviation of the gyro's white noise, rad/s.
    #[arg(long, value_name = "RAD/S", default_value_t = 0.002)]
    pub gyro_noise: f64,
    /// Random walk of the gyro bias, rad/s per sqrt(s).
    #[arg(long, value_name = "X", default_value_t = 0.0)]
    pub gyro_bias_walk: f64,
    /// MAVLink system id of the vehicle the simulated board belongs to
    /// (`rovpilot sitl`; with `run --sitl` it follows SYSID_THISMAV).
    #[arg(long, value_name = "ID", default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..))]
    pub sysid: u8,
    /// Seed of the simulated sensors' noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulated IMU sample rate, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub imu_rate: f64,
    /// Heading at start, degrees.
    #[arg(long, value_name = "DEG", default_value_t = 0.0)]
    pub initial_heading: f64,
    /// A constant disturbance torque on the simulated vehicle, as equivalent differential PWM.
    #[arg(
        long,
        value_name = "PWM",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub disturbance_pwm: f64,
    /// N times real time, or `max`: lock-step, each sample as soon as the
    /// daemon has answered the last (default: 1, or max with --scenario).
    #[arg(long, value_name = "N|max", value_parser = clap::value_parser!(Pace), allow_hyphen_values = true)]
    pub speed: Option<Pace>,
    /// What the simulated board sends: SCALED_IMU (imu) or ATTITUDE (attitude).
    #[arg(long, value_name = "imu|attitude", default_value = "imu", value_parser = clap::value_parser!(SensorOutput))]
    pub board_sends: SensorOutput,
    /// A thruster of the simulated board wired backwards (1 port rear,
    /// 2 starboard rear, 3 vertical; repeatable), for MOTOR_DETECT to find.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=3))]
    pub sitl_reverse: Vec<u8>,
    /// The simulated board's depth sensor: a Bar30 (MS5837-30BA, 10 Pa a
    /// count), a Bar02 (MS5837-02BA, 1 Pa a count; the built-in board's
    /// noise 2 Pa) or none (ALT_HOLD is then refused, as on a board without one).
    #[arg(long, value_enum, default_value = "bar30")]
    pub depth_sensor: DepthSensorArg,
}

/// The simulated board's depth sensor.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DepthSensorArg {
    Bar30,
    Bar02,
    None,
}

impl SimArgs {
    pub fn board_config(&self) -> anyhow::Result<BoardConfig> {
        if !(self.gyro_noise.is_finite() && self.gyro_noise >= 0.0) {
            bail!(
                "--gyro-noise must be a finite number >= 0, got {}",
                self.gyro_noise
            );
        }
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
            gyro_noise_rad_s: self.gyro_noise,
            sys_id: self.sysid,
            sensor: self.board_sends,
            reversed: [1, 2, 3].map(|n| self.sitl_reverse.contains(&n)),
            depth_sensor: self.depth_sensor != DepthSensorArg::None,
            baro_noise_pa: match self.depth_sensor {
                DepthSensorArg::Bar02 => 2.0,
                _ => BoardConfig::default().baro_noise_pa,
            },
            ..BoardConfig::default()
        })
    }
}

#[derive(Args)]
pub struct SitlArgs {
    /// `pty` (the default; prints the device), `pty:PATH` (also symlinks PATH to it), or an
    /// endpoint URL. With --scenario: the board link, `hub` (the default: in-process, the board
    /// and the ground station as links of the daemon's hub), `pty` (a pseudo-terminal, the
    /// serial path) or `unix` (a Unix socket, no tty layer); every link gives the same figures.
    #[arg(long, value_name = "LINK")]
    pub link: Option<String>,
    /// Play a scenario file through the whole daemon (in this process) instead.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// SCHED_FIFO priority of the board's thread (as `run --rt-priority`; a board keeps its
    /// pace on a loaded machine); 0: the normal priority. Not raised faster than real time
    /// or with --scenario.
    #[arg(long, value_name = "N", default_value_t = rovpilot::realtime::DEFAULT_RT_PRIORITY,
          value_parser = clap::value_parser!(u8).range(0..=99))]
    pub rt_priority: u8,
    /// Run the board's real firmware (firmware/build/rovboard.elf) in an emulated ATmega2560,
    /// in real time on a pty (`--link pty[:PATH]`), its pins driving the plant.
    #[arg(long, value_name = "ELF", conflicts_with = "scenario")]
    pub firmware: Option<PathBuf>,
    /// With --firmware: the thruster drivers the build drives (its OUTPUTS=), so its pins are
    /// read as those drivers read them.
    #[arg(long, value_enum, default_value = "hbridge", requires = "firmware")]
    pub outputs: OutputsArg,
    /// With --firmware: the UART its link is on, as the build's ROV_LINK_PORT says (0: Serial,
    /// the USB port; 1: Serial1; 2: Serial2). Its baud rate is the firmware's own setting.
    #[arg(long, value_name = "N", default_value_t = 0,
          value_parser = clap::value_parser!(u8).range(0..=3), requires = "firmware")]
    pub firmware_uart: u8,
    /// With --scenario: print each step's figures.
    #[arg(long)]
    pub report: bool,
    /// With --scenario --report: one JSON object.
    #[arg(long)]
    pub json: bool,
    /// With --scenario: exit non-zero if a `check` fails, naming it.
    #[arg(long)]
    pub check: bool,
    /// With --scenario: write a JUnit XML report to FILE.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// With --scenario: folder for the .tlog, run.csv and params (default logs/scenario-NAME).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub sim: SimArgs,
}

/// The firmware build's thruster drivers (`scripts/build-firmware.sh`'s `OUTPUTS=`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OutputsArg {
    /// Dual H-bridges of the L298N kind (PWM enable, IN1, IN2): the default build.
    Hbridge,
    /// One PWM and one direction input per channel.
    Pwmdir,
    /// Servo pulses for ESCs.
    Esc,
}

#[derive(Subcommand)]
pub enum ParamsCmd {
    /// Print every parameter: value, range, units, description.
    List {
        /// Default: the parameter file `run` uses (its config's, or the data folder's).
        #[arg(long, value_name = "FILE")]
        params: Option<PathBuf>,
        /// `markdown`: a Markdown table; `text`: aligned columns for a terminal.
        #[arg(long, value_enum, default_value_t = ListFormat::Markdown)]
        format: ListFormat,
    },
    /// Print the parameter reference page (docs/parameters.md): every
    /// parameter's type, default, range, units and meaning, from the table.
    Reference,
    /// Write the current parameters (defaults where the file has none) to FILE.
    Export {
        file: PathBuf,
        /// Default: the parameter file `run` uses (its config's, or the data folder's).
        #[arg(long, value_name = "FILE")]
        params: Option<PathBuf>,
    },
    /// Check FILE and merge its values into the parameter file.
    Import {
        file: PathBuf,
        /// Default: the parameter file `run` uses (its config's, or the data folder's).
        #[arg(long, value_name = "FILE")]
        params: Option<PathBuf>,
    },
}

/// How `params list` prints.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ListFormat {
    Markdown,
    Text,
}

/// A model name, `tf:NUM/DEN`, or a file holding one on its first line that
/// is not a `#` comment (as `rovpilot identify --out` writes).
pub fn parse_model(s: &str) -> Result<Model, String> {
    let err = match s.parse::<Model>() {
        Ok(m) => return Ok(m),
        Err(e) => e,
    };
    let p = std::path::Path::new(s);
    if !p.is_file() {
        return Err(format!("{err}, or a file holding one"));
    }
    let text = std::fs::read_to_string(p).map_err(|e| format!("{s}: {e}"))?;
    Model::from_file_text(&text, s)
}
