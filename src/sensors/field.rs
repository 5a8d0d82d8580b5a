//! Whether a magnetometer reading is the earth's field (pure maths): its
//! strength and inclination against the earth's field as the calibration
//! measured it. A thruster's magnet or current, a steel hull nearby, a
//! cable on the tether: each changes one or both, and the heading they
//! would give is wrong.
//!
//! In: the corrected field turned level (north-ish, east-ish, down; mGauss).
//! Out: nothing when it agrees, or which check it failed and by how much.

/// The earth's field to check against; strength 0 checks nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldCheck {
    /// Expected strength, mGauss (0: unknown, no check).
    pub strength_mgauss: f32,
    /// Expected inclination, rad below the horizon.
    pub inclination_rad: f32,
    /// Strength tolerance, a fraction of the expected (0.25: +-25 %).
    pub strength_tol: f32,
    /// Inclination tolerance, rad.
    pub inclination_tol_rad: f32,
}

impl Default for FieldCheck {
    fn default() -> Self {
        FieldCheck {
            strength_mgauss: 0.0,
            inclination_rad: 0.0,
            strength_tol: 0.25,
            inclination_tol_rad: 10f32.to_radians(),
        }
    }
}

/// A reading that is not the earth's field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldVerdict {
    /// Stronger or weaker than the earth's beyond the tolerance.
    Strength,
    /// Pointing more up or down than the earth's.
    Inclination,
}

impl FieldVerdict {
    /// What the pilot is told.
    pub fn reason(self) -> &'static str {
        match self {
            FieldVerdict::Strength => "field strength",
            FieldVerdict::Inclination => "field inclination",
        }
    }
}

impl FieldCheck {
    /// `None` when `level` (mGauss) agrees with the earth's field.
    pub fn check(&self, level: [f32; 3]) -> Option<FieldVerdict> {
        if self.strength_mgauss <= 0.0 {
            return None;
        }
        let [x, y, z] = level;
        let h = x.hypot(y);
        let strength = h.hypot(z);
        if (strength / self.strength_mgauss - 1.0).abs() > self.strength_tol {
            return Some(FieldVerdict::Strength);
        }
        let inc = z.atan2(h);
        if (inc - self.inclination_rad).abs() > self.inclination_tol_rad {
            return Some(FieldVerdict::Inclination);
        }
        None
    }

    /// Strength and inclination of a level field, mGauss and rad.
    pub fn measure(level: [f32; 3]) -> (f32, f32) {
        let [x, y, z] = level;
        let h = x.hypot(y);
        (h.hypot(z), z.atan2(h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_within_tolerance_and_names_what_failed() {
        let c = FieldCheck {
            strength_mgauss: 447.0,
            inclination_rad: 63.4f32.to_radians(),
            ..FieldCheck::default()
        };
        assert_eq!(c.check([200.0, 0.0, 400.0]), None);
        assert_eq!(c.check([0.0, 200.0, 400.0]), None, "any heading");
        assert_eq!(c.check([400.0, 0.0, 800.0]), Some(FieldVerdict::Strength));
        // Same strength, the field flattened towards the horizon.
        assert_eq!(
            c.check([300.0, 0.0, 333.0]),
            Some(FieldVerdict::Inclination)
        );
        assert_eq!(FieldCheck::default().check([1e4, 0.0, 0.0]), None);
        let (s, i) = FieldCheck::measure([200.0, 0.0, 400.0]);
        assert!((s - 447.2).abs() < 0.1 && (i.to_degrees() - 63.43).abs() < 0.01);
    }
}
