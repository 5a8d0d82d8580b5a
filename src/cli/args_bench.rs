//! `analyze benchmark`'s command line (binary only): which plants and
//! inertias, the seed, the holds' lengths, the search's budget, threads,
//! and the output (Markdown, JSON, a figure). Checked by
//! [`rovpilot::benchmark::Settings`] before anything is flown.

use clap::Args;

#[derive(Args)]
pub struct BenchmarkArgs {
    /// Plants, comma-separated (tf, armax, first-principles).
    #[arg(long, value_delimiter = ',', default_value = "tf,armax")]
    pub plants: Vec<String>,
    /// Inertia scales, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.5,1.0,1.5")]
    pub inertia: Vec<f64>,
    /// Seed of the sensor noise and of the tuner's search.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Station keeping, simulated s.
    #[arg(long, default_value_t = 120.0)]
    pub station_s: f64,
    /// Drift hold with a 1 deg/s gyro bias, simulated s.
    #[arg(long, default_value_t = 600.0)]
    pub drift_s: f64,
    /// Candidates the search tries per structure and plant (0: no searched rows).
    #[arg(long, default_value_t = 120)]
    pub tune: usize,
    /// Worker threads.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Print the Markdown table (the default).
    #[arg(long, conflicts_with = "json")]
    pub markdown: bool,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also draw the 90 deg steps and the bounce-back (first plant, nominal inertia) to FILE (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<std::path::PathBuf>,
}
