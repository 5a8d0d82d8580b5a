//! The vehicle's depth: the board's depth sensor (SCALED_PRESSURE2, as
//! ArduSub's external Bar30) through the estimator of
//! [`crate::sensors::depth`], its zeroing (at start, and by
//! PREFLIGHT_CALIBRATION param3 1 while disarmed), its health (what
//! ALT_HOLD and SURFACE need, ArduSub's `control_check_barometer`), and
//! depth as ArduSub reports it: VFR_HUD `alt` and `climb`,
//! GLOBAL_POSITION_INT `relative_alt`, AHRS2 `altitude` and the vehicle's
//! own SCALED_PRESSURE2 (Cockpit's depth and water temperature widgets).
//!
//! In: the board's SCALED_PRESSURE2 and SYS_STATUS, each IMU sample's
//! acceleration and attitude. Out: the estimate for the modes, messages.

use mavlink::dialects::ardupilotmega::*;

use super::Vehicle;
use crate::params::Param;
use crate::sensors::depth::{DepthEstimate, DepthEstimator, GRAVITY_M_S2};
use crate::sensors::estimator::{Attitude, ImuSample};

/// What the depth modes see of the sensor.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DepthStatus {
    /// A depth sensor has been heard (ArduSub's depth_sensor_present).
    pub present: bool,
    /// It is zeroed, fresh and reports no fault.
    pub healthy: bool,
    /// The estimate, when healthy.
    pub estimate: Option<DepthEstimate>,
    /// SURFACE_DEPTH, m (negative: below the surface).
    pub surface_alt_m: f64,
}

impl DepthStatus {
    /// ArduSub's `control_check_barometer`: the reason a depth mode is
    /// refused, if it is.
    pub fn check(&self) -> Result<DepthEstimate, String> {
        match (self.present, self.healthy, self.estimate) {
            (false, _, _) => Err("Depth sensor is not connected.".into()),
            (true, true, Some(e)) => Ok(e),
            _ => Err("Depth sensor error.".into()),
        }
    }

    /// ArduSub's `ap.at_surface`: above SURFACE_DEPTH.
    pub fn at_surface(&self) -> bool {
        self.estimate.is_some_and(|e| e.alt_m > self.surface_alt_m)
    }
}

/// The depth sensor's state in the vehicle.
#[derive(Debug, Clone, Default)]
pub struct Depth {
    est: DepthEstimator,
    /// The board says its depth sensor is faulty (SYS_STATUS'
    /// ABSOLUTE_PRESSURE present but unhealthy: a bad PROM CRC, readings
    /// stopped).
    board_fault: bool,
    /// The board says it looks for one and none answers (enabled, not
    /// present: unplugged, or never plugged in).
    board_absent: bool,
    /// The last pressure message (for the vehicle's own SCALED_PRESSURE2).
    last: Option<SCALED_PRESSURE2_DATA>,
    /// A zeroing was asked for and has not yet completed.
    zeroing: bool,
}

impl Vehicle {
    /// The board's depth sensor reading.
    pub(super) fn on_board_pressure(&mut self, m: &SCALED_PRESSURE2_DATA, now_us: u64) {
        let had_ground = self.depth.est.ground_pa().is_some();
        let pa = m.press_abs as f64 * 100.0;
        if self
            .depth
            .est
            .pressure(pa, m.temperature as f64 / 100.0, now_us)
            .is_err()
        {
            return;
        }
        self.depth.last = Some(m.clone());
        if !had_ground {
            if let Some(g) = self.depth.est.ground_pa() {
                // ArduPilot keeps the zero in BARO1_GND_PRESS; it is set at
                // every start, so it is not written to the file.
                let _ = self.params.set("BARO1_GND_PRESS", g as f32);
                if self.depth.zeroing {
                    self.depth.zeroing = false;
                    self.status_text(
                        MavSeverity::MAV_SEVERITY_INFO,
                        "Barometer calibration complete",
                    );
                }
            }
        }
    }

    /// The board's SYS_STATUS: its depth sensor's fault, or its absence,
    /// if it reports either.
    pub(super) fn on_board_baro_health(&mut self, st: &SYS_STATUS_DATA) {
        let baro = MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE;
        let present = st.onboard_control_sensors_present.contains(baro);
        let enabled = st.onboard_control_sensors_enabled.contains(baro);
        let healthy = st.onboard_control_sensors_health.contains(baro);
        self.depth.board_fault = present && !healthy;
        self.depth.board_absent = enabled && !present;
    }

    /// One filter step on an IMU sample: the vertical acceleration from the
    /// accelerometer, turned to the earth frame by the attitude.
    pub(super) fn depth_imu_step(&mut self, s: &ImuSample, att: &Attitude) {
        let [fx, fy, fz] = s.accel.map(|v| v as f64 * GRAVITY_M_S2 / 1000.0);
        let (sr, cr) = (att.roll_rad as f64).sin_cos();
        let (sp, cp) = (att.pitch_rad as f64).sin_cos();
        // The specific force's down component, then the acceleration up.
        let f_down = -sp * fx + sr * cp * fy + cr * cp * fz;
        let accel_up = -(f_down + GRAVITY_M_S2);
        let sg = self.params.value(Param::BARO_SPEC_GRAV) as f64;
        self.depth.est.step(Some(accel_up), s.time_us, sg);
    }

    /// A step without an accelerometer (a board that sends ATTITUDE).
    pub(super) fn depth_step_without_imu(&mut self, time_us: u64) {
        let sg = self.params.value(Param::BARO_SPEC_GRAV) as f64;
        self.depth.est.step(None, time_us, sg);
    }

    /// The depth sensor as the modes see it now.
    pub fn depth_status(&self, now_us: u64) -> DepthStatus {
        let healthy =
            self.depth.est.healthy(now_us) && !self.depth.board_fault && !self.depth.board_absent;
        let sg = self.params.value(Param::BARO_SPEC_GRAV) as f64;
        DepthStatus {
            present: self.depth_present(),
            healthy,
            estimate: if healthy {
                self.depth.est.estimate(sg)
            } else {
                None
            },
            surface_alt_m: self.params.value(Param::SURFACE_DEPTH) as f64 / 100.0,
        }
    }

    /// PREFLIGHT_CALIBRATION param3 1: zero depth here (the caller has
    /// checked the vehicle is disarmed).
    pub(super) fn baro_calibrate(&mut self) -> MavResult {
        if !self.depth.est.present() {
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Depth sensor is not connected.",
            );
            return MavResult::MAV_RESULT_FAILED;
        }
        self.depth.est.zero();
        self.depth.zeroing = true;
        self.status_text(MavSeverity::MAV_SEVERITY_INFO, "Calibrating barometer");
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Altitude and climb for the reports: (m, m/s), 0 without a sensor.
    pub(super) fn reported_alt(&self, now_us: u64) -> (f32, f32) {
        self.depth_status(now_us)
            .estimate
            .map_or((0.0, 0.0), |e| (e.alt_m as f32, e.climb_m_s as f32))
    }

    /// AHRS2: the attitude and the depth (Cockpit's depth widget).
    pub(super) fn ahrs2(&self, now_us: u64) -> AHRS2_DATA {
        let att = self.estimator.attitude().unwrap_or_default();
        AHRS2_DATA {
            roll: att.roll_rad,
            pitch: att.pitch_rad,
            yaw: att.yaw_rad,
            altitude: self.reported_alt(now_us).0,
            lat: 0,
            lng: 0,
        }
    }

    /// The depth sensor's last reading as the vehicle's own (`None`
    /// before one), with the time of the vehicle's clock.
    pub(super) fn scaled_pressure2(&self, time_boot_ms: u32) -> Option<SCALED_PRESSURE2_DATA> {
        self.depth
            .last
            .clone()
            .map(|m| SCALED_PRESSURE2_DATA { time_boot_ms, ..m })
    }

    /// Whether the board has a depth sensor (SYS_STATUS' present bit).
    pub(super) fn depth_present(&self) -> bool {
        (self.depth.est.present() && !self.depth.board_absent) || self.depth.board_fault
    }
}
