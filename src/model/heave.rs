//! The heave axis (pure maths): the vehicle's vertical motion in the water
//! under its vertical thruster, its net buoyancy and its drag, between the
//! surface and the bottom.
//!
//! `(m + m_a) dw/dt = T - B - d_lin w - d_quad w |w|`, with `w` the speed
//! down (z down, as the paper's axes), `T` the thruster's force down, `B`
//! the net buoyancy (positive floats), and `T` the paper's thruster model
//! ([`super::thruster`]). The quadratic drag is chosen so
//! that full thrust down gives the paper's measured top speed down
//! (0.2 m/s, section 2). The vehicle cannot rise above the surface (z = 0)
//! nor sink through the bottom.
//!
//! In: the vertical thruster's pulse offset (positive pushes up, as
//! ArduSub's throttle), the net buoyancy, the water's depth, time steps.
//! Out: depth, vertical speed and acceleration.

use super::thruster::ThrusterSpec;

/// The vertical thruster and the hull in heave.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeaveSpec {
    /// Dry mass, kg (the paper's Table 1: 1.68 kg).
    pub mass_kg: f64,
    /// Added mass in heave, kg (the flat hull drags water along).
    pub added_mass_kg: f64,
    /// The vertical thruster.
    pub thruster: ThrusterSpec,
    /// Linear drag (the tether's), N per m/s.
    pub drag_lin_n_s_m: f64,
    /// Quadratic drag, N per (m/s)^2.
    pub drag_quad_n_s2_m2: f64,
}

/// The buoyancy the default drag is fitted at, N: the SITL's default
/// `SIM_BUOYANCY` (trimmed slightly positive, as an ROV is).
pub const TRIM_BUOYANCY_N: f64 = 0.2;

/// The paper's measured top speed down, m/s.
pub const TOP_SPEED_DOWN_M_S: f64 = 0.2;

impl Default for HeaveSpec {
    fn default() -> Self {
        let mut s = HeaveSpec {
            mass_kg: 1.68,
            added_mass_kg: 1.0,
            thruster: ThrusterSpec::default(),
            drag_lin_n_s_m: 1.0,
            drag_quad_n_s2_m2: 0.0,
        };
        s.drag_quad_n_s2_m2 = s.quad_drag_for(TOP_SPEED_DOWN_M_S, TRIM_BUOYANCY_N);
        s
    }
}

impl HeaveSpec {
    /// The thruster's steady force for a pulse offset, N (positive up).
    pub fn static_thrust_up_n(&self, pwm: f64) -> f64 {
        self.thruster.static_n(pwm)
    }

    /// The quadratic drag that makes full thrust down reach `v_m_s` with
    /// buoyancy `b_n`.
    pub fn quad_drag_for(&self, v_m_s: f64, b_n: f64) -> f64 {
        let t = self.thruster.full_n();
        ((t - b_n - self.drag_lin_n_s_m * v_m_s) / (v_m_s * v_m_s)).max(0.0)
    }

    /// Mass with added mass, kg.
    pub fn inertia_kg(&self) -> f64 {
        self.mass_kg + self.added_mass_kg
    }

    /// Steady speed down for a constant force down `f_n`, m/s (negative
    /// rises): where drag balances it.
    pub fn steady_speed_down_m_s(&self, f_n: f64) -> f64 {
        let (a, b) = (self.drag_quad_n_s2_m2, self.drag_lin_n_s_m);
        let f = f_n.abs();
        let v = if a > 0.0 {
            (-b + (b * b + 4.0 * a * f).sqrt()) / (2.0 * a)
        } else if b > 0.0 {
            f / b
        } else {
            f64::INFINITY
        };
        v * f_n.signum()
    }
}

/// The heave state.
#[derive(Debug, Clone, PartialEq)]
pub struct Heave {
    pub spec: HeaveSpec,
    /// Depth below the surface, m (0 at the surface, positive down).
    depth_m: f64,
    /// Speed down, m/s.
    speed_down_m_s: f64,
    /// Acceleration down over the last step, m/s^2.
    accel_down_m_s2: f64,
    /// The thruster's force now (after its lag), N up.
    thrust_up_n: f64,
}

impl Heave {
    /// At rest at `depth_m`.
    pub fn new(spec: HeaveSpec, depth_m: f64) -> Heave {
        Heave {
            spec,
            depth_m: depth_m.max(0.0),
            speed_down_m_s: 0.0,
            accel_down_m_s2: 0.0,
            thrust_up_n: 0.0,
        }
    }

    /// Moving: at `depth_m`, `speed_down_m_s`, the thruster giving
    /// `thrust_up_n` (a simulation started from a measured state).
    pub fn moving(spec: HeaveSpec, depth_m: f64, speed_down_m_s: f64, thrust_up_n: f64) -> Heave {
        Heave {
            speed_down_m_s: if speed_down_m_s.is_finite() {
                speed_down_m_s
            } else {
                0.0
            },
            thrust_up_n: if thrust_up_n.is_finite() {
                thrust_up_n
            } else {
                0.0
            },
            ..Heave::new(spec, depth_m)
        }
    }

    pub fn depth_m(&self) -> f64 {
        self.depth_m
    }

    pub fn speed_down_m_s(&self) -> f64 {
        self.speed_down_m_s
    }

    pub fn accel_down_m_s2(&self) -> f64 {
        self.accel_down_m_s2
    }

    /// The thruster's force now, N (positive up).
    pub fn thrust_up_n(&self) -> f64 {
        self.thrust_up_n
    }

    /// Advances `dt_s` with the thruster at `pwm_up` (offset from neutral,
    /// positive up), net buoyancy `buoyancy_n` (positive floats) and the
    /// bottom at `water_depth_m`. Sub-steps keep the quadratic drag stable
    /// at any sample rate.
    pub fn step(&mut self, pwm_up: f64, buoyancy_n: f64, water_depth_m: f64, dt_s: f64) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        let buoyancy_n = if buoyancy_n.is_finite() {
            buoyancy_n
        } else {
            0.0
        };
        let bottom_m = if water_depth_m.is_finite() {
            water_depth_m.max(0.0)
        } else {
            f64::INFINITY
        };
        let target = self.spec.static_thrust_up_n(pwm_up);
        let n = (dt_s / 0.002).ceil().max(1.0) as usize;
        let h = dt_s / n as f64;
        let v0 = self.speed_down_m_s;
        let s = self.spec;
        for _ in 0..n {
            self.thrust_up_n = s.thruster.lag(self.thrust_up_n, target, h);
            let w = self.speed_down_m_s;
            let drag = s.drag_lin_n_s_m * w + s.drag_quad_n_s2_m2 * w * w.abs();
            let f_down = -self.thrust_up_n - buoyancy_n - drag;
            let mut w = w + f_down / s.inertia_kg() * h;
            let mut z = self.depth_m + w * h;
            // The surface and the bottom stop the motion into them.
            if z <= 0.0 {
                z = 0.0;
                w = w.max(0.0);
            }
            if z >= bottom_m {
                z = bottom_m;
                w = w.min(0.0);
            }
            self.depth_m = z;
            self.speed_down_m_s = w;
        }
        self.accel_down_m_s2 = (self.speed_down_m_s - v0) / dt_s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settle(h: &mut Heave, pwm: f64, b: f64, secs: f64) {
        for _ in 0..(secs * 50.0) as usize {
            h.step(pwm, b, 10.0, 0.02);
        }
    }

    #[test]
    fn full_thrust_down_reaches_the_papers_top_speed() {
        let mut h = Heave::new(HeaveSpec::default(), 1.0);
        settle(&mut h, -400.0, TRIM_BUOYANCY_N, 20.0);
        assert!(
            (h.speed_down_m_s() - TOP_SPEED_DOWN_M_S).abs() < 1e-3,
            "{}",
            h.speed_down_m_s()
        );
        let s = HeaveSpec::default();
        let f = -s.static_thrust_up_n(-400.0) - TRIM_BUOYANCY_N;
        assert!((s.steady_speed_down_m_s(f) - TOP_SPEED_DOWN_M_S).abs() < 1e-9);
    }

    #[test]
    fn floats_to_the_surface_and_stays_there() {
        let mut h = Heave::new(HeaveSpec::default(), 0.5);
        settle(&mut h, 0.0, 1.0, 30.0);
        assert_eq!(h.depth_m(), 0.0);
        assert_eq!(h.speed_down_m_s(), 0.0);
        // Pushing up at the surface does not lift it out.
        settle(&mut h, 400.0, 1.0, 5.0);
        assert_eq!(h.depth_m(), 0.0);
    }

    #[test]
    fn stops_on_the_bottom() {
        let mut h = Heave::new(HeaveSpec::default(), 9.9);
        for _ in 0..500 {
            h.step(-400.0, -1.0, 10.0, 0.02);
        }
        assert_eq!(h.depth_m(), 10.0);
        assert_eq!(h.speed_down_m_s(), 0.0);
    }

    #[test]
    fn the_thrust_lags_as_the_papers_thruster() {
        let s = HeaveSpec::default();
        // After one time constant, 63 % of the step.
        let mut h = Heave::new(s, 5.0);
        let mut t = 0.0;
        while t < 0.3 - 1e-9 {
            h.step(225.0, 0.0, 10.0, 0.01);
            t += 0.01;
        }
        let frac = h.thrust_up_n() / s.static_thrust_up_n(225.0);
        assert!((frac - (1.0 - (-1.0f64).exp())).abs() < 0.01, "{frac}");
    }

    #[test]
    fn neutral_buoyancy_holds_still_and_bad_input_changes_nothing() {
        let mut h = Heave::new(HeaveSpec::default(), 2.0);
        settle(&mut h, 0.0, 0.0, 5.0);
        assert_eq!(h.depth_m(), 2.0);
        let before = h.clone();
        h.step(0.0, 0.0, 10.0, f64::NAN);
        h.step(0.0, 0.0, 10.0, -1.0);
        assert_eq!(h, before);
        h.step(f64::NAN, f64::NAN, f64::NAN, 0.02);
        assert!(h.depth_m().is_finite());
    }
}
