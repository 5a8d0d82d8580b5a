//! The command line of the identification tools (binary only): `experiment`,
//! `identify` and `autotune`, parsed by clap.

use std::path::PathBuf;

use clap::Args;

use rovpilot::ident::signal::Signal;

#[derive(Args, Clone)]
pub struct ExperimentArgs {
    /// Where the vehicle is: tcp:127.0.0.1:5760, udpin:0.0.0.0:14550 or udpout:HOST:PORT.
    #[arg(long, value_name = "URL", default_value = "tcp:127.0.0.1:5760")]
    pub connect: String,
    /// doublet (a square wave) or prbs (a seeded pseudo-random binary sequence).
    #[arg(long, default_value = "doublet", value_parser = clap::value_parser!(Signal))]
    pub signal: Signal,
    /// Differential PWM amplitude.
    #[arg(long, value_name = "PWM", default_value_t = 60.0)]
    pub amplitude: f64,
    /// Doublet: the square wave's period; PRBS: the time between sign draws, s.
    #[arg(long, value_name = "S", default_value_t = 8.0)]
    pub period: f64,
    /// How long the signal runs, s.
    #[arg(long, value_name = "S", default_value_t = 120.0)]
    pub duration: f64,
    /// PRBS seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Arm the vehicle if it is disarmed (without it, a disarmed vehicle is refused).
    #[arg(long)]
    pub arm: bool,
    /// Also record what this client hears (ATTITUDE, SERVO_OUTPUT_RAW at 50 Hz) to FILE.
    #[arg(long, value_name = "FILE")]
    pub tlog: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum IdentModel {
    Tf,
    Arx,
    Armax,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum IdentAxis {
    /// The heading: the rear thrusters' differential PWM to yaw (the paper's).
    Yaw,
    /// Depth: the vertical thruster to depth, from a dive's .tlog (the
    /// board's SERVO_OUTPUT_RAW and SCALED_PRESSURE2); fits the inertia,
    /// buoyancy and drag (--model and the orders do not apply).
    Heave,
}

#[derive(Args)]
pub struct IdentifyArgs {
    /// A .tlog (rovpilot's or MAVProxy's) or a CSV with t_s, u_pwm and yaw_rad columns.
    pub log: PathBuf,
    /// Which axis.
    #[arg(long, value_enum, default_value = "yaw")]
    pub axis: IdentAxis,
    /// Heave: the water's specific gravity (BARO_SPEC_GRAV: 1.0 fresh, 1.024 sea).
    #[arg(long, value_name = "SG", default_value_t = 1.0)]
    pub spec_grav: f64,
    /// Model structure.
    #[arg(long, value_enum, default_value = "armax")]
    pub model: IdentModel,
    /// Poles.
    #[arg(long, default_value_t = 2)]
    pub na: usize,
    /// Input coefficients (tf: zeros + 1). Default: 1 for tf, 2 for ARX/ARMAX.
    #[arg(long)]
    pub nb: Option<usize>,
    /// Noise coefficients (ARMAX).
    #[arg(long, default_value_t = 1)]
    pub nc: usize,
    /// Input delay, samples.
    #[arg(long, default_value_t = 1)]
    pub nk: usize,
    /// Sample period of the resampled data, s.
    #[arg(long, default_value_t = 0.02)]
    pub dt: f64,
    /// Share of the record, at its end, kept for validation.
    #[arg(long, default_value_t = 1.0 / 3.0)]
    pub validation: f64,
    /// Only the data from this many seconds into the record...
    #[arg(long, value_name = "S")]
    pub from: Option<f64>,
    /// ...up to this many seconds.
    #[arg(long, value_name = "S")]
    pub to: Option<f64>,
    /// Write the model to FILE: as `--plant` takes it (yaw), as JSON for
    /// `analyze depth --heave` (heave).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Also write the resampled input and output (t_s,u_pwm,yaw_rad) to FILE.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct AutotuneArgs {
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// The loop tuned: the heading (YAW_KP/KI: a yaw experiment, ARMAX, the
    /// GA) or depth (ALT_HOLD: a dive of throttle steps in MANUAL, the heave
    /// model, --method on the depth loop, the depth benchmark through the
    /// daemon; --duration and --seed are the dive's).
    #[arg(long, value_enum, default_value = "yaw")]
    pub axis: super::args_design::TuneAxis,
    /// Depth: the registry's method on the depth loop.
    #[arg(long, default_value = "ga")]
    pub method: String,
    /// Depth: how long each throttle level of the dive is held, s.
    #[arg(long, value_name = "S", default_value_t = 3.0)]
    pub step: f64,
    /// Depth: the dive stays above this depth, m.
    #[arg(long, value_name = "M", default_value_t = 5.0)]
    pub max_depth: f64,
    /// Depth: BARO_SPEC_GRAV of the water (1.0 fresh, 1.024 sea).
    #[arg(long, value_name = "SG", default_value_t = 1.0)]
    pub spec_grav: f64,
    /// Depth: the search's population and iterations.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(4..=1000))]
    pub population: u32,
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=10000))]
    pub iterations: u32,
    /// Folder for the report, the experiment's log, the plots and restore.parm.
    #[arg(long, value_name = "DIR", default_value = "autotune")]
    pub report: PathBuf,
    /// Set the gains without asking.
    #[arg(long)]
    pub yes: bool,
    /// Instead: set the gains saved in FILE (a restore.parm) on the vehicle.
    #[arg(long, value_name = "FILE")]
    pub restore: Option<PathBuf>,
    /// Requirements (the paper's): largest peak time, s...
    #[arg(long, default_value_t = 3.0)]
    pub max_peak_time: f64,
    /// ...largest overshoot, percent...
    #[arg(long, default_value_t = 20.0)]
    pub max_overshoot: f64,
    /// ...largest 2 % settling time, s.
    #[arg(long, default_value_t = 5.0)]
    pub max_settling: f64,
    /// Robustness constraints: smallest phase margin of the loop, degrees...
    #[arg(long, default_value_t = 40.0)]
    pub min_phase_margin: f64,
    /// ...and largest overshoot with 1.5 times the inertia, percent.
    #[arg(long, default_value_t = 35.0)]
    pub max_overshoot_heavy: f64,
    /// GA seed.
    #[arg(long, default_value_t = 1)]
    pub ga_seed: u64,
}
