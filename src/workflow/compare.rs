//! Several controllers side by side on one plant, in the layout of the
//! paper's table 6 (with table 7's margins): `rovpilot analyze compare`.
//!
//! In: [`CompareSettings`] (a plant, the controllers, the step simulated).
//! Out: a [`Comparison`]: one [`Column`] of figures per controller, its JSON
//! form (`--json`) and the table as text ([`Comparison::table`]). Pure
//! maths: nothing is read, written or printed here.

use crate::model::plants::PlantSpec;
use crate::tune::robust::{self, Column, Controller, SimSettings};

/// What to compare.
#[derive(Debug, Clone)]
pub struct CompareSettings {
    pub plant: PlantSpec,
    /// The controllers, in column order. Empty: the paper's four (root locus,
    /// LQR, GA, MPA), the LQR left out, with a note saying why, on a plant it
    /// cannot serve (one with zeros, such as ARMAX).
    pub controllers: Vec<Controller>,
    /// Append the paper's LQR (Annex A) to `controllers`.
    pub paper_lqr: bool,
    /// The step simulated for every column.
    pub sim: SimSettings,
    /// The PI output and integrator limit.
    pub limit_pwm: f32,
}

impl Default for CompareSettings {
    /// The paper's four on equation 18, a 0.5 rad step at 50 Hz, 400 PWM.
    fn default() -> Self {
        CompareSettings {
            plant: PlantSpec::default(),
            controllers: Vec::new(),
            paper_lqr: false,
            sim: SimSettings::default(),
            limit_pwm: 400.0,
        }
    }
}

/// The comparison (its serialised form is `analyze compare --json`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Comparison {
    /// The plant's model, as `{:?}` names it.
    pub plant: String,
    pub controllers: Vec<Column>,
    /// Why a default controller was left out, if one was.
    #[serde(skip)]
    pub note: Option<String>,
    /// The step simulated.
    #[serde(skip)]
    pub sim: SimSettings,
}

/// Why the comparison could not be made.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error(transparent)]
    Robust(#[from] robust::CompareError),
    #[error("the paper's LQR")]
    NoPaperLqr,
}

/// The paper's LQR of Annex A: Q = diag(240, 0.1), R = 1/1000.
pub fn paper_lqr() -> Option<Controller> {
    Controller::paper()
        .into_iter()
        .find(|x| matches!(x, Controller::Lqr { .. }))
}

/// The figures of each controller of `s` on its plant.
pub fn compare(s: &CompareSettings) -> Result<Comparison, CompareError> {
    let mut list = s.controllers.clone();
    if s.paper_lqr {
        list.push(paper_lqr().ok_or(CompareError::NoPaperLqr)?);
    }
    let mut note = None;
    if list.is_empty() {
        list = Controller::paper();
        // The paper's LQR needs a plant without zeros: leave it out, saying
        // why, for one that has them (ARMAX).
        if let Err(robust::CompareError::Lqr { err, .. }) =
            robust::compare(&s.plant, &list[1..2], &s.sim, s.limit_pwm)
        {
            list.remove(1);
            note = Some(format!("LQR left out: {err}"));
        }
    }
    let controllers = robust::compare(&s.plant, &list, &s.sim, s.limit_pwm)?;
    Ok(Comparison {
        plant: format!("{:?}", s.plant.model),
        controllers,
        note,
        sim: s.sim,
    })
}

impl Comparison {
    /// The table: a title line, one row per figure with a column per
    /// controller, and the note, each line ending in a newline.
    pub fn table(&self) -> String {
        let cols = &self.controllers;
        let opt = |v: Option<f64>, unit: &str, inf: &str| {
            v.map_or(inf.to_string(), |x| format!("{x:.1}{unit}"))
        };
        let mut rows: Vec<(String, Vec<String>)> = vec![
            ("".into(), cols.iter().map(|c| c.name.clone()).collect()),
            (
                "Gains".into(),
                cols.iter()
                    .map(|c| match (c.gains.get("kp"), c.gains.get("k")) {
                        (Some(kp), _) => format!("{kp}/{}", c.gains["ki"]),
                        (_, Some(k)) => format!(
                            "K=[{:.0} {:.0}] N={:.0}",
                            k[0].as_f64().unwrap_or(f64::NAN),
                            k[1].as_f64().unwrap_or(f64::NAN),
                            c.gains["n_bar"].as_f64().unwrap_or(f64::NAN)
                        ),
                        _ => "?".into(),
                    })
                    .collect(),
            ),
        ];
        let m = |f: fn(&Column) -> String| cols.iter().map(f).collect::<Vec<_>>();
        rows.push(("T_p".into(), m(|c| format!("{:.2} s", c.metrics.tp_s))));
        rows.push((
            "T_s (2 %)".into(),
            m(|c| format!("{:.2} s", c.metrics.ts2_s)),
        ));
        rows.push((
            "Percentage Overshoot".into(),
            m(|c| format!("{:.1}%", c.metrics.overshoot_pct)),
        ));
        rows.push((
            "Peak effort".into(),
            m(|c| format!("{:.0} PWM", c.metrics.peak_effort_pwm)),
        ));
        rows.push(("ITAE".into(), m(|c| format!("{:.4}", c.metrics.itae))));
        rows.push((
            "GM / PM, loop gain".into(),
            cols.iter()
                .map(|c| match c.phase_margin_deg {
                    Some(_) => format!(
                        "{} / {}",
                        opt(c.gain_margin_db, " dB", "Inf"),
                        opt(c.phase_margin_deg, "°", "none")
                    ),
                    None => "-".into(),
                })
                .collect(),
        ));
        rows.push((
            "GM / PM, table 7 reading".into(),
            cols.iter()
                .map(|c| match c.cl_phase_margin_deg.or(c.cl_gain_margin_db) {
                    Some(_) => format!(
                        "{} / {}",
                        opt(c.cl_gain_margin_db, " dB", "Inf"),
                        opt(c.cl_phase_margin_deg, "°", "none")
                    ),
                    None if c.phase_margin_deg.is_some() => "Inf / none".into(),
                    None => "-".into(),
                })
                .collect(),
        ));
        rows.push((
            "Overshoot at 0.5x / 1.5x inertia".into(),
            cols.iter()
                .map(
                    |c| match (c.overshoot_inertia_half_pct, c.overshoot_inertia_1_5_pct) {
                        (Some(a), Some(b)) => format!("{a:.1}% / {b:.1}%"),
                        _ => "-".into(),
                    },
                )
                .collect(),
        ));
        let w0 = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(0);
        let widths: Vec<usize> = (0..cols.len())
            .map(|i| {
                rows.iter()
                    .map(|r| r.1[i].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let mut out = format!(
            "Performance comparison on {}, {} rad step, {:.0} Hz (the paper's table 6 layout)\n",
            self.plant,
            self.sim.step_rad,
            1.0 / self.sim.dt_s
        );
        for (label, cells) in &rows {
            let mut line = format!("{label:<w0$}");
            for (cell, w) in cells.iter().zip(&widths) {
                line.push_str(&format!("  {cell:>w$}"));
            }
            out.push_str(line.trim_end());
            out.push('\n');
        }
        if let Some(n) = &self.note {
            out.push_str(n);
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::plants::Model;

    /// The cells of the table row labelled `label`.
    fn row<'t>(table: &'t str, label: &str) -> Vec<&'t str> {
        let line = table
            .lines()
            .find(|l| l.starts_with(label))
            .unwrap_or_else(|| panic!("no row {label} in\n{table}"));
        line[label.len()..]
            .split("  ")
            .map(str::trim)
            .filter(|c| !c.is_empty())
            .collect()
    }

    #[test]
    fn the_paper_four_in_table_6_layout() {
        let c = compare(&CompareSettings::default()).unwrap();
        let names: Vec<&str> = c.controllers.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["Root-locus", "LQR", "GA", "MPA"]);
        assert!(c.note.is_none());
        let t = c.table();
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(
            lines[0],
            "Performance comparison on Tf, 0.5 rad step, 50 Hz (the paper's table 6 layout)"
        );
        assert_eq!(row(lines[1], ""), ["Root-locus", "LQR", "GA", "MPA"]);
        // The rows in table 6's order, then table 7's margins and the
        // robustness study.
        let labels = [
            "Gains",
            "T_p",
            "T_s (2 %)",
            "Percentage Overshoot",
            "Peak effort",
            "ITAE",
            "GM / PM, loop gain",
            "GM / PM, table 7 reading",
            "Overshoot at 0.5x / 1.5x inertia",
        ];
        for (line, label) in lines[2..].iter().zip(labels) {
            assert!(line.starts_with(label), "{line:?} is not {label}");
        }
        assert_eq!(lines.len(), 2 + labels.len());
        // docs/design.md's figures on equation 18.
        assert_eq!(
            row(&t, "Gains"),
            [
                "230.0/90.0",
                "K=[457 147] N=491",
                "260.0/70.0",
                "300.0/82.0"
            ]
        );
        assert_eq!(row(&t, "T_p"), ["2.02 s", "1.96 s", "1.86 s", "1.70 s"]);
        assert_eq!(
            row(&t, "Percentage Overshoot"),
            ["24.3%", "1.7%", "19.6%", "22.8%"]
        );
        assert_eq!(row(&t, "T_s (2 %)")[2], "4.32 s");
        // The LQR has no PI loop gain to read margins from.
        assert_eq!(row(&t, "GM / PM, loop gain")[1], "-");
        let j = serde_json::to_value(&c).unwrap();
        assert_eq!(j["plant"], "Tf");
        assert_eq!(j["controllers"].as_array().unwrap().len(), 4);
        assert!(j.get("note").is_none());
    }

    #[test]
    fn the_lqr_is_left_out_on_a_plant_with_zeros_and_named_ones_kept() {
        let armax = CompareSettings {
            plant: PlantSpec {
                model: Model::Armax,
                ..PlantSpec::default()
            },
            ..CompareSettings::default()
        };
        let c = compare(&armax).unwrap();
        assert_eq!(c.controllers.len(), 3);
        let note = c.note.clone().unwrap();
        assert!(note.starts_with("LQR left out"), "{note}");
        assert!(c.table().ends_with(&format!("{note}\n")));
        let two = CompareSettings {
            controllers: vec![
                Controller::Pi {
                    name: "A".into(),
                    kp: 300.0,
                    ki: 76.9,
                },
                Controller::Pi {
                    name: "B".into(),
                    kp: 100.0,
                    ki: 10.0,
                },
            ],
            paper_lqr: true,
            ..CompareSettings::default()
        };
        let c = compare(&two).unwrap();
        let names: Vec<&str> = c.controllers.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["A", "B", "LQR"]);
        assert!(c.controllers[0].metrics.itae < c.controllers[1].metrics.itae);
    }
}
