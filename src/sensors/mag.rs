//! The compass correction (pure maths): what the calibrations found,
//! applied to each raw reading, in ArduPilot's order.
//!
//! In: the board's raw field (mGauss, body frame) and each thruster's
//! signed current (A). Out: `D * (raw + offsets) + sum_i k_i * I_i`, the
//! earth's field as the board would read it with nothing around it.

/// The calibration's terms (COMPASS_OFS_*, COMPASS_DIA_*, COMPASS_ODI_*,
/// COMPASS_PMOTn_*).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagCorrection {
    /// Hard iron, added to the reading, mGauss.
    pub offsets_mgauss: [f32; 3],
    /// Soft iron's diagonal (0 read as 1).
    pub diag: [f32; 3],
    /// Soft iron's off-diagonal xy, xz, yz.
    pub offdiag: [f32; 3],
    /// Each thruster's field per amp, subtracted: added as found (the
    /// calibration stores the negative of the interference), mGauss/A.
    pub per_motor_mgauss_a: [[f32; 3]; 3],
}

impl Default for MagCorrection {
    fn default() -> Self {
        MagCorrection {
            offsets_mgauss: [0.0; 3],
            diag: [1.0; 3],
            offdiag: [0.0; 3],
            per_motor_mgauss_a: [[0.0; 3]; 3],
        }
    }
}

impl MagCorrection {
    /// The soft-iron matrix, row by row.
    pub fn matrix(&self) -> [[f32; 3]; 3] {
        let d = self.diag.map(|v| if v == 0.0 { 1.0 } else { v });
        let [xy, xz, yz] = self.offdiag;
        [[d[0], xy, xz], [xy, d[1], yz], [xz, yz, d[2]]]
    }

    /// The corrected field; an all-zero reading (no magnetometer) stays zero.
    pub fn apply(&self, raw: [f32; 3], currents_a: [f32; 3]) -> [f32; 3] {
        if raw.iter().all(|v| *v == 0.0) {
            return raw;
        }
        let w: [f32; 3] = std::array::from_fn(|i| raw[i] + self.offsets_mgauss[i]);
        let m = self.matrix();
        std::array::from_fn(|r| {
            let soft: f32 = (0..3).map(|c| m[r][c] * w[c]).sum();
            let motors: f32 = (0..3)
                .map(|i| self.per_motor_mgauss_a[i][r] * currents_a[i])
                .sum();
            soft + motors
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_then_matrix_then_motors() {
        let c = MagCorrection {
            offsets_mgauss: [10.0, 0.0, 0.0],
            diag: [2.0, 0.0, 1.0],
            offdiag: [0.5, 0.0, 0.0],
            per_motor_mgauss_a: [[0.0; 3], [1.0, 0.0, 0.0], [0.0; 3]],
        };
        // w = (11, 1, 1); D w = (2*11 + 0.5, 0.5*11 + 1, 1); motor 2 at 3 A adds 3 to x.
        assert_eq!(c.apply([1.0, 1.0, 1.0], [0.0, 3.0, 0.0]), [25.5, 6.5, 1.0]);
        assert_eq!(c.apply([0.0; 3], [5.0; 3]), [0.0; 3]);
    }
}
