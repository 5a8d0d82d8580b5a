use super::*;
use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;
use serde_json::json;

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 19,
        mavtype: MavType::MAV_TYPE_SUBMARINE,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        base_mode: MavModeFlag::from_bits_retain(209),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

#[test]
fn the_schema_is_found_from_the_crate() {
    assert_eq!(
        schema(HEARTBEAT_DATA::ID).fields,
        vec![("base_mode".to_string(), Kind::Bits)]
    );
    assert_eq!(
        schema(PARAM_VALUE_DATA::ID).kind("param_id"),
        Some(Kind::Chars(16))
    );
    assert_eq!(
        schema(STATUSTEXT_DATA::ID).kind("text"),
        Some(Kind::Chars(50))
    );
    assert_eq!(
        schema(SYS_STATUS_DATA::ID).kind("onboard_control_sensors_present"),
        Some(Kind::Bits)
    );
    assert_eq!(schema(ATTITUDE_DATA::ID).fields, vec![]);
    // Every message of the dialect is probed (none is left without its
    // schema because its default failed to serialise).
    let with_chars = crate::mav::msg_table::MSG_TABLE
        .iter()
        .filter(|i| {
            schema(i.id)
                .fields
                .iter()
                .any(|(_, k)| matches!(k, Kind::Chars(n) if *n > 0))
        })
        .count();
    assert!(with_chars > 20, "{with_chars} messages with char arrays");
    for i in crate::mav::msg_table::MSG_TABLE {
        for (f, k) in &schema(i.id).fields {
            assert_ne!(*k, Kind::Chars(0), "message {} field {f}", i.id);
        }
    }
}

#[test]
fn a_heartbeat_is_written_as_cockpit_reads_it() {
    let v = to_legacy(&heartbeat()).unwrap();
    assert_eq!(v["type"], "HEARTBEAT");
    assert_eq!(v["mavtype"], json!({"type": "MAV_TYPE_SUBMARINE"}));
    assert_eq!(
        v["autopilot"],
        json!({"type": "MAV_AUTOPILOT_ARDUPILOTMEGA"})
    );
    assert_eq!(v["base_mode"], json!({"bits": 209}));
    assert_eq!(v["base_mode"]["bits"].as_u64().unwrap() & 128, 128, "armed");
    assert_eq!(v["custom_mode"], 19);
    assert_eq!(v["system_status"], json!({"type": "MAV_STATE_ACTIVE"}));
}

#[test]
fn char_arrays_are_arrays_of_characters_padded_to_their_length() {
    let mut id = [0u8; 16];
    id[..6].copy_from_slice(b"YAW_KP");
    let pv = MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value: 260.0,
        param_count: 186,
        param_index: 3,
        param_id: id.into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    });
    let v = to_legacy(&pv).unwrap();
    let chars = v["param_id"].as_array().unwrap();
    assert_eq!(chars.len(), 16);
    let joined: String = chars.iter().map(|c| c.as_str().unwrap()).collect();
    assert_eq!(joined, "YAW_KP\0\0\0\0\0\0\0\0\0\0");
    assert_eq!(v["param_value"], 260.0);
    assert_eq!(v["param_type"], json!({"type": "MAV_PARAM_TYPE_REAL32"}));
}

#[test]
fn cockpits_padded_param_set_reads_back() {
    let mut id: Vec<Value> = "YAW_KI".chars().map(|c| Value::String(c.into())).collect();
    id.resize(16, Value::String("\0".into()));
    let text = json!({
        "header": {"system_id": 255, "component_id": 240, "sequence": 7},
        "message": {
            "type": "PARAM_SET",
            "target_system": 1, "target_component": 1,
            "param_id": id,
            "param_value": 71.5,
            "param_type": {"type": "MAV_PARAM_TYPE_REAL32"},
        }
    })
    .to_string();
    let (h, msg) = from_json(&text).unwrap();
    assert_eq!(
        h,
        Header {
            system_id: 255,
            component_id: 240,
            sequence: 7
        }
    );
    let MavMessage::PARAM_SET(s) = msg else {
        panic!("{msg:?}")
    };
    assert_eq!(&s.param_id[..7], b"YAW_KI\0");
    assert_eq!(s.param_value, 71.5);
    assert_eq!(s.target_system, 1);
}

#[test]
fn bits_read_back_from_every_form() {
    for base_mode in [json!({"bits": 209}), json!(209), json!("0xd1")] {
        let m = from_legacy(&json!({"type": "HEARTBEAT", "base_mode": base_mode,
            "mavtype": {"type": "MAV_TYPE_GCS"}}))
        .unwrap();
        let MavMessage::HEARTBEAT(hb) = m else {
            panic!()
        };
        assert_eq!(hb.base_mode.bits(), 209);
        assert_eq!(hb.mavtype, MavType::MAV_TYPE_GCS);
    }
}

#[test]
fn fields_left_out_keep_their_defaults() {
    let m = from_legacy(
        &json!({"type": "MANUAL_CONTROL", "target": 1, "x": 0, "y": 0,
        "z": 500, "r": 300, "buttons": 0, "buttons2": 4, "s": 100, "t": -100}),
    )
    .unwrap();
    let MavMessage::MANUAL_CONTROL(mc) = m else {
        panic!()
    };
    assert_eq!(
        (mc.r, mc.z, mc.buttons2, mc.s, mc.t),
        (300, 500, 4, 100, -100)
    );
    assert_eq!(mc.aux1, 0);
}

#[test]
fn every_message_of_the_dialect_round_trips() {
    for i in crate::mav::msg_table::MSG_TABLE {
        let Some(m) = MavMessage::default_message_from_id(i.id) else {
            continue;
        };
        let v = to_legacy(&m).unwrap_or_else(|e| panic!("{}: {e}", i.id));
        let back = from_legacy(&v).unwrap_or_else(|e| panic!("{v}: {e}"));
        assert_eq!(back, m, "{v}");
    }
    let v = to_legacy(&heartbeat()).unwrap();
    assert_eq!(from_legacy(&v).unwrap(), heartbeat());
}

#[test]
fn bad_frames_get_a_reason() {
    assert!(matches!(from_json("{"), Err(LegacyError::Json(_))));
    assert_eq!(from_json("[1]"), Err(LegacyError::Shape));
    assert_eq!(
        from_json(r#"{"message":{"type":"NO_SUCH"}}"#),
        Err(LegacyError::UnknownType("NO_SUCH".into()))
    );
    assert_eq!(
        from_json(r#"{"header":{"system_id":300},"message":{"type":"HEARTBEAT"}}"#),
        Err(LegacyError::Header("system_id"))
    );
    let e = from_json(r#"{"message":{"type":"HEARTBEAT","base_mode":{"bitz":1}}}"#).unwrap_err();
    assert!(e.to_string().contains("base_mode"), "{e}");
    let e = from_json(r#"{"message":{"type":"HEARTBEAT","custom_mode":"x"}}"#).unwrap_err();
    assert!(e.to_string().starts_with("HEARTBEAT: "), "{e}");
    let e = from_json(r#"{"message":{"type":"HEARTBEAT","mavtype":{"type":"MAV_TYPE_NOPE"}}}"#)
        .unwrap_err();
    assert!(e.to_string().contains("MAV_TYPE_NOPE"), "{e}");
}

#[test]
fn a_template_is_a_whole_frame() {
    let t = template("COMMAND_LONG").unwrap();
    assert_eq!(t["header"]["system_id"], 255);
    assert_eq!(t["message"]["type"], "COMMAND_LONG");
    assert!(t["message"]["command"]["type"].is_string());
    assert!(template("NOPE").is_err());
}
