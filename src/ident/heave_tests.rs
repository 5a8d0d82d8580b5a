//! The heave fit against the simulated board: a pilot's dive (seeded
//! thrust levels, kept off the surface) in the built-in SITL, its frames as
//! a `.tlog` holds them, and the model the SITL was built from recovered.

use mavlink::dialects::ardupilotmega::*;

use super::heave::*;
use crate::mav::{Encoder, Frame, BOARD_COMP_ID};
use crate::model::heave::HeaveSpec;
use crate::sitl::board::{BoardConfig, SitlBoard};

/// `secs` of a dive with buoyancy `buoyancy_n` in water `water_m` deep:
/// every 3 s a new thrust level (seeded), downwards while shallower than
/// 0.4 m, upwards while deeper than 5 m.
fn dive(buoyancy_n: f64, water_m: f64, secs: f64, seed: u64) -> Vec<(u64, Frame)> {
    let mut b = SitlBoard::new(BoardConfig {
        seed,
        ..BoardConfig::default()
    })
    .unwrap();
    let mut enc = Encoder::new(1, 1);
    let set = enc.encode(&MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: buoyancy_n as f32,
        target_system: 1,
        target_component: BOARD_COMP_ID,
        param_id: "SIM_BUOYANCY".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    b.take_sim_param(&set);
    let set = enc.encode(&MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: water_m as f32,
        target_system: 1,
        target_component: BOARD_COMP_ID,
        param_id: "SIM_WATER_DEPTH".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    b.take_sim_param(&set);
    let levels = [-350.0, -220.0, -120.0, -60.0, 0.0, 60.0, 150.0, 300.0];
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let (mut offset, mut next_s, mut t_s) = (-350.0, 8.0, 0.0);
    let mut out = Vec::new();
    while t_s < secs {
        if t_s >= next_s {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            offset = levels[(x % levels.len() as u64) as usize];
            if b.water().depth_m() < 0.4 && offset > -100.0 {
                offset = -220.0;
            }
            if b.water().depth_m() > 5.0 && offset < 100.0 {
                offset = 300.0;
            }
            next_s += 3.0;
        }
        let cmd = enc.encode(&MavMessage::RC_CHANNELS_OVERRIDE(
            RC_CHANNELS_OVERRIDE_DATA {
                chan1_raw: 1500,
                chan2_raw: 1500,
                chan3_raw: (1500.0 + offset) as u16,
                target_system: 1,
                target_component: BOARD_COMP_ID,
                ..Default::default()
            },
        ));
        b.handle(&cmd);
        for f in b.step() {
            out.push(((t_s * 1e6) as u64, f));
        }
        t_s += b.period_us() as f64 * 1e-6;
    }
    out
}

#[test]
fn the_fit_recovers_the_simulated_heave_model() {
    let truth = HeaveSpec::default();
    // The last: 2 m of water, the vehicle often on the bottom.
    for (buoyancy_n, water_m, seed) in [
        (0.2, 10.0, 1),
        (-0.5, 10.0, 2),
        (0.8, 10.0, 3),
        (-0.3, 2.0, 4),
    ] {
        let frames = dive(buoyancy_n, water_m, 240.0, seed);
        let rec = from_tlog(&frames, 1.0).unwrap();
        let f = fit(&rec, 1.0 / 3.0).unwrap();
        eprint!(
            "buoyancy {buoyancy_n} N, {water_m} m of water, seed {seed}: {}",
            f.summary()
        );
        let inertia = f.spec.inertia_kg() / truth.inertia_kg() - 1.0;
        assert!(
            inertia.abs() < 0.08,
            "inertia off by {:.1} %",
            inertia * 100.0
        );
        assert!((f.buoyancy_n - buoyancy_n).abs() < 0.05, "{}", f.buoyancy_n);
        // The drag as the speeds it gives (the two terms trade off).
        for force_n in [0.5, 1.0, 2.0] {
            let got = f.spec.steady_speed_down_m_s(force_n);
            let want = truth.steady_speed_down_m_s(force_n);
            assert!(
                (got / want - 1.0).abs() < 0.06,
                "{force_n} N: {got} vs {want}"
            );
        }
        assert!(f.fit_10s_pct > 90.0 && f.fit_pct > 60.0, "fit {f:?}");
    }
}

#[test]
fn a_log_without_a_dive_says_what_is_missing() {
    let frames = dive(0.2, 10.0, 20.0, 1)
        .into_iter()
        .filter(|(_, f)| f.msg_id() != 137)
        .collect::<Vec<_>>();
    let e = from_tlog(&frames, 1.0).unwrap_err().to_string();
    assert!(e.contains("SCALED_PRESSURE2"), "{e}");
    // At the surface all along: nothing to fit.
    let rec = HeaveRecord {
        dt_s: HEAVE_DT_S,
        up_pwm: vec![100.0; 2000],
        depth_m: vec![0.0; 2000],
    };
    let e = fit(&rec, 1.0 / 3.0).unwrap_err().to_string();
    assert!(e.contains("away from the surface"), "{e}");
}
