//! mavlink2rest's *legacy* JSON schema, the one Cockpit parses, both ways.
//!
//! In: a decoded [`MavMessage`] (out to a browser), or one frame's JSON as a
//! browser sends it. Out: `{"type":"HEARTBEAT",...}` with enums as
//! `{"type":"MAV_TYPE_SUBMARINE"}`, bit masks as `{"bits":N}` and char arrays
//! as arrays of one-character strings padded with `"\u0000"` to their
//! length; or the message the JSON names, with its header.
//!
//! The mavlink crate's own serde output is the *modern* schema (bit masks as
//! `"A | B"` strings, char arrays as strings). Which fields are which is not
//! written down twice here: it is found once per message from the crate
//! itself ([`schema`]): a field that serialises as a string for a
//! human-readable format and as an integer for a binary one (CBOR, through
//! `ciborium`) is a bit mask; one that is a string both ways is a char
//! array, whose length is what survives a round trip of a too-long string.
//! A message is written from its binary serde form, where bit masks are
//! their bits.

use std::collections::HashMap;
use std::sync::LazyLock;

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::Message;
use serde_json::Value;

/// Why a browser's frame could not be read, or a message not written.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LegacyError {
    #[error("not JSON: {0}")]
    Json(String),
    #[error("expected {{\"header\":{{...}},\"message\":{{\"type\":NAME,...}}}}")]
    Shape,
    #[error("unknown message type {0:?}")]
    UnknownType(String),
    #[error("{msg}: {err}")]
    Field { msg: String, err: String },
    #[error("header field {0} must be an integer 0-255")]
    Header(&'static str),
    #[error("{0} cannot be written as JSON: {1}")]
    Encode(&'static str, String),
}

/// How a field differs from the crate's modern serde form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A bit mask: `{"bits":N}`.
    Bits,
    /// A char array of this many characters.
    Chars(usize),
}

/// One message's special fields, by name.
#[derive(Debug, Default)]
pub struct MsgSchema {
    pub fields: Vec<(String, Kind)>,
}

impl MsgSchema {
    fn kind(&self, field: &str) -> Option<Kind> {
        self.fields
            .iter()
            .find(|(f, _)| f == field)
            .map(|(_, k)| *k)
    }
}

/// The header mavlink2rest puts on every frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    pub system_id: u8,
    pub component_id: u8,
    pub sequence: u8,
}

static SCHEMAS: LazyLock<HashMap<u32, MsgSchema>> = LazyLock::new(|| {
    crate::mav::msg_table::MSG_TABLE
        .iter()
        .filter_map(|i| Some((i.id, probe(&MavMessage::default_message_from_id(i.id)?))))
        .collect()
});

/// The special fields of message `id` (none for an id the dialect lacks).
pub fn schema(id: u32) -> &'static MsgSchema {
    static NONE: MsgSchema = MsgSchema { fields: Vec::new() };
    SCHEMAS.get(&id).unwrap_or(&NONE)
}

/// Finds a message's bit masks and char arrays from the crate's serde forms.
fn probe(msg: &MavMessage) -> MsgSchema {
    let (Ok(Value::Object(human)), Ok(binary)) =
        (serde_json::to_value(msg), ciborium::Value::serialized(msg))
    else {
        return MsgSchema::default();
    };
    let binary = from_cbor(&binary);
    let mut fields = Vec::new();
    for (name, v) in &human {
        if name == "type" || !v.is_string() {
            continue;
        }
        match binary.get(name) {
            Some(Value::Number(_)) => fields.push((name.clone(), Kind::Bits)),
            Some(Value::String(_)) => {
                let mut long = human.clone();
                long.insert(name.clone(), Value::String("x".repeat(300)));
                let n = serde_json::from_value::<MavMessage>(Value::Object(long))
                    .ok()
                    .and_then(|m| serde_json::to_value(&m).ok())
                    .and_then(|v| v[name].as_str().map(str::len))
                    .unwrap_or(0);
                fields.push((name.clone(), Kind::Chars(n)));
            }
            _ => {}
        }
    }
    MsgSchema { fields }
}

/// A CBOR value as JSON (floats that JSON cannot hold become null, as
/// serde_json writes them).
fn from_cbor(v: &ciborium::Value) -> Value {
    use ciborium::Value as C;
    match v {
        C::Integer(i) => {
            let i = i128::from(*i);
            match (i64::try_from(i), u64::try_from(i)) {
                (Ok(s), _) => Value::from(s),
                (_, Ok(u)) => Value::from(u),
                _ => Value::Null,
            }
        }
        C::Float(f) => serde_json::Number::from_f64(*f).map_or(Value::Null, Value::Number),
        C::Text(s) => Value::String(s.clone()),
        C::Bool(b) => Value::Bool(*b),
        C::Array(a) => Value::Array(a.iter().map(from_cbor).collect()),
        C::Map(m) => Value::Object(
            m.iter()
                .filter_map(|(k, v)| Some((k.as_text()?.to_string(), from_cbor(v))))
                .collect(),
        ),
        C::Bytes(b) => Value::Array(b.iter().map(|x| Value::from(*x)).collect()),
        C::Tag(_, inner) => from_cbor(inner),
        _ => Value::Null,
    }
}

/// A message in the legacy schema: `{"type":NAME, fields...}`.
pub fn to_legacy(msg: &MavMessage) -> Result<Value, LegacyError> {
    let binary = ciborium::Value::serialized(msg)
        .map_err(|e| LegacyError::Encode(msg.message_name(), e.to_string()))?;
    let Value::Object(mut obj) = from_cbor(&binary) else {
        return Err(LegacyError::Encode(msg.message_name(), "not a map".into()));
    };
    for (name, kind) in &schema(msg.message_id()).fields {
        let Some(v) = obj.get_mut(name) else { continue };
        *v = match kind {
            Kind::Bits => serde_json::json!({ "bits": v.take() }),
            Kind::Chars(n) => {
                let s = v.as_str().unwrap_or_default();
                let mut chars: Vec<Value> = s.chars().map(|c| Value::String(c.into())).collect();
                chars.resize(chars.len().max(*n), Value::String("\0".into()));
                Value::Array(chars)
            }
        };
    }
    Ok(Value::Object(obj))
}

/// One frame as mavlink2rest pushes it: `{"header":{...},"message":{...}}`.
pub fn frame_json(h: Header, msg: &MavMessage) -> Result<Value, LegacyError> {
    Ok(serde_json::json!({
        "header": {
            "system_id": h.system_id,
            "component_id": h.component_id,
            "sequence": h.sequence,
        },
        "message": to_legacy(msg)?,
    }))
}

/// A template of message `name` for a client to fill in
/// (`GET /v1/helper/mavlink?name=`).
pub fn template(name: &str) -> Result<Value, LegacyError> {
    let id = MavMessage::message_id_from_name(name)
        .ok_or_else(|| LegacyError::UnknownType(name.to_string()))?;
    let msg = MavMessage::default_message_from_id(id)
        .ok_or_else(|| LegacyError::UnknownType(name.to_string()))?;
    frame_json(
        Header {
            system_id: 255,
            component_id: 240,
            sequence: 0,
        },
        &msg,
    )
}

/// Reads one frame's JSON as a browser sends it. Fields left out keep the
/// message's defaults (zero); fields the dialect does not have are ignored,
/// as serde ignores them; the header defaults to a ground station's
/// (255/240).
pub fn from_json(text: &str) -> Result<(Header, MavMessage), LegacyError> {
    let v: Value = serde_json::from_str(text).map_err(|e| LegacyError::Json(e.to_string()))?;
    let header = read_header(v.get("header"))?;
    let msg = v.get("message").ok_or(LegacyError::Shape)?;
    Ok((header, from_legacy(msg)?))
}

fn read_header(h: Option<&Value>) -> Result<Header, LegacyError> {
    let field = |name: &'static str, default: u8| -> Result<u8, LegacyError> {
        match h.and_then(|h| h.get(name)) {
            None | Some(Value::Null) => Ok(default),
            Some(v) => v
                .as_u64()
                .and_then(|n| u8::try_from(n).ok())
                .ok_or(LegacyError::Header(name)),
        }
    };
    Ok(Header {
        system_id: field("system_id", 255)?,
        component_id: field("component_id", 240)?,
        sequence: field("sequence", 0)?,
    })
}

/// A message from its legacy JSON (`{"type":NAME,...}`).
pub fn from_legacy(msg: &Value) -> Result<MavMessage, LegacyError> {
    let obj = msg.as_object().ok_or(LegacyError::Shape)?;
    let name = obj
        .get("type")
        .and_then(Value::as_str)
        .ok_or(LegacyError::Shape)?;
    let unknown = || LegacyError::UnknownType(name.to_string());
    let id = MavMessage::message_id_from_name(name).ok_or_else(unknown)?;
    let default = MavMessage::default_message_from_id(id).ok_or_else(unknown)?;
    let Ok(Value::Object(mut filled)) = serde_json::to_value(&default) else {
        return Err(unknown());
    };
    let schema = schema(id);
    let bad = |err: String| LegacyError::Field {
        msg: name.to_string(),
        err,
    };
    for (field, v) in obj {
        if field == "type" || !filled.contains_key(field) {
            continue;
        }
        let modern = match schema.kind(field) {
            Some(Kind::Bits) => bits_to_modern(v).map_err(|e| bad(format!("{field}: {e}")))?,
            Some(Kind::Chars(_)) => chars_to_modern(v).map_err(|e| bad(format!("{field}: {e}")))?,
            None => v.clone(),
        };
        filled.insert(field.clone(), modern);
    }
    serde_json::from_value(Value::Object(filled)).map_err(|e| bad(e.to_string()))
}

/// `{"bits":N}` (or a bare N, or the modern `"A | B"`) as the modern form.
fn bits_to_modern(v: &Value) -> Result<Value, String> {
    let n = match v {
        Value::Object(o) => o.get("bits").and_then(Value::as_u64),
        Value::Number(n) => n.as_u64(),
        Value::String(_) => return Ok(v.clone()),
        _ => None,
    }
    .ok_or_else(|| format!("expected {{\"bits\":N}}, got {v}"))?;
    Ok(Value::String(if n == 0 {
        String::new()
    } else {
        format!("{n:#x}")
    }))
}

/// An array of one-character strings (or a string) as the modern string,
/// cut at the first NUL.
fn chars_to_modern(v: &Value) -> Result<Value, String> {
    let s: String = match v {
        Value::String(s) => s.clone(),
        Value::Array(a) => a
            .iter()
            .map(|c| {
                c.as_str()
                    .ok_or_else(|| format!("expected characters, got {c}"))
            })
            .collect::<Result<String, String>>()?,
        _ => return Err(format!("expected an array of characters, got {v}")),
    };
    Ok(Value::String(match s.find('\0') {
        Some(i) => s[..i].to_string(),
        None => s,
    }))
}

#[cfg(test)]
#[path = "legacy_tests.rs"]
mod tests;
