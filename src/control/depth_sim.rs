//! The depth loop flown offline (pure, seeded): the cascade of
//! [`super::depth`] on the heave model of [`crate::model::heave`], sensed
//! as the vehicle senses it (the pressure with its noise and the
//! accelerometer with its own, through the estimator of
//! [`crate::sensors::depth`]), at the vehicle's 50 Hz. The depth benchmark:
//! a dive on the stick and its release (overrun past the release, bounce
//! back), the hold under a 1 N step of buoyancy either way, and the effort
//! (RMS and total variation of the vertical thrust), for any gains.
//!
//! In: the heave plant ([`HeavePlant`]: the model's defaults, or one
//! identified from a dive), gains, limits, a seed. Out: [`DepthFigures`].

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::depth::{DepthController, LqiGains, PscGains, PscLimits};

/// The depth law flown: ArduSub's cascade, or the stacked LQI's depth row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    Psc(PscGains),
    Lqi(LqiGains),
}
use crate::model::heave::{Heave, HeaveSpec, TRIM_BUOYANCY_N};
use crate::sensors::depth::{DepthEstimator, GRAVITY_M_S2};

/// The loop's sample time, s.
pub const DT_S: f64 = 0.02;

/// What the benchmark measures.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DepthFigures {
    /// How far the vehicle went on past the point where the stick was
    /// released after a 10 s dive at full stick, m.
    pub overrun_m: f64,
    /// How far it came back from its deepest point afterwards, m.
    pub bounce_m: f64,
    /// Largest depth error after a +1 N and a -1 N step of buoyancy while
    /// holding, m (the worse of the two).
    pub hold_dev_m: f64,
    /// Largest error of the estimate against the truth over the runs, m.
    pub est_err_m: f64,
    /// RMS of the vertical thrust over the holds, us.
    pub effort_rms_pwm: f64,
    /// Total variation of the vertical thrust over the holds, us.
    pub effort_tv_pwm: f64,
}

/// The plant the benchmark flies: the heave model and the buoyancy it is
/// trimmed at (the holds step it by 1 N each way).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeavePlant {
    pub spec: HeaveSpec,
    pub trim_buoyancy_n: f64,
}

impl Default for HeavePlant {
    fn default() -> Self {
        HeavePlant {
            spec: HeaveSpec::default(),
            trim_buoyancy_n: TRIM_BUOYANCY_N,
        }
    }
}

/// The sensors' noise: pressure, Pa; acceleration, m/s^2.
const BARO_NOISE_PA: f64 = 10.0;
const ACCEL_NOISE_M_S2: f64 = 0.05;

struct Flight {
    heave: Heave,
    est: DepthEstimator,
    ctl: DepthController,
    rng: ChaCha8Rng,
    t_us: u64,
    u_pwm: f64,
    est_err_m: f64,
}

impl Flight {
    fn new(spec: HeaveSpec, depth_m: f64, seed: u64) -> Flight {
        let mut f = Flight {
            heave: Heave::new(spec, depth_m),
            est: DepthEstimator::default(),
            ctl: DepthController::default(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            t_us: 0,
            u_pwm: 0.0,
            est_err_m: 0.0,
        };
        // Zeroed at the surface: the ground pressure is the surface's.
        f.est.set_ground_pa(101_325.0);
        f
    }

    fn noise(&mut self, sd: f64) -> f64 {
        Normal::new(0.0, sd).map_or(0.0, |n| n.sample(&mut self.rng))
    }

    /// One sample: the plant moves, the sensors read, the estimate steps.
    fn sense(&mut self, buoyancy_n: f64) {
        self.heave.step(self.u_pwm, buoyancy_n, 10.0, DT_S);
        self.t_us += (DT_S * 1e6) as u64;
        let pa =
            101_325.0 + 1000.0 * GRAVITY_M_S2 * self.heave.depth_m() + self.noise(BARO_NOISE_PA);
        let _ = self.est.pressure(pa, 15.0, self.t_us);
        let a_up = -self.heave.accel_down_m_s2() + self.noise(ACCEL_NOISE_M_S2);
        self.est.step(Some(a_up), self.t_us, 1.0);
        if let Some(e) = self.est.estimate(1.0) {
            let err = (e.depth_m() - self.heave.depth_m()).abs();
            if self.t_us > 2_000_000 {
                self.est_err_m = self.est_err_m.max(err);
            }
        }
    }

    /// One control cycle at `climb_m_s`.
    fn control(&mut self, climb_m_s: f64, law: &Law, lim: &PscLimits) {
        let Some(e) = self.est.estimate(1.0) else {
            return;
        };
        self.ctl.set_climb_rate(climb_m_s, lim, DT_S);
        self.u_pwm = match law {
            Law::Psc(g) => self
                .ctl
                .update(e.alt_m, e.climb_m_s, e.accel_up_m_s2, g, lim, DT_S),
            Law::Lqi(k) => self.ctl.update_lqi(e.alt_m, e.climb_m_s, k, lim, DT_S),
        };
    }

    /// Settles the estimate, then starts the controller where it is.
    fn start(&mut self, g: &Law, lim: &PscLimits, b: f64) {
        for _ in 0..50 {
            self.sense(b);
        }
        let e = self.est.estimate(1.0).unwrap_or_default();
        self.ctl = DepthController::new(e.alt_m, e.climb_m_s, 0.0);
        // Trim found before the figures start.
        for _ in 0..(20.0 / DT_S) as usize {
            self.sense(b);
            self.control(0.0, g, lim);
        }
    }
}

/// Flies the benchmark with these gains and limits on the default plant.
pub fn fly(g: &PscGains, lim: &PscLimits, seed: u64) -> DepthFigures {
    fly_on(&HeavePlant::default(), g, lim, seed)
}

/// Flies the benchmark on `plant`.
pub fn fly_on(plant: &HeavePlant, g: &PscGains, lim: &PscLimits, seed: u64) -> DepthFigures {
    fly_law(plant, &Law::Psc(*g), lim, seed)
}

/// Flies the benchmark on `plant` with either law.
pub fn fly_law(plant: &HeavePlant, g: &Law, lim: &PscLimits, seed: u64) -> DepthFigures {
    let trim = plant.trim_buoyancy_n;
    // The dive and its release.
    let mut f = Flight::new(plant.spec, 1.0, seed);
    f.start(g, lim, trim);
    for _ in 0..(10.0 / DT_S) as usize {
        f.sense(trim);
        f.control(-lim.speed_dn_m_s, g, lim);
    }
    let released = f.heave.depth_m();
    let mut deepest = released;
    let mut last = released;
    for _ in 0..(20.0 / DT_S) as usize {
        f.sense(trim);
        f.control(0.0, g, lim);
        deepest = deepest.max(f.heave.depth_m());
        last = f.heave.depth_m();
    }
    let (overrun_m, bounce_m) = (deepest - released, deepest - last);
    let mut est_err_m = f.est_err_m;
    // The holds under a buoyancy step each way.
    let (mut hold_dev_m, mut sum2, mut n, mut tv) = (0.0f64, 0.0, 0usize, 0.0);
    for (k, step) in [1.0, -1.0].into_iter().enumerate() {
        let mut f = Flight::new(plant.spec, 2.0, seed.wrapping_add(1 + k as u64));
        f.start(g, lim, trim);
        let held = f.heave.depth_m();
        let mut prev = f.u_pwm;
        for _ in 0..(30.0 / DT_S) as usize {
            f.sense(trim + step);
            f.control(0.0, g, lim);
            hold_dev_m = hold_dev_m.max((f.heave.depth_m() - held).abs());
            sum2 += f.u_pwm * f.u_pwm;
            tv += (f.u_pwm - prev).abs();
            prev = f.u_pwm;
            n += 1;
        }
        est_err_m = est_err_m.max(f.est_err_m);
    }
    DepthFigures {
        overrun_m,
        bounce_m,
        hold_dev_m,
        est_err_m,
        effort_rms_pwm: (sum2 / n.max(1) as f64).sqrt(),
        effort_tv_pwm: tv,
    }
}

/// ArduSub's own defaults for a BlueROV2 (AC_PosControl's Sub values), as
/// they are: what this vehicle gets with no scaling.
pub fn ardusub_gains() -> PscGains {
    PscGains {
        pos_p: 3.0,
        vel_p: 8.0,
        acc_p: 0.5,
        acc_i: 0.1,
        acc_d: 0.0,
        acc_imax: 100.0,
        acc_filt_hz: 20.0,
    }
}

/// A cost of the figures: the hold and the bounce in mm, the effort's
/// variation a little.
pub fn cost(f: &DepthFigures) -> f64 {
    1000.0 * (f.hold_dev_m + f.bounce_m + 0.5 * f.overrun_m) + 0.01 * f.effort_tv_pwm
}

/// The grid search over the cascade's gains (the acceleration filter and
/// limit kept) on the default plant.
pub fn search(lim: &PscLimits, seed: u64) -> (PscGains, DepthFigures) {
    search_on(&HeavePlant::default(), lim, seed)
}

/// The grid search on `plant`: the gains of least [`cost`], and their
/// figures.
pub fn search_on(plant: &HeavePlant, lim: &PscLimits, seed: u64) -> (PscGains, DepthFigures) {
    let base = PscGains::default();
    let mut best: Option<(f64, PscGains, DepthFigures)> = None;
    for pos_p in [0.75, 1.0, 1.5, 2.0, 3.0] {
        for vel_p in [4.0, 6.0, 8.0, 12.0] {
            for acc_p in [5.0, 10.0, 15.0] {
                for acc_i in [3.0, 6.0, 12.0] {
                    let g = PscGains {
                        pos_p,
                        vel_p,
                        acc_p,
                        acc_i,
                        ..base
                    };
                    let f = fly_on(plant, &g, lim, seed);
                    let c = cost(&f);
                    if best.as_ref().is_none_or(|(bc, _, _)| c < *bc) {
                        best = Some((c, g, f));
                    }
                }
            }
        }
    }
    let (_, g, f) = best.unwrap_or((0.0, base, fly_on(plant, &base, lim, seed)));
    (g, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lim() -> PscLimits {
        PscLimits::from_pilot_cm(15.0, 15.0, 25.0)
    }

    #[test]
    fn the_scaled_defaults_hold_and_ardusubs_own_do_not() {
        let ours = fly(&PscGains::default(), &lim(), 1);
        let theirs = fly(&ardusub_gains(), &lim(), 1);
        assert!(ours.hold_dev_m < 0.05 && ours.bounce_m < 0.02, "{ours:?}");
        assert!(ours.est_err_m < 0.05, "{ours:?}");
        // A BlueROV2's acceleration gains are 20 times too weak here.
        assert!(
            theirs.hold_dev_m > 2.0 * ours.hold_dev_m,
            "{theirs:?} vs {ours:?}"
        );
        assert_eq!(fly(&PscGains::default(), &lim(), 1), ours, "seeded");
    }
}
