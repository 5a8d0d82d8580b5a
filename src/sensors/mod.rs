//! The sensor room (pure maths, no I/O): what turns the board's raw IMU
//! into a heading the pilot can trust, and its pressure into depth.
//!
//! - [`estimator`]: attitude from the corrected samples (the paper's
//!   complementary filter), the gyro's yaw bias learnt while running, the
//!   compass leaned on only while its field is the earth's.
//! - [`mag`]: the compass correction the calibrations found (hard iron,
//!   soft iron, each thruster's field), applied to every reading.
//! - [`field`]: the check of a reading's strength and inclination against
//!   the earth's field as calibrated.
//! - [`depth`]: depth from the pressure sensor, its climb rate from the
//!   accelerometer (ArduPilot's inertial navigation, one axis).
//! - [`compass_cal`]: the onboard bench calibration, as ArduPilot's
//!   CompassCalibrator behaves.
//! - [`fit`]: sphere and ellipsoid fits (Levenberg-Marquardt) in three
//!   dimensions (the bench) or two (the water).
//! - [`motor_cal`]: each thruster's field per amp, with the gyro to
//!   take the turn it makes out.
//! - [`water_cal`]: the calibration in the water, yaw only: the horizontal
//!   terms from two level turns, judged by the gyro.
//!
//! In: raw samples and calibration terms as plain numbers. Out: corrected
//! samples, attitudes, fits. The vehicle maps its parameters to these and
//! drives the calibrations; nothing here knows MAVLink or parameters.

pub mod compass_cal;
pub mod depth;
pub mod estimator;
pub mod field;
pub mod fit;
pub mod mag;
pub mod motor_cal;
pub mod water_cal;
