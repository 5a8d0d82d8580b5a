//! The multivariable LQI of the paper's future work ("MIMO control with
//! heave and surge"), designed on the three axes stacked (pure maths): the
//! first question it answers is whether there is anything multivariable to
//! control on this vehicle's models.
//!
//! The plant, linearised at rest: yaw as the identified `b0 / (s^2 + a1 s +
//! a0)` from the differential PWM `(port - starboard) / 2`; surge as
//! `M_s du/dt = k (port + starboard) - d_s u`; heave as `M_h dw/dt = -k v -
//! d_h w` (w down, v the vertical thruster's offset, positive up), `dz/dt =
//! w`. States `[yaw, yaw rate, surge speed, depth, heave speed, int yaw
//! error, int depth error]`, inputs `[port, starboard, vertical]`, weights
//! `Q = diag(q)`, `R = r I`. The gain `K = R^-1 B' P` from the continuous
//! Riccati equation ([`super::riccati`]).
//!
//! What it shows: the models share no state (the rear thrusters share the
//! yaw and surge *inputs*, but `port + starboard` and `port - starboard`
//! are independent directions), so `K`, written in the mixer's surge / yaw
//! / heave coordinates, is block diagonal: three single-axis LQIs. Its
//! [`MimoDesign::coupling`] (the largest cross-axis gain over the largest
//! own-axis one) is zero to rounding. What the mixer adds, the shared
//! limits, is a nonlinearity no linear gain sees; the mixer already
//! resolves it yaw first, as ArduSub's does. Coupling that would make a
//! multivariable design pay (speed-dependent yaw damping, a thrust
//! asymmetry, heave-pitch) is in none of the paper's identified models.
//!
//! In: [`MimoPlant`], [`MimoWeights`]. Out: [`MimoDesign`] or an
//! [`LqrError`].

use nalgebra::DMatrix;

use super::riccati::{care_newton, care_sign, LqrError};

/// The linearised axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MimoPlant {
    /// Yaw: `b0 / (s^2 + a1 s + a0)`, rad per differential PWM.
    pub yaw_b0: f64,
    pub yaw_a1: f64,
    pub yaw_a0: f64,
    /// Each thruster's force per PWM, N/us.
    pub n_per_pwm: f64,
    /// Surge: inertia with added mass (kg) and linear drag at rest (N s/m).
    pub surge_inertia_kg: f64,
    pub surge_drag_n_s_m: f64,
    /// Heave: the same.
    pub heave_inertia_kg: f64,
    pub heave_drag_n_s_m: f64,
}

/// The LQI's weights: one per state, and the input weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MimoWeights {
    pub q: [f64; 7],
    pub r: f64,
}

impl Default for MimoWeights {
    /// The Annex A yaw weights (240 on yaw, 0.1 on its rate, R 1/1000), the
    /// same weight on a metre of depth as on a radian of yaw, and integral
    /// weights that put the integrators' poles near the paper's settling.
    fn default() -> Self {
        MimoWeights {
            q: [240.0, 0.1, 10.0, 240.0, 1.0, 50.0, 50.0],
            r: 1e-3,
        }
    }
}

/// The design.
#[derive(Debug, Clone, PartialEq)]
pub struct MimoDesign {
    /// 3 x 7: port, starboard, vertical from the states.
    pub k: DMatrix<f64>,
    /// The same in the mixer's coordinates: surge, yaw (differential),
    /// heave rows.
    pub k_axes: DMatrix<f64>,
    /// Largest cross-axis gain over the largest own-axis gain.
    pub coupling: f64,
    /// The closed loop's poles (re, im).
    pub poles: Vec<(f64, f64)>,
}

/// The weights `DEPTH_LQI_*`'s defaults come from: the heave row stiff
/// enough to hold as the cascade does (`the_depth_row_flown_against_the_cascade`
/// scans them).
pub fn depth_weights() -> MimoWeights {
    let mut w = MimoWeights::default();
    w.q[3] = 2.4e5;
    w.q[4] = 1e5;
    w.q[6] = 5e4;
    w
}

/// The paper's models as [`MimoPlant`]: eq 18's yaw (the default plant),
/// the heave and surge models' inertia and linear drag.
pub fn paper_plant() -> MimoPlant {
    use crate::model::{heave::HeaveSpec, plants::PlantSpec, surge::SurgeSpec};
    let tf = PlantSpec::default().transfer_function();
    let (n, d) = (&tf.num, &tf.den);
    let (h, s) = (HeaveSpec::default(), SurgeSpec::default());
    MimoPlant {
        yaw_b0: n[n.len() - 1] / d[0],
        yaw_a1: d.get(1).copied().unwrap_or(0.0) / d[0],
        yaw_a0: d.get(2).copied().unwrap_or(0.0) / d[0],
        n_per_pwm: h.thruster.n_per_pwm,
        surge_inertia_kg: s.mass_kg + s.added_mass_kg,
        surge_drag_n_s_m: s.drag_lin_n_s_m,
        heave_inertia_kg: h.inertia_kg(),
        heave_drag_n_s_m: h.drag_lin_n_s_m,
    }
}

/// The depth row of the design on [`paper_plant`] with [`depth_weights`]:
/// what `DEPTH_LQI_*` default to (rounded).
pub fn default_depth_gains() -> crate::control::depth::LqiGains {
    design(&paper_plant(), &depth_weights()).map_or(
        crate::control::depth::LqiGains {
            pos_pwm_m: 19_800.0,
            vel_pwm_m_s: 10_700.0,
            int_pwm_m_s: 7_070.0,
        },
        |d| d.depth_gains(),
    )
}

impl MimoDesign {
    /// The heave row as a depth controller's gains, in altitude terms (the
    /// design's state is depth, down).
    pub fn depth_gains(&self) -> crate::control::depth::LqiGains {
        let row = 2;
        crate::control::depth::LqiGains {
            pos_pwm_m: -self.k_axes[(row, 3)],
            vel_pwm_m_s: -self.k_axes[(row, 4)],
            int_pwm_m_s: self.k_axes[(row, 6)],
        }
    }
}

/// Which axis each state belongs to: 0 surge, 1 yaw, 2 heave.
const STATE_AXIS: [usize; 7] = [1, 1, 0, 2, 2, 1, 2];

/// The stacked model's A and B.
pub fn model(p: &MimoPlant) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut a = DMatrix::zeros(7, 7);
    let mut b = DMatrix::zeros(7, 3);
    // Yaw from the differential (port - starboard) / 2.
    a[(0, 1)] = 1.0;
    a[(1, 0)] = -p.yaw_a0;
    a[(1, 1)] = -p.yaw_a1;
    b[(1, 0)] = 0.5 * p.yaw_b0;
    b[(1, 1)] = -0.5 * p.yaw_b0;
    // Surge from the sum.
    a[(2, 2)] = -p.surge_drag_n_s_m / p.surge_inertia_kg;
    b[(2, 0)] = p.n_per_pwm / p.surge_inertia_kg;
    b[(2, 1)] = p.n_per_pwm / p.surge_inertia_kg;
    // Heave: the vertical thruster pushes up, depth is down.
    a[(3, 4)] = 1.0;
    a[(4, 4)] = -p.heave_drag_n_s_m / p.heave_inertia_kg;
    b[(4, 2)] = -p.n_per_pwm / p.heave_inertia_kg;
    // The integrators of the yaw and depth errors (reference 0).
    a[(5, 0)] = -1.0;
    a[(6, 3)] = -1.0;
    (a, b)
}

/// The LQI for `p` with weights `w`.
pub fn design(p: &MimoPlant, w: &MimoWeights) -> Result<MimoDesign, LqrError> {
    let (a, b) = model(p);
    if w.r <= 0.0 || !w.r.is_finite() || w.q.iter().any(|q| !(q.is_finite() && *q >= 0.0)) {
        return Err(LqrError::SingularR);
    }
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&w.q));
    let r = DMatrix::identity(3, 3) * w.r;
    let p0 = care_sign(&a, &b, &q, &r)?;
    let k0 = (b.transpose() * &p0) / w.r;
    // Polished by Newton-Kleinman from the sign method's stabilising gain.
    let p1 = care_newton(&a, &b, &q, &r, &k0).unwrap_or(p0);
    let k = (b.transpose() * &p1) / w.r;
    // Port = surge + yaw, starboard = surge - yaw: surge = (p + s) / 2,
    // yaw = (p - s) / 2.
    let t = DMatrix::from_row_slice(3, 3, &[0.5, 0.5, 0.0, 0.5, -0.5, 0.0, 0.0, 0.0, 1.0]);
    let k_axes = &t * &k;
    let (mut own, mut cross) = (0.0f64, 0.0f64);
    for row in 0..3 {
        for (col, axis) in STATE_AXIS.iter().enumerate() {
            let v = k_axes[(row, col)].abs();
            if *axis == row {
                own = own.max(v);
            } else {
                cross = cross.max(v);
            }
        }
    }
    let closed = &a - &b * &k;
    let poles = closed
        .complex_eigenvalues()
        .iter()
        .map(|e| (e.re, e.im))
        .collect();
    Ok(MimoDesign {
        k,
        k_axes,
        coupling: if own > 0.0 { cross / own } else { f64::NAN },
        poles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::plants::PlantSpec;

    #[test]
    fn on_the_papers_models_the_lqi_is_three_single_axis_ones() {
        let tf = PlantSpec::default().transfer_function();
        assert_eq!(tf.den.len(), 3, "second order: {tf:?}");
        let d = design(&paper_plant(), &MimoWeights::default()).unwrap();
        eprintln!(
            "K in surge/yaw/heave rows:\n{}coupling {:.1e}",
            d.k_axes, d.coupling
        );
        assert!(d.coupling < 1e-9, "coupling {}", d.coupling);
        assert!(d.poles.iter().all(|(re, _)| *re < 0.0), "{:?}", d.poles);
        // Every axis is controlled: its own gains are not zero.
        assert!(d.k_axes[(0, 2)].abs() > 0.0);
        assert!(d.k_axes[(1, 0)].abs() > 0.0 && d.k_axes[(1, 5)].abs() > 0.0);
        assert!(d.k_axes[(2, 3)].abs() > 0.0 && d.k_axes[(2, 6)].abs() > 0.0);
    }

    #[test]
    fn the_depth_row_flown_against_the_cascade() {
        use crate::control::depth::{PscGains, PscLimits};
        use crate::control::depth_sim::{fly_law, HeavePlant, Law};
        let lim = PscLimits::from_pilot_cm(15.0, 15.0, 25.0);
        let plant = HeavePlant::default();
        let psc = fly_law(&plant, &Law::Psc(PscGains::default()), &lim, 1);
        for (qz, qw, qi) in [
            (240.0, 1.0, 50.0),
            (2.4e4, 1.0, 5e3),
            (2.4e4, 1e4, 5e3),
            (2.4e4, 3e4, 5e3),
            (6e4, 1e4, 1e4),
            (6e4, 3e4, 2e4),
            (1e5, 3e4, 2e4),
            (1e5, 1e5, 5e4),
            (2.4e5, 1e5, 5e4),
        ] {
            let mut w = MimoWeights::default();
            w.q[3] = qz;
            w.q[4] = qw;
            w.q[6] = qi;
            let k = design(&paper_plant(), &w).unwrap().depth_gains();
            let f = fly_law(&plant, &Law::Lqi(k), &lim, 1);
            eprintln!("LQI q_z {qz} q_w {qw} q_int {qi}: kp {:.0} kv {:.0} ki {:.0}: overrun {:.4} bounce {:.4} hold {:.4} tv {:.0}", k.pos_pwm_m, k.vel_pwm_m_s, k.int_pwm_m_s, f.overrun_m, f.bounce_m, f.hold_dev_m, f.effort_tv_pwm);
        }
        eprintln!("PSC: {psc:?}");
        // The defaults' weights: as close a hold as the cascade's with half
        // its thruster chatter and half its overrun.
        let k = design(&paper_plant(), &depth_weights())
            .unwrap()
            .depth_gains();
        let f = fly_law(&plant, &Law::Lqi(k), &lim, 1);
        assert!(f.hold_dev_m < 0.03 && f.bounce_m < 0.02, "{f:?}");
        assert!(
            f.effort_tv_pwm < 0.6 * psc.effort_tv_pwm,
            "{f:?} vs {psc:?}"
        );
        assert!(f.overrun_m < psc.overrun_m, "{f:?} vs {psc:?}");
    }

    #[test]
    fn a_coupled_plant_would_show_as_coupling() {
        // The check can fail: a yaw moment from surge speed (a thrust
        // asymmetry or a hull's Munk moment, none in the paper's models)
        // couples the axes, and the gains then mix them.
        let p = paper_plant();
        let (mut a, b) = model(&p);
        a[(1, 2)] = 0.5;
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(
            &MimoWeights::default().q,
        ));
        let r = DMatrix::identity(3, 3) * 1e-3;
        let pm = care_sign(&a, &b, &q, &r).unwrap();
        let k = (b.transpose() * &pm) / 1e-3;
        let t = DMatrix::from_row_slice(3, 3, &[0.5, 0.5, 0.0, 0.5, -0.5, 0.0, 0.0, 0.0, 1.0]);
        let ka = t * k;
        // The yaw row now feeds back surge speed.
        assert!(ka[(1, 2)].abs() > 1e-3 * ka[(1, 0)].abs(), "{ka}");
    }
}
