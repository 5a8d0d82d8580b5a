//! `rovpilot experiment` and `rovpilot identify` (binary only): the settings
//! from the command line, [`rovpilot::workflow::experiment`] and
//! [`rovpilot::workflow::identify`], and what they return printed.

use super::args::{ExperimentArgs, IdentAxis, IdentModel, IdentifyArgs};
use rovpilot::ident::Kind;
use rovpilot::workflow::experiment::{self, ExperimentSettings, Note};
use rovpilot::workflow::identify::{self, IdentifySettings};
use rovpilot::workflow::identify_heave::{identify_heave, HeaveSettings};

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
    let mut shown = NoteShower::default();
    let done = experiment::experiment(&experiment_settings(&a), &mut |n| shown.show(n));
    shown.done();
    println!("{}", done?);
    Ok(())
}

/// The experiment's notes on stderr, its progress as a bar (drawn on a
/// terminal only: indicatif draws nothing otherwise).
#[derive(Default)]
pub struct NoteShower {
    bar: Option<indicatif::ProgressBar>,
}

impl NoteShower {
    pub fn show(&mut self, n: &Note) {
        match n {
            Note::Progress {
                elapsed_s,
                duration_s,
            } => {
                let bar = self.bar.get_or_insert_with(|| {
                    let b = indicatif::ProgressBar::new(duration_s.ceil() as u64);
                    b.set_style(
                        indicatif::ProgressStyle::with_template(
                            "experiment {bar:30} {pos}/{len} s (eta {eta})",
                        )
                        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                    );
                    b
                });
                bar.set_position(elapsed_s.round() as u64);
            }
            n => match &self.bar {
                Some(b) => b.suspend(|| eprintln!("{n}")),
                None => eprintln!("{n}"),
            },
        }
    }

    /// The signal is over: the bar goes.
    pub fn done(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

pub fn identify(a: IdentifyArgs) -> anyhow::Result<()> {
    if a.axis == IdentAxis::Heave {
        let s = HeaveSettings {
            log: &a.log,
            spec_grav: a.spec_grav,
            validation_fraction: a.validation,
            from_s: a.from,
            to_s: a.to,
            out: a.out.as_deref(),
        };
        let fit = identify_heave(&s)?;
        if a.json {
            println!("{}", serde_json::to_string(&fit)?);
        } else {
            print!("{}", fit.summary());
            if let Some(out) = &a.out {
                println!(
                    "written to {} (rovpilot analyze depth --heave {0})",
                    out.display()
                );
            }
        }
        return Ok(());
    }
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
