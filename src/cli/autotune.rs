//! `rovpilot autotune` (binary only): the settings from the command line,
//! [`rovpilot::workflow::autotune`] with the stages printed and the
//! confirmation asked on the terminal, or `--restore`.

use std::io::{BufRead, Write};

use super::args::AutotuneArgs;
use super::ident::{experiment_settings, NoteShower};
use rovpilot::workflow::autotune::{self, AutotuneSettings, Observer};
use rovpilot::workflow::experiment::{Note, Outcome};

/// The stages on stdout, the experiment's notes on stderr (its progress as
/// a bar), and the question on the terminal unless `--yes`.
struct Terminal {
    yes: bool,
    notes: NoteShower,
}

impl Observer for Terminal {
    fn stage(&mut self, line: &str) {
        println!("{line}");
    }

    fn experiment_note(&mut self, note: &Note) {
        self.notes.show(note);
    }

    fn experiment_done(&mut self, outcome: &Outcome) {
        self.notes.done();
        println!("{outcome}");
    }

    fn confirm(&mut self, kp: f64, ki: f64) -> std::io::Result<bool> {
        if self.yes {
            return Ok(true);
        }
        print!(
            "set YAW_KP {:.1} and YAW_KI {:.2} on the vehicle? [y/N] ",
            kp, ki
        );
        ask()
    }

    fn confirm_set(&mut self, what: &str) -> std::io::Result<bool> {
        if self.yes {
            return Ok(true);
        }
        print!("set {what} on the vehicle? [y/N] ");
        ask()
    }
}

/// A yes from the terminal.
fn ask() -> std::io::Result<bool> {
    std::io::stdout().flush()?;
    let mut line = String::new();
    std::io::stdin().lock().read_line(&mut line)?;
    Ok(line.trim().eq_ignore_ascii_case("y"))
}

pub fn autotune(a: AutotuneArgs) -> anyhow::Result<()> {
    if let Some(file) = &a.restore {
        autotune::restore(file, &a.experiment.connect, &mut |name, v| {
            println!("{name} = {v} (set and echoed)")
        })?;
        return Ok(());
    }
    if a.axis == super::args_design::TuneAxis::Depth {
        return depth(a);
    }
    let s = AutotuneSettings {
        experiment: experiment_settings(&a.experiment),
        report_dir: a.report.clone(),
        max_peak_time_s: a.max_peak_time,
        max_overshoot_pct: a.max_overshoot,
        max_settling_s: a.max_settling,
        min_phase_margin_deg: a.min_phase_margin,
        max_overshoot_heavy_pct: a.max_overshoot_heavy,
        ga: rovpilot::tune::ga::GaConfig::default(),
        ga_seed: a.ga_seed,
    };
    let mut terminal = Terminal {
        yes: a.yes,
        notes: NoteShower::default(),
    };
    let done = autotune::autotune(&s, &mut terminal);
    terminal.notes.done();
    done?;
    Ok(())
}

/// `autotune --axis depth`.
fn depth(a: AutotuneArgs) -> anyhow::Result<()> {
    use rovpilot::tune::registry::DesignSettings;
    use rovpilot::workflow::autotune_depth::{autotune_depth, DepthAutotuneSettings};
    anyhow::ensure!(
        rovpilot::tune::registry::method(&a.method).is_some(),
        "--method {}: one of root-locus, ga, mpa, lqr, robust",
        a.method
    );
    let s = DepthAutotuneSettings {
        connect: a.experiment.connect.clone(),
        step_s: a.step,
        duration_s: a.experiment.duration,
        seed: a.experiment.seed,
        arm: a.experiment.arm,
        max_depth_m: a.max_depth,
        spec_grav: a.spec_grav,
        report_dir: a.report.clone(),
        method: a.method.clone(),
        design: DesignSettings {
            overshoot_pct: 5.0,
            settling_s: 2.0,
            pm_min_deg: 30.0,
            gm_min_db: 6.0,
            ..DesignSettings::default()
        },
        population: a.population as usize,
        iterations: a.iterations as usize,
    };
    let mut terminal = Terminal {
        yes: a.yes,
        notes: NoteShower::default(),
    };
    autotune_depth(&s, &mut terminal)?;
    Ok(())
}
