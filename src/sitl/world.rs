//! The simulated vehicle's world around its plant (pure, synchronous): the
//! true attitude (the plant's heading, level, or the bench tumble a person
//! gives a vehicle to calibrate it), the earth's field, what the board's
//! surroundings do to it (hard iron, soft iron, the thrusters' currents),
//! the gyro's bias, and the water's buoyancy and depth (which
//! [`super::water`] acts on), set by ArduPilot's SITL parameter names.
//!
//! In: `SIM_*` values by name (PARAM_SET from the vehicle, see
//! [`SimParams::set`]), the plant's heading, the thrusters' signed currents
//! and time steps. Out: the true attitude, and the field, specific force
//! and body rates the MPU-9250 on the board measures, in the board link's
//! frame (x forward, y right, z down) and units (mGauss, mg, rad/s).
//!
//! The distortion follows ArduPilot's SITL, so a calibration finds its
//! parameters with their signs: the board reads
//! `m = E^-1 * (b + sum_i w_i * SIM_MAG_MOT * I_i) - SIM_MAG1_OFS`, where `b`
//! is the earth's field in the body frame, `E` the symmetric matrix of
//! `SIM_MAG1_DIA` (diagonal) and `SIM_MAG1_ODI` (xy, xz, yz), and `I_i`
//! thruster i's signed current with its distance weight `w_i`
//! ([`MOTOR_WEIGHTS`]). A calibration that finds `COMPASS_OFS = SIM_MAG1_OFS`
//! and `COMPASS_DIA/ODI = SIM_MAG1_DIA/ODI` restores `b = E * (m + OFS)`
//! with the thrusters still; their fields are what a motor calibration
//! finds and subtracts.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// How much of `SIM_MAG_MOT` each thruster puts on the board per amp (port
/// rear, starboard rear, vertical): the vertical thruster sits nearest the
/// board, the starboard one farthest, and the starboard motor's field
/// reaches the board mirrored across the centre line (its y flipped).
pub const MOTOR_WEIGHTS: [[f64; 3]; 3] = [[1.0, 1.0, 1.0], [0.7, -0.7, 0.7], [1.3, 1.3, 1.3]];

/// The world's settings, by their `SIM_*` names. All settable while running.
#[derive(Debug, Clone, PartialEq)]
pub struct SimParams {
    /// Hard iron, mGauss (`SIM_MAG1_OFS_X/Y/Z`).
    pub mag_ofs_mgauss: [f64; 3],
    /// Soft iron's diagonal (`SIM_MAG1_DIA_X/Y/Z`; 0 reads as 1, as ArduPilot).
    pub mag_dia: [f64; 3],
    /// Soft iron's off-diagonal xy, xz, yz (`SIM_MAG1_ODI_X/Y/Z`).
    pub mag_odi: [f64; 3],
    /// Field per amp of thruster current, mGauss/A (`SIM_MAG_MOT_X/Y/Z`).
    pub mag_mot_mgauss_a: [f64; 3],
    /// The gyro's bias on top of its random walk, rad/s (`SIM_GYR1_BIAS_X/Y/Z`).
    pub gyro_bias_rad_s: [f64; 3],
    /// The earth field's strength, mGauss (`SIM_MAG_STRENGTH`).
    pub field_mgauss: f64,
    /// Its declination, deg east of true north (`SIM_MAG_DEC`).
    pub declination_deg: f64,
    /// Its inclination, deg below the horizon (`SIM_MAG_INC`).
    pub inclination_deg: f64,
    /// The bench tumble's rate, deg/s (`SIM_TUMBLE_RATE`; 0: in the water).
    pub tumble_deg_s: f64,
    /// Net buoyancy, N (`SIM_BUOYANCY`; positive floats).
    pub buoyancy_n: f64,
    /// The water's depth where the vehicle is, m (`SIM_WATER_DEPTH`).
    pub water_depth_m: f64,
}

impl Default for SimParams {
    /// A clean board in the paper's earth field (200 mGauss horizontal,
    /// 400 down), so the SITL flies out of the box; `params/sim-vehicle.parm`
    /// holds the paper's vehicle's own distortion.
    fn default() -> Self {
        SimParams {
            mag_ofs_mgauss: [0.0; 3],
            mag_dia: [1.0; 3],
            mag_odi: [0.0; 3],
            mag_mot_mgauss_a: [0.0; 3],
            gyro_bias_rad_s: [0.0; 3],
            field_mgauss: (200.0f64).hypot(400.0),
            declination_deg: 0.0,
            inclination_deg: 2.0f64.atan().to_degrees(),
            tumble_deg_s: 0.0,
            buoyancy_n: crate::model::heave::TRIM_BUOYANCY_N,
            water_depth_m: 10.0,
        }
    }
}

/// One `SIM_*` parameter: its name, range and where it lives.
pub struct SimParamDef {
    pub name: &'static str,
    pub min: f64,
    pub max: f64,
    pub field: fn(&mut SimParams) -> &mut f64,
}

macro_rules! sim_defs {
    ($($name:literal, $min:expr, $max:expr, |$p:ident| $place:expr;)*) => {
        /// Every `SIM_*` parameter the world takes, in the vehicle table's order.
        pub const SIM_PARAMS: &[SimParamDef] = &[
            $(SimParamDef { name: $name, min: $min, max: $max, field: |$p| &mut $place },)*
        ];
    };
}

sim_defs! {
    "SIM_MAG1_OFS_X", -2000.0, 2000.0, |p| p.mag_ofs_mgauss[0];
    "SIM_MAG1_OFS_Y", -2000.0, 2000.0, |p| p.mag_ofs_mgauss[1];
    "SIM_MAG1_OFS_Z", -2000.0, 2000.0, |p| p.mag_ofs_mgauss[2];
    "SIM_MAG1_DIA_X", 0.0, 2.0, |p| p.mag_dia[0];
    "SIM_MAG1_DIA_Y", 0.0, 2.0, |p| p.mag_dia[1];
    "SIM_MAG1_DIA_Z", 0.0, 2.0, |p| p.mag_dia[2];
    "SIM_MAG1_ODI_X", -0.5, 0.5, |p| p.mag_odi[0];
    "SIM_MAG1_ODI_Y", -0.5, 0.5, |p| p.mag_odi[1];
    "SIM_MAG1_ODI_Z", -0.5, 0.5, |p| p.mag_odi[2];
    "SIM_MAG_MOT_X", -100.0, 100.0, |p| p.mag_mot_mgauss_a[0];
    "SIM_MAG_MOT_Y", -100.0, 100.0, |p| p.mag_mot_mgauss_a[1];
    "SIM_MAG_MOT_Z", -100.0, 100.0, |p| p.mag_mot_mgauss_a[2];
    "SIM_GYR1_BIAS_X", -1.0, 1.0, |p| p.gyro_bias_rad_s[0];
    "SIM_GYR1_BIAS_Y", -1.0, 1.0, |p| p.gyro_bias_rad_s[1];
    "SIM_GYR1_BIAS_Z", -1.0, 1.0, |p| p.gyro_bias_rad_s[2];
    "SIM_MAG_STRENGTH", 0.0, 1000.0, |p| p.field_mgauss;
    "SIM_MAG_DEC", -180.0, 180.0, |p| p.declination_deg;
    "SIM_MAG_INC", -90.0, 90.0, |p| p.inclination_deg;
    "SIM_TUMBLE_RATE", 0.0, 360.0, |p| p.tumble_deg_s;
    "SIM_BUOYANCY", -20.0, 20.0, |p| p.buoyancy_n;
    "SIM_WATER_DEPTH", 0.5, 100.0, |p| p.water_depth_m;
}

impl SimParams {
    /// Sets a `SIM_*` value by name; false (and nothing changed) for a name
    /// it does not have or a value outside its range.
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        match SIM_PARAMS.iter().find(|d| d.name == name) {
            Some(d) if value.is_finite() && (d.min..=d.max).contains(&value) => {
                *(d.field)(self) = value;
                true
            }
            _ => false,
        }
    }

    /// The value of a `SIM_*` parameter by name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let mut copy = self.clone();
        SIM_PARAMS
            .iter()
            .find(|d| d.name == name)
            .map(|d| *(d.field)(&mut copy))
    }

    /// The earth's field in the north-east-down frame, mGauss.
    pub fn earth_ned_mgauss(&self) -> Vector3<f64> {
        let (si, ci) = self.inclination_deg.to_radians().sin_cos();
        let (sd, cd) = self.declination_deg.to_radians().sin_cos();
        let h = self.field_mgauss * ci;
        Vector3::new(h * cd, h * sd, self.field_mgauss * si)
    }

    /// The soft-iron matrix `E` (diagonal 0 read as 1).
    pub fn soft_iron(&self) -> Matrix3<f64> {
        let d = self.mag_dia.map(|v| if v == 0.0 { 1.0 } else { v });
        let o = self.mag_odi;
        Matrix3::new(d[0], o[0], o[1], o[0], d[1], o[2], o[1], o[2], d[2])
    }

    /// What the magnetometer reads for the earth's field `body` (body
    /// frame) with the thrusters drawing `currents_a` (signed, A).
    pub fn distort(&self, body: Vector3<f64>, currents_a: [f64; 3]) -> Vector3<f64> {
        let e_inv = self
            .soft_iron()
            .try_inverse()
            .unwrap_or_else(Matrix3::identity);
        let mot = Vector3::from(self.mag_mot_mgauss_a);
        let motors: Vector3<f64> = (0..3)
            .map(|i| mot.component_mul(&Vector3::from(MOTOR_WEIGHTS[i])) * currents_a[i])
            .sum();
        e_inv * (body + motors) - Vector3::from(self.mag_ofs_mgauss)
    }
}

/// The vehicle's true attitude: level at the plant's heading in the water,
/// or turned through every orientation on the bench.
#[derive(Debug, Clone)]
pub struct Truth {
    /// The bench tumble's orientation (body to NED) while it runs.
    tumble: Option<UnitQuaternion<f64>>,
    /// Time into the tumble, s.
    tumble_t_s: f64,
    /// Body rates over the last step, rad/s.
    rates_rad_s: Vector3<f64>,
}

impl Default for Truth {
    fn default() -> Self {
        Truth {
            tumble: None,
            tumble_t_s: 0.0,
            rates_rad_s: Vector3::zeros(),
        }
    }
}

impl Truth {
    /// Advances `dt_s`. In the water (`tumble_deg_s` 0) the attitude is level
    /// at `yaw_rad`, turning at `yaw_rate_rad_s`; on the bench it tumbles
    /// about an axis that wanders through the body, so the earth's field
    /// passes every direction of the board's frame within a minute at 60 deg/s.
    pub fn step(&mut self, tumble_deg_s: f64, yaw_rad: f64, yaw_rate_rad_s: f64, dt_s: f64) {
        if tumble_deg_s <= 0.0 {
            self.tumble = None;
            self.tumble_t_s = 0.0;
            self.rates_rad_s = Vector3::new(0.0, 0.0, yaw_rate_rad_s);
            return;
        }
        let q = self
            .tumble
            .unwrap_or_else(|| UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad));
        let t = self.tumble_t_s;
        // An axis that wanders through the body frame: incommensurate
        // frequencies, so no orientation is missed for long.
        let axis = Vector3::new(
            (0.23 * t).sin() + 0.4,
            (0.17 * t + 1.0).cos(),
            (0.11 * t + 2.0).sin() * 0.8,
        );
        let w = axis.normalize() * tumble_deg_s.to_radians();
        self.rates_rad_s = w;
        self.tumble = Some(q * UnitQuaternion::from_scaled_axis(w * dt_s));
        self.tumble_t_s = t + dt_s;
    }

    /// The attitude (body to north-east-down) at heading `yaw_rad`.
    pub fn attitude(&self, yaw_rad: f64) -> UnitQuaternion<f64> {
        self.tumble
            .unwrap_or_else(|| UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad))
    }

    /// Body rates over the last step (what a perfect gyro reads), rad/s.
    pub fn rates_rad_s(&self) -> Vector3<f64> {
        self.rates_rad_s
    }

    /// Whether the bench tumble is running.
    pub fn tumbling(&self) -> bool {
        self.tumble.is_some()
    }
}

/// A world vector (NED) seen in the body frame of `att`.
pub fn to_body(att: &UnitQuaternion<f64>, ned: Vector3<f64>) -> Vector3<f64> {
    att.inverse_transform_vector(&ned)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clean_world_reads_the_earth_field_rotated_by_the_heading() {
        let p = SimParams::default();
        let att = UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0);
        let m = p.distort(to_body(&att, p.earth_ned_mgauss()), [0.0; 3]);
        assert!((m - Vector3::new(200.0 * 1f64.cos(), -200.0 * 1f64.sin(), 400.0)).norm() < 1e-9);
    }

    #[test]
    fn a_calibration_in_ardupilots_convention_undoes_the_distortion() {
        let mut p = SimParams::default();
        for (n, v) in [
            ("SIM_MAG1_OFS_X", 130.0),
            ("SIM_MAG1_OFS_Y", -90.0),
            ("SIM_MAG1_OFS_Z", 50.0),
            ("SIM_MAG1_DIA_X", 1.1),
            ("SIM_MAG1_ODI_Z", -0.05),
        ] {
            assert!(p.set(n, v), "{n}");
        }
        assert!(!p.set("SIM_MAG1_DIA_X", 5.0), "out of range");
        assert!(!p.set("SIM_NOPE", 1.0));
        assert_eq!(p.get("SIM_MAG1_DIA_X"), Some(1.1));
        let b = Vector3::new(120.0, -80.0, 390.0);
        let m = p.distort(b, [0.0; 3]);
        let back = p.soft_iron() * (m + Vector3::from(p.mag_ofs_mgauss));
        assert!((back - b).norm() < 1e-9, "{back}");
    }

    #[test]
    fn thrusters_add_their_weighted_field() {
        let p = SimParams {
            mag_mot_mgauss_a: [3.0, 0.0, -1.0],
            ..SimParams::default()
        };
        let m = p.distort(Vector3::zeros(), [0.0, 2.0, 0.0]);
        assert!((m - Vector3::new(4.2, 0.0, -1.4)).norm() < 1e-9, "{m}");
    }

    #[test]
    fn declination_and_inclination_place_the_field() {
        let mut p = SimParams::default();
        p.set("SIM_MAG_DEC", 90.0);
        p.set("SIM_MAG_INC", 0.0);
        p.set("SIM_MAG_STRENGTH", 300.0);
        let e = p.earth_ned_mgauss();
        assert!((e - Vector3::new(0.0, 300.0, 0.0)).norm() < 1e-9, "{e}");
    }

    #[test]
    fn the_tumble_turns_the_field_through_every_octant() {
        let p = SimParams::default();
        let mut t = Truth::default();
        let mut octants = [false; 8];
        for _ in 0..(50 * 60) {
            t.step(60.0, 0.0, 0.0, 0.02);
            let b = to_body(&t.attitude(0.0), p.earth_ned_mgauss());
            let i =
                (b.x > 0.0) as usize | ((b.y > 0.0) as usize) << 1 | ((b.z > 0.0) as usize) << 2;
            octants[i] = true;
        }
        assert!(octants.iter().all(|o| *o), "{octants:?}");
        assert!((t.rates_rad_s().norm() - 60f64.to_radians()).abs() < 1e-9);
        t.step(0.0, 0.5, 0.1, 0.02);
        assert!(!t.tumbling());
        assert!((t.attitude(0.5).euler_angles().2 - 0.5).abs() < 1e-12);
    }
}

#[cfg(test)]
mod table_tests {
    use super::*;
    use crate::params::ParamStore;

    #[test]
    fn every_sim_parameter_is_in_the_vehicle_table_with_the_worlds_default_and_range() {
        let store = ParamStore::default();
        let world = SimParams::default();
        let in_table: Vec<&str> = crate::params::PARAMS
            .iter()
            .map(|d| d.name)
            .filter(|n| n.starts_with("SIM_"))
            .collect();
        assert_eq!(
            in_table,
            SIM_PARAMS.iter().map(|d| d.name).collect::<Vec<_>>()
        );
        for d in SIM_PARAMS {
            let i = ParamStore::index_of(d.name).unwrap();
            let (def, v) = store.get_index(i).unwrap();
            let w = world.get(d.name).unwrap();
            assert!(
                (v as f64 - w).abs() < 1e-3,
                "{}: table {v}, world {w}",
                d.name
            );
            assert_eq!(
                (def.min as f64, def.max as f64),
                (d.min, d.max),
                "{}",
                d.name
            );
        }
    }
}
