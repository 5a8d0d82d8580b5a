//! The page's routes over real sockets: a daemon run in this process
//! (`daemon::run` with its simulated board and `--web` on a free loopback
//! port), asked as a browser asks. Checked: the page and its assets; the
//! parameter and mode tables; the gains analysis (the figures `rovpilot
//! analyze` computes, and a clear 400 for `kp=abc` and the like); the
//! status with per-link rates; the logs (list, download, series) and
//! names that try to leave the log folder. After the bad requests the
//! server still answers: nothing panicked.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::time::Duration;

use rovpilot::control::sim::simulate_step;
use rovpilot::control::PiConfig;
use rovpilot::daemon::{self, BoardSpec, RunConfig};
use rovpilot::params::PARAMS;
use rovpilot::sitl::board::BoardConfig;
use rovpilot::sitl::Pace;
use rovpilot::web::WebConfig;
use serde_json::Value;

/// A daemon on a thread of its own, stopped and joined when dropped.
struct InProcessDaemon {
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
    port: u16,
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

impl InProcessDaemon {
    /// `rovpilot run --sitl --gcs tcpin:... --web 127.0.0.1:PORT [--log DIR/logs]`.
    fn start(dir: &Path, log: bool) -> InProcessDaemon {
        let port = free_port();
        let gcs = free_port();
        let mut web = WebConfig::default_loopback();
        web.addr = ([127, 0, 0, 1], port).into();
        web.explicit = true;
        let cfg = RunConfig {
            gcs: vec![format!("tcpin:127.0.0.1:{gcs}").parse().unwrap()],
            board: BoardSpec::Sitl(Box::default(), Pace::Times(1.0)),
            params_path: dir.join("p.parm"),
            log_dir: log.then(|| dir.join("logs")),
            log_policy: Default::default(),
            status_path: None,
            stats_interval: Duration::from_secs(3600),
            signing_key: None,
            web: Some(web),
        };
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .unwrap();
            rt.block_on(daemon::run(cfg, async {
                let _ = rx.await;
            }))
            .unwrap();
        });
        let ok = (0..500).any(|_| {
            std::thread::sleep(Duration::from_millis(20));
            TcpStream::connect(("127.0.0.1", port)).is_ok()
        });
        assert!(ok, "the web server does not listen on {port}");
        InProcessDaemon {
            stop: Some(tx),
            thread: Some(thread),
            port,
        }
    }

    /// One HTTP/1.0 request (the answer is the body until the server
    /// closes, never chunked): status, headers (lower case), body.
    fn get_raw(&self, path: &str) -> (u16, String, Vec<u8>) {
        let mut s = TcpStream::connect(("127.0.0.1", self.port)).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        write!(s, "GET {path} HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n").unwrap();
        let mut all = Vec::new();
        s.read_to_end(&mut all).unwrap();
        let split = all
            .windows(4)
            .position(|w| w == b"\r\n\r\n")
            .expect("a header");
        let head = String::from_utf8_lossy(&all[..split]).to_lowercase();
        let status = head
            .split_whitespace()
            .nth(1)
            .and_then(|c| c.parse().ok())
            .expect("a status");
        (status, head, all[split + 4..].to_vec())
    }

    fn get(&self, path: &str) -> (u16, String) {
        let (code, _, body) = self.get_raw(path);
        (code, String::from_utf8_lossy(&body).into_owned())
    }

    fn json(&self, path: &str) -> Value {
        let (code, body) = self.get(path);
        assert_eq!(code, 200, "{path}: {body}");
        serde_json::from_str(&body).unwrap_or_else(|e| panic!("{path}: {e}: {body}"))
    }
}

impl Drop for InProcessDaemon {
    fn drop(&mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rovpilot-web-page-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_page_its_tables_and_the_gains_analysis() {
    let d = InProcessDaemon::start(&temp_dir("page"), false);
    let (code, head, body) = d.get_raw("/");
    assert_eq!(code, 200);
    assert!(head.contains("content-type: text/html"), "{head}");
    let html = String::from_utf8(body).unwrap();
    assert!(html.contains(r#"src="/assets/app.js""#));
    for a in [
        "app.js",
        "mav.js",
        "live.js",
        "params.js",
        "gains.js",
        "logs.js",
        "chart.js",
    ] {
        let (code, head, _) = d.get_raw(&format!("/assets/{a}"));
        assert_eq!(code, 200, "{a}");
        assert!(
            head.contains("content-type: text/javascript"),
            "{a}: {head}"
        );
    }
    assert_eq!(d.get("/assets/style.css").0, 200);
    assert_eq!(d.get("/assets/nothing.js").0, 404);

    let p = d.json("/api/params");
    assert_eq!(p["count"], PARAMS.len());
    let names: Vec<&str> = p["params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, PARAMS.iter().map(|p| p.name).collect::<Vec<_>>());
    let m = d.json("/api/modes");
    let flown: Vec<&str> = m["modes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|x| x["flown"] == true)
        .map(|x| x["name"].as_str().unwrap())
        .collect();
    for mode in [
        "MANUAL",
        "STABILIZE",
        "ACRO",
        "ALT_HOLD",
        "GUIDED",
        "SURFACE",
    ] {
        assert!(flown.contains(&mode), "{mode} in {flown:?}");
    }
    assert!(!flown.contains(&"POSHOLD"));

    // The figures are those of the same simulation on the daemon's plant.
    let g = d.json("/api/gains?kp=300&ki=50");
    let cfg = PiConfig {
        kp: 300.0,
        ki: 50.0,
        imax_pwm: 200.0,
        limit_pwm: 400.0,
    };
    let plant = BoardConfig::default().plant;
    let want = simulate_step(&plant, &cfg, 0.5, 0.02, 30.0)
        .unwrap()
        .metrics();
    assert_eq!(g["metrics"]["tp_s"].as_f64(), Some(want.tp_s));
    assert_eq!(g["metrics"]["ts2_s"].as_f64(), Some(want.ts2_s));
    assert!(g["analysis"]["phase_margin_deg"].as_f64().unwrap() > 0.0);
    assert_eq!(
        g["series"]["t_s"].as_array().unwrap().len(),
        g["series"]["yaw_rad"].as_array().unwrap().len()
    );
    // Bad input: a 400 that says what is wrong.
    for (q, says) in [
        ("kp=abc&ki=70", "kp: expected a number"),
        ("kp=260", "ki is missing"),
        ("kp=-5&ki=70", "kp must be finite"),
        ("kp=260&ki=inf", "ki must be finite"),
        ("kp=260&ki=70&horizon=1e12", "horizon must be"),
        ("kp=%FF&ki=1", ""),
    ] {
        let (code, body) = d.get(&format!("/api/gains?{q}"));
        assert_eq!(code, 400, "{q}: {body}");
        assert!(body.contains(says), "{q}: {body}");
    }
    // Still serving.
    assert_eq!(d.get("/api/gains?kp=260&ki=70").0, 200);
}

#[test]
fn the_status_carries_rates_from_counter_deltas() {
    let d = InProcessDaemon::start(&temp_dir("status"), false);
    // The hub publishes once a second; rates need two publications.
    let mut rated = None;
    for _ in 0..60 {
        std::thread::sleep(Duration::from_millis(100));
        let s = d.json("/api/status");
        if s["interval_s"].is_number() {
            rated = Some(s);
            break;
        }
    }
    let s = rated.expect("no status with rates within 6 s");
    assert_eq!(s["mode"], "MANUAL");
    let dt = s["interval_s"].as_f64().unwrap();
    assert!((0.5..2.0).contains(&dt), "{dt}");
    let links = s["links"].as_array().unwrap();
    let board = links
        .iter()
        .find(|l| l["role"] == "board")
        .expect("the board's link");
    // The board sends its IMU at 50 Hz, and more.
    let fin = board["rate"]["frames_in"].as_f64().unwrap();
    assert!(fin > 40.0, "board frames in {fin}/s");
    assert!(board["loss_pct"].is_number());
}

#[test]
fn logs_are_listed_served_and_plotted_and_names_stay_in_the_folder() {
    let dir = temp_dir("logs");
    let d = InProcessDaemon::start(&dir, true);
    std::thread::sleep(Duration::from_millis(2500));
    let l = d.json("/api/logs");
    assert_eq!(l["dir"], dir.join("logs").display().to_string());
    let logs = l["logs"].as_array().unwrap();
    assert_eq!(logs.len(), 1, "{l}");
    let name = logs[0]["name"].as_str().unwrap().to_string();
    assert!(name.starts_with("rovpilot-") && name.ends_with(".tlog"));
    assert!(logs[0]["bytes"].as_u64().unwrap() > 0);
    assert!(logs[0]["duration_s"].as_f64().unwrap() > 0.5, "{l}");
    assert_eq!(logs[0]["current"], true, "the file being written: {l}");

    // The download is the file (the recording goes on: what came is a prefix).
    let (code, head, body) = d.get_raw(&format!("/api/logs/{name}"));
    assert_eq!(code, 200);
    assert!(head.contains("content-disposition: attachment"), "{head}");
    let file = std::fs::read(dir.join("logs").join(&name)).unwrap();
    assert!(!body.is_empty() && file.starts_with(&body));

    let s = d.json(&format!("/api/logs/{name}/series"));
    assert_eq!(s["system"], 1);
    let n = s["heading"]["t_s"].as_array().unwrap().len();
    assert!(n > 10, "{n} headings");
    assert_eq!(s["thrusters"]["source"], "RC_CHANNELS_OVERRIDE");
    assert_eq!(s["thrusters"]["series"]["port_pwm"][0], 1500.0);

    std::fs::write(dir.join("secret.tlog"), b"outside").unwrap();
    for (path, code) in [
        ("/api/logs/..%2Fetc%2Fpasswd", 400),
        ("/api/logs/..%2Fsecret.tlog", 400),
        ("/api/logs/..%2Fsecret.tlog/series", 400),
        ("/api/logs/..", 400),
        ("/api/logs/passwd", 400),
        ("/api/logs/nothing.tlog", 404),
        ("/api/logs/nothing.tlog/series", 404),
        // Not one path segment: no route (and nothing read).
        ("/api/logs/../../etc/passwd", 404),
        ("/api/logs/%2E%2E/secret.tlog", 404),
    ] {
        let (got, body) = d.get(path);
        assert_eq!(got, code, "{path}: {body}");
        assert!(!body.contains("outside"), "{path}");
    }
    assert_eq!(d.get(&format!("/api/logs/{name}/series")).0, 200);

    // A daemon that does not record says so.
    let quiet = InProcessDaemon::start(&temp_dir("nolog"), false);
    assert_eq!(quiet.json("/api/logs")["dir"], Value::Null);
    let (code, body) = quiet.get(&format!("/api/logs/{name}"));
    assert_eq!(code, 404);
    assert!(body.contains("not recording"), "{body}");
}

/// TIMESYNC through the page's socket while the telemetry streams on it:
/// the echo is not held behind it (without TCP_NODELAY it waited for the
/// client's delayed ACK: 40-50 ms a round trip on loopback).
#[test]
fn a_timesync_echo_is_not_held_behind_the_telemetry() {
    use futures_util::{SinkExt, StreamExt};
    use tokio_tungstenite::tungstenite::Message;
    let d = InProcessDaemon::start(&temp_dir("rtt"), false);
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let rtts_ms = rt.block_on(async {
        let url = format!("ws://127.0.0.1:{}/v1/ws/mavlink", d.port);
        let (mut ws, _) = tokio_tungstenite::connect_async(url).await.unwrap();
        let mut rtts_ms = Vec::new();
        for i in 0..12i64 {
            let ts1 = 1_000_000 + i;
            let frame = serde_json::json!({
                "header": {"system_id": 255, "component_id": 190, "sequence": i},
                "message": {"type": "TIMESYNC", "tc1": 0, "ts1": ts1,
                            "target_system": 1, "target_component": 1}});
            let t0 = std::time::Instant::now();
            ws.send(Message::text(frame.to_string())).await.unwrap();
            let until = tokio::time::Instant::now() + Duration::from_secs(3);
            while let Ok(Some(Ok(m))) = tokio::time::timeout_at(until, ws.next()).await {
                let Message::Text(t) = m else { continue };
                let Ok(v) = serde_json::from_str::<Value>(&t) else {
                    continue;
                };
                let m = &v["message"];
                if m["type"] == "TIMESYNC" && m["ts1"] == ts1 && m["tc1"] != 0 {
                    rtts_ms.push(t0.elapsed().as_secs_f64() * 1e3);
                    break;
                }
            }
            // Telemetry keeps flowing (and is read) between the requests.
            let pause = tokio::time::Instant::now() + Duration::from_millis(300);
            while tokio::time::timeout_at(pause, ws.next()).await.is_ok() {}
        }
        rtts_ms
    });
    assert_eq!(rtts_ms.len(), 12, "answered: {rtts_ms:?}");
    // Held ones took 40-50 ms, most of them; a busy machine may delay a few.
    let slow = rtts_ms.iter().filter(|&&ms| ms > 25.0).count();
    assert!(slow <= 3, "TIMESYNC round trips {rtts_ms:?} ms");
}
