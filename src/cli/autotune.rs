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
        std::io::stdout().flush()?;
        let mut line = String::new();
        std::io::stdin().lock().read_line(&mut line)?;
        Ok(line.trim().eq_ignore_ascii_case("y"))
    }
}

pub fn autotune(a: AutotuneArgs) -> anyhow::Result<()> {
    if let Some(file) = &a.restore {
        autotune::restore(file, &a.experiment.connect, &mut |name, v| {
            println!("{name} = {v} (set and echoed)")
        })?;
        return Ok(());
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
