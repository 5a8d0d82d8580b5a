//! The page's JSON about the vehicle and its controller: the hub's status
//! with per-link rates, the parameter table, the mode table, and a PI's
//! step response and margins on the daemon's plant.
//!
//! In: the hub's status JSON (a watch channel, once a second), the daemon's
//! plant, query strings. Out: JSON; a bad query is a 400 saying which
//! value is wrong, never a panic. The analysis is the code `rovpilot
//! analyze` runs ([`SimSettings::step`], [`crate::tune::analyze`]), on a
//! blocking thread: the daemon's runtime also runs the hub.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::extract::{Query, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::{json, Map, Value};
use tokio::sync::watch;

use super::WebState;
use crate::control::sim::SimSettings;
use crate::control::PiConfig;
use crate::model::plants::{Model, PlantSpec};
use crate::params::{Param, PARAMS};
use crate::vehicle::modes;

/// Why a query was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ApiError {
    #[error("{0} is missing")]
    Missing(&'static str),
    #[error("{name}: expected a number, got {got:?}")]
    NotANumber { name: &'static str, got: String },
    #[error("{name} must be finite and {range}, got {got}")]
    OutOfRange {
        name: &'static str,
        range: &'static str,
        got: f64,
    },
    #[error("the plant: {0}")]
    Plant(String),
    #[error("no status: the hub publishes none to this server")]
    NoStatus,
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let code = match self {
            ApiError::Plant(_) => StatusCode::INTERNAL_SERVER_ERROR,
            ApiError::NoStatus => StatusCode::NOT_FOUND,
            _ => StatusCode::BAD_REQUEST,
        };
        (code, self.to_string()).into_response()
    }
}

/// `GET /api/params`: every parameter's declaration, in PARAM_VALUE's
/// index order (the values come from the vehicle, over the socket).
pub(super) async fn params() -> Json<Value> {
    Json(params_json())
}

/// A float32 as its shortest decimal (0.1, not 0.10000000149011612).
fn short(v: f32) -> Value {
    v.to_string()
        .parse::<f64>()
        .ok()
        .and_then(serde_json::Number::from_f64)
        .map_or(Value::Null, Value::Number)
}

fn params_json() -> Value {
    let list: Vec<Value> = PARAMS
        .iter()
        .enumerate()
        .map(|(index, d)| {
            json!({
                "index": index,
                "name": d.name,
                "kind": format!("{:?}", d.kind),
                "default": short(d.default),
                "min": short(d.min),
                "max": short(d.max),
                "units": d.units,
                "description": d.description,
            })
        })
        .collect();
    json!({ "count": list.len(), "params": list })
}

/// `GET /api/modes`: ArduSub's mode table, with which modes this vehicle
/// flies and, for the rest, the reason it gives when asked.
pub(super) async fn modes() -> Json<Value> {
    Json(modes_json())
}

fn modes_json() -> Value {
    let list: Vec<Value> = modes::ARDUSUB_MODES
        .iter()
        .map(|&(number, name)| {
            json!({
                "number": number,
                "name": name,
                "flown": modes::REGISTRY.iter().any(|m| m.number == number),
                "refusal": modes::refusal(number),
            })
        })
        .collect();
    json!({ "modes": list })
}

/// A query value: a number, finite and within `lo..=hi`; `default` when absent.
fn number(
    q: &HashMap<String, String>,
    name: &'static str,
    default: Option<f64>,
    (lo, hi, range): (f64, f64, &'static str),
) -> Result<f64, ApiError> {
    let v = match (q.get(name), default) {
        (Some(s), _) => s.trim().parse::<f64>().map_err(|_| ApiError::NotANumber {
            name,
            got: s.clone(),
        })?,
        (None, Some(d)) => d,
        (None, None) => return Err(ApiError::Missing(name)),
    };
    if !(v.is_finite() && v >= lo && v <= hi) {
        return Err(ApiError::OutOfRange {
            name,
            range,
            got: v,
        });
    }
    Ok(v)
}

/// What `/api/gains` simulates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainsQuery {
    pub kp: f64,
    pub ki: f64,
    pub imax_pwm: f64,
    pub limit_pwm: f64,
    pub step_rad: f64,
    pub horizon_s: f64,
    /// The step's shaping (YAW_INPUT_TC), s; 0: the paper's loop.
    pub input_tc_s: f64,
}

/// `tc`'s accepted range: YAW_INPUT_TC's own.
fn input_tc_range() -> (f64, f64, &'static str) {
    let d = Param::YAW_INPUT_TC.def();
    (d.min.into(), d.max.into(), "within YAW_INPUT_TC's range")
}

/// The control period the board samples at (`rovpilot analyze --dt`).
const DT_S: f64 = 0.02;

/// Points per series sent to the page (a canvas a few hundred pixels wide).
const MAX_POINTS: usize = 600;

impl GainsQuery {
    /// `kp` and `ki` required; `imax`, `limit` default to YAW_IMAX's and
    /// THR_LIMIT's defaults, `step` to 0.5 rad, `horizon` to 30 s and `tc`
    /// (YAW_INPUT_TC) to 0, as in `rovpilot analyze`.
    pub fn parse(q: &HashMap<String, String>) -> Result<GainsQuery, ApiError> {
        let gain = (0.0, 1e6, ">= 0 and at most 1e6");
        let pwm = (0.0, 1e4, ">= 0 and at most 10000");
        Ok(GainsQuery {
            kp: number(q, "kp", None, gain)?,
            ki: number(q, "ki", None, gain)?,
            imax_pwm: number(q, "imax", Some(Param::YAW_IMAX.def().default.into()), pwm)?,
            limit_pwm: number(q, "limit", Some(Param::THR_LIMIT.def().default.into()), pwm)?,
            step_rad: number(q, "step", Some(0.5), (-3.2, 3.2, "within +-3.2 rad"))?,
            horizon_s: number(q, "horizon", Some(30.0), (1.0, 300.0, "1 to 300 s"))?,
            input_tc_s: number(q, "tc", Some(0.0), input_tc_range())?,
        })
    }
}

/// A short name for the plant (the `--plant` spelling).
fn plant_name(p: &PlantSpec) -> String {
    match &p.model {
        Model::FirstPrinciples => "first-principles".into(),
        Model::Tf => "tf (equation 18)".into(),
        Model::Armax => "armax (equation 20)".into(),
        Model::Custom(tf) => format!("custom {:?}/{:?}", tf.num, tf.den),
    }
}

/// Every `stride`-th sample (and the last), so a series has at most
/// [`MAX_POINTS`] points.
fn thin(v: &[f64], stride: usize) -> Vec<f64> {
    if v.is_empty() {
        return Vec::new();
    }
    let mut out: Vec<f64> = v.iter().step_by(stride).copied().collect();
    if !(v.len() - 1).is_multiple_of(stride) {
        out.extend(v.last());
    }
    out
}

/// The step response, its figures and the loop's margins: what `rovpilot
/// analyze --json` prints, plus the series to plot.
pub fn gains_json(plant: &PlantSpec, g: &GainsQuery) -> Result<Value, ApiError> {
    let cfg = PiConfig {
        kp: g.kp as f32,
        ki: g.ki as f32,
        imax_pwm: g.imax_pwm as f32,
        limit_pwm: g.limit_pwm as f32,
    };
    let sim = SimSettings {
        step_rad: g.step_rad,
        dt_s: DT_S,
        horizon_s: g.horizon_s,
        input_tc_s: g.input_tc_s,
    };
    let r = sim
        .step(plant, &cfg)
        .map_err(|e| ApiError::Plant(e.to_string()))?;
    let metrics = r.metrics();
    let analysis = crate::tune::analyze(&plant.transfer_function(), g.kp, g.ki);
    let stride = r.t_s.len().div_ceil(MAX_POINTS).max(1);
    let accepts = |p: Param, v: f64| p.def().check(v as f32).is_ok();
    Ok(json!({
        "kp": g.kp,
        "ki": g.ki,
        "imax_pwm": g.imax_pwm,
        "limit_pwm": g.limit_pwm,
        "step_rad": g.step_rad,
        "input_tc_s": g.input_tc_s,
        "dt_s": DT_S,
        "plant": plant_name(plant),
        "vehicle_accepts": accepts(Param::YAW_KP, g.kp) && accepts(Param::YAW_KI, g.ki),
        "metrics": metrics,
        "analysis": analysis,
        "series": {
            "t_s": thin(&r.t_s, stride),
            "target_rad": thin(&r.target_rad, stride),
            "yaw_rad": thin(&r.yaw_rad, stride),
            "u_pwm": thin(&r.u_pwm, stride),
        },
    }))
}

/// `GET /api/gains?kp=&ki=[&imax=&limit=&step=&horizon=&tc=]`, on the daemon's
/// plant (equation 18 when it has none of its own).
pub(super) async fn gains(
    State(st): State<Arc<WebState>>,
    Query(q): Query<HashMap<String, String>>,
) -> Response {
    let g = match GainsQuery::parse(&q) {
        Ok(g) => g,
        Err(e) => return e.into_response(),
    };
    let plant = st.ctx.plant.clone().unwrap_or_default();
    match tokio::task::spawn_blocking(move || gains_json(&plant, &g)).await {
        Ok(Ok(v)) => Json(v).into_response(),
        Ok(Err(e)) => e.into_response(),
        Err(e) => (StatusCode::INTERNAL_SERVER_ERROR, e.to_string()).into_response(),
    }
}

/// The hub's latest status with each link's rates since the one before.
#[derive(Clone)]
pub(super) struct StatusRates {
    latest: Option<Arc<Mutex<Value>>>,
}

impl StatusRates {
    /// Watches the hub's status (none: `/api/status` answers 404).
    pub(super) fn start(rx: Option<watch::Receiver<Arc<str>>>) -> StatusRates {
        let Some(mut rx) = rx else {
            return StatusRates { latest: None };
        };
        let first = serde_json::from_str(&rx.borrow_and_update()).unwrap_or(Value::Null);
        let latest = Arc::new(Mutex::new(with_rates(&first, None)));
        let shared = latest.clone();
        tokio::spawn(async move {
            let mut prev: Option<(Instant, Value)> = None;
            while rx.changed().await.is_ok() {
                let at = Instant::now();
                let text = rx.borrow_and_update().clone();
                let Ok(cur) = serde_json::from_str::<Value>(&text) else {
                    continue;
                };
                let out = with_rates(&cur, prev.as_ref().map(|(t, v)| (at - *t, v)));
                if let Ok(mut l) = shared.lock() {
                    *l = out;
                }
                prev = Some((at, cur));
            }
        });
        StatusRates {
            latest: Some(latest),
        }
    }
}

/// `GET /api/status`.
pub(super) async fn status(State(r): State<StatusRates>) -> Response {
    let Some(latest) = r.latest else {
        return ApiError::NoStatus.into_response();
    };
    let v = latest.lock().map(|v| v.clone()).unwrap_or(Value::Null);
    Json(v).into_response()
}

/// Counters a rate is given for, per second.
const RATED: &[&str] = &[
    "frames_in",
    "frames_out",
    "bytes_in",
    "bytes_out",
    "drops",
    "crc_errors",
    "garbage_bytes",
];

/// `cur` with, on each link also in `prev`, `"rate": {COUNTER: per second}`,
/// `"loss_pct"` (frames the hub dropped for the link, of those it had for
/// it) and `"error_pct"` (frames that failed their CRC, of those that
/// came), over the interval; `"interval_s"` on the whole. Links new since
/// `prev` get `null` rates.
pub fn with_rates(cur: &Value, prev: Option<(Duration, &Value)>) -> Value {
    let mut out = cur.clone();
    let dt = prev.map(|(d, _)| d.as_secs_f64()).filter(|d| *d > 0.0);
    let before: HashMap<u64, &Map<String, Value>> = prev
        .and_then(|(_, p)| p["links"].as_array())
        .into_iter()
        .flatten()
        .filter_map(|l| Some((l["id"].as_u64()?, l.as_object()?)))
        .collect();
    let counter = |l: &Map<String, Value>, k: &str| l.get(k).and_then(Value::as_u64).unwrap_or(0);
    if let Some(links) = out.get_mut("links").and_then(Value::as_array_mut) {
        for l in links.iter_mut().filter_map(Value::as_object_mut) {
            let old = l["id"].as_u64().and_then(|id| before.get(&id));
            let (Some(old), Some(dt)) = (old, dt) else {
                l.insert("rate".into(), Value::Null);
                l.insert("loss_pct".into(), Value::Null);
                l.insert("error_pct".into(), Value::Null);
                continue;
            };
            // Counters only grow; a smaller one (a link id reused) counts as 0.
            let delta = |k: &str| counter(l, k).saturating_sub(counter(old, k)) as f64;
            let rate: Map<String, Value> = RATED
                .iter()
                .map(|k| (k.to_string(), json!(delta(k) / dt)))
                .collect();
            let pct = |bad: f64, good: f64| {
                if bad + good > 0.0 {
                    json!(100.0 * bad / (bad + good))
                } else {
                    json!(0.0)
                }
            };
            let loss = pct(delta("drops"), delta("frames_out"));
            let errors = pct(delta("crc_errors"), delta("frames_in"));
            l.insert("rate".into(), Value::Object(rate));
            l.insert("loss_pct".into(), loss);
            l.insert("error_pct".into(), errors);
        }
    }
    if let Some(o) = out.as_object_mut() {
        o.insert("interval_s".into(), dt.map_or(Value::Null, |d| json!(d)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(pairs: &[(&str, &str)]) -> HashMap<String, String> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    #[test]
    fn gains_queries_are_checked_value_by_value() {
        let g = GainsQuery::parse(&q(&[("kp", "260"), ("ki", " 70 ")])).unwrap();
        assert_eq!(
            (g.kp, g.ki, g.imax_pwm, g.limit_pwm),
            (260.0, 70.0, 200.0, 400.0)
        );
        assert_eq!(
            GainsQuery::parse(&q(&[("kp", "abc"), ("ki", "70")])),
            Err(ApiError::NotANumber {
                name: "kp",
                got: "abc".into()
            })
        );
        assert_eq!(
            GainsQuery::parse(&q(&[("kp", "260")])),
            Err(ApiError::Missing("ki"))
        );
        for bad in ["-1", "NaN", "inf", "1e300"] {
            let e = GainsQuery::parse(&q(&[("kp", bad), ("ki", "70")])).unwrap_err();
            assert!(
                matches!(e, ApiError::OutOfRange { name: "kp", .. }),
                "{bad}: {e}"
            );
        }
        let e = GainsQuery::parse(&q(&[("kp", "1"), ("ki", "1"), ("horizon", "1e9")]));
        assert!(matches!(
            e,
            Err(ApiError::OutOfRange {
                name: "horizon",
                ..
            })
        ));
    }

    #[test]
    fn the_gains_figures_are_those_of_rovpilot_analyze() {
        let g = GainsQuery::parse(&q(&[("kp", "260"), ("ki", "70")])).unwrap();
        let plant = PlantSpec::default();
        let v = gains_json(&plant, &g).unwrap();
        let cfg = PiConfig {
            kp: 260.0,
            ki: 70.0,
            imax_pwm: 200.0,
            limit_pwm: 400.0,
        };
        let m = crate::control::sim::simulate_step(&plant, &cfg, 0.5, 0.02, 30.0)
            .unwrap()
            .metrics();
        assert_eq!(v["metrics"]["tp_s"], json!(m.tp_s));
        assert_eq!(v["metrics"]["overshoot_pct"], json!(m.overshoot_pct));
        let an = crate::tune::analyze(&plant.transfer_function(), 260.0, 70.0);
        assert_eq!(
            v["analysis"]["phase_margin_deg"],
            json!(an.phase_margin_deg)
        );
        assert_eq!(v["vehicle_accepts"], true);
        let s = &v["series"];
        let n = s["t_s"].as_array().unwrap().len();
        assert!(n <= MAX_POINTS + 1 && n > 100, "{n} points");
        assert_eq!(s["yaw_rad"].as_array().unwrap().len(), n);
        assert_eq!(s["t_s"][n - 1], json!(30.0));
        // With the vehicle's shaping, the step as `analyze --input-tc`.
        let shaped = GainsQuery::parse(&q(&[("kp", "260"), ("ki", "70"), ("tc", "0.9")])).unwrap();
        let m = crate::control::sim::simulate_shaped_step(&plant, &cfg, 0.9, 0.5, 0.02, 30.0)
            .unwrap()
            .metrics();
        let v = gains_json(&plant, &shaped).unwrap();
        assert_eq!(v["input_tc_s"], json!(0.9));
        assert_eq!(v["metrics"]["overshoot_pct"], json!(m.overshoot_pct));
        assert!(m.overshoot_pct < 1.0, "{m:?}");
        assert!(GainsQuery::parse(&q(&[("kp", "260"), ("ki", "70"), ("tc", "9")])).is_err());
        let too_big = GainsQuery { kp: 5000.0, ..g };
        assert_eq!(
            gains_json(&plant, &too_big).unwrap()["vehicle_accepts"],
            false
        );
    }

    #[test]
    fn the_tables_list_every_parameter_and_mode() {
        let p = params_json();
        assert_eq!(p["count"], PARAMS.len());
        let kp = &p["params"][Param::YAW_KP as usize];
        assert_eq!(kp["name"], "YAW_KP");
        assert_eq!(kp["units"], "PWM/rad");
        assert_eq!(kp["max"], 2000.0);
        assert_eq!(p["params"][Param::JS_GAIN_DEFAULT as usize]["min"], 0.1);
        let m = modes_json();
        let find = |n: &str| {
            m["modes"]
                .as_array()
                .unwrap()
                .iter()
                .find(|x| x["name"] == n)
                .cloned()
                .unwrap()
        };
        assert_eq!(find("STABILIZE")["flown"], true);
        assert_eq!(find("STABILIZE")["number"], 0);
        assert_eq!(find("POSHOLD")["flown"], false);
        assert_eq!(
            find("POSHOLD")["refusal"],
            "Mode change failed: POSHOLD requires position"
        );
    }

    #[test]
    fn rates_come_from_counter_deltas() {
        let a = json!({"links": [
            {"id": 1, "name": "a", "frames_in": 100, "frames_out": 90, "bytes_in": 1000,
             "bytes_out": 900, "drops": 10, "crc_errors": 0, "garbage_bytes": 0}],
            "armed": false});
        let b = json!({"links": [
            {"id": 1, "name": "a", "frames_in": 150, "frames_out": 130, "bytes_in": 1500,
             "bytes_out": 1300, "drops": 20, "crc_errors": 50, "garbage_bytes": 0},
            {"id": 2, "name": "new", "frames_in": 5}],
            "armed": false});
        let first = with_rates(&a, None);
        assert_eq!(first["links"][0]["rate"], Value::Null);
        assert_eq!(first["interval_s"], Value::Null);
        let r = with_rates(&b, Some((Duration::from_secs(2), &a)));
        let l = &r["links"][0];
        assert_eq!(l["rate"]["frames_in"], 25.0);
        assert_eq!(l["rate"]["bytes_out"], 200.0);
        assert_eq!(l["loss_pct"], 20.0);
        assert_eq!(l["error_pct"], 50.0);
        assert_eq!(l["frames_in"], 150, "the counters stay");
        assert_eq!(r["links"][1]["rate"], Value::Null);
        assert_eq!(r["interval_s"], 2.0);
        assert_eq!(r["armed"], false);
        // Not the hub's JSON: passed through, nothing added to the links.
        assert_eq!(with_rates(&json!("x"), None), json!("x"));
    }
}
