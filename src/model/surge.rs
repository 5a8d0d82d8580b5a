//! The surge axis (pure maths): the vehicle's forward motion under its two
//! rear thrusters, which it shares with yaw.
//!
//! `(m + m_a) du/dt = T_port + T_stbd - d_lin u - d_quad u |u|`: each rear
//! thruster's force from its own pulse ([`super::thruster`], dead zone and
//! lag included), so what the mixer takes from one axis to keep the other
//! shows here. The linear term is mostly the tether's drag; the quadratic
//! one is set so both thrusters at full give [`TOP_SPEED_M_S`] (the paper
//! gives no surge figure; 0.5 m/s is the class's usual top speed).
//!
//! In: the two rear thrusters' pulse offsets (positive pushes forward),
//! time steps. Out: surge speed and distance run.

use super::thruster::ThrusterSpec;

/// Top surge speed with both rear thrusters at full, m/s.
pub const TOP_SPEED_M_S: f64 = 0.5;

/// The hull and the rear thrusters in surge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurgeSpec {
    /// Dry mass, kg (the paper's Table 1).
    pub mass_kg: f64,
    /// Added mass in surge, kg (the paper's 0.34 kg of displaced water).
    pub added_mass_kg: f64,
    /// Each rear thruster.
    pub thruster: ThrusterSpec,
    /// Linear drag (the tether's), N per m/s.
    pub drag_lin_n_s_m: f64,
    /// Quadratic drag, N per (m/s)^2.
    pub drag_quad_n_s2_m2: f64,
}

impl Default for SurgeSpec {
    fn default() -> Self {
        let mut s = SurgeSpec {
            mass_kg: 1.68,
            added_mass_kg: 0.34,
            thruster: ThrusterSpec::default(),
            drag_lin_n_s_m: 1.5,
            drag_quad_n_s2_m2: 0.0,
        };
        let v = TOP_SPEED_M_S;
        s.drag_quad_n_s2_m2 = (2.0 * s.thruster.full_n() - s.drag_lin_n_s_m * v) / (v * v);
        s
    }
}

/// The surge state.
#[derive(Debug, Clone, PartialEq)]
pub struct Surge {
    pub spec: SurgeSpec,
    speed_m_s: f64,
    distance_m: f64,
    /// Each rear thruster's force now (after its lag), N forward.
    thrust_n: [f64; 2],
}

impl Surge {
    pub fn new(spec: SurgeSpec) -> Surge {
        Surge {
            spec,
            speed_m_s: 0.0,
            distance_m: 0.0,
            thrust_n: [0.0; 2],
        }
    }

    /// Forward speed through the water, m/s.
    pub fn speed_m_s(&self) -> f64 {
        self.speed_m_s
    }

    /// Distance run forward since start, m.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    /// Advances `dt_s` with the port and starboard thrusters at these
    /// offsets (positive forward).
    pub fn step(&mut self, pwm: [f64; 2], dt_s: f64) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        let s = self.spec;
        let target = pwm.map(|p| s.thruster.static_n(p));
        let n = (dt_s / 0.002).ceil().max(1.0) as usize;
        let h = dt_s / n as f64;
        for _ in 0..n {
            for (t, target) in self.thrust_n.iter_mut().zip(target) {
                *t = s.thruster.lag(*t, target, h);
            }
            let u = self.speed_m_s;
            let drag = s.drag_lin_n_s_m * u + s.drag_quad_n_s2_m2 * u * u.abs();
            let f = self.thrust_n[0] + self.thrust_n[1] - drag;
            self.speed_m_s = u + f / (s.mass_kg + s.added_mass_kg) * h;
            self.distance_m += self.speed_m_s * h;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_thrusters_at_full_reach_the_top_speed_and_one_gives_less() {
        let mut s = Surge::new(SurgeSpec::default());
        for _ in 0..1000 {
            s.step([400.0, 400.0], 0.02);
        }
        assert!(
            (s.speed_m_s() - TOP_SPEED_M_S).abs() < 1e-3,
            "{}",
            s.speed_m_s()
        );
        // A pure turn (equal and opposite) gives no surge.
        let mut t = Surge::new(SurgeSpec::default());
        for _ in 0..500 {
            t.step([200.0, -200.0], 0.02);
        }
        assert!(t.speed_m_s().abs() < 1e-12);
        // One thruster alone: less than the top speed, more than half of it
        // (drag is quadratic).
        let mut o = Surge::new(SurgeSpec::default());
        for _ in 0..1000 {
            o.step([400.0, 0.0], 0.02);
        }
        assert!(o.speed_m_s() > 0.5 * TOP_SPEED_M_S && o.speed_m_s() < TOP_SPEED_M_S);
        assert!(o.distance_m() > 0.0);
    }
}
