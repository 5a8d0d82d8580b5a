//! ArduSub's parameters that rovpilot adds to its own table: the gamepad
//! (JS_*, BTNn_FUNCTION/SFUNCTION with ArduSub's default layout), ACRO's yaw
//! rate loop, ArduSub's heading hold (YAW_CTRL 1), and what QGroundControl's
//! Sub setup pages read. Where rovpilot
//! has the function the parameter is live; where it has not, it is fixed
//! (min == max == default) and its description says "fixed: rovpilot has no
//! ...", so the pages open clean and a PARAM_SET of another value is refused.
//!
//! In: nothing at run time; this is declarations only. Out: entries appended
//! to [`super::table`]'s `params!` list by `with_ardusub_params!`, so `Param`
//! stays one enum and the main table's indices do not move.

/// Calls `params!` with the main table's entries (`$main`) followed by these.
macro_rules! with_ardusub_params {
    ($($main:tt)*) => {
        with_sensor_params! {
            $($main)*
    // The pilot's gamepad (ArduSub's JS_* and BTNn_*).
    JS_GAIN_MAX, Float, 1.0, 0.2, 1.0, "",
        "Largest pilot gain the gain buttons reach";
    JS_GAIN_MIN, Float, 0.25, 0.1, 0.8, "",
        "Smallest pilot gain the gain buttons reach";
    JS_GAIN_STEPS, Int8, 4.0, 1.0, 10.0, "",
        "Number of pilot gain steps from JS_GAIN_MIN to JS_GAIN_MAX (1: JS_GAIN_DEFAULT only)";
    JS_LIGHTS_STEPS, Int8, 8.0, 1.0, 10.0, "",
        "Number of steps from lights off (1100 PWM) to full (1900 PWM) for the lights buttons";
    JS_THR_GAIN, Float, 1.0, 0.5, 4.0, "",
        "Heave stick scale on top of the pilot gain (ArduSub's throttle gain)";
    BTN0_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 0: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN0_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 0: function while a shift button is held";
    BTN1_FUNCTION, Int8, 5.0, 0.0, 111.0, "",
        "Gamepad button 1: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN1_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 1: function while a shift button is held";
    BTN2_FUNCTION, Int8, 7.0, 0.0, 111.0, "",
        "Gamepad button 2: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN2_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 2: function while a shift button is held";
    BTN3_FUNCTION, Int8, 6.0, 0.0, 111.0, "",
        "Gamepad button 3: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN3_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 3: function while a shift button is held";
    BTN4_FUNCTION, Int8, 4.0, 0.0, 111.0, "",
        "Gamepad button 4: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN4_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 4: function while a shift button is held";
    BTN5_FUNCTION, Int8, 1.0, 0.0, 111.0, "",
        "Gamepad button 5: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN5_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 5: function while a shift button is held";
    BTN6_FUNCTION, Int8, 3.0, 0.0, 111.0, "",
        "Gamepad button 6: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN6_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 6: function while a shift button is held";
    BTN7_FUNCTION, Int8, 21.0, 0.0, 111.0, "",
        "Gamepad button 7: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN7_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 7: function while a shift button is held";
    BTN8_FUNCTION, Int8, 48.0, 0.0, 111.0, "",
        "Gamepad button 8: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN8_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 8: function while a shift button is held";
    BTN9_FUNCTION, Int8, 23.0, 0.0, 111.0, "",
        "Gamepad button 9: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN9_SFUNCTION, Int8, 27.0, 0.0, 111.0, "",
        "Gamepad button 9: function while a shift button is held";
    BTN10_FUNCTION, Int8, 22.0, 0.0, 111.0, "",
        "Gamepad button 10: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN10_SFUNCTION, Int8, 26.0, 0.0, 111.0, "",
        "Gamepad button 10: function while a shift button is held";
    BTN11_FUNCTION, Int8, 42.0, 0.0, 111.0, "",
        "Gamepad button 11: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN11_SFUNCTION, Int8, 47.0, 0.0, 111.0, "",
        "Gamepad button 11: function while a shift button is held";
    BTN12_FUNCTION, Int8, 43.0, 0.0, 111.0, "",
        "Gamepad button 12: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN12_SFUNCTION, Int8, 46.0, 0.0, 111.0, "",
        "Gamepad button 12: function while a shift button is held";
    BTN13_FUNCTION, Int8, 33.0, 0.0, 111.0, "",
        "Gamepad button 13: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN13_SFUNCTION, Int8, 45.0, 0.0, 111.0, "",
        "Gamepad button 13: function while a shift button is held";
    BTN14_FUNCTION, Int8, 32.0, 0.0, 111.0, "",
        "Gamepad button 14: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN14_SFUNCTION, Int8, 44.0, 0.0, 111.0, "",
        "Gamepad button 14: function while a shift button is held";
    BTN15_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 15: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN15_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 15: function while a shift button is held";
    BTN16_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 16: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN16_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 16: function while a shift button is held";
    BTN17_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 17: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN17_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 17: function while a shift button is held";
    BTN18_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 18: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN18_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 18: function while a shift button is held";
    BTN19_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 19: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN19_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 19: function while a shift button is held";
    BTN20_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 20: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN20_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 20: function while a shift button is held";
    BTN21_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 21: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN21_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 21: function while a shift button is held";
    BTN22_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 22: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN22_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 22: function while a shift button is held";
    BTN23_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 23: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN23_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 23: function while a shift button is held";
    BTN24_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 24: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN24_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 24: function while a shift button is held";
    BTN25_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 25: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN25_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 25: function while a shift button is held";
    BTN26_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 26: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN26_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 26: function while a shift button is held";
    BTN27_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 27: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN27_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 27: function while a shift button is held";
    BTN28_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 28: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN28_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 28: function while a shift button is held";
    BTN29_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 29: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN29_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 29: function while a shift button is held";
    BTN30_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 30: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN30_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 30: function while a shift button is held";
    BTN31_FUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 31: function (ArduSub's JSButton numbers; see docs/vehicle.md, Gamepad)";
    BTN31_SFUNCTION, Int8, 0.0, 0.0, 111.0, "",
        "Gamepad button 31: function while a shift button is held";
    // ACRO: the yaw rate loop (ArduSub's names; rovpilot's units).
    ACRO_YAW_P, Float, 1.0, 0.1, 4.5, "",
        "ACRO: full yaw stick commands ACRO_YAW_P x 45 deg/s of yaw rate";
    ATC_RAT_YAW_P, Float, 300.0, 0.0, 2000.0, "PWM/(rad/s)",
        "ACRO yaw rate loop: proportional gain on the gyro's yaw rate error";
    ATC_RAT_YAW_I, Float, 1500.0, 0.0, 5000.0, "PWM/rad",
        "ACRO yaw rate loop: integral gain";
    ATC_RAT_YAW_IMAX, Float, 300.0, 0.0, 400.0, "PWM",
        "ACRO yaw rate loop: largest integral term";
    ATC_RAT_YAW_D, Float, 0.0, 0.0, 20.0, "PWM/(rad/s/s)",
        "YAW_CTRL 1 (ArduSub's heading hold): yaw rate loop derivative gain (ACRO's loop is PI and ignores it)";
    ATC_ANG_YAW_P, Float, 6.0, 0.0, 12.0, "1/s",
        "YAW_CTRL 1 (ArduSub's heading hold): yaw rate demanded per rad of heading error (ArduSub's Sub default 6)";
    ATC_ANG_PIT_P, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no pitch control";
    ATC_RAT_PIT_P, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no pitch control";
    ATC_RAT_PIT_I, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no pitch control";
    ATC_RAT_PIT_IMAX, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no pitch control";
    ATC_RAT_PIT_D, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no pitch control";
    ATC_ANG_RLL_P, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no roll control";
    ATC_RAT_RLL_P, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no roll control";
    ATC_RAT_RLL_I, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no roll control";
    ATC_RAT_RLL_IMAX, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no roll control";
    ATC_RAT_RLL_D, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no roll control";
    // What QGroundControl's Sub pages read that rovpilot has no use for.
    POS_XY_P, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no position or depth control";
    POS_Z_P, Float, 0.0, 0.0, 0.0, "",
        "fixed: ArduSub 3.5\'s name, unused; depth hold\'s gains are the PSC_* parameters";
    VEL_XY_P, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no position or depth control";
    VEL_XY_I, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no position or depth control";
    VEL_XY_IMAX, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no position or depth control";
    VEL_Z_P, Float, 0.0, 0.0, 0.0, "",
        "fixed: ArduSub 3.5\'s name, unused; depth hold\'s gains are the PSC_* parameters";
    ACCEL_Z_D, Float, 0.0, 0.0, 0.0, "",
        "fixed: ArduSub 3.5\'s name, unused; depth hold\'s gains are the PSC_* parameters";
    ACCEL_Z_FILT, Float, 0.0, 0.0, 0.0, "",
        "fixed: ArduSub 3.5\'s name, unused; depth hold\'s gains are the PSC_* parameters";
    ACCEL_Z_I, Float, 0.0, 0.0, 0.0, "",
        "fixed: ArduSub 3.5\'s name, unused; depth hold\'s gains are the PSC_* parameters";
    ACCEL_Z_IMAX, Float, 0.0, 0.0, 0.0, "",
        "fixed: ArduSub 3.5\'s name, unused; depth hold\'s gains are the PSC_* parameters";
    ACCEL_Z_P, Float, 0.0, 0.0, 0.0, "",
        "fixed: ArduSub 3.5\'s name, unused; depth hold\'s gains are the PSC_* parameters";
    WPNAV_ACCEL, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no waypoint navigation";
    WPNAV_ACCEL_Z, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no waypoint navigation";
    WPNAV_LOIT_JERK, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no waypoint navigation";
    WPNAV_LOIT_MAXA, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no waypoint navigation";
    WPNAV_LOIT_MINA, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no waypoint navigation";
    WPNAV_LOIT_SPEED, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no waypoint navigation";
    WPNAV_RADIUS, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no waypoint navigation";
    WPNAV_SPEED, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no waypoint navigation";
    WPNAV_SPEED_DN, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no waypoint navigation";
    WPNAV_SPEED_UP, Float, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no waypoint navigation";
    FRAME_CONFIG, Int8, 4.0, 4.0, 4.0, "",
        "fixed: ArduSub's SimpleROV-3 frame: two rear thrusters and one vertical, as this vehicle is built";
    MOT_4_DIRECTION, Int8, 1.0, 1.0, 1.0, "",
        "fixed: rovpilot has no thruster 4 (three thrusters: MOT_1..3_DIRECTION)";
    MOT_5_DIRECTION, Int8, 1.0, 1.0, 1.0, "",
        "fixed: rovpilot has no thruster 5 (three thrusters: MOT_1..3_DIRECTION)";
    MOT_6_DIRECTION, Int8, 1.0, 1.0, 1.0, "",
        "fixed: rovpilot has no thruster 6 (three thrusters: MOT_1..3_DIRECTION)";
    MOT_7_DIRECTION, Int8, 1.0, 1.0, 1.0, "",
        "fixed: rovpilot has no thruster 7 (three thrusters: MOT_1..3_DIRECTION)";
    MOT_8_DIRECTION, Int8, 1.0, 1.0, 1.0, "",
        "fixed: rovpilot has no thruster 8 (three thrusters: MOT_1..3_DIRECTION)";
    FS_LEAK_ENABLE, Int8, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no leak detector";
    LEAK1_PIN, Int8, -1.0, -1.0, -1.0, "",
        "fixed: rovpilot has no leak detector";
    LEAK1_LOGIC, Int8, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no leak detector";
    FS_EKF_ACTION, Int8, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no EKF; board silence is BRD_TIMEOUT_MS";
    FS_EKF_THRESH, Float, 0.8, 0.8, 0.8, "",
        "fixed: rovpilot has no EKF";
    FS_TEMP_ENABLE, Int8, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no internal temperature sensor";
    FS_TEMP_MAX, Int8, 62.0, 62.0, 62.0, "degC",
        "fixed: rovpilot has no internal temperature sensor";
    FS_PRESS_ENABLE, Int8, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no internal pressure sensor";
    FS_PRESS_MAX, Int32, 105000.0, 105000.0, 105000.0, "Pa",
        "fixed: rovpilot has no internal pressure sensor";
    // Sensors page: the board's IMU (MPU-9250) is calibrated on the board.
    INS_ACCOFFS_X, Float, 0.001, 0.001, 0.001, "m/s/s",
        "fixed: the board's IMU is calibrated on the board; non-zero so ground stations count the accelerometer as calibrated";
    INS_ACCOFFS_Y, Float, 0.001, 0.001, 0.001, "m/s/s",
        "fixed: the board's IMU is calibrated on the board; non-zero so ground stations count the accelerometer as calibrated";
    INS_ACCOFFS_Z, Float, 0.001, 0.001, 0.001, "m/s/s",
        "fixed: the board's IMU is calibrated on the board; non-zero so ground stations count the accelerometer as calibrated";
    AHRS_ORIENTATION, Int8, 0.0, 0.0, 0.0, "",
        "fixed: the board's IMU is mounted level, forward (rotation none)";
    COMPASS_DEV_ID2, Int32, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no ArduPilot compass 2; the board's magnetometer reaches it through SCALED_IMU";
    COMPASS_USE2, Int8, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no ArduPilot compass 2";
    COMPASS_DEV_ID3, Int32, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no ArduPilot compass 3; the board's magnetometer reaches it through SCALED_IMU";
    COMPASS_USE3, Int8, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot has no ArduPilot compass 3";
    COMPASS_OFS2_X, Float, 0.0, 0.0, 0.0, "mGauss",
        "fixed: rovpilot has no ArduPilot compass calibration";
    COMPASS_OFS2_Y, Float, 0.0, 0.0, 0.0, "mGauss",
        "fixed: rovpilot has no ArduPilot compass calibration";
    COMPASS_OFS2_Z, Float, 0.0, 0.0, 0.0, "mGauss",
        "fixed: rovpilot has no ArduPilot compass calibration";
    COMPASS_OFS3_X, Float, 0.0, 0.0, 0.0, "mGauss",
        "fixed: rovpilot has no ArduPilot compass calibration";
    COMPASS_OFS3_Y, Float, 0.0, 0.0, 0.0, "mGauss",
        "fixed: rovpilot has no ArduPilot compass calibration";
    COMPASS_OFS3_Z, Float, 0.0, 0.0, 0.0, "mGauss",
        "fixed: rovpilot has no ArduPilot compass calibration";
    // Outputs (SERVOn_FUNCTION, ArduPilot's output function numbers).
    SERVO1_FUNCTION, Int16, 33.0, 33.0, 33.0, "",
        "fixed: Motor1: the port rear thruster (board channel 1)";
    SERVO2_FUNCTION, Int16, 34.0, 34.0, 34.0, "",
        "fixed: Motor2: the starboard rear thruster (board channel 2)";
    SERVO3_FUNCTION, Int16, 35.0, 35.0, 35.0, "",
        "fixed: Motor3: the vertical thruster (board channel 3)";
    SERVO4_FUNCTION, Int16, 181.0, 181.0, 181.0, "",
        "fixed: Lights1: the lights the board drives on channel 4";
    SERVO5_FUNCTION, Int16, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot's board has no output 5";
    SERVO6_FUNCTION, Int16, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot's board has no output 6";
    SERVO7_FUNCTION, Int16, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot's board has no output 7";
    SERVO8_FUNCTION, Int16, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot's board has no output 8";
    SERVO9_FUNCTION, Int16, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot's board has no output 9";
    SERVO10_FUNCTION, Int16, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot's board has no output 10";
    SERVO11_FUNCTION, Int16, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot's board has no output 11";
    SERVO12_FUNCTION, Int16, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot's board has no output 12";
    SERVO13_FUNCTION, Int16, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot's board has no output 13";
    SERVO14_FUNCTION, Int16, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot's board has no output 14";
    SERVO15_FUNCTION, Int16, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot's board has no output 15";
    SERVO16_FUNCTION, Int16, 0.0, 0.0, 0.0, "",
        "fixed: rovpilot's board has no output 16";
    // The heading controller of the heading modes, and ArduSub's cascade
    // (src/control/ardusub_yaw.rs; ATC_ANG_YAW_P and ATC_RAT_YAW_* above).
    YAW_CTRL, Int8, 0.0, 0.0, 1.0, "",
        "Heading controller of STABILIZE, GUIDED and SURFACE: 0 the paper's PI (YAW_KP/YAW_KI) with the stick-release brake, 1 ArduSub's cascade (ATC_ANG_YAW_P into the ATC_RAT_YAW_* rate PID)";
    ATC_RAT_YAW_FLTT, Float, 5.0, 0.0, 100.0, "Hz",
        "YAW_CTRL 1: yaw rate loop target filter (0: none; ArduSub's Sub default 5)";
    ATC_RAT_YAW_FLTE, Float, 0.0, 0.0, 100.0, "Hz",
        "YAW_CTRL 1: yaw rate loop error filter (0: none; ArduSub's Sub default 0)";
    ATC_RAT_YAW_FLTD, Float, 5.0, 0.0, 100.0, "Hz",
        "YAW_CTRL 1: yaw rate loop derivative filter (0: none; ArduSub's Sub default 5)";
    ATC_INPUT_TC, Float, 0.15, 0.0, 1.0, "s",
        "YAW_CTRL 1: attitude input time constant (ArduSub's default 0.15)";
    ATC_ACCEL_Y_MAX, Float, 110000.0, 0.0, 200000.0, "cdeg/s/s",
        "YAW_CTRL 1: largest yaw acceleration of the shaped target (0: no limit; ArduSub's Sub default 110000)";
    ATC_RATE_Y_MAX, Float, 0.0, 0.0, 1080.0, "deg/s",
        "YAW_CTRL 1: largest yaw rate the angle loop demands (0: no limit, ArduSub's default)";
    ATC_SLEW_YAW, Float, 6000.0, 500.0, 18000.0, "cdeg/s",
        "YAW_CTRL 1: largest rate at which a held heading is approached (ArduSub's default 6000)";
        }
    };
}
