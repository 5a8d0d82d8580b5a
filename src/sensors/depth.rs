//! Depth from the board's pressure sensor, steadied by the accelerometer
//! (pure maths): ArduPilot's inertial navigation in one axis.
//!
//! The pressure gives depth through the water's weight,
//! `depth = (p - p_ground) / (1000 * BARO_SPEC_GRAV * g)` (ArduSub's water
//! formula; `p_ground` is the pressure at the surface, found when the
//! sensor is zeroed). A third-order complementary filter (AP_InertialNav's,
//! gains `3/tc`, `3/tc^2`, `1/tc^3`) runs on the vertical acceleration and
//! corrects toward the pressure's depth, so the climb rate comes without
//! differentiating the pressure and the accelerometer's bias is learnt.
//!
//! In: pressure samples (Pa), vertical accelerations (m/s^2 up) with their
//! times, the water's specific gravity. Out: altitude (m, negative below
//! the surface, as ArduSub reports it), climb rate, and whether the sensor
//! is present and fresh.

use thiserror::Error;

/// Standard gravity, m/s^2.
pub const GRAVITY_M_S2: f64 = 9.80665;

/// Pressure per metre of water of specific gravity `spec_grav`, Pa
/// (ArduSub's: fresh water 1000 kg/m^3 times BARO_SPEC_GRAV).
pub fn pa_per_m(spec_grav: f64) -> f64 {
    1000.0 * spec_grav * GRAVITY_M_S2
}

/// Samples older than this leave the sensor unhealthy (ArduPilot's baro
/// health: a reading within 500 ms).
pub const STALE_US: u64 = 500_000;

/// How many samples the ground pressure is averaged over when zeroed.
pub const GROUND_SAMPLES: usize = 10;

/// What is wrong with a pressure sample.
#[derive(Debug, Error, PartialEq)]
pub enum DepthError {
    #[error("pressure {0} Pa is not a reading (the sensor reads 0 to 30 bar)")]
    OutOfRange(f64),
}

/// The estimate at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DepthEstimate {
    /// Altitude, m (0 at the surface as zeroed, negative below).
    pub alt_m: f64,
    /// Climb rate, m/s (positive up).
    pub climb_m_s: f64,
    /// Vertical acceleration, m/s^2 (positive up), as measured.
    pub accel_up_m_s2: f64,
    /// The pressure's own altitude, m (unfiltered).
    pub baro_alt_m: f64,
}

impl DepthEstimate {
    /// Depth below the surface, m (positive down).
    pub fn depth_m(&self) -> f64 {
        -self.alt_m
    }
}

/// The estimator's state.
#[derive(Debug, Clone)]
pub struct DepthEstimator {
    /// The filter's time constant, s.
    pub tc_s: f64,
    /// The pressure at the surface, Pa (`None` until zeroed).
    ground_pa: Option<f64>,
    /// Samples being averaged into the ground pressure.
    zeroing: Vec<f64>,
    /// The latest pressure, Pa, and its time.
    last: Option<(f64, u64)>,
    /// The latest temperature, degC.
    temperature_c: Option<f64>,
    alt_m: f64,
    climb_m_s: f64,
    accel_bias: f64,
    accel_up: f64,
    /// Time of the last filter step, us.
    last_step_us: Option<u64>,
    started: bool,
}

impl Default for DepthEstimator {
    fn default() -> Self {
        DepthEstimator {
            tc_s: 1.0,
            ground_pa: None,
            zeroing: Vec::with_capacity(GROUND_SAMPLES),
            last: None,
            temperature_c: None,
            alt_m: 0.0,
            climb_m_s: 0.0,
            accel_bias: 0.0,
            accel_up: 0.0,
            last_step_us: None,
            started: false,
        }
    }
}

impl DepthEstimator {
    /// Takes a pressure sample; the first [`GROUND_SAMPLES`] after start or
    /// after [`DepthEstimator::zero`] set the ground pressure.
    pub fn pressure(
        &mut self,
        pa: f64,
        temperature_c: f64,
        time_us: u64,
    ) -> Result<(), DepthError> {
        if !pa.is_finite() || !(0.0..=3.1e6).contains(&pa) {
            return Err(DepthError::OutOfRange(pa));
        }
        self.last = Some((pa, time_us));
        self.temperature_c = temperature_c.is_finite().then_some(temperature_c);
        if self.ground_pa.is_none() {
            self.zeroing.push(pa);
            if self.zeroing.len() >= GROUND_SAMPLES {
                let mean = self.zeroing.iter().sum::<f64>() / self.zeroing.len() as f64;
                self.ground_pa = Some(mean);
                self.zeroing.clear();
                self.started = false;
            }
        }
        Ok(())
    }

    /// Zeroes depth here (ArduSub's baro calibration): the next
    /// [`GROUND_SAMPLES`] set the ground pressure afresh.
    pub fn zero(&mut self) {
        self.ground_pa = None;
        self.zeroing.clear();
    }

    /// Sets the ground pressure, Pa (a value kept from before).
    pub fn set_ground_pa(&mut self, pa: f64) {
        if pa.is_finite() && pa > 0.0 {
            self.ground_pa = Some(pa);
            self.zeroing.clear();
            self.started = false;
        }
    }

    pub fn ground_pa(&self) -> Option<f64> {
        self.ground_pa
    }

    /// The latest water temperature, degC.
    pub fn temperature_c(&self) -> Option<f64> {
        self.temperature_c
    }

    /// The latest pressure, Pa.
    pub fn pressure_pa(&self) -> Option<f64> {
        self.last.map(|(p, _)| p)
    }

    /// Whether a sensor has ever been heard (ArduSub's depth_sensor_present).
    pub fn present(&self) -> bool {
        self.last.is_some()
    }

    /// Whether the sensor is present, zeroed, and its last sample is fresh.
    pub fn healthy(&self, now_us: u64) -> bool {
        self.ground_pa.is_some()
            && self
                .last
                .is_some_and(|(_, t)| now_us.saturating_sub(t) <= STALE_US)
    }

    /// The pressure's altitude for water of specific gravity `spec_grav`.
    fn baro_alt_m(&self, spec_grav: f64) -> Option<f64> {
        let g = self.ground_pa?;
        let (p, _) = self.last?;
        let sg = if spec_grav.is_finite() && spec_grav > 0.1 {
            spec_grav
        } else {
            1.0
        };
        Some((g - p) / pa_per_m(sg))
    }

    /// One filter step at `time_us` with the vertical acceleration
    /// `accel_up_m_s2` (`None`: no accelerometer; the filter then runs on
    /// the pressure alone).
    pub fn step(&mut self, accel_up_m_s2: Option<f64>, time_us: u64, spec_grav: f64) {
        let Some(baro) = self.baro_alt_m(spec_grav) else {
            return;
        };
        let dt = match self.last_step_us {
            Some(t) if time_us > t => ((time_us - t) as f64 * 1e-6).min(0.2),
            _ => 0.0,
        };
        self.last_step_us = Some(time_us);
        if !self.started {
            self.alt_m = baro;
            self.climb_m_s = 0.0;
            self.accel_bias = 0.0;
            self.started = true;
            return;
        }
        let a = accel_up_m_s2.filter(|a| a.is_finite()).unwrap_or(0.0);
        let tc = self.tc_s.max(0.05);
        let (k1, k2, k3) = (3.0 / tc, 3.0 / (tc * tc), 1.0 / (tc * tc * tc));
        let e = baro - self.alt_m;
        if accel_up_m_s2.is_some() {
            self.accel_bias += e * k3 * dt;
        }
        self.climb_m_s += e * k2 * dt;
        self.alt_m += e * k1 * dt;
        let acc = a + self.accel_bias;
        self.alt_m += self.climb_m_s * dt + 0.5 * acc * dt * dt;
        self.climb_m_s += acc * dt;
        self.accel_up = a;
    }

    /// The estimate now (`None` before the sensor is zeroed).
    pub fn estimate(&self, spec_grav: f64) -> Option<DepthEstimate> {
        let baro = self.baro_alt_m(spec_grav)?;
        self.started.then_some(DepthEstimate {
            alt_m: self.alt_m,
            climb_m_s: self.climb_m_s,
            accel_up_m_s2: self.accel_up,
            baro_alt_m: baro,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P0: f64 = 101_325.0;

    fn pa_at(depth_m: f64) -> f64 {
        P0 + 1000.0 * GRAVITY_M_S2 * depth_m
    }

    #[test]
    fn zeroes_at_the_surface_then_reads_depth_by_the_waters_weight() {
        let mut e = DepthEstimator::default();
        for i in 0..GROUND_SAMPLES as u64 {
            e.pressure(P0, 15.0, i * 40_000).unwrap();
        }
        assert_eq!(e.ground_pa(), Some(P0));
        e.pressure(pa_at(2.0), 14.6, 400_000).unwrap();
        e.step(Some(0.0), 400_000, 1.0);
        let d = e.estimate(1.0).unwrap();
        assert!((d.depth_m() - 2.0).abs() < 1e-9);
        // Sea water is heavier: the same pressure is less depth.
        assert!((e.estimate(1.024).unwrap().baro_alt_m + 2.0 / 1.024).abs() < 1e-9);
        assert!(e.healthy(800_000) && !e.healthy(1_000_000));
    }

    #[test]
    fn follows_a_dive_with_its_climb_rate_and_learns_the_accelerometers_bias() {
        let mut e = DepthEstimator::default();
        let mut t = 0u64;
        for _ in 0..GROUND_SAMPLES {
            e.pressure(P0, 15.0, t).unwrap();
            t += 20_000;
        }
        // Sinking at 0.2 m/s with an accelerometer reading 0.05 m/s^2 high.
        let mut depth = 0.0;
        for _ in 0..(30 * 50) {
            depth += 0.2 * 0.02;
            t += 20_000;
            e.pressure(pa_at(depth), 15.0, t).unwrap();
            e.step(Some(0.05), t, 1.0);
        }
        let d = e.estimate(1.0).unwrap();
        assert!(
            (d.depth_m() - depth).abs() < 0.01,
            "{} vs {depth}",
            d.depth_m()
        );
        assert!((d.climb_m_s + 0.2).abs() < 0.01, "{}", d.climb_m_s);
        assert!((e.accel_bias + 0.05).abs() < 0.01, "{}", e.accel_bias);
    }

    #[test]
    fn a_bad_reading_is_refused_and_changes_nothing() {
        let mut e = DepthEstimator::default();
        assert!(e.pressure(f64::NAN, 15.0, 0).is_err());
        assert!(e.pressure(-5.0, 15.0, 0).is_err());
        assert!(!e.present());
        assert_eq!(e.estimate(1.0), None);
    }
}
