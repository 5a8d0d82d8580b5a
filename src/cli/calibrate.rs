//! `rovpilot calibrate` (binary only): its command line, the question on
//! the terminal before the thrusters move, [`rovpilot::workflow::calibrate`]
//! and what it returns printed.

use std::io::{BufRead, Write};
use std::path::PathBuf;

use clap::{Args, Subcommand};

use rovpilot::workflow::calibrate::{self, WaterSettings};

#[derive(Subcommand)]
pub enum CalibrateCmd {
    /// The compass in the water, yaw only: turn the vehicle on its own yaw
    /// thrusters in MANUAL through two full turns (or fit a recorded
    /// dive's), fit the horizontal hard and soft iron, set them, disarm.
    Compass(CompassArgs),
    /// Each thruster's field on the compass (compassmot, per thruster): the
    /// vehicle runs each thruster through its range in turn while disarmed,
    /// fits the field per amp and saves COMPASS_PMOTn_*.
    Motors(MotorsArgs),
}

#[derive(Args)]
pub struct MotorsArgs {
    /// Where the vehicle is.
    #[arg(long, value_name = "URL", default_value = "tcp:127.0.0.1:5760")]
    pub connect: String,
    /// Do not ask before the thrusters move.
    #[arg(long)]
    pub yes: bool,
}

fn ask(question: &str) -> anyhow::Result<()> {
    print!("{question} [y/N] ");
    std::io::stdout().flush()?;
    let mut line = String::new();
    std::io::stdin().lock().read_line(&mut line)?;
    if !line.trim().eq_ignore_ascii_case("y") {
        anyhow::bail!("not confirmed; nothing moved");
    }
    Ok(())
}

fn motors(a: MotorsArgs) -> anyhow::Result<()> {
    if !a.yes {
        ask("each thruster will run to 70 % both ways, one at a time, for 42 s; clear around the vehicle?")?;
    }
    let saved = calibrate::calibrate_motors(&a.connect, &mut |s| {
        eprintln!(
            "thrust {:5.1} %  current {:5.2} A  interference {:3} %",
            s.throttle_pct, s.current_a, s.interference_pct
        )
    })?;
    for (name, v) in &saved {
        println!("{name:<16} {v}");
    }
    println!("saved on the vehicle (COMPASS_PMOT_EN 1)");
    Ok(())
}

#[derive(Args)]
pub struct CompassArgs {
    /// Where the vehicle is: tcp:127.0.0.1:5760, udpin:0.0.0.0:14550 or udpout:HOST:PORT
    /// (with --log: where to save the result; without it the result is printed only).
    #[arg(long, value_name = "URL")]
    pub connect: Option<String>,
    /// Fit from this recorded dive (its SCALED_IMU) instead of turning the vehicle.
    #[arg(long, value_name = "DIVE.tlog")]
    pub log: Option<PathBuf>,
    /// Arm the vehicle if it is disarmed (it is disarmed again at the end).
    #[arg(long)]
    pub arm: bool,
    /// Do not ask before the thrusters move.
    #[arg(long)]
    pub yes: bool,
    /// Yaw stick while turning (MANUAL_CONTROL r, 100..1000).
    #[arg(long, value_name = "R", default_value_t = 300,
          value_parser = clap::value_parser!(i16).range(100..=1000))]
    pub stick: i16,
    /// Full turns to make (at least 2).
    #[arg(long, default_value_t = 2.0)]
    pub turns: f64,
    /// Give up turning after this long, s.
    #[arg(long, value_name = "S", default_value_t = 240.0)]
    pub max_time: f64,
}

pub fn calibrate(cmd: CalibrateCmd) -> anyhow::Result<()> {
    let a = match cmd {
        CalibrateCmd::Compass(a) => a,
        CalibrateCmd::Motors(a) => return motors(a),
    };
    if !(a.turns.is_finite() && a.turns >= 2.0) {
        anyhow::bail!("--turns must be at least 2 (the fit needs two full turns)");
    }
    if a.log.is_none() && a.connect.is_some() && !a.yes {
        print!(
            "the vehicle will turn on its thrusters through {} full turns; clear around it? [y/N] ",
            a.turns
        );
        std::io::stdout().flush()?;
        let mut line = String::new();
        std::io::stdin().lock().read_line(&mut line)?;
        if !line.trim().eq_ignore_ascii_case("y") {
            anyhow::bail!("not confirmed; nothing moved");
        }
    }
    let s = WaterSettings {
        connect: a.connect.clone(),
        log: a.log.clone(),
        arm: a.arm,
        stick: a.stick,
        turns: a.turns,
        max_time_s: a.max_time,
    };
    let out = calibrate::calibrate_compass(&s, &mut |n| eprintln!("{n}"))?;
    let f = &out.fit;
    println!(
        "turned {:.0} deg; horizontal field {:.0} mGauss; fit residual {:.1} mGauss, heading against the gyro {:.2} deg RMS",
        f.turned_rad.to_degrees(),
        f.horizontal_mgauss,
        f.fitness_mgauss,
        f.gyro_rms_rad.to_degrees()
    );
    let shown = if out.saved.is_empty() {
        &out.params
    } else {
        &out.saved
    };
    for (name, v) in shown {
        println!("{name:<16} {v}");
    }
    println!(
        "{}",
        if out.saved.is_empty() {
            "not saved (no --connect): set these with `param load` or `rovpilot params import`"
        } else {
            "saved on the vehicle"
        }
    );
    Ok(())
}
