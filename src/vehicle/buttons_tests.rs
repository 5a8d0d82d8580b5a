//! Unit tests of the gamepad buttons: each function, edges, shift, limits.

use super::function as F;
use super::*;

fn params_with(buttons: &[(usize, u8, u8)]) -> ParamStore {
    let mut p = ParamStore::default();
    for &(i, f, s) in buttons {
        p.set(&format!("BTN{i}_FUNCTION"), f as f32).unwrap();
        p.set(&format!("BTN{i}_SFUNCTION"), s as f32).unwrap();
    }
    p
}

/// Presses button `i` once (a frame with it down, then one with it up).
fn tap(j: &mut Joystick, i: usize, armed: bool, p: &ParamStore) -> Vec<Action> {
    let a = j.update(1 << i, Sticks::default(), armed, p);
    j.update(0, Sticks::default(), armed, p);
    a
}

#[test]
fn the_table_is_laid_out_as_the_index_lookup_expects() {
    for i in 0..BUTTONS {
        for shift in [false, true] {
            let index = Param::BTN0_FUNCTION as usize + 2 * i + usize::from(shift);
            let want = format!("BTN{i}_{}", if shift { "SFUNCTION" } else { "FUNCTION" });
            assert_eq!(PARAMS_NAME(index), want);
        }
    }
}

#[allow(non_snake_case)]
fn PARAMS_NAME(i: usize) -> &'static str {
    crate::params::PARAMS[i].name
}

#[test]
fn defaults_are_ardusubs_gamepad_layout() {
    let p = ParamStore::default();
    let want = [0, 5, 7, 6, 4, 1, 3, 21, 48, 23, 22, 42, 43, 33, 32, 0];
    for (i, f) in want.iter().enumerate() {
        assert_eq!(button_function(&p, i, false), *f, "button {i}");
    }
    assert_eq!(button_function(&p, 9, true), 27);
    assert_eq!(button_function(&p, 14, true), 44);
    assert_eq!(button_function(&p, 20, false), F::NONE);
    assert_eq!(button_function(&p, 99, false), F::NONE);
}

#[test]
fn a_held_button_acts_once_and_again_after_release() {
    let p = ParamStore::default();
    let mut j = Joystick::default();
    // Button 6 is ARM by default.
    assert_eq!(
        j.update(1 << 6, Sticks::default(), false, &p),
        [Action::Arm]
    );
    for _ in 0..10 {
        assert!(j.update(1 << 6, Sticks::default(), false, &p).is_empty());
    }
    assert!(j.update(0, Sticks::default(), false, &p).is_empty());
    assert_eq!(
        j.update(1 << 6, Sticks::default(), false, &p),
        [Action::Arm]
    );
}

#[test]
fn arm_disarm_and_toggle() {
    let p = params_with(&[(0, F::ARM_TOGGLE, 0)]);
    let mut j = Joystick::default();
    assert_eq!(tap(&mut j, 0, false, &p), [Action::Arm]);
    assert_eq!(tap(&mut j, 0, true, &p), [Action::Disarm]);
    assert_eq!(tap(&mut j, 4, true, &p), [Action::Disarm]);
    assert_eq!(tap(&mut j, 6, false, &p), [Action::Arm]);
}

#[test]
fn mode_buttons_ask_for_ardusubs_mode_numbers() {
    let fs = [
        (F::MODE_MANUAL, 19),
        (F::MODE_STABILIZE, 0),
        (F::MODE_DEPTH_HOLD, 2),
        (F::MODE_POSHOLD, 16),
        (F::MODE_AUTO, 3),
        (F::MODE_CIRCLE, 7),
        (F::MODE_GUIDED, 4),
        (F::MODE_ACRO, 1),
        (F::MODE_SURFTRAK, 21),
    ];
    for (f, n) in fs {
        let p = params_with(&[(20, f, 0)]);
        let mut j = Joystick::default();
        assert_eq!(
            tap(&mut j, 20, false, &p),
            [Action::Mode(n)],
            "function {f}"
        );
    }
}

#[test]
fn buttons2_bits_are_buttons_16_to_31() {
    let p = params_with(&[(31, F::MODE_ACRO, 0), (16, F::ARM, 0)]);
    let mut j = Joystick::default();
    assert_eq!(
        j.update(1 << 31 | 1 << 16, Sticks::default(), false, &p),
        [Action::Arm, Action::Mode(1)]
    );
}

#[test]
fn shift_selects_the_shift_function_while_held() {
    // Button 5 is SHIFT by default; button 1 MANUAL, with ACRO as shift function.
    let p = params_with(&[(1, F::MODE_MANUAL, F::MODE_ACRO)]);
    let mut j = Joystick::default();
    assert!(j.update(1 << 5, Sticks::default(), false, &p).is_empty());
    assert_eq!(
        j.update(1 << 5 | 1 << 1, Sticks::default(), false, &p),
        [Action::Mode(1)]
    );
    j.update(1 << 5, Sticks::default(), false, &p);
    j.update(0, Sticks::default(), false, &p);
    assert_eq!(tap(&mut j, 1, false, &p), [Action::Mode(19)]);
    // Shift and the button in the same frame: shifted too.
    assert_eq!(
        j.update(1 << 5 | 1 << 1, Sticks::default(), false, &p),
        [Action::Mode(1)]
    );
}

#[test]
fn a_param_set_of_a_button_function_acts_at_once() {
    let mut p = ParamStore::default();
    let mut j = Joystick::default();
    assert!(tap(&mut j, 0, false, &p).is_empty());
    p.set("BTN0_FUNCTION", F::MODE_STABILIZE as f32).unwrap();
    assert_eq!(tap(&mut j, 0, false, &p), [Action::Mode(0)]);
}

#[test]
fn gain_steps_stay_within_their_limits() {
    // Defaults: 0.25..1 in 4 steps (0.25 a step), starting at JS_GAIN_DEFAULT 0.5.
    let p = ParamStore::default();
    let mut j = Joystick::default();
    assert_eq!(j.gain(&p), 0.5);
    // Button 11 gain up, 12 gain down.
    let says = tap(&mut j, 11, false, &p);
    assert_eq!(says, [Action::Say("#Gain is 75%".into())]);
    for _ in 0..5 {
        tap(&mut j, 11, false, &p);
    }
    assert_eq!(j.gain(&p), 1.0);
    for _ in 0..10 {
        tap(&mut j, 12, false, &p);
    }
    assert_eq!(j.gain(&p), 0.25);
    // One step: the gain is JS_GAIN_DEFAULT whatever is pressed.
    let mut p1 = ParamStore::default();
    p1.set("JS_GAIN_STEPS", 1.0).unwrap();
    tap(&mut j, 11, false, &p1);
    assert_eq!(j.gain(&p1), 0.5);
    // Crossed limits do not panic; the gain stays in 0.1..1.
    let mut px = ParamStore::default();
    px.set("JS_GAIN_MIN", 0.8).unwrap();
    px.set("JS_GAIN_MAX", 0.2).unwrap();
    tap(&mut j, 11, false, &px);
    assert!((0.1..=1.0).contains(&j.gain(&px)));
}

#[test]
fn initial_gain_is_ardusubs() {
    let mut p = ParamStore::default();
    assert_eq!(initial_gain(&p), 0.5);
    // A default outside the limits: the step below the middle.
    p.set("JS_GAIN_MIN", 0.6).unwrap();
    p.set("JS_GAIN_STEPS", 5.0).unwrap();
    let g = initial_gain(&p);
    assert!((g - 0.7).abs() < 1e-6, "{g}");
}

#[test]
fn gain_toggle_switches_between_half_and_full() {
    let p = params_with(&[(0, F::GAIN_TOGGLE, 0)]);
    let mut j = Joystick::default();
    assert_eq!(
        tap(&mut j, 0, false, &p),
        [Action::Say("#Gain: 50%".into())]
    );
    assert_eq!(j.gain(&p), 0.5);
    tap(&mut j, 0, false, &p);
    assert_eq!(j.gain(&p), 1.0);
    tap(&mut j, 0, false, &p);
    assert_eq!(j.gain(&p), 0.5);
}

#[test]
fn lights_step_brighter_dimmer_and_cycle() {
    // Defaults: 14 brighter, 13 dimmer, 8 steps of 100 PWM.
    let p = params_with(&[(0, F::LIGHTS1_CYCLE, 0)]);
    let mut j = Joystick::default();
    assert_eq!(j.lights_pwm, LIGHTS_MIN_PWM);
    tap(&mut j, 14, false, &p);
    assert_eq!(j.lights_pwm, 1200);
    for _ in 0..20 {
        tap(&mut j, 14, false, &p);
    }
    assert_eq!(j.lights_pwm, 1900);
    tap(&mut j, 13, false, &p);
    assert_eq!(j.lights_pwm, 1800);
    for _ in 0..20 {
        tap(&mut j, 13, false, &p);
    }
    assert_eq!(j.lights_pwm, 1100);
    // Cycle: up to full, then back down.
    let seen: Vec<u16> = (0..10)
        .map(|_| {
            tap(&mut j, 0, false, &p);
            j.lights_pwm
        })
        .collect();
    assert_eq!(
        seen,
        [1200, 1300, 1400, 1500, 1600, 1700, 1800, 1900, 1800, 1700]
    );
}

#[test]
fn input_hold_latches_surge_and_heave_until_cleared() {
    // Button 8 is INPUT_HOLD_SET by default.
    let p = ParamStore::default();
    let mut j = Joystick::default();
    let fwd = Sticks {
        surge: 0.6,
        yaw: 0.0,
        heave: -0.3,
    };
    // Not armed: nothing.
    j.update(0, fwd, false, &p);
    assert!(j.update(1 << 8, fwd, false, &p).is_empty());
    assert!(!j.holding());
    j.update(0, fwd, true, &p);
    assert_eq!(
        j.update(1 << 8, fwd, true, &p),
        [Action::Say("#Input Hold Set".into())]
    );
    // The pilot lets go: the held values stay.
    let centre = Sticks::default();
    assert_eq!(j.shape(fwd), fwd);
    assert_eq!(j.shape(centre), fwd);
    // After neutral, the sticks add to the hold; yaw is never held.
    let more = Sticks {
        surge: 0.2,
        yaw: 0.5,
        heave: 0.0,
    };
    let s = j.shape(more);
    assert!((s.surge - 0.8).abs() < 1e-6 && s.yaw == 0.5 && (s.heave + 0.3).abs() < 1e-6);
    // Pressed again with the sticks centred: disabled.
    j.update(0, centre, true, &p);
    assert_eq!(
        j.update(1 << 8, centre, true, &p),
        [Action::Say("#Input Hold Disabled".into())]
    );
    assert_eq!(j.shape(more), more);
}

#[test]
fn unused_functions_do_nothing() {
    for f in [F::NONE, 21, 22, 24, 35, 44, 51, 61, 91, 108, 111, 200] {
        let p = {
            let mut p = ParamStore::default();
            let _ = p.set("BTN0_FUNCTION", f as f32);
            p
        };
        let mut j = Joystick::default();
        assert!(tap(&mut j, 0, true, &p).is_empty(), "function {f}");
        assert_eq!(j.lights_pwm, LIGHTS_MIN_PWM);
    }
}
