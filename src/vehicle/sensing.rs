//! The vehicle's sensing: the board's raw IMU turned into the estimator's
//! samples through the calibrations, the estimator's settings from the
//! parameters, the pilot told when the compass is not trusted, and the
//! simulated board's world (its `SIM_*` values handed to it, its SIM_STATE
//! passed on to ground stations).
//!
//! In: SCALED_IMU and SIM_STATE from the board, the parameters, the
//! pulses last sent. Out: the estimator's samples, STATUSTEXTs, PARAM_SETs
//! to the board, SIM_STATE to ground stations, and the raw samples the
//! calibrations ([`super::calibration`]) take.

use mavlink::dialects::ardupilotmega::*;

use super::Vehicle;
use crate::mixer::NEUTRAL_PWM;
use crate::params::{Param, PARAMS};
use crate::sensors::estimator::{EstimatorConfig, ImuSample, MagUse};
use crate::sensors::field::FieldCheck;
use crate::sensors::mag::MagCorrection;

/// A raw sample as the board sent it, in SI units (what calibrations fit).
#[derive(Debug, Clone, Copy, Default)]
pub struct RawImu {
    pub time_us: u64,
    pub gyro_rad_s: [f32; 3],
    /// Specific force, mg.
    pub accel_mg: [f32; 3],
    /// Field, mGauss (all zero: none).
    pub mag_mgauss: [f32; 3],
    /// Each thruster's modelled signed current when it was taken, A.
    pub currents_a: [f32; 3],
}

/// What the sensing keeps between samples.
#[derive(Debug, Default)]
pub struct Sensing {
    /// The `SIM_*` values last handed to the board (by table index).
    sim_sent: Vec<(usize, f32)>,
    /// What the heading leaned on when the pilot was last told.
    told: Option<MagUse>,
    /// The board's last SIM_STATE (the simulated truth).
    pub sim_state: Option<SIM_STATE_DATA>,
    /// The last raw sample.
    pub raw: Option<RawImu>,
}

impl Vehicle {
    /// Each thruster's signed current now, A: in proportion to its pulse's
    /// offset from neutral (MOT_CURR_FULL at 400 us).
    pub(super) fn thruster_currents_a(&self) -> [f32; 3] {
        let full = self.params.value(Param::MOT_CURR_FULL);
        self.outputs
            .map(|p| (p as f32 - NEUTRAL_PWM as f32) / 400.0 * full)
    }

    /// The compass correction the parameters hold.
    pub fn mag_correction(&self) -> MagCorrection {
        let p = &self.params;
        let v3 = |a: Param, b: Param, c: Param| [p.value(a), p.value(b), p.value(c)];
        let per_motor = if p.value(Param::COMPASS_PMOT_EN) != 0.0 {
            [
                v3(
                    Param::COMPASS_PMOT1_X,
                    Param::COMPASS_PMOT1_Y,
                    Param::COMPASS_PMOT1_Z,
                ),
                v3(
                    Param::COMPASS_PMOT2_X,
                    Param::COMPASS_PMOT2_Y,
                    Param::COMPASS_PMOT2_Z,
                ),
                v3(
                    Param::COMPASS_PMOT3_X,
                    Param::COMPASS_PMOT3_Y,
                    Param::COMPASS_PMOT3_Z,
                ),
            ]
        } else {
            [[0.0; 3]; 3]
        };
        MagCorrection {
            offsets_mgauss: v3(
                Param::COMPASS_OFS_X,
                Param::COMPASS_OFS_Y,
                Param::COMPASS_OFS_Z,
            ),
            diag: v3(
                Param::COMPASS_DIA_X,
                Param::COMPASS_DIA_Y,
                Param::COMPASS_DIA_Z,
            ),
            offdiag: v3(
                Param::COMPASS_ODI_X,
                Param::COMPASS_ODI_Y,
                Param::COMPASS_ODI_Z,
            ),
            per_motor_mgauss_a: per_motor,
        }
    }

    /// The estimator's settings from the parameters.
    pub(super) fn estimator_config(&self) -> EstimatorConfig {
        let p = &self.params;
        let tol = p.value(Param::COMPASS_FLD_TOL);
        EstimatorConfig {
            learn_bias: p.value(Param::AHRS_GYR_BIAS) != 0.0,
            declination_rad: p.value(Param::COMPASS_DEC),
            use_mag: p.value(Param::COMPASS_USE) != 0.0,
            field: FieldCheck {
                strength_mgauss: p.value(Param::COMPASS_FLD_STR),
                inclination_rad: p.value(Param::COMPASS_FLD_INC).to_radians(),
                strength_tol: tol / 100.0,
                inclination_tol_rad: (tol / 3.0).to_radians(),
            },
            trim_rad: [p.value(Param::AHRS_TRIM_X), p.value(Param::AHRS_TRIM_Y)],
            ..self.estimator.config
        }
    }

    /// A SCALED_IMU from the board as the estimator's sample: the gyro's
    /// offsets taken off, the compass corrected.
    pub(super) fn corrected_sample(&mut self, m: &SCALED_IMU_DATA) -> ImuSample {
        let p = &self.params;
        let raw = RawImu {
            time_us: m.time_boot_ms as u64 * 1000,
            gyro_rad_s: [m.xgyro, m.ygyro, m.zgyro].map(|v| v as f32 * 1e-3),
            accel_mg: [m.xacc, m.yacc, m.zacc].map(|v| v as f32),
            mag_mgauss: [m.xmag, m.ymag, m.zmag].map(|v| v as f32),
            currents_a: self.thruster_currents_a(),
        };
        let offs = [
            p.value(Param::INS_GYROFFS_X),
            p.value(Param::INS_GYROFFS_Y),
            p.value(Param::INS_GYROFFS_Z),
        ];
        self.sense.raw = Some(raw);
        ImuSample {
            time_us: raw.time_us,
            gyro_rad_s: std::array::from_fn(|i| raw.gyro_rad_s[i] - offs[i]),
            accel: raw.accel_mg,
            mag: self.mag_correction().apply(raw.mag_mgauss, raw.currents_a),
        }
    }

    /// ArduSub's sensor pre-arm checks, in its order (`None`: they pass).
    pub(super) fn sensor_prearm_failure(&self) -> Option<&'static str> {
        if self.cal.gyro_failed {
            return Some("Gyros not calibrated");
        }
        let p = &self.params;
        if p.value(Param::COMPASS_USE) == 0.0 || !self.board_has_mag || self.board_mag_unhealthy {
            return None;
        }
        if p.value(Param::COMPASS_DEV_ID) == 0.0 {
            return Some("Compass not calibrated");
        }
        let c = self.mag_correction();
        let ofs = c.offsets_mgauss.iter().map(|v| v * v).sum::<f32>().sqrt();
        if ofs > p.value(Param::COMPASS_OFFS_MAX) {
            return Some("Compass offsets too high");
        }
        if let Some(raw) = self.sense.raw {
            let b = c.apply(raw.mag_mgauss, raw.currents_a);
            let strength = b.iter().map(|v| v * v).sum::<f32>().sqrt();
            if !(185.0..=875.0).contains(&strength) {
                return Some("Check mag field");
            }
        }
        if matches!(self.estimator.mag_use(), MagUse::Disturbed(_)) {
            return Some("Compass field inconsistent with calibration");
        }
        None
    }

    /// A simulated board (one that sends SIM_STATE) first heard while the
    /// compass was never calibrated: calibrated to the simulated world's
    /// own terms, as ArduPilot's SITL starts (its SIM_MAG1_* copied to
    /// COMPASS_*), so the simulation arms out of the box.
    fn seed_sitl_calibration(&mut self) {
        if self.params.value(Param::COMPASS_DEV_ID) != 0.0 {
            return;
        }
        let p = &self.params;
        let v = |x: Param| p.value(x);
        let values = [
            (Param::COMPASS_OFS_X, v(Param::SIM_MAG1_OFS_X)),
            (Param::COMPASS_OFS_Y, v(Param::SIM_MAG1_OFS_Y)),
            (Param::COMPASS_OFS_Z, v(Param::SIM_MAG1_OFS_Z)),
            (Param::COMPASS_DIA_X, v(Param::SIM_MAG1_DIA_X)),
            (Param::COMPASS_DIA_Y, v(Param::SIM_MAG1_DIA_Y)),
            (Param::COMPASS_DIA_Z, v(Param::SIM_MAG1_DIA_Z)),
            (Param::COMPASS_ODI_X, v(Param::SIM_MAG1_ODI_X)),
            (Param::COMPASS_ODI_Y, v(Param::SIM_MAG1_ODI_Y)),
            (Param::COMPASS_ODI_Z, v(Param::SIM_MAG1_ODI_Z)),
            (Param::COMPASS_DEV_ID, super::calibration::BOARD_MAG_DEV_ID),
        ];
        self.save_params(&values);
    }

    /// Tells the pilot when the heading stops or starts trusting the compass.
    pub(super) fn report_mag_use(&mut self) {
        let now = self.estimator.mag_use();
        let before = self.sense.told.replace(now);
        match (before, now) {
            (Some(MagUse::Fused), MagUse::Disturbed(v)) => self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("Compass disturbed ({}): heading on gyro", v.reason()),
            ),
            (Some(MagUse::Disturbed(_)), MagUse::Fused) => {
                self.status_text(MavSeverity::MAV_SEVERITY_INFO, "Compass field good again")
            }
            _ => {}
        }
    }

    /// Hands the board the `SIM_*` values it has not been given yet (all of
    /// them when it is first heard), one PARAM_SET each. A real board has
    /// no such parameters and ignores them.
    pub(super) fn hand_sim_params(&mut self) {
        let Some((bs, bc)) = self.board_id else {
            return;
        };
        if self.sense.sim_sent.is_empty() {
            self.sense.sim_sent = PARAMS
                .iter()
                .enumerate()
                .filter(|(_, d)| d.name.starts_with("SIM_"))
                .map(|(i, _)| (i, f32::NAN))
                .collect();
        }
        for k in 0..self.sense.sim_sent.len() {
            let (i, sent) = self.sense.sim_sent[k];
            let Some((def, value)) = self.params.get_index(i) else {
                continue;
            };
            if sent.to_bits() == value.to_bits() {
                continue;
            }
            self.sense.sim_sent[k].1 = value;
            let mut id = [0u8; 16];
            id[..def.name.len()].copy_from_slice(def.name.as_bytes());
            self.send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
                param_value: value,
                target_system: bs,
                target_component: bc,
                param_id: id.into(),
                param_type: def.kind.mav_type(),
            }));
        }
    }

    /// The board's SIM_STATE: kept, and passed on as the vehicle's own (as
    /// ArduPilot's SITL sends it).
    pub(super) fn on_sim_state(&mut self, s: SIM_STATE_DATA) {
        if self.sense.sim_state.is_none() {
            self.seed_sitl_calibration();
        }
        self.sense.sim_state = Some(s.clone());
        self.send(&MavMessage::SIM_STATE(s));
    }
}
