//! Tests of ArduSub's heading hold against hand-computed values.

use super::*;

#[test]
fn sqrt_controller_is_linear_then_square_root() {
    // p 6, accel 2: linear within 2/36 = 0.0556 rad.
    assert!((sqrt_controller(0.05, 6.0, 2.0, 0.0) - 0.3).abs() < 1e-6);
    // 0.5 rad: sqrt(2 * 2 * (0.5 - 0.02778)) = 1.3744.
    assert!((sqrt_controller(0.5, 6.0, 2.0, 0.0) - 1.374_369).abs() < 1e-4);
    assert!((sqrt_controller(-0.5, 6.0, 2.0, 0.0) + 1.374_369).abs() < 1e-4);
    // No p: sqrt(2 a e) = 2; no accel: p e.
    assert!((sqrt_controller(1.0, 0.0, 2.0, 0.0) - 2.0).abs() < 1e-6);
    assert!((sqrt_controller(1.0, 6.0, 0.0, 0.0) - 6.0).abs() < 1e-6);
    // One step never passes zero: 0.01 rad in 0.02 s is at most 0.5 rad/s.
    assert!((sqrt_controller(0.01, 100.0, 0.0, 0.02) - 0.5).abs() < 1e-6);
    // The inverse gives the error back.
    for e in [0.01f32, 0.05, 0.3, 1.2] {
        let r = sqrt_controller(e, 6.0, 2.0, 0.0);
        assert!((inv_sqrt_controller(r, 6.0, 2.0) - e).abs() < 1e-4, "{e}");
    }
}

#[test]
fn filters_and_shaping_match_hand_values() {
    // 5 Hz at 50 Hz: rc = 0.031831, alpha = 0.02 / 0.051831 = 0.38587.
    assert!((filt_alpha(0.02, 5.0) - 0.385_87).abs() < 1e-4);
    assert_eq!(filt_alpha(0.02, 0.0), 1.0);
    // 1100 deg/s/s for 0.02 s: 0.38397 rad/s per step at most.
    let a = 1100f32.to_radians();
    assert!((shape_rate(0.0, 1.0, a, 0.02) - 0.383_97).abs() < 1e-4);
    assert_eq!(shape_rate(0.0, 0.1, a, 0.02), 0.1);
    assert_eq!(shape_rate(0.0, 5.0, 0.0, 0.02), 5.0);
}

#[test]
fn rate_pid_filters_integrates_and_stops_winding_up() {
    let c = YawConfig::sub_defaults();
    let mut pid = RatePid::new();
    // First step: no filtering; P = 72 * 1 rad/s, I = 7.2 * 1 * 0.02.
    let u = pid.update(1.0, 0.0, 0.02, &c);
    assert!((u - (72.0 + 0.144)).abs() < 1e-3, "{u}");
    // Second step at target 0: the target filter (FLTT 5 Hz) keeps 61 %.
    let u2 = pid.update(0.0, 0.0, 0.02, &c);
    let t = 1.0 - 0.385_87;
    assert!((u2 - (72.0 * t + 0.144 + 0.144 * t)).abs() < 1e-2, "{u2}");
    // Saturated with the error: the integrator does not grow.
    let mut tight = c;
    tight.limit_pwm = 10.0;
    let mut p = RatePid::new();
    for _ in 0..100 {
        p.update(1.0, 0.0, 0.02, &tight);
    }
    assert!(p.integrator_pwm <= 0.144 + 1e-6, "{}", p.integrator_pwm);
    assert_eq!(p.output_pwm(), 10.0);
    // Non-finite inputs give nothing.
    assert_eq!(RatePid::new().update(f32::NAN, 0.0, 0.02, &c), 0.0);
}

#[test]
fn release_commands_zero_rate_for_250_ms_then_captures() {
    let c = YawConfig::sub_defaults();
    let mut y = ArduSubYaw::default();
    y.engage(0.0, 0.0, &c);
    // Steering at 1 rad/s: the heading held follows the vehicle.
    let mut yaw = 0.0f32;
    for _ in 0..10 {
        yaw += 0.02;
        y.update(YawInput::Rate(1.0), yaw, 1.0, 0.02, &c);
    }
    assert!((y.held_rad - yaw).abs() < 1e-6);
    // Released: for 250 ms (12 samples of 20 ms, the 13th captures) the
    // held heading keeps following the vehicle, then stays.
    for k in 0..13 {
        yaw += 0.01;
        y.update(YawInput::Hold, yaw, 0.5, 0.02, &c);
        assert!(y.releasing(), "sample {k}");
        assert!((y.held_rad - yaw).abs() < 1e-6);
    }
    y.update(YawInput::Hold, yaw + 0.01, 0.5, 0.02, &c);
    assert!(!y.releasing());
    assert!(
        (y.held_rad - yaw).abs() < 1e-6,
        "captured before this sample"
    );
    assert!(YawConfig { ang_p: -1.0, ..c }.checked().is_err());
}

#[test]
fn a_held_heading_far_away_is_approached_at_the_slew_rate() {
    let c = YawConfig::sub_defaults();
    let mut y = ArduSubYaw::default();
    y.engage(0.0, 0.0, &c);
    y.hold(1.5);
    for _ in 0..50 {
        y.update(YawInput::Hold, 0.0, 0.0, 0.02, &c);
    }
    // ATC_SLEW_YAW 6000 cdeg/s bounds the shaped rate at 60 deg/s.
    assert!((y.rate_target_rad_s - 60f32.to_radians()).abs() < 1e-4);
    // ATC_RATE_Y_MAX, when lower, bounds it instead.
    let r = YawConfig {
        rate_max_rad_s: 0.5,
        ..c
    };
    let mut z = ArduSubYaw::default();
    z.engage(0.0, 0.0, &r);
    z.hold(1.5);
    for _ in 0..50 {
        z.update(YawInput::Hold, 0.0, 0.0, 0.02, &r);
    }
    assert!((z.rate_target_rad_s - 0.5).abs() < 1e-4);
}

#[test]
fn the_angle_error_is_limited_to_what_the_rate_loop_corrects() {
    let c = YawConfig::sub_defaults();
    let mut y = ArduSubYaw::default();
    y.engage(0.0, 0.0, &c);
    y.hold(1.0);
    // 400 / 72 = 5.56 rad/s saturates the rate P term; the inverse sqrt
    // controller of it exceeds 45 deg, so 45 deg bounds the error.
    y.target_rad = 1.0;
    y.update(YawInput::Hold, 0.0, 0.0, 0.02, &c);
    assert!(y.target_rad <= YAW_MAX_ERROR_RAD + 0.05, "{}", y.target_rad);
}
