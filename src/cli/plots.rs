//! `rovpilot plot` (binary only): picks the controllers and settings, runs
//! what a figure needs (GA runs for the scatter, with a progress bar), and
//! writes SVG or PNG files through the library's [`rovpilot::plot`].

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

use super::args::{FigureArg, FormatArg, PlotArgs};
use super::design::parse_pi;
use rovpilot::model::plants::{Model, PlantSpec};
use rovpilot::plot::{figures, render, Panel};
use rovpilot::tune::ga::{Ga, GaConfig};
use rovpilot::tune::robust::{Controller, SimSettings, PAPER_INERTIA_SCALES};
use rovpilot::tune::{Cost, CostConfig, Outcome, Problem, Quiet, Tuner};

const LIMIT_PWM: f32 = 400.0;

fn name(f: FigureArg) -> &'static str {
    match f {
        FigureArg::Steps => "steps",
        FigureArg::Bode => "bode",
        FigureArg::Inertia => "inertia",
        FigureArg::RootLocus => "root-locus",
        FigureArg::GaScatter => "ga-scatter",
        FigureArg::All => "all",
    }
}

fn controllers(a: &PlotArgs) -> anyhow::Result<Vec<Controller>> {
    let mut list: Vec<Controller> = a.pi.iter().map(|s| parse_pi(s)).collect::<Result<_, _>>()?;
    let lqr = || {
        Controller::paper()
            .into_iter()
            .find(|c| matches!(c, Controller::Lqr { .. }))
    };
    if list.is_empty() {
        list = Controller::paper();
    } else if a.lqr {
        list.extend(lqr());
    }
    Ok(list)
}

/// The GA runs of figure 19: `runs` seeds for each cost function.
fn ga_runs(plant: &PlantSpec, runs: u32, seed: u64) -> anyhow::Result<Vec<(Cost, Vec<Outcome>)>> {
    let costs = [Cost::Itae, Cost::Ise, Cost::Iae];
    let bar = indicatif::ProgressBar::new(costs.len() as u64 * runs as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("GA runs {bar:30} {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let ga = Ga::new(GaConfig::default())?;
    let out = costs
        .iter()
        .map(|&cost| {
            let cfg = CostConfig {
                cost,
                ..CostConfig::default()
            };
            let problem = Problem::new(plant.clone(), cfg)?;
            let rs = (0..runs as u64)
                .map(|k| {
                    let r = ga.tune(&problem, seed + k, &mut Quiet);
                    bar.inc(1);
                    r
                })
                .collect::<Result<_, _>>()?;
            Ok((cost, rs))
        })
        .collect();
    bar.finish_and_clear();
    out
}

/// The title and panels of one figure.
fn figure(a: &PlotArgs, f: FigureArg, plant: &PlantSpec) -> anyhow::Result<(String, Vec<Panel>)> {
    let sim = SimSettings {
        horizon_s: 12.0,
        ..SimSettings::default()
    };
    let model = match &plant.model {
        Model::Tf => "tf (equation 18)".to_string(),
        Model::Armax => "armax (equation 20)".to_string(),
        Model::FirstPrinciples => "first-principles (equation 11)".to_string(),
        Model::Custom(tf) => format!("tf {:?} / {:?}", tf.num, tf.den),
    };
    let list = controllers(a)?;
    Ok(match f {
        FigureArg::Steps => {
            // The paper's LQR was designed on equation 18 (no zeros).
            let usable: Vec<Controller> = list
                .iter()
                .filter(|c| {
                    !matches!(c, Controller::Lqr { .. }) || plant.transfer_function().num.len() == 1
                })
                .cloned()
                .collect();
            (
                format!("0.5 rad heading step on {model}"),
                figures::step_responses(plant, &usable, &sim, LIMIT_PWM)?,
            )
        }
        FigureArg::Bode => (
            format!("Bode plots on {model}"),
            figures::bode(plant, &list),
        ),
        FigureArg::Inertia => {
            let (kp, ki) = list
                .iter()
                .find_map(|c| match c {
                    Controller::Pi { name, kp, ki } if !a.pi.is_empty() || name == "GA" => {
                        Some((*kp, *ki))
                    }
                    _ => None,
                })
                .context("the inertia sweep needs a PI controller")?;
            (
                format!("Inertia study on {model}"),
                figures::inertia_sweep(plant, kp, ki, &sim, &PAPER_INERTIA_SCALES, LIMIT_PWM)?,
            )
        }
        FigureArg::RootLocus => {
            if !(a.zeta > 0.0 && a.zeta < 1.0 && a.wn.is_finite() && a.wn > 0.0) {
                bail!("--zeta must be within 0..1 and --wn positive");
            }
            if a.kp_set.is_empty() || a.kp_set.iter().any(|k| !(k.is_finite() && *k >= 0.0)) {
                bail!("--kp-set needs finite gains >= 0");
            }
            (
                format!("Multi-parameter root locus on {model}"),
                figures::root_locus_contour(plant, &a.kp_set, 200.0, a.zeta, a.wn),
            )
        }
        FigureArg::GaScatter => (
            format!("GA gains per cost function on {model}"),
            figures::ga_scatter(&ga_runs(plant, a.runs, a.seed)?),
        ),
        FigureArg::All => bail!("`all` is not one figure"),
    })
}

fn write(path: &Path, title: &str, panels: &[Panel]) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    }
    render(path, title, panels)?;
    println!("wrote {}", path.display());
    Ok(())
}

pub fn plot(a: PlotArgs) -> anyhow::Result<()> {
    let plant = a.plant.spec()?;
    let exts: &[&str] = match a.format {
        FormatArg::Svg => &["svg"],
        FormatArg::Png => &["png"],
        FormatArg::Both => &["svg", "png"],
    };
    let figs: Vec<FigureArg> = if a.figure == FigureArg::All {
        vec![
            FigureArg::Steps,
            FigureArg::Bode,
            FigureArg::Inertia,
            FigureArg::RootLocus,
            FigureArg::GaScatter,
        ]
    } else {
        vec![a.figure]
    };
    // One file named by --out, or FIGURE.EXT files in a folder.
    let single = a.figure != FigureArg::All
        && a.out
            .as_ref()
            .is_some_and(|o| o.extension().is_some() && !o.is_dir());
    for f in figs {
        let (title, panels) = figure(&a, f, &plant)?;
        if single {
            if let Some(o) = &a.out {
                write(o, &title, &panels)?;
            }
            continue;
        }
        let dir = a.out.clone().unwrap_or_else(|| PathBuf::from("plots"));
        for ext in exts {
            write(&dir.join(format!("{}.{ext}", name(f))), &title, &panels)?;
        }
    }
    Ok(())
}
