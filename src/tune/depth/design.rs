//! The registry's five methods on the depth loop: each gives ALT_HOLD a law
//! ([`Law`]: the cascade's `PSC_*`, or the LQI's `DEPTH_LQI_*`), flown on
//! the depth benchmark ([`crate::control::depth_sim`]) and analysed linearly
//! ([`super::linear`]).
//!
//! - root locus: the position and velocity gains that put the outer loop's
//!   pair at the damping of `--overshoot` and the frequency of `--settling`
//!   (or `--wn`), the acceleration loop taken as fast (`s^2 + Kv s + Kv Kp`:
//!   `Kv = 2 zeta wn`, `Kp = wn / (2 zeta)`); the full loop's poles are
//!   reported beside the target, the acceleration PID kept;
//! - GA, MPA: the acceleration PID's P and I (what must scale with the
//!   vehicle's mass; the outer gains kept), minimising the benchmark's cost
//!   (hold, bounce, overrun, effort) with the heading's search tuners as
//!   they are, through a custom [`Problem`];
//! - LQR: the LQI's depth row from its weights (the stacked design of
//!   [`super::super::mimo`] on this plant's inertia and drag);
//! - robust: the acceleration PID on a log grid, then a pattern search; a
//!   candidate must keep `--pm-deg` and `--gm-db` with the sampled loop's
//!   delay at every inertia scale (0.5, 1, 1.5: hard), and then has the
//!   least worst-case benchmark cost over them.
//!
//! In: the method's [`DesignSettings`] and a [`DepthProblem`]. Out: a
//! [`DepthDesign`], or a [`TuneError`] for bad settings.

use super::super::ga::{Ga, GaConfig};
use super::super::mimo;
use super::super::mpa::{Mpa, MpaConfig};
use super::super::registry::DesignSettings;
use super::super::root_locus::{wn_for_settling, zeta_for_overshoot};
use super::super::tuner::{check, Custom, Observer, Problem, TuneError, Tuner};
use super::linear::{analyse, LoopFigures};
use crate::control::depth::{PscGains, PscLimits};
use crate::control::depth_sim::{cost, fly_law, DepthFigures, HeavePlant, Law, DT_S};

/// The depth loop to design for.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthProblem {
    /// The heave model (the defaults, or one identified from a dive).
    pub plant: HeavePlant,
    /// The gains a method does not set are kept from these.
    pub base: PscGains,
    /// The pilot's limits (`PILOT_SPEED_UP/DN`, `PILOT_ACCEL_Z`).
    pub lim: PscLimits,
    /// The benchmark's noise seed (and the searches').
    pub seed: u64,
    /// The searches' population and iterations (GA, MPA; the robust
    /// search's grid points per axis is the population's square root).
    pub population: usize,
    pub iterations: usize,
}

impl Default for DepthProblem {
    fn default() -> Self {
        DepthProblem {
            plant: HeavePlant::default(),
            base: PscGains::default(),
            lim: PscLimits::from_pilot_cm(15.0, 15.0, 25.0),
            seed: 1,
            population: 20,
            iterations: 30,
        }
    }
}

/// What a method designed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DepthDesign {
    pub method: &'static str,
    #[serde(skip)]
    pub law: Law,
    /// The law as the vehicle's parameters, name and value.
    pub params: Vec<(&'static str, f64)>,
    /// The benchmark flown on the problem's plant.
    pub figures: DepthFigures,
    /// The design cost ([`design_cost`]).
    pub cost: f64,
    pub linear: LoopFigures,
    /// Benchmark flights (or designs) computed.
    pub evaluations: usize,
    /// Figures particular to the method, as lines.
    pub lines: Vec<String>,
}

/// The parameters that hold `law`.
pub fn params_of(law: &Law) -> Vec<(&'static str, f64)> {
    match law {
        Law::Psc(g) => vec![
            ("DEPTH_CTRL", 0.0),
            ("PSC_POSZ_P", g.pos_p),
            ("PSC_VELZ_P", g.vel_p),
            ("PSC_ACCZ_P", g.acc_p),
            ("PSC_ACCZ_I", g.acc_i),
        ],
        Law::Lqi(k) => vec![
            ("DEPTH_CTRL", 1.0),
            ("DEPTH_LQI_P", k.pos_pwm_m),
            ("DEPTH_LQI_D", k.vel_pwm_m_s),
            ("DEPTH_LQI_I", k.int_pwm_m_s),
        ],
    }
}

fn finish(
    method: &'static str,
    p: &DepthProblem,
    law: Law,
    evaluations: usize,
    lines: Vec<String>,
) -> DepthDesign {
    let figures = fly_law(&p.plant, &law, &p.lim, p.seed);
    DepthDesign {
        method,
        params: params_of(&law),
        cost: design_cost(&figures),
        linear: analyse(&p.plant.spec, &law, DT_S),
        law,
        figures,
        evaluations: evaluations + 1,
        lines,
    }
}

fn check_problem(p: &DepthProblem) -> Result<(), TuneError> {
    check(p.population >= 4, "population", "at least 4", p.population)?;
    check(p.iterations >= 1, "iterations", "at least 1", p.iterations)
}

/// Root locus: the outer pair placed, the full loop's poles reported.
pub fn root_locus(
    s: &DesignSettings,
    p: &DepthProblem,
    _obs: &mut dyn Observer,
) -> Result<DepthDesign, TuneError> {
    check(
        s.overshoot_pct > 0.0 && s.overshoot_pct < 100.0,
        "overshoot_pct",
        "within 0..100 (exclusive)",
        s.overshoot_pct,
    )?;
    check(
        s.settling_s.is_finite() && s.settling_s > 0.0,
        "settling_s",
        "a positive time",
        s.settling_s,
    )?;
    let zeta = zeta_for_overshoot(s.overshoot_pct);
    let wn = match s.wn_rad_s {
        Some(w) => {
            check(w.is_finite() && w > 0.0, "wn_rad_s", "positive", w)?;
            w
        }
        None => wn_for_settling(zeta, s.settling_s),
    };
    let g = PscGains {
        vel_p: 2.0 * zeta * wn,
        pos_p: wn / (2.0 * zeta),
        ..p.base
    };
    let target = (-zeta * wn, wn * (1.0 - zeta * zeta).max(0.0).sqrt());
    let law = Law::Psc(g);
    let lin = analyse(&p.plant.spec, &law, DT_S);
    // The closed loop's pole nearest the target pair.
    let nearest = lin
        .poles
        .iter()
        .copied()
        .min_by(|a, b| {
            let d = |q: &(f64, f64)| (q.0 - target.0).hypot(q.1.abs() - target.1);
            d(a).total_cmp(&d(b))
        })
        .unwrap_or((f64::NAN, f64::NAN));
    let lines = vec![
        format!(
            "target pair {:.3} +- {:.3}j (zeta {zeta:.3}, wn {wn:.3} rad/s): Kv {:.3}, Kp {:.3}",
            target.0, target.1, g.vel_p, g.pos_p
        ),
        format!(
            "nearest closed-loop pole with the acceleration loop and the thruster: {:.3} {:+.3}j",
            nearest.0, nearest.1
        ),
    ];
    Ok(finish("root-locus", p, law, 1, lines))
}

/// The hold the searches require under a 1 N step of buoyancy, m: ArduSub's
/// AltitudeHold test scaled to this vehicle (the issue's +-0.05 m).
pub const HOLD_MAX_M: f64 = 0.05;
/// The bounce back after a released stick they allow, m.
pub const BOUNCE_MAX_M: f64 = 0.02;

/// What the searches minimise: the benchmark's [`cost`] (whose effort term
/// alone would trade the hold away for less chatter), plus 1e5 per metre
/// beyond [`HOLD_MAX_M`] and [`BOUNCE_MAX_M`].
pub fn design_cost(f: &DepthFigures) -> f64 {
    cost(f) + 1e5 * ((f.hold_dev_m - HOLD_MAX_M).max(0.0) + (f.bounce_m - BOUNCE_MAX_M).max(0.0))
}

/// The design cost of the acceleration PID's P and I on `p`.
fn accel_cost(p: &DepthProblem, acc_p: f64, acc_i: f64) -> f64 {
    if !(acc_p >= 0.0 && acc_i >= 0.0) {
        return f64::INFINITY;
    }
    let g = PscGains {
        acc_p,
        acc_i,
        ..p.base
    };
    design_cost(&fly_law(&p.plant, &Law::Psc(g), &p.lim, p.seed))
}

/// The phase margin the searches keep in the sampled loop, deg: the
/// benchmark's flights are bounded by the thruster's saturation, so a
/// linearly unstable loop can fly them in a limit cycle that its figures
/// barely show; the searches' penalty keeps them to loops that are stable
/// with this margin.
pub const SEARCH_PM_MIN_DEG: f64 = 30.0;

/// 0 where the sampled loop is stable with [`SEARCH_PM_MIN_DEG`], else a
/// penalty above any benchmark cost (1e4, plus the shortfall).
fn stability_penalty(p: &DepthProblem, acc_p: f64, acc_i: f64) -> f64 {
    let g = PscGains {
        acc_p,
        acc_i,
        ..p.base
    };
    let lin = analyse(&p.plant.spec, &Law::Psc(g), DT_S);
    let pm = lin.sampled_phase_margin_deg.unwrap_or(180.0);
    if !lin.stable {
        2e4
    } else if pm < SEARCH_PM_MIN_DEG {
        1e4 * (1.0 + (SEARCH_PM_MIN_DEG - pm) / SEARCH_PM_MIN_DEG)
    } else {
        0.0
    }
}

/// The searches' box for PSC_ACCZ_P and PSC_ACCZ_I.
pub const ACC_P_BOUNDS: (f64, f64) = (1.0, 40.0);
pub const ACC_I_BOUNDS: (f64, f64) = (0.5, 40.0);

fn search(
    method: &'static str,
    tuner: &dyn Tuner,
    p: &DepthProblem,
    obs: &mut dyn Observer,
) -> Result<DepthDesign, TuneError> {
    let f = |kp: f64, ki: f64| accel_cost(p, kp, ki);
    let pen = |kp: f64, ki: f64| stability_penalty(p, kp, ki);
    let problem = Problem::custom(Custom {
        name: "depth benchmark",
        cost: &f,
    })
    .with_penalty(&pen);
    let o = tuner.tune(&problem, p.seed, obs)?;
    let (acc_p, acc_i) = o.gains.pi().ok_or(TuneError::NoCandidate(method))?;
    let law = Law::Psc(PscGains {
        acc_p,
        acc_i,
        ..p.base
    });
    let lines = vec![format!(
        "PSC_ACCZ_P and PSC_ACCZ_I searched in {ACC_P_BOUNDS:?} x {ACC_I_BOUNDS:?}, the sampled loop stable with {SEARCH_PM_MIN_DEG} deg of phase margin: {} iterations, {}",
        o.iterations, o.termination
    )];
    Ok(finish(method, p, law, o.evaluations, lines))
}

/// The GA on the acceleration PID.
pub fn ga(
    _s: &DesignSettings,
    p: &DepthProblem,
    obs: &mut dyn Observer,
) -> Result<DepthDesign, TuneError> {
    check_problem(p)?;
    let inside = |x: f64, b: (f64, f64)| x.clamp(b.0, b.1);
    let ga = Ga::new(GaConfig {
        kp_bounds: ACC_P_BOUNDS,
        ki_bounds: ACC_I_BOUNDS,
        population: p.population,
        max_generations: p.iterations,
        stall_generations: (p.iterations / 3).max(1),
        elite: 2.min(p.population - 1),
        seed_point: Some((
            inside(p.base.acc_p, ACC_P_BOUNDS),
            inside(p.base.acc_i, ACC_I_BOUNDS),
        )),
        ..GaConfig::default()
    })?;
    search("ga", &ga, p, obs)
}

/// The MPA on the acceleration PID (one box for both gains).
pub fn mpa(
    _s: &DesignSettings,
    p: &DepthProblem,
    obs: &mut dyn Observer,
) -> Result<DepthDesign, TuneError> {
    check_problem(p)?;
    let mpa = Mpa::new(MpaConfig {
        bounds: (ACC_I_BOUNDS.0, ACC_P_BOUNDS.1),
        agents: p.population,
        iterations: p.iterations,
        target_cost: None,
    })?;
    search("mpa", &mpa, p, obs)
}

/// The LQI's depth row from the weights on depth, its speed and its
/// integral, and the input's.
pub fn lqr(
    s: &DesignSettings,
    p: &DepthProblem,
    _obs: &mut dyn Observer,
) -> Result<DepthDesign, TuneError> {
    let (qz, qw, qi) = s.depth_q;
    for (name, v) in [("q_depth", qz), ("q_climb", qw), ("q_depth_int", qi)] {
        check(v.is_finite() && v > 0.0, name, "positive", v)?;
    }
    check(s.r.is_finite() && s.r > 0.0, "r", "positive", s.r)?;
    let mut plant = mimo::paper_plant();
    plant.heave_inertia_kg = p.plant.spec.inertia_kg();
    plant.heave_drag_n_s_m = p.plant.spec.drag_lin_n_s_m;
    plant.n_per_pwm = p.plant.spec.thruster.n_per_pwm;
    let mut w = mimo::depth_weights();
    w.q[3] = qz;
    w.q[4] = qw;
    w.q[6] = qi;
    w.r = s.r;
    let d = mimo::design(&plant, &w)?;
    let lines = vec![format!(
        "Q depth {qz}, climb {qw}, integral {qi}; R {}; cross-axis coupling {:.1e}",
        s.r, d.coupling
    )];
    Ok(finish("lqr", p, Law::Lqi(d.depth_gains()), 1, lines))
}

/// The inertia scales the robust method holds at.
pub const INERTIA_SCALES: [f64; 3] = [0.5, 1.0, 1.5];

/// How far `g` misses the margins at any inertia (0: met everywhere), and
/// its worst benchmark cost over them.
fn robust_score(s: &DesignSettings, p: &DepthProblem, g: &PscGains) -> (f64, f64) {
    let dt = if s.sample_hz > 0.0 {
        1.0 / s.sample_hz
    } else {
        DT_S
    };
    let (mut short, mut worst) = (0.0, 0.0f64);
    for k in INERTIA_SCALES {
        let mut plant = p.plant;
        plant.spec.mass_kg *= k;
        plant.spec.added_mass_kg *= k;
        let lin = analyse(&plant.spec, &Law::Psc(*g), dt);
        let (gm, pm) = if s.sample_hz > 0.0 {
            (lin.sampled_gain_margin_db, lin.sampled_phase_margin_deg)
        } else {
            (lin.gain_margin_db, lin.phase_margin_deg)
        };
        if !lin.stable {
            short += 10.0;
        }
        short += (1.0 - pm.unwrap_or(180.0) / s.pm_min_deg).max(0.0);
        short += (1.0 - gm.unwrap_or(f64::INFINITY) / s.gm_min_db).max(0.0);
        worst = worst.max(design_cost(&fly_law(&plant, &Law::Psc(*g), &p.lim, p.seed)));
    }
    (short, worst)
}

/// Margins at every inertia first (hard), then the worst-case cost.
pub fn robust(
    s: &DesignSettings,
    p: &DepthProblem,
    _obs: &mut dyn Observer,
) -> Result<DepthDesign, TuneError> {
    check_problem(p)?;
    check(
        s.pm_min_deg.is_finite() && s.pm_min_deg > 0.0,
        "pm_min_deg",
        "positive",
        s.pm_min_deg,
    )?;
    check(
        s.gm_min_db.is_finite() && s.gm_min_db > 0.0,
        "gm_min_db",
        "positive",
        s.gm_min_db,
    )?;
    check(
        s.sample_hz.is_finite() && s.sample_hz >= 0.0,
        "sample_hz",
        "0 (continuous) or a positive rate",
        s.sample_hz,
    )?;
    let n = ((p.population as f64).sqrt().round() as usize).max(2);
    let at = |b: (f64, f64), i: usize| b.0 * (b.1 / b.0).powf(i as f64 / (n - 1) as f64);
    let better = |a: (f64, f64), b: (f64, f64)| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1);
    let mut evals = 0;
    let mut best = (p.base, (f64::INFINITY, f64::INFINITY));
    for i in 0..n {
        for j in 0..n {
            let g = PscGains {
                acc_p: at(ACC_P_BOUNDS, i),
                acc_i: at(ACC_I_BOUNDS, j),
                ..p.base
            };
            let sc = robust_score(s, p, &g);
            evals += INERTIA_SCALES.len();
            if better(sc, best.1) {
                best = (g, sc);
            }
        }
    }
    // Pattern search: compass steps by a factor, halved (in log) on failure.
    let mut step = (ACC_P_BOUNDS.1 / ACC_P_BOUNDS.0).powf(0.5 / (n - 1) as f64);
    for _ in 0..p.iterations {
        let g0 = best.0;
        let mut moved = false;
        for (dp, di) in [
            (step, 1.0),
            (1.0 / step, 1.0),
            (1.0, step),
            (1.0, 1.0 / step),
        ] {
            let g = PscGains {
                acc_p: (g0.acc_p * dp).clamp(ACC_P_BOUNDS.0, ACC_P_BOUNDS.1),
                acc_i: (g0.acc_i * di).clamp(ACC_I_BOUNDS.0, ACC_I_BOUNDS.1),
                ..g0
            };
            let sc = robust_score(s, p, &g);
            evals += INERTIA_SCALES.len();
            if better(sc, best.1) {
                best = (g, sc);
                moved = true;
            }
        }
        if !moved {
            step = step.sqrt();
            if step < 1.005 {
                break;
            }
        }
    }
    let (g, (short, worst)) = best;
    let lines = vec![
        format!(
            "margins {} dB / {} deg {} at inertia x{INERTIA_SCALES:?}{}",
            s.gm_min_db,
            s.pm_min_deg,
            if short == 0.0 { "met" } else { "MISSED" },
            if s.sample_hz > 0.0 {
                format!(", sampled at {} Hz", s.sample_hz)
            } else {
                ", continuous".to_string()
            }
        ),
        format!("worst benchmark cost over the inertias {worst:.2}"),
    ];
    let mut d = finish("robust", p, Law::Psc(g), evals, lines);
    d.lines
        .push(format!("margin shortfall {short:.3} (0: met)"));
    Ok(d)
}
