//! `rovpilot experiment` and `rovpilot identify` (binary only): the settings
//! from the command line, [`rovpilot::workflow::experiment`] and
//! [`rovpilot::workflow::identify`], and what they return printed.

use super::args::{ExperimentArgs, IdentModel, IdentifyArgs};
use rovpilot::ident::Kind;
use rovpilot::workflow::experiment::{self, ExperimentSettings};
use rovpilot::workflow::identify::{self, IdentifySettings};

/// The experiment the arguments describe (also autotune's).
pub fn experiment_settings(a: &ExperimentArgs) -> ExperimentSettings {
    ExperimentSettings {
        connect: a.connect.clone(),
        signal: a.signal,
        amplitude_pwm: a.amplitude,
        period_s: a.period,
        duration_s: a.duration,
        seed: a.seed,
        arm: a.arm,
        tlog: a.tlog.clone(),
    }
}

pub fn experiment(a: ExperimentArgs) -> anyhow::Result<()> {
    let done = experiment::experiment(&experiment_settings(&a), &mut |n| eprintln!("{n}"))?;
    println!("{done}");
    Ok(())
}

pub fn identify(a: IdentifyArgs) -> anyhow::Result<()> {
    let s = IdentifySettings {
        log: a.log,
        kind: match a.model {
            IdentModel::Tf => Kind::Tf,
            IdentModel::Arx => Kind::Arx,
            IdentModel::Armax => Kind::Armax,
        },
        na: a.na,
        nb: a.nb,
        nc: a.nc,
        nk: a.nk,
        dt_s: a.dt,
        validation_fraction: a.validation,
        from_s: a.from,
        to_s: a.to,
        model_out: a.out,
        csv_out: a.csv,
    };
    let id = identify::identify(&s)?;
    if a.json {
        println!("{}", serde_json::to_string(&id.identified)?);
    } else {
        print!("{}", id.summary());
    }
    Ok(())
}
