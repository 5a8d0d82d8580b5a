//! The depth room's parameters, appended after the sensor room's
//! (`table_sensors.rs`): ArduSub's vertical position controller (`PSC_*`,
//! with this vehicle's defaults) or the stacked LQI's depth row
//! (`DEPTH_CTRL`, `DEPTH_LQI_*`), the pilot's climb limits, the surface,
//! and the depth sensor's water and zero (`BARO_*`).
//!
//! In: nothing at run time; declarations only. Out: entries for
//! [`super::table`]'s `params!` list, through `with_depth_params!`.

/// Calls `params!` with everything before (`$before`) followed by these.
macro_rules! with_depth_params {
    ($($before:tt)*) => {
        params! {
            $($before)*
    // ArduSub's vertical position controller (src/control/depth.rs), in
    // ArduSub's units; the acceleration PID scaled to this vehicle.
    PSC_POSZ_P, Float, 1.5, 0.0, 10.0, "1/s",
        "Depth hold: position P (altitude error to the velocity correction, through the square-root controller)";
    PSC_VELZ_P, Float, 8.0, 0.0, 30.0, "1/s",
        "Depth hold: velocity P (velocity error to the acceleration target)";
    PSC_ACCZ_P, Float, 10.0, 0.0, 100.0, "",
        "Depth hold: acceleration P (cm/s/s of error to throttle per 1000; 0.5 of throttle is the vertical thruster's full 400 us)";
    PSC_ACCZ_I, Float, 6.0, 0.0, 100.0, "",
        "Depth hold: acceleration I (holds the vehicle against its buoyancy)";
    PSC_ACCZ_D, Float, 0.0, 0.0, 10.0, "",
        "Depth hold: acceleration D";
    PSC_ACCZ_IMAX, Float, 400.0, 0.0, 1000.0, "",
        "Depth hold: the acceleration integrator's limit (throttle per 1000: 400 is 320 us, 1.8 N)";
    PSC_ACCZ_FLTE, Float, 10.0, 0.0, 25.0, "Hz",
        "Depth hold: the acceleration error's filter (0: none)";
    DEPTH_CTRL, Int8, 0.0, 0.0, 1.0, "",
        "Depth hold's controller: 0 ArduSub's PSC cascade (PSC_*), 1 the stacked LQI's depth row (DEPTH_LQI_*; docs/depth.md)";
    DEPTH_LQI_P, Float, 19800.0, 0.0, 100000.0, "us/m",
        "Depth hold, LQI: thrust per metre of depth error";
    DEPTH_LQI_D, Float, 10700.0, 0.0, 100000.0, "us/(m/s)",
        "Depth hold, LQI: thrust per m/s of climb-rate error";
    DEPTH_LQI_I, Float, 7070.0, 0.0, 100000.0, "us/(m s)",
        "Depth hold, LQI: thrust per metre-second of integrated depth error";
    PILOT_SPEED_UP, Int16, 15.0, 1.0, 100.0, "cm/s",
        "ALT_HOLD: the pilot's largest climb rate (ArduSub's 50, scaled to this vehicle's 0.2 m/s top speed)";
    PILOT_SPEED_DN, Int16, 15.0, 0.0, 100.0, "cm/s",
        "ALT_HOLD: the pilot's largest descent rate (0: PILOT_SPEED_UP)";
    PILOT_ACCEL_Z, Int16, 25.0, 1.0, 500.0, "cm/s/s",
        "ALT_HOLD: the vertical acceleration the pilot's climb rate is reached at, and a released stick stops at";
    THR_DZ, Int16, 100.0, 0.0, 300.0, "",
        "ALT_HOLD: the throttle stick's dead zone either side of centre, per mille of the stick's travel";
    SURFACE_DEPTH, Int16, -10.0, -100.0, 0.0, "cm",
        "Depth above which the vehicle is at the surface (SURFACE stops climbing there; ALT_HOLD holds no higher)";
    BARO_SPEC_GRAV, Float, 1.0, 0.98, 1.05, "",
        "The water's specific gravity, for depth from pressure (1.0 fresh, 1.024 sea water)";
    BARO1_GND_PRESS, Float, 0.0, 0.0, 200000.0, "Pa",
        "Pressure at the surface, depth 0 (set when the depth sensor is zeroed: at start and by a baro calibration)";
        }
    };
}
