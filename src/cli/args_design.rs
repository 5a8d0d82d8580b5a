//! The design commands' command line (binary only): `analyze` (with
//! `compare` and `benchmark` under it), `tune` and `plot`: the plant, the
//! gains, the tuner and its requirements, the figure and its output.
//! Numbers are checked where they are used ([`super::design`],
//! [`super::plots`]), with messages that name the flag.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use rovpilot::model::plants::Model;

use super::args::{parse_model, PlantArgs};
use super::args_bench::BenchmarkArgs;

#[derive(Subcommand)]
pub enum AnalyzeCmd {
    /// Several controllers side by side in the layout of the paper's table 6
    /// (default: its root locus 230/90, LQR, GA 260/70 and MPA 300/82).
    Compare(CompareArgs),
    /// The heading benchmark: every heading controller flown through the
    /// daemon in lock-step SITL on eq 18 and ARMAX at 0.5/1/1.5 inertia
    /// (station keeping, steps, bounce-back, drift, effort); seeded.
    Benchmark(BenchmarkArgs),
    /// The depth benchmark: ArduSub's depth cascade on the heave model,
    /// sensed with noise through the depth estimator (a dive and its
    /// release, holds under +-1 N of buoyancy, effort), with ArduSub's own
    /// defaults, rovpilot's scaled ones, the PSC_* given, and (with
    /// --search) the gains a grid search finds; with --daemon, each also
    /// through the whole daemon in lock-step SITL; seeded.
    Depth(DepthArgs),
}

#[derive(Args)]
pub struct DepthArgs {
    /// PSC_POSZ_P, PSC_VELZ_P, PSC_ACCZ_P, PSC_ACCZ_I of a controller to
    /// add, NAME=POS/VEL/ACCP/ACCI (repeatable).
    #[arg(long, value_name = "NAME=POS/VEL/ACCP/ACCI")]
    pub psc: Vec<String>,
    /// Also search the gains on a grid (180 flights).
    #[arg(long)]
    pub search: bool,
    /// Also fly every controller through the whole daemon in lock-step SITL
    /// (the built-in board's heave model: --heave applies offline only).
    #[arg(long)]
    pub daemon: bool,
    /// Also fly every controller through the daemon with the axes coupled:
    /// surge steps (heading and depth error) and yaw turns (depth error).
    #[arg(long)]
    pub coupled: bool,
    /// Fly it on the heave model `rovpilot identify --axis heave --out FILE`
    /// fitted to a dive (default: the model's own defaults).
    #[arg(long, value_name = "FILE")]
    pub heave: Option<std::path::PathBuf>,
    /// Seed of the sensors' noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    /// A PI controller, NAME=KP/KI (repeatable), e.g. `--pi GA=260/70`.
    #[arg(long, value_name = "NAME=KP/KI")]
    pub pi: Vec<String>,
    /// Add the Annex A LQR with Q = diag(240, 0.1), R = 1/1000.
    #[arg(long)]
    pub lqr: bool,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct AnalyzeArgs {
    #[command(subcommand)]
    pub cmd: Option<AnalyzeCmd>,
    #[command(flatten)]
    pub plant: PlantArgs,
    /// Proportional gain, PWM/rad.
    #[arg(long, default_value_t = 260.0)]
    pub kp: f32,
    /// Integral gain, PWM/rad/s.
    #[arg(long, default_value_t = 70.0)]
    pub ki: f32,
    /// Step size, rad.
    #[arg(long, default_value_t = 0.5)]
    pub step: f64,
    /// Sample period, s (the board's IMU period).
    #[arg(long, default_value_t = 0.02)]
    pub dt: f64,
    /// Simulated time, s.
    #[arg(long, default_value_t = 30.0)]
    pub horizon: f64,
    /// Differential PWM limit (THR_LIMIT).
    #[arg(long, default_value_t = 400.0)]
    pub limit: f32,
    /// Integrator limit (YAW_IMAX).
    #[arg(long, default_value_t = 200.0)]
    pub imax: f32,
    /// The step's shaping (the vehicle's YAW_INPUT_TC), s: 0, the default
    /// here, is the paper's loop; the vehicle's default is 0.9, so
    /// `--input-tc 0.9` predicts a GUIDED step as the vehicle flies it.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub input_tc: f64,
    /// Disturbance-rejection test: a constant torque of this many PWM while holding heading.
    #[arg(
        long,
        value_name = "PWM",
        default_value_t = 20.0,
        allow_hyphen_values = true
    )]
    pub disturbance_test: f64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct TuneArgs {
    /// Design method (the tuner registry, `src/tune/registry.rs`).
    #[arg(long, value_parser = tune_methods())]
    pub method: String,
    /// The loop designed: the heading (YAW_KP/KI, the paper's) or depth
    /// (ALT_HOLD's PSC_* or DEPTH_LQI_*, flown on the depth benchmark).
    #[arg(long, value_enum, default_value = "yaw")]
    pub axis: TuneAxis,
    /// Root locus: largest overshoot, percent (equation 22) [yaw: 20, depth: 5].
    #[arg(long)]
    pub overshoot: Option<f64>,
    /// Root locus: settling time, s (equation 23) [yaw: 5, depth: 2].
    #[arg(long)]
    pub settling: Option<f64>,
    /// Root locus: set the natural frequency directly (the paper's equation 24 uses 1.75).
    #[arg(long)]
    pub wn: Option<f64>,
    /// Root locus: the proportional gains to try (figure 12 uses 200,230,250).
    #[arg(long, value_delimiter = ',', default_value = "200,230,250")]
    pub kp_set: Vec<f64>,
    /// Plant (LQR: a second-order `b0 / (s^2 + a1 s + a0)`, such as tf).
    #[arg(long, default_value = "tf", value_parser = parse_model)]
    pub plant: Model,
    /// GA and MPA: the cost to minimise (equations 29 to 31).
    #[arg(long, value_enum, default_value = "itae")]
    pub cost: CostArg,
    /// GA and MPA: seed of the random generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// GA and MPA: runs with seeds seed, seed+1, ... (the paper's figure 19 spread).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub runs: u32,
    /// GA and MPA: simulated horizon of each cost evaluation, s.
    #[arg(long, default_value_t = 20.0)]
    pub horizon: f64,
    /// Send the chosen kp and ki to a running vehicle as YAW_KP and YAW_KI
    /// (tcp:HOST:PORT, udpin:ADDR:PORT or udpout:ADDR:PORT) and confirm the echo.
    #[arg(long, value_name = "URL")]
    pub apply: Option<String>,
    /// LQR: weight on yaw.
    #[arg(long, default_value_t = 240.0)]
    pub q_yaw: f64,
    /// LQR: weight on yaw rate.
    #[arg(long, default_value_t = 0.1)]
    pub q_rate: f64,
    /// LQR: weight on the input.
    #[arg(long, default_value_t = 1.0 / 1000.0)]
    pub r: f64,
    /// Robust: loop phase margin required at every inertia, deg [yaw: 60, depth: 30].
    #[arg(long)]
    pub pm_deg: Option<f64>,
    /// Robust: loop gain margin required at every inertia, dB [yaw: 10, depth: 6].
    #[arg(long)]
    pub gm_db: Option<f64>,
    /// Robust: the loop's sample rate, Hz, its margins are taken at (the board's IMU rate;
    /// 0: the continuous loop, as the paper's table 7).
    #[arg(long, default_value_t = 50.0)]
    pub sample_hz: f64,
    /// Depth: the heave model `rovpilot identify --axis heave --out FILE`
    /// fitted to a dive (default: the model's own defaults).
    #[arg(long, value_name = "FILE")]
    pub heave: Option<std::path::PathBuf>,
    /// Depth LQR: weight on depth, on its speed, on its integral.
    #[arg(long, default_value_t = 2.4e5)]
    pub q_depth: f64,
    #[arg(long, default_value_t = 1e5)]
    pub q_climb: f64,
    #[arg(long, default_value_t = 5e4)]
    pub q_depth_int: f64,
    /// Depth GA, MPA and robust: population (agents; the robust grid is its
    /// square root per axis) and iterations.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(4..=1000))]
    pub population: u32,
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=10000))]
    pub iterations: u32,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// The loop `rovpilot tune` designs.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TuneAxis {
    Yaw,
    Depth,
}

/// `--method`'s accepted values and their help, from the tuner registry.
fn tune_methods() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(
        rovpilot::tune::registry::TUNERS
            .iter()
            .map(|m| clap::builder::PossibleValue::new(m.name).help(m.summary)),
    )
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum CostArg {
    Itae,
    Ise,
    Iae,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FigureArg {
    /// Step responses with control effort (figures 13, 17, 22).
    Steps,
    /// Bode plots of the loop gain and the closed loop, margins marked (figures 14, 20).
    Bode,
    /// The first controller with the inertia at 0.5, 1 and 1.5 times (figures 15, 21).
    Inertia,
    /// The multi-parameter root-locus contour (figure 12).
    RootLocus,
    /// PI gains of repeated GA runs for each cost function (figure 19).
    GaScatter,
    /// Every figure, into the folder --out.
    All,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    Svg,
    Png,
    Both,
}

#[derive(Args)]
pub struct PlotArgs {
    /// Which figure.
    #[arg(value_enum)]
    pub figure: FigureArg,
    #[command(flatten)]
    pub plant: PlantArgs,
    /// A PI controller, NAME=KP/KI (repeatable; default: the paper's RL, GA and MPA).
    #[arg(long, value_name = "NAME=KP/KI")]
    pub pi: Vec<String>,
    /// Add the Annex A LQR to the step responses (on by default with the paper's set).
    #[arg(long)]
    pub lqr: bool,
    /// File to write (.svg or .png); with `all`, a folder. Default: plots/FIGURE.svg.
    #[arg(long, short, value_name = "PATH")]
    pub out: Option<PathBuf>,
    /// File format when --out is a folder or not given.
    #[arg(long, value_enum, default_value = "svg")]
    pub format: FormatArg,
    /// GA scatter: runs per cost function.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub runs: u32,
    /// GA scatter: seed of the first run.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Root locus: the proportional gains of the contour.
    #[arg(long, value_delimiter = ',', default_value = "200,230,250")]
    pub kp_set: Vec<f64>,
    /// Root locus: the desired damping and natural frequency (the paper's 0.45, 1.75).
    #[arg(long, default_value_t = 0.453)]
    pub zeta: f64,
    #[arg(long, default_value_t = 1.75)]
    pub wn: f64,
}
