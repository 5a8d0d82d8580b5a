//! The depth loop linearised at rest, for its poles and margins: the heave
//! model (inertia with added mass, the linear drag, the thruster's gain and
//! lag; the quadratic drag and the dead zone vanish at rest) closed by
//! either of ALT_HOLD's laws, the loop broken at the vertical thruster's
//! input.
//!
//! The cascade (ArduSub's, in its units: the acceleration error in cm/s^2,
//! the PID's output in thousandths of throttle, [`PWM_PER_THROTTLE`]) near
//! its target, where the square-root controller is linear:
//!
//! `L(s) = 0.1 k_t w_c (d s^2 + p s + i) (s^2 + Kv s + Kv Kp)
//!         / (s^2 (s + w_c) (tau s + 1) (M s + c))`
//!
//! with `k_t` N/us, `w_c` the error filter's corner, `M` the inertia and `c`
//! the drag; the LQI's depth row: `L(s) = k_t (D s^2 + P s + I) / (s^2 (tau
//! s + 1) (M s + c))`. Both are type 2: the depth's integrator and the
//! controller's. The estimator is taken as exact (its 1 s complementary
//! filter sits outside this loop's band, and the benchmark flies it).
//!
//! In: a [`HeaveSpec`], a [`Law`], the loop's period. Out: [`LoopFigures`]
//! (closed-loop poles, and the margins with the sampled loop's delay).

use super::super::margins::{delayed_margins, margins};
use crate::control::depth::{PscGains, PWM_PER_THROTTLE};
use crate::control::depth_sim::Law;
use crate::model::heave::HeaveSpec;
use crate::model::lti::TransferFunction;
use crate::model::poly;

/// The loop's delay, in periods: the thrusters' hold (half a period) and the
/// one period from the board's reading to the pulse it sets through the
/// daemon (the offline benchmark flies with the hold's half period only).
pub const DELAY_PERIODS: f64 = 1.5;

/// The loop gain of `law` on `spec`, broken at the thruster's input.
pub fn loop_gain(spec: &HeaveSpec, law: &Law) -> TransferFunction {
    let kt = spec.thruster.n_per_pwm;
    let tau = spec.thruster.tau_s;
    // s^2 (tau s + 1) (M s + c): the plant's denominator with both integrators.
    let plant_den = poly::mul(
        &[1.0, 0.0, 0.0],
        &poly::mul(&[tau, 1.0], &[spec.inertia_kg(), spec.drag_lin_n_s_m]),
    );
    match law {
        Law::Psc(g) => cascade(kt, &plant_den, g),
        Law::Lqi(k) => TransferFunction {
            num: poly::mul(&[kt], &[k.vel_pwm_m_s, k.pos_pwm_m, k.int_pwm_m_s]),
            den: plant_den,
        },
    }
}

fn cascade(kt: f64, plant_den: &[f64], g: &PscGains) -> TransferFunction {
    // 100 cm/s^2 per m/s^2, PWM_PER_THROTTLE / 1000 us per thousandth.
    let scale = kt * 100.0 * PWM_PER_THROTTLE / 1000.0;
    let pid = [g.acc_d, g.acc_p, g.acc_i];
    let outer = [1.0, g.vel_p, g.vel_p * g.pos_p];
    let num = poly::mul(&[scale], &poly::mul(&pid, &outer));
    if g.acc_filt_hz > 0.0 {
        let wc = std::f64::consts::TAU * g.acc_filt_hz;
        TransferFunction {
            num: poly::mul(&[wc], &num),
            den: poly::mul(plant_den, &[1.0, wc]),
        }
    } else {
        TransferFunction {
            num,
            den: plant_den.to_vec(),
        }
    }
}

/// The linear figures of a depth law.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LoopFigures {
    /// Closed-loop poles of the continuous loop (re, im), 1/s.
    pub poles: Vec<(f64, f64)>,
    /// Every pole in the left half plane.
    pub stable: bool,
    /// The slowest pole's real part, 1/s (how fast the slowest mode dies).
    pub slowest_re: f64,
    /// Margins of the continuous loop gain.
    pub gain_margin_db: Option<f64>,
    pub phase_margin_deg: Option<f64>,
    /// The largest extra delay the continuous loop takes before it is
    /// unstable (phase margin over the gain crossover), s.
    pub delay_margin_s: Option<f64>,
    /// Margins with the sampled loop's delay ([`DELAY_PERIODS`] periods).
    pub sampled_gain_margin_db: Option<f64>,
    pub sampled_phase_margin_deg: Option<f64>,
    /// The period the sampled margins are taken at, s.
    pub dt_s: f64,
}

/// Poles and margins of `law` on `spec`, the loop run every `dt_s`.
pub fn analyse(spec: &HeaveSpec, law: &Law, dt_s: f64) -> LoopFigures {
    let l = loop_gain(spec, law);
    let cl = poly::add(&l.den, &l.num);
    let poles: Vec<(f64, f64)> = poly::roots(&cl).iter().map(|c| (c.re, c.im)).collect();
    let slowest_re = poles.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    let m = margins(&l);
    let sm = delayed_margins(&l, DELAY_PERIODS * dt_s, dt_s);
    LoopFigures {
        stable: poles.iter().all(|p| p.0 < 0.0),
        slowest_re,
        poles,
        gain_margin_db: m.gain_margin_db,
        phase_margin_deg: m.phase_margin_deg,
        delay_margin_s: m
            .phase_margin_deg
            .zip(m.gain_crossover_rad_s)
            .map(|(pm, wc)| pm.to_radians() / wc),
        sampled_gain_margin_db: sm.gain_margin_db,
        sampled_phase_margin_deg: sm.phase_margin_deg,
        dt_s,
    }
}

impl LoopFigures {
    /// One line for a report.
    pub fn line(&self) -> String {
        let db = |v: Option<f64>| v.map_or("inf".to_string(), |v| format!("{v:.1} dB"));
        let deg = |v: Option<f64>| v.map_or("none".to_string(), |v| format!("{v:.1} deg"));
        format!(
            "{}: slowest pole {:.3}/s; margins {} / {} continuous (delay margin {}), {} / {} sampled at {:.0} Hz",
            if self.stable { "stable" } else { "UNSTABLE" },
            self.slowest_re,
            db(self.gain_margin_db),
            deg(self.phase_margin_deg),
            self.delay_margin_s
                .map_or("none".to_string(), |d| format!("{:.0} ms", d * 1e3)),
            db(self.sampled_gain_margin_db),
            deg(self.sampled_phase_margin_deg),
            1.0 / self.dt_s
        )
    }
}
