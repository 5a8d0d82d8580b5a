//! Routing benchmark, rovpilot and MAVProxy side by side in one run.
//!
//! Each router gets the same stream on loopback UDP: a ground station sends
//! frames to the router's `udpin` port and a second one listens where the
//! router forwards them (`--gcs udpout:` for rovpilot, `--out udpout:` for
//! MAVProxy). Two measurements per router:
//! - throughput: the sender sends as fast as it can for a few seconds; the
//!   receiver counts the frames that come out per second;
//! - latency: 2,000 frames at 500 per second, each numbered, timed from send
//!   to receive; p50 and p99.
//!
//! Run with `cargo bench --bench router`. MAVProxy is taken from `.venv`
//! (scripts/setup-venv.sh) and skipped with a note when it is not there.

use std::net::UdpSocket;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use rovpilot::mav::{Encoder, Splitter};

const SENDER_SYS: u8 = 77;

struct Router {
    name: &'static str,
    child: Child,
    in_port: u16,
    out_sock: UdpSocket,
}

impl Drop for Router {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn start_rovpilot(dir: &std::path::Path) -> Router {
    let in_port = free_port();
    let out_sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let out_port = out_sock.local_addr().unwrap().port();
    let child = Command::new(env!("CARGO_BIN_EXE_rovpilot"))
        .args([
            "run",
            "--gcs",
            &format!("udpin:127.0.0.1:{in_port}"),
            "--gcs",
            &format!("udpout:127.0.0.1:{out_port}"),
            "--params",
            &dir.join("bench.parm").display().to_string(),
            "--log-level",
            "warn",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start rovpilot");
    Router {
        name: "rovpilot",
        child,
        in_port,
        out_sock,
    }
}

fn start_mavproxy(dir: &std::path::Path) -> Option<Router> {
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".venv/bin");
    let py = venv.join("python");
    let mp = venv.join("mavproxy.py");
    if !mp.exists() {
        eprintln!(
            "MAVProxy not found at {} (run scripts/setup-venv.sh); skipped",
            mp.display()
        );
        return None;
    }
    let in_port = free_port();
    let out_sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let out_port = out_sock.local_addr().unwrap().port();
    let child = Command::new(py)
        .arg(mp)
        .args([
            &format!("--master=udpin:127.0.0.1:{in_port}"),
            &format!("--out=udpout:127.0.0.1:{out_port}"),
            "--daemon",
            "--default-modules=",
            &format!("--state-basedir={}", dir.display()),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    Some(Router {
        name: "MAVProxy",
        child,
        in_port,
        out_sock,
    })
}

/// A numbered frame from the sending ground station.
fn probe(enc: &mut Encoder, n: u32) -> Vec<u8> {
    enc.encode(&MavMessage::NAMED_VALUE_INT(NAMED_VALUE_INT_DATA {
        time_boot_ms: n,
        name: "bench".into(),
        value: n as i32,
    }))
    .bytes()
    .to_vec()
}

/// Reads forwarded probes until `stop`; calls `seen` with each probe's number.
fn receive(sock: &UdpSocket, stop: &AtomicBool, mut seen: impl FnMut(u32)) {
    sock.set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let mut buf = [0u8; 65536];
    let mut split = Splitter::new();
    while !stop.load(Ordering::Relaxed) {
        if let Ok(n) = sock.recv(&mut buf) {
            split.push(&buf[..n], |f| {
                if f.sys_id() == SENDER_SYS && f.msg_id() == 252 {
                    let p = f.payload();
                    let mut b = [0u8; 4];
                    b[..p.len().min(4)].copy_from_slice(&p[..p.len().min(4)]);
                    seen(u32::from_le_bytes(b));
                }
            });
        }
    }
}

fn wait_ready(r: &Router, send: &UdpSocket, enc: &mut Encoder) -> bool {
    let stop = AtomicBool::new(false);
    let got = AtomicU64::new(0);
    let end = Instant::now() + Duration::from_secs(30);
    std::thread::scope(|s| {
        s.spawn(|| {
            receive(&r.out_sock, &stop, |_| {
                got.fetch_add(1, Ordering::Relaxed);
            })
        });
        while Instant::now() < end && got.load(Ordering::Relaxed) == 0 {
            let _ = send.send_to(&probe(enc, 0), ("127.0.0.1", r.in_port));
            std::thread::sleep(Duration::from_millis(100));
        }
        // Let the warm-up traffic drain.
        std::thread::sleep(Duration::from_millis(500));
        stop.store(true, Ordering::Relaxed);
    });
    got.load(Ordering::Relaxed) > 0
}

/// Frames forwarded per second while the sender sends flat out for `dur`.
fn throughput(r: &Router, send: &UdpSocket, enc: &mut Encoder, dur: Duration) -> (f64, f64) {
    let stop = AtomicBool::new(false);
    let got = AtomicU64::new(0);
    let mut sent = 0u64;
    let frame = probe(enc, 1);
    let t0 = Instant::now();
    std::thread::scope(|s| {
        s.spawn(|| {
            receive(&r.out_sock, &stop, |_| {
                got.fetch_add(1, Ordering::Relaxed);
            })
        });
        while t0.elapsed() < dur {
            for _ in 0..64 {
                if send.send_to(&frame, ("127.0.0.1", r.in_port)).is_ok() {
                    sent += 1;
                }
            }
        }
        std::thread::sleep(Duration::from_millis(300));
        stop.store(true, Ordering::Relaxed);
    });
    let secs = dur.as_secs_f64();
    (
        got.load(Ordering::Relaxed) as f64 / secs,
        sent as f64 / secs,
    )
}

/// Send-to-receive latency of `n` numbered frames sent at `rate_hz`.
fn latency(
    r: &Router,
    send: &UdpSocket,
    enc: &mut Encoder,
    n: u32,
    rate_hz: f64,
) -> Option<(f64, f64, usize)> {
    let stop = AtomicBool::new(false);
    let sent_at: Vec<AtomicU64> = (0..n).map(|_| AtomicU64::new(0)).collect();
    let lat = std::sync::Mutex::new(Vec::with_capacity(n as usize));
    let origin = Instant::now();
    let frames: Vec<Vec<u8>> = (0..n).map(|i| probe(enc, 1000 + i)).collect();
    std::thread::scope(|s| {
        s.spawn(|| {
            receive(&r.out_sock, &stop, |k| {
                let now = origin.elapsed().as_nanos() as u64;
                if let Some(i) = k.checked_sub(1000).filter(|i| *i < n) {
                    let t = sent_at[i as usize].load(Ordering::Relaxed);
                    if t > 0 {
                        if let Ok(mut l) = lat.lock() {
                            l.push((now - t) as f64 / 1000.0);
                        }
                    }
                }
            })
        });
        let period = Duration::from_secs_f64(1.0 / rate_hz);
        let mut next = Instant::now();
        for (i, f) in frames.iter().enumerate() {
            // Sleep, not spin: on two cores a spinning sender would take
            // the CPU the router and the receiver need.
            if let Some(wait) = next.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
            sent_at[i].store(origin.elapsed().as_nanos() as u64, Ordering::Relaxed);
            let _ = send.send_to(f, ("127.0.0.1", r.in_port));
            next += period;
        }
        std::thread::sleep(Duration::from_millis(500));
        stop.store(true, Ordering::Relaxed);
    });
    let mut l = lat.into_inner().ok()?;
    if l.is_empty() {
        return None;
    }
    l.sort_by(|a, b| a.total_cmp(b));
    let pct = |p: f64| l[((l.len() as f64 - 1.0) * p).round() as usize];
    Some((pct(0.50), pct(0.99), l.len()))
}

fn main() {
    let dir = std::env::temp_dir().join(format!("rovpilot-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let send = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut enc = Encoder::new(SENDER_SYS, 190);
    let mut rows = Vec::new();
    let routers: Vec<Box<dyn Fn() -> Option<Router>>> = vec![
        Box::new(|| Some(start_rovpilot(&dir))),
        Box::new(|| start_mavproxy(&dir)),
    ];
    for start in routers {
        let Some(r) = start() else { continue };
        if !wait_ready(&r, &send, &mut enc) {
            eprintln!("{}: never forwarded a frame; skipped", r.name);
            continue;
        }
        let (fps, offered) = throughput(&r, &send, &mut enc, Duration::from_secs(3));
        // Let the flood drain before timing single frames.
        std::thread::sleep(Duration::from_secs(1));
        let lat = latency(&r, &send, &mut enc, 2000, 500.0);
        rows.push((r.name, fps, offered, lat));
    }
    println!();
    println!("| router | forwarded frames/s | offered frames/s | p50 latency (µs) | p99 latency (µs) | probes back |");
    println!("| --- | ---: | ---: | ---: | ---: | ---: |");
    for (name, fps, offered, lat) in &rows {
        match lat {
            Some((p50, p99, k)) => {
                println!("| {name} | {fps:.0} | {offered:.0} | {p50:.0} | {p99:.0} | {k}/2000 |")
            }
            None => println!("| {name} | {fps:.0} | {offered:.0} | - | - | 0/2000 |"),
        }
    }
    if rows.len() == 2 {
        let (a, b) = (&rows[0], &rows[1]);
        println!();
        println!(
            "throughput ratio rovpilot/MAVProxy: {:.1}x",
            a.1 / b.1.max(1.0)
        );
        if let (Some(la), Some(lb)) = (a.3, b.3) {
            println!("p99 latency ratio MAVProxy/rovpilot: {:.1}x", lb.1 / la.1);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
