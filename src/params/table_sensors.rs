//! The sensor room's parameters, appended after ArduSub's
//! (`table_ardusub.rs`): the compass correction and its checks, the gyro's
//! offsets and the level trims (ArduPilot's names, live), the
//! per-thruster compass compensation and the current model it uses, and
//! the simulated world's `SIM_*` (ArduPilot's SITL names, and our own for
//! the earth's field and the bench tumble), which the vehicle hands the
//! simulated board and a real board ignores.
//!
//! In: nothing at run time; declarations only. Out: entries for
//! [`super::table`]'s `params!` list, through `with_sensor_params!` (the
//! depth room's, `table_depth.rs`, follow).

/// Calls `with_depth_params!` with everything before (`$before`)
/// followed by these.
macro_rules! with_sensor_params {
    ($($before:tt)*) => {
        with_depth_params! {
            $($before)*
    // The compass (the board's AK8963), corrected as ArduPilot does:
    // D * (raw + OFS) + sum of each thruster's field.
    COMPASS_USE, Int8, 1.0, 0.0, 1.0, "",
        "Use the board's magnetometer for the heading (0: the gyro alone)";
    COMPASS_DEV_ID, Int32, 0.0, 0.0, 16777215.0, "",
        "Id of the magnetometer the calibration is for (set by a calibration: 265217 is the board's AK8963 on I2C 0x0C); 0: never calibrated";
    COMPASS_OFS_X, Float, 0.0, -3000.0, 3000.0, "mGauss",
        "Compass hard-iron offset, x (added to the reading; set by a calibration)";
    COMPASS_OFS_Y, Float, 0.0, -3000.0, 3000.0, "mGauss",
        "Compass hard-iron offset, y (added to the reading; set by a calibration)";
    COMPASS_OFS_Z, Float, 0.0, -3000.0, 3000.0, "mGauss",
        "Compass hard-iron offset, z (added to the reading; set by a calibration)";
    COMPASS_DIA_X, Float, 1.0, 0.0, 5.0, "",
        "Compass soft-iron matrix, xx (0 is read as 1; set by a calibration)";
    COMPASS_DIA_Y, Float, 1.0, 0.0, 5.0, "",
        "Compass soft-iron matrix, yy (0 is read as 1; set by a calibration)";
    COMPASS_DIA_Z, Float, 1.0, 0.0, 5.0, "",
        "Compass soft-iron matrix, zz (0 is read as 1; set by a calibration)";
    COMPASS_ODI_X, Float, 0.0, -1.0, 1.0, "",
        "Compass soft-iron matrix, xy (set by a calibration)";
    COMPASS_ODI_Y, Float, 0.0, -1.0, 1.0, "",
        "Compass soft-iron matrix, xz (set by a calibration)";
    COMPASS_ODI_Z, Float, 0.0, -1.0, 1.0, "",
        "Compass soft-iron matrix, yz (set by a calibration)";
    COMPASS_DEC, Float, 0.0, -3.15, 3.15, "rad",
        "Magnetic declination, added to the magnetic heading: ATTITUDE's yaw is the true heading";
    COMPASS_OFFS_MAX, Int16, 1800.0, 500.0, 3000.0, "mGauss",
        "Largest compass offset the pre-arm check and the calibrations accept";
    COMPASS_CAL_FIT, Float, 16.0, 4.0, 100.0, "mGauss",
        "Largest RMS residual an onboard compass calibration accepts";
    COMPASS_FLD_STR, Float, 0.0, 0.0, 1000.0, "mGauss",
        "Earth field strength as the last calibration measured it (0: not checked); readings beyond COMPASS_FLD_TOL of it are not fused";
    COMPASS_FLD_INC, Float, 0.0, -90.0, 90.0, "deg",
        "Earth field inclination as the last calibration measured it";
    COMPASS_FLD_TOL, Float, 25.0, 5.0, 100.0, "%",
        "Field check tolerance: strength within this percentage of COMPASS_FLD_STR, inclination within a third of it in degrees of COMPASS_FLD_INC";
    COMPASS_PMOT_EN, Int8, 0.0, 0.0, 1.0, "",
        "Per-thruster compass compensation on (set by rovpilot calibrate motors)";
    COMPASS_PMOT1_X, Float, 0.0, -100.0, 100.0, "mGauss/A",
        "Compass compensation per amp of the port rear thruster, x";
    COMPASS_PMOT1_Y, Float, 0.0, -100.0, 100.0, "mGauss/A",
        "Compass compensation per amp of the port rear thruster, y";
    COMPASS_PMOT1_Z, Float, 0.0, -100.0, 100.0, "mGauss/A",
        "Compass compensation per amp of the port rear thruster, z";
    COMPASS_PMOT2_X, Float, 0.0, -100.0, 100.0, "mGauss/A",
        "Compass compensation per amp of the starboard rear thruster, x";
    COMPASS_PMOT2_Y, Float, 0.0, -100.0, 100.0, "mGauss/A",
        "Compass compensation per amp of the starboard rear thruster, y";
    COMPASS_PMOT2_Z, Float, 0.0, -100.0, 100.0, "mGauss/A",
        "Compass compensation per amp of the starboard rear thruster, z";
    COMPASS_PMOT3_X, Float, 0.0, -100.0, 100.0, "mGauss/A",
        "Compass compensation per amp of the vertical thruster, x";
    COMPASS_PMOT3_Y, Float, 0.0, -100.0, 100.0, "mGauss/A",
        "Compass compensation per amp of the vertical thruster, y";
    COMPASS_PMOT3_Z, Float, 0.0, -100.0, 100.0, "mGauss/A",
        "Compass compensation per amp of the vertical thruster, z";
    MOT_CURR_FULL, Float, 10.0, 0.1, 100.0, "A",
        "Current of one thruster at full pulse offset (400 us), the current model of the compass compensation";
    // The gyro and the level (the board's MPU-9250).
    INS_GYROFFS_X, Float, 0.0, -0.5, 0.5, "rad/s",
        "Gyro offset, x (subtracted; set by the gyro calibration)";
    INS_GYROFFS_Y, Float, 0.0, -0.5, 0.5, "rad/s",
        "Gyro offset, y (subtracted; set by the gyro calibration)";
    INS_GYROFFS_Z, Float, 0.0, -0.5, 0.5, "rad/s",
        "Gyro offset, z (subtracted; set by the gyro calibration)";
    AHRS_TRIM_X, Float, 0.0, -0.1745, 0.1745, "rad",
        "Roll trim, subtracted from the roll (set by the level calibration)";
    AHRS_TRIM_Y, Float, 0.0, -0.1745, 0.1745, "rad",
        "Pitch trim, subtracted from the pitch (set by the level calibration)";
    AHRS_TRIM_Z, Float, 0.0, 0.0, 0.0, "rad",
        "fixed: yaw trim is not used (as ArduPilot)";
    AHRS_GYR_BIAS, Int8, 1.0, 0.0, 1.0, "",
        "Learn the gyro's yaw bias from the compass while running (0: the offsets alone)";
    // The simulated world (src/sitl/world.rs): the vehicle hands these to the
    // simulated board; a real board ignores them.
    SIM_MAG1_OFS_X, Float, 0.0, -2000.0, 2000.0, "mGauss",
        "SITL: board magnetometer hard iron, x (a calibration finds COMPASS_OFS_X = this)";
    SIM_MAG1_OFS_Y, Float, 0.0, -2000.0, 2000.0, "mGauss",
        "SITL: board magnetometer hard iron, y";
    SIM_MAG1_OFS_Z, Float, 0.0, -2000.0, 2000.0, "mGauss",
        "SITL: board magnetometer hard iron, z";
    SIM_MAG1_DIA_X, Float, 1.0, 0.0, 2.0, "",
        "SITL: soft iron, xx (0 is read as 1)";
    SIM_MAG1_DIA_Y, Float, 1.0, 0.0, 2.0, "",
        "SITL: soft iron, yy (0 is read as 1)";
    SIM_MAG1_DIA_Z, Float, 1.0, 0.0, 2.0, "",
        "SITL: soft iron, zz (0 is read as 1)";
    SIM_MAG1_ODI_X, Float, 0.0, -0.5, 0.5, "",
        "SITL: soft iron, xy";
    SIM_MAG1_ODI_Y, Float, 0.0, -0.5, 0.5, "",
        "SITL: soft iron, xz";
    SIM_MAG1_ODI_Z, Float, 0.0, -0.5, 0.5, "",
        "SITL: soft iron, yz";
    SIM_MAG_MOT_X, Float, 0.0, -100.0, 100.0, "mGauss/A",
        "SITL: field per amp of thruster current, x (weighted per thruster, see docs/calibration.md)";
    SIM_MAG_MOT_Y, Float, 0.0, -100.0, 100.0, "mGauss/A",
        "SITL: field per amp of thruster current, y";
    SIM_MAG_MOT_Z, Float, 0.0, -100.0, 100.0, "mGauss/A",
        "SITL: field per amp of thruster current, z";
    SIM_GYR1_BIAS_X, Float, 0.0, -1.0, 1.0, "rad/s",
        "SITL: gyro bias, x";
    SIM_GYR1_BIAS_Y, Float, 0.0, -1.0, 1.0, "rad/s",
        "SITL: gyro bias, y";
    SIM_GYR1_BIAS_Z, Float, 0.0, -1.0, 1.0, "rad/s",
        "SITL: gyro bias, z";
    SIM_MAG_STRENGTH, Float, 447.2136, 0.0, 1000.0, "mGauss",
        "SITL: earth field strength";
    SIM_MAG_DEC, Float, 0.0, -180.0, 180.0, "deg",
        "SITL: earth field declination, east of true north";
    SIM_MAG_INC, Float, 63.43495, -90.0, 90.0, "deg",
        "SITL: earth field inclination, below the horizon";
    SIM_TUMBLE_RATE, Float, 0.0, 0.0, 360.0, "deg/s",
        "SITL: the bench tumble through every orientation, as for a calibration (0: in the water)";
    SIM_BUOYANCY, Float, 0.2, -20.0, 20.0, "N",
        "SITL: the vehicle's net buoyancy (positive floats; ArduSub's autotest changes it while running)";
    SIM_WATER_DEPTH, Float, 10.0, 0.5, 100.0, "m",
        "SITL: the water's depth, where the bottom stops the vehicle";
        }
    };
}
