//! The simulated vehicle in its water (pure, synchronous): heave and surge
//! from [`crate::model`] driven by the thrusters' pulses and the world's
//! buoyancy and depth, and what the board's depth sensor (a Blue Robotics
//! Bar30) reads there: the water's pressure and temperature.
//!
//! In: the three thrusters' offsets from neutral as they push (reversed
//! wiring already undone), [`SimParams`]' `SIM_BUOYANCY` and
//! `SIM_WATER_DEPTH`, time steps. Out: true depth, vertical speed and
//! acceleration, surge speed, and SCALED_PRESSURE2 as the board sends it
//! (absolute pressure in hPa, temperature in cdegC; ArduSub's external
//! depth sensor's message).

use mavlink::dialects::ardupilotmega::SCALED_PRESSURE2_DATA;

use super::world::SimParams;
use crate::model::heave::{Heave, HeaveSpec};
use crate::model::surge::{Surge, SurgeSpec};

/// The air's pressure at the surface, Pa (the standard atmosphere).
pub const SURFACE_PA: f64 = 101_325.0;

/// The simulated water's density, kg/m^3 (fresh water: `BARO_SPEC_GRAV` 1).
pub const WATER_DENSITY_KG_M3: f64 = 1000.0;

/// Standard gravity, m/s^2 (ArduPilot's GRAVITY_MSS).
pub const GRAVITY_M_S2: f64 = 9.80665;

/// The water's temperature at the surface, degC, and how it falls with
/// depth, degC per m (a gentle thermocline).
const SURFACE_TEMP_C: f64 = 15.0;
const TEMP_LAPSE_C_M: f64 = 0.2;

/// The vehicle in the water.
#[derive(Debug, Clone)]
pub struct Water {
    heave: Heave,
    surge: Surge,
}

impl Default for Water {
    /// Floating at the surface, still.
    fn default() -> Self {
        Water::new(HeaveSpec::default(), SurgeSpec::default(), 0.0)
    }
}

impl Water {
    pub fn new(heave: HeaveSpec, surge: SurgeSpec, depth_m: f64) -> Water {
        Water {
            heave: Heave::new(heave, depth_m),
            surge: Surge::new(surge),
        }
    }

    /// Advances `dt_s` with the thrusters pushing at `offsets_pwm` (port
    /// rear and starboard rear forward, vertical up).
    pub fn step(&mut self, offsets_pwm: [f64; 3], sim: &SimParams, dt_s: f64) {
        let [p, s, v] = offsets_pwm;
        self.heave.step(v, sim.buoyancy_n, sim.water_depth_m, dt_s);
        self.surge.step([p, s], dt_s);
    }

    /// True depth below the surface, m.
    pub fn depth_m(&self) -> f64 {
        self.heave.depth_m()
    }

    /// Vertical speed, m/s (positive down).
    pub fn speed_down_m_s(&self) -> f64 {
        self.heave.speed_down_m_s()
    }

    /// Vertical acceleration over the last step, m/s^2 (positive down).
    pub fn accel_down_m_s2(&self) -> f64 {
        self.heave.accel_down_m_s2()
    }

    /// Forward speed through the water, m/s.
    pub fn surge_speed_m_s(&self) -> f64 {
        self.surge.speed_m_s()
    }

    /// The heave model.
    pub fn heave(&self) -> &Heave {
        &self.heave
    }

    /// Absolute pressure at the sensor, Pa.
    pub fn pressure_pa(&self) -> f64 {
        SURFACE_PA + WATER_DENSITY_KG_M3 * GRAVITY_M_S2 * self.depth_m()
    }

    /// The water's temperature at the vehicle, degC.
    pub fn temperature_c(&self) -> f64 {
        SURFACE_TEMP_C - TEMP_LAPSE_C_M * self.depth_m()
    }

    /// The depth sensor's message, with `noise_pa` added to the pressure.
    pub fn scaled_pressure2(&self, time_boot_ms: u32, noise_pa: f64) -> SCALED_PRESSURE2_DATA {
        SCALED_PRESSURE2_DATA {
            time_boot_ms,
            press_abs: ((self.pressure_pa() + noise_pa) / 100.0) as f32,
            press_diff: 0.0,
            temperature: (self.temperature_c() * 100.0).round() as i16,
            ..Default::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinks_under_thrust_down_and_the_pressure_follows() {
        let mut w = Water::default();
        let sim = SimParams::default();
        assert_eq!(w.pressure_pa(), SURFACE_PA);
        for _ in 0..(20 * 50) {
            w.step([0.0, 0.0, -400.0], &sim, 0.02);
        }
        // At the paper's 0.2 m/s, less the start: about 3.7 m in 20 s.
        let d = w.depth_m();
        assert!(d > 3.5 && d < 4.0, "{d}");
        let m = w.scaled_pressure2(1000, 0.0);
        let from_p = (m.press_abs as f64 * 100.0 - SURFACE_PA) / (1000.0 * GRAVITY_M_S2);
        assert!((from_p - d).abs() < 0.002, "{from_p} vs {d}");
        assert_eq!(m.temperature, (1500.0 - 20.0 * d).round() as i16);
    }

    #[test]
    fn negative_buoyancy_sinks_to_the_bottom_set_by_name() {
        let mut w = Water::default();
        let mut sim = SimParams::default();
        assert!(sim.set("SIM_BUOYANCY", -2.0));
        assert!(sim.set("SIM_WATER_DEPTH", 3.0));
        for _ in 0..(60 * 50) {
            w.step([0.0; 3], &sim, 0.02);
        }
        assert_eq!(w.depth_m(), 3.0);
    }
}
