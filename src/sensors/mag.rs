//! The compass correction (pure maths): what the calibrations found,
//! applied to each raw reading, in ArduPilot's order.
//!
//! In: the board's raw field (mGauss, body frame) and each thruster's
//! signed current (A). Out: `D * (raw + offsets) + sum_i k_i * I_i`, the
//! earth's field as the board would read it with nothing around it; and
//! how far a run of readings turned about the vertical.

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

    /// How far a run of raw readings turned about the vertical, rad (0
    /// without a compass). The change between the means of the first and
    /// last quarters is free of the hard-iron offsets, so it holds however
    /// wrong they are; it is set against the corrected field's part across
    /// gravity (`accel_mg`, the mean specific force), which a turn about the
    /// vertical swings round.
    pub fn turn_rad(&self, raw: &[[f32; 3]], accel_mg: [f32; 3]) -> f32 {
        if raw.len() < 2 || raw.contains(&[0.0; 3]) {
            return 0.0;
        }
        let q = (raw.len() / 4).max(1);
        let mean = |rs: &[[f32; 3]]| -> [f32; 3] {
            std::array::from_fn(|i| rs.iter().map(|r| r[i]).sum::<f32>() / rs.len() as f32)
        };
        let dot = |a: [f32; 3], b: [f32; 3]| -> f32 { (0..3).map(|i| a[i] * b[i]).sum() };
        let (first, last) = (mean(&raw[..q]), mean(&raw[raw.len() - q..]));
        let d: [f32; 3] = std::array::from_fn(|i| last[i] - first[i]);
        let field = self.apply(mean(raw), [0.0; 3]);
        let g_norm = dot(accel_mg, accel_mg).sqrt();
        let along = if g_norm > 0.0 {
            dot(field, accel_mg) / g_norm
        } else {
            0.0
        };
        let horizontal = (dot(field, field) - along * along).max(0.0).sqrt();
        if horizontal < 1.0 {
            return 0.0;
        }
        2.0 * (dot(d, d).sqrt() / (2.0 * horizontal)).min(1.0).asin()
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

    /// A level board at `yaw` in a 200 mGauss horizontal, 400 down field,
    /// read through large offsets (the raw horizontal field nearly cancels).
    fn raw_at(yaw_rad: f32, offsets: [f32; 3]) -> [f32; 3] {
        let (s, c) = yaw_rad.sin_cos();
        [
            200.0 * c - offsets[0],
            -200.0 * s - offsets[1],
            400.0 - offsets[2],
        ]
    }

    #[test]
    fn the_turn_is_measured_whatever_the_offsets() {
        let ofs = [195.0, 10.0, 50.0];
        let level = [0.0, 0.0, -1000.0];
        for corr in [
            MagCorrection::default(),
            MagCorrection {
                offsets_mgauss: ofs,
                ..Default::default()
            },
        ] {
            // Still, with the raw heading (atan2 of raw y, x) near its pole.
            let still: Vec<_> = (0..20).map(|_| raw_at(0.3, ofs)).collect();
            assert!(corr.turn_rad(&still, level) < 1e-4);
            // 10 deg between the quarters' middles (15 samples apart).
            let turning: Vec<_> = (0..20)
                .map(|i| raw_at(0.3 + (i as f32 - 2.0) * (10f32.to_radians() / 15.0), ofs))
                .collect();
            let t = corr.turn_rad(&turning, level).to_degrees();
            // Uncorrected, the horizontal part is misread; still seen as a turn.
            assert!(t > 5.0, "{t}");
            if corr.offsets_mgauss == ofs {
                assert!((t - 10.0).abs() < 0.2, "{t}");
            }
        }
        assert_eq!(
            MagCorrection::default().turn_rad(&[[0.0; 3]; 20], [0.0; 3]),
            0.0
        );
    }
}
