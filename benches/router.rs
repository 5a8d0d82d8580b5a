//! Routing benchmark: a rate sweep through rovpilot and MAVProxy in one run.
//!
//! Each router gets the same stream on loopback UDP: a paced ground station
//! sends numbered broadcast frames (NAMED_VALUE_INT: its sequence number and
//! its send time) to the router's `udpin` port, and a second ground station
//! receives them where the router forwards them (`--gcs udpout:` for
//! rovpilot, `--out udpout:` for MAVProxy). For each offered rate (20k, 50k,
//! 100k, 150k, 200k, 300k frames/s, 2 s each; 3 runs unless
//! `ROUTER_BENCH_RUNS` says otherwise, the routers and rates interleaved) it
//! reports:
//! - delivered: distinct sequence numbers received / frames sent;
//! - p50 and p99 latency, send to receive, over every frame received;
//! - the router process's CPU: on-CPU time of all its threads over the run
//!   (/proc/PID/task/*/schedstat, in nanoseconds), its system part (from
//!   /proc/PID/stat, in 10 ms ticks), and the CPU time per frame delivered;
//! - datagrams the kernel dropped on the router's receive socket
//!   (/proc/net/udp), to tell the router's losses from the receiver's.
//!
//! Routers: rovpilot; rovpilot with five stale peers on its `udpin` endpoint
//! (five ground stations that sent a frame and closed their socket, made
//! anew before each run, as five restarted stations leave behind); rovpilot
//! with five deaf peers (they sent a frame and never read again, their
//! sockets open: no ICMP comes back, so only `peer_timeout` would end them);
//! MAVProxy
//! (only at 20k and 50k: it forwards a few thousand frames per second, so
//! higher rates only measure its backlog). Sender and receiver batch their
//! own system calls (sendmmsg, recvmmsg) so that the two cores go to the
//! router.
//!
//! mavlink-router (C++) joins when `$MAVLINK_ROUTERD` names its binary,
//! mavlink-server (Rust, Blue Robotics) when `$MAVLINK_SERVER` names its.
//!
//! `cargo bench --bench router`; MAVProxy is `$MAVPROXY` (the path of
//! mavproxy.py, run by the `python` beside it) or `.venv/bin/mavproxy.py`,
//! skipped with a note when absent. `ROUTER_BENCH_RUNS=1` for a quick look;
//! `ROUTER_BENCH_RATES=50000,100000` and `ROUTER_BENCH_ONLY=rovpilot,mavlink-router`
//! (of rovpilot, stale, deaf, mavproxy, mavlink-router, mavlink-server)
//! narrow the sweep, e.g. to attach a profiler to one router;
//! `ROUTER_BENCH_WRAPPER="valgrind --tool=callgrind"` runs rovpilot under a
//! profiler (each router is stopped with SIGTERM, so the profiler writes
//! its report).

use std::io::{IoSlice, IoSliceMut};
use std::net::UdpSocket;
use std::os::fd::AsRawFd;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use nix::sys::signal::{kill, Signal};
use nix::sys::socket::{
    recvmmsg, sendmmsg, setsockopt, sockopt, MsgFlags, MultiHeaders, SockaddrStorage,
};
use nix::unistd::Pid;
use rovpilot::mav::{Encoder, Splitter};

const SENDER_SYS: u8 = 77;
const RATES_HZ: [u32; 6] = [20_000, 50_000, 100_000, 150_000, 200_000, 300_000];
const MAVPROXY_MAX_RATE_HZ: u32 = 50_000;
const RUN: Duration = Duration::from_secs(2);
const STALE_PEERS: usize = 5;
/// Linux's USER_HZ, the unit of /proc/PID/stat's times.
const CLOCK_TICKS_PER_S: f64 = 100.0;

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Rovpilot,
    RovpilotStale,
    RovpilotDeaf,
    MavProxy,
    MavlinkRouter,
    MavlinkServer,
}

impl Kind {
    /// Its name in `ROUTER_BENCH_ONLY`.
    fn key(self) -> &'static str {
        match self {
            Kind::Rovpilot => "rovpilot",
            Kind::RovpilotStale => "stale",
            Kind::RovpilotDeaf => "deaf",
            Kind::MavProxy => "mavproxy",
            Kind::MavlinkRouter => "mavlink-router",
            Kind::MavlinkServer => "mavlink-server",
        }
    }

    fn name(self) -> &'static str {
        match self {
            Kind::Rovpilot => "rovpilot",
            Kind::RovpilotStale => "rovpilot, 5 stale peers",
            Kind::RovpilotDeaf => "rovpilot, 5 deaf peers",
            Kind::MavProxy => "MAVProxy",
            Kind::MavlinkRouter => "mavlink-router",
            Kind::MavlinkServer => "mavlink-server",
        }
    }
}

struct Router {
    kind: Kind,
    child: Child,
    in_port: u16,
    /// The receiving ground station's socket.
    out_sock: UdpSocket,
}

impl Drop for Router {
    /// SIGTERM (so that a profiler wrapping the router writes its report),
    /// then SIGKILL after 5 s.
    fn drop(&mut self) {
        let pid = Pid::from_raw(self.child.id() as i32);
        let _ = kill(pid, Signal::SIGCONT);
        let _ = kill(pid, Signal::SIGTERM);
        let end = Instant::now() + Duration::from_secs(5);
        while Instant::now() < end {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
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

fn receiver() -> UdpSocket {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    let _ = setsockopt(&s, sockopt::RcvBuf, &(8 << 20));
    s.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
    s
}

fn start_rovpilot(dir: &std::path::Path, kind: Kind) -> Router {
    let in_port = free_port();
    let out_sock = receiver();
    let out_port = out_sock.local_addr().unwrap().port();
    // `ROUTER_BENCH_WRAPPER="valgrind --tool=callgrind"` runs rovpilot
    // under a profiler (with a low `ROUTER_BENCH_RATES`).
    let wrapper = std::env::var("ROUTER_BENCH_WRAPPER").unwrap_or_default();
    let mut words = wrapper.split_whitespace();
    let mut cmd = match words.next() {
        Some(w) => {
            let mut c = Command::new(w);
            c.args(words).arg(env!("CARGO_BIN_EXE_rovpilot"));
            c
        }
        None => Command::new(env!("CARGO_BIN_EXE_rovpilot")),
    };
    let child = cmd
        .args([
            "run",
            "--gcs",
            &format!("udpin:127.0.0.1:{in_port}"),
            "--gcs",
            &format!("udpout:127.0.0.1:{out_port}"),
            "--params",
            &dir.join(format!("bench-{in_port}.parm"))
                .display()
                .to_string(),
            "--log-level",
            "warn",
            "--no-config",
            "--log",
            "off",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start rovpilot");
    Router {
        kind,
        child,
        in_port,
        out_sock,
    }
}

fn start_mavproxy(dir: &std::path::Path) -> Option<Router> {
    let mp = std::env::var_os("MAVPROXY")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/mavproxy.py"));
    let py = mp.with_file_name("python");
    if !mp.exists() || !py.exists() {
        eprintln!(
            "MAVProxy not found at {} (set MAVPROXY or run scripts/setup-venv.sh); skipped",
            mp.display()
        );
        return None;
    }
    let in_port = free_port();
    let out_sock = receiver();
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
        kind: Kind::MavProxy,
        child,
        in_port,
        out_sock,
    })
}

/// A router built outside this repository, from the binary `$var` names:
/// started with `args(in_port, out_port)`, its output quiet.
fn start_external(
    kind: Kind,
    var: &str,
    args: impl FnOnce(u16, u16) -> Option<Vec<String>>,
) -> Option<Router> {
    let bin = PathBuf::from(std::env::var_os(var)?);
    let in_port = free_port();
    let out_sock = receiver();
    let out_port = out_sock.local_addr().unwrap().port();
    let child = Command::new(bin)
        .args(args(in_port, out_port)?)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    Some(Router {
        kind,
        child,
        in_port,
        out_sock,
    })
}

/// mavlink-router (C++), when `$MAVLINK_ROUTERD` names its binary (built
/// from its sources outside this repository): server mode on the input
/// port, a normal-mode endpoint towards the receiver, no TCP listener.
fn start_mavlink_router() -> Option<Router> {
    start_external(
        Kind::MavlinkRouter,
        "MAVLINK_ROUTERD",
        |in_port, out_port| {
            Some(vec![
                format!("127.0.0.1:{in_port}"),
                "-e".into(),
                format!("127.0.0.1:{out_port}"),
                "-t".into(),
                "0".into(),
            ])
        },
    )
}

/// mavlink-server (Blue Robotics, Rust), when `$MAVLINK_SERVER` names its
/// binary (built from its sources outside this repository): a UDP server
/// on the input port, a UDP client towards the receiver, its web server on
/// a free loopback port (it cannot be turned off) and its own heartbeat
/// all but silenced (0 stops its heartbeat task with a division by zero).
fn start_mavlink_server(dir: &std::path::Path) -> Option<Router> {
    start_external(
        Kind::MavlinkServer,
        "MAVLINK_SERVER",
        |in_port, out_port| {
            let web_port = std::net::TcpListener::bind("127.0.0.1:0")
                .ok()?
                .local_addr()
                .ok()?
                .port();
            let logs = dir.join(format!("mavlink-server-{in_port}"));
            Some(vec![
                format!("udpin:127.0.0.1:{in_port}"),
                format!("udpout:127.0.0.1:{out_port}"),
                "--web-server".into(),
                format!("127.0.0.1:{web_port}"),
                "--log-path".into(),
                logs.display().to_string(),
                "--mavlink-heartbeat-frequency".into(),
                "0.001".into(),
            ])
        },
    )
}

/// A numbered frame: its sequence number and its send time (µs).
fn probe(enc: &mut Encoder, n: u32, sent_us: u32) -> Vec<u8> {
    enc.encode(&MavMessage::NAMED_VALUE_INT(NAMED_VALUE_INT_DATA {
        time_boot_ms: sent_us,
        name: "bench".into(),
        value: n as i32,
    }))
    .bytes()
    .to_vec()
}

/// On-CPU time of all of a process's threads so far, in seconds, from
/// /proc/PID/task/*/schedstat (nanoseconds, unlike /proc/PID/stat's 10 ms
/// ticks).
fn cpu_total_s(pid: u32) -> f64 {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return 0.0;
    };
    tasks
        .flatten()
        .filter_map(|t| std::fs::read_to_string(t.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .sum::<f64>()
        / 1e9
}

/// CPU time of a process so far, in seconds: (user, system), in 10 ms ticks.
fn cpu_s(pid: u32) -> (f64, f64) {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    // Fields after the command name, which is in parentheses.
    let rest = s.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let t = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // utime and stime are fields 14 and 15; `rest` starts at field 3.
    (t(11) / CLOCK_TICKS_PER_S, t(12) / CLOCK_TICKS_PER_S)
}

/// Datagrams the kernel dropped so far on the loopback UDP socket bound to `port`.
fn kernel_drops(port: u16) -> u64 {
    let s = std::fs::read_to_string("/proc/net/udp").unwrap_or_default();
    s.lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            let local = f.get(1)?;
            let p = u16::from_str_radix(local.rsplit_once(':')?.1, 16).ok()?;
            (p == port).then(|| f.last()?.parse::<u64>().ok())?
        })
        .sum()
}

/// What the receiving station saw of one run.
#[derive(Default)]
struct Seen {
    distinct: u64,
    lat_us: Vec<f64>,
}

/// Receives until `stop`: marks each probe's number, times it.
fn receive(sock: &UdpSocket, stop: &AtomicBool, origin: Instant, max_n: u32) -> Seen {
    let mut got = vec![false; max_n as usize];
    let mut seen = Seen::default();
    const SLOTS: usize = 64;
    const SLOT_BYTES: usize = 2048;
    let mut bufs = vec![0u8; SLOTS * SLOT_BYTES];
    let mut lens = Vec::with_capacity(SLOTS);
    let mut split = Splitter::new();
    while !stop.load(Ordering::Relaxed) {
        lens.clear();
        {
            let mut hdrs = MultiHeaders::<()>::preallocate(SLOTS, None);
            let mut iovs: Vec<[IoSliceMut<'_>; 1]> = bufs
                .chunks_mut(SLOT_BYTES)
                .map(|c| [IoSliceMut::new(c)])
                .collect();
            // Blocks for the first (up to the socket's 20 ms timeout), then
            // takes what else is there.
            match recvmmsg(
                sock.as_raw_fd(),
                &mut hdrs,
                iovs.iter_mut(),
                MsgFlags::MSG_WAITFORONE,
                None,
            ) {
                Ok(res) => lens.extend(res.map(|m| m.bytes)),
                Err(_) => continue,
            }
        }
        let now_us = origin.elapsed().as_micros() as f64;
        for (i, &n) in lens.iter().enumerate() {
            let d = &bufs[i * SLOT_BYTES..i * SLOT_BYTES + n.min(SLOT_BYTES)];
            split.push(d, |f| {
                if f.sys_id() != SENDER_SYS || f.msg_id() != 252 {
                    return;
                }
                let mut p = [0u8; 18];
                let k = f.payload().len().min(18);
                p[..k].copy_from_slice(&f.payload()[..k]);
                let sent_us = u32::from_le_bytes([p[0], p[1], p[2], p[3]]) as f64;
                let n = i32::from_le_bytes([p[4], p[5], p[6], p[7]]);
                if let Some(slot) = usize::try_from(n).ok().and_then(|n| got.get_mut(n)) {
                    if !*slot {
                        *slot = true;
                        seen.distinct += 1;
                        seen.lat_us.push(now_us - sent_us);
                    }
                }
            });
        }
    }
    seen
}

/// Sends `frames` (already encoded) in one sendmmsg on a connected socket.
fn send_batch(sock: &UdpSocket, frames: &[Vec<u8>]) {
    let slices: Vec<[IoSlice<'_>; 1]> = frames.iter().map(|f| [IoSlice::new(f)]).collect();
    let addrs: Vec<Option<SockaddrStorage>> = vec![None; frames.len()];
    let mut done = 0;
    while done < frames.len() {
        let mut hdrs = MultiHeaders::<SockaddrStorage>::preallocate(frames.len() - done, None);
        match sendmmsg(
            sock.as_raw_fd(),
            &mut hdrs,
            slices[done..].iter(),
            &addrs[done..],
            [],
            MsgFlags::empty(),
        ) {
            Ok(r) => done += r.count().max(1),
            Err(_) => done += 1,
        }
    }
}

struct Point {
    delivered_pct: f64,
    p50_us: f64,
    p99_us: f64,
    cpu_pct: f64,
    /// The system (kernel) part of `cpu_pct`.
    sys_pct: f64,
    /// CPU time per frame delivered.
    cpu_us_per_frame: f64,
    router_drops: u64,
    receiver_drops: u64,
}

/// One run at `rate_hz`: paced sender, counting receiver, CPU of the router.
fn run_at(r: &Router, rate_hz: u32) -> Point {
    // Stale: five stations that spoke once and closed their sockets. Deaf:
    // five that spoke once and never read again, their sockets still open
    // (as a station gone from a network that sends no ICMP back).
    let mut deaf = Vec::new();
    if matches!(r.kind, Kind::RovpilotStale | Kind::RovpilotDeaf) {
        let mut enc = Encoder::new(200, 190);
        for _ in 0..STALE_PEERS {
            let s = UdpSocket::bind("127.0.0.1:0").unwrap();
            let hb = enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
            let _ = s.send_to(hb.bytes(), ("127.0.0.1", r.in_port));
            if r.kind == Kind::RovpilotDeaf {
                deaf.push(s);
            }
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let send = UdpSocket::bind("127.0.0.1:0").unwrap();
    send.connect(("127.0.0.1", r.in_port)).unwrap();
    let total = (rate_hz as f64 * RUN.as_secs_f64()) as u32;
    let stop = AtomicBool::new(false);
    let origin = Instant::now();
    let pid = r.child.id();
    let drops0 = kernel_drops(r.in_port);
    let out_port = r.out_sock.local_addr().unwrap().port();
    let rx_drops0 = kernel_drops(out_port);
    let cpu0 = (cpu_total_s(pid), cpu_s(pid));
    let mut enc = Encoder::new(SENDER_SYS, 190);
    let (seen, wall_s, cpu1) = std::thread::scope(|s| {
        let rx = s.spawn(|| receive(&r.out_sock, &stop, origin, total));
        let t0 = Instant::now();
        let mut sent = 0u32;
        let mut batch = Vec::with_capacity(1024);
        while sent < total {
            let due = ((t0.elapsed().as_secs_f64() * rate_hz as f64) as u32).min(total);
            while sent < due {
                let chunk = (due - sent).min(512);
                batch.clear();
                let now_us = origin.elapsed().as_micros() as u32;
                batch.extend((sent..sent + chunk).map(|n| probe(&mut enc, n, now_us)));
                send_batch(&send, &batch);
                sent += chunk;
            }
            // Sleep, not spin: the cores are for the router.
            std::thread::sleep(Duration::from_micros(100));
        }
        let wall_s = t0.elapsed().as_secs_f64();
        let cpu1 = (cpu_total_s(pid), cpu_s(pid));
        std::thread::sleep(Duration::from_millis(300));
        stop.store(true, Ordering::Relaxed);
        (rx.join().unwrap(), wall_s, cpu1)
    });
    let mut lat = seen.lat_us;
    lat.sort_by(|a, b| a.total_cmp(b));
    let pct = |p: f64| {
        if lat.is_empty() {
            f64::NAN
        } else {
            lat[((lat.len() as f64 - 1.0) * p).round() as usize]
        }
    };
    drop(deaf);
    Point {
        delivered_pct: 100.0 * seen.distinct as f64 / total as f64,
        p50_us: pct(0.5),
        p99_us: pct(0.99),
        cpu_pct: 100.0 * (cpu1.0 - cpu0.0) / wall_s,
        sys_pct: 100.0 * ((cpu1.1).1 - (cpu0.1).1) / wall_s,
        cpu_us_per_frame: 1e6 * (cpu1.0 - cpu0.0) / seen.distinct.max(1) as f64,
        router_drops: kernel_drops(r.in_port).saturating_sub(drops0),
        receiver_drops: kernel_drops(out_port).saturating_sub(rx_drops0),
    }
}

fn wait_ready(r: &Router) -> bool {
    let send = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut enc = Encoder::new(SENDER_SYS, 190);
    let end = Instant::now() + Duration::from_secs(30);
    let mut buf = vec![0u8; 65536];
    let mut split = Splitter::new();
    let mut ready = false;
    while Instant::now() < end && !ready {
        let _ = send.send_to(&probe(&mut enc, 0, 0), ("127.0.0.1", r.in_port));
        for _ in 0..5 {
            if let Ok(n) = r.out_sock.recv(&mut buf) {
                split.push(&buf[..n], |f| ready |= f.sys_id() == SENDER_SYS);
            }
        }
    }
    // Let the warm-up traffic drain.
    let drain = Instant::now();
    while drain.elapsed() < Duration::from_millis(300) {
        let _ = r.out_sock.recv(&mut buf);
    }
    ready
}

fn pause_others(routers: &[Router], running: &Router, sig: Signal) {
    for o in routers.iter().filter(|o| o.kind != running.kind) {
        let _ = kill(Pid::from_raw(o.child.id() as i32), sig);
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let dir = std::env::temp_dir().join(format!("rovpilot-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let runs: usize = std::env::var("ROUTER_BENCH_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    let rates: Vec<u32> = match std::env::var("ROUTER_BENCH_RATES") {
        Ok(v) => v
            .split(',')
            .map(|r| {
                r.trim()
                    .parse()
                    .expect("ROUTER_BENCH_RATES: frames/s, comma-separated")
            })
            .collect(),
        Err(_) => RATES_HZ.to_vec(),
    };
    let only: Option<Vec<String>> = std::env::var("ROUTER_BENCH_ONLY")
        .ok()
        .map(|v| v.split(',').map(|n| n.trim().to_string()).collect());
    let wanted = |k: Kind| only.as_ref().is_none_or(|o| o.iter().any(|n| n == k.key()));
    let mut routers = Vec::new();
    for kind in [Kind::Rovpilot, Kind::RovpilotStale, Kind::RovpilotDeaf] {
        if wanted(kind) {
            routers.push(start_rovpilot(&dir, kind));
        }
    }
    if wanted(Kind::MavProxy) {
        routers.extend(start_mavproxy(&dir));
    }
    if wanted(Kind::MavlinkRouter) {
        routers.extend(start_mavlink_router());
    }
    if wanted(Kind::MavlinkServer) {
        routers.extend(start_mavlink_server(&dir));
    }
    routers.retain(|r| {
        let ok = wait_ready(r);
        if !ok {
            eprintln!("{}: never forwarded a frame; skipped", r.kind.name());
        }
        ok
    });
    // (router, rate) -> one point per run.
    let mut points: Vec<(Kind, u32, Vec<Point>)> = Vec::new();
    for run in 0..runs {
        for &rate in &rates {
            for r in &routers {
                if r.kind == Kind::MavProxy && rate > MAVPROXY_MAX_RATE_HZ {
                    continue;
                }
                // The other routers are stopped (SIGSTOP) meanwhile, so
                // that their idle loops take nothing from this one.
                pause_others(&routers, r, Signal::SIGSTOP);
                std::thread::sleep(Duration::from_millis(200));
                let p = run_at(r, rate);
                pause_others(&routers, r, Signal::SIGCONT);
                eprintln!(
                    "run {} {:>24} {rate:>6}/s: {:7.3} % p50 {:6.0} µs p99 {:7.0} µs CPU {:5.1} % (system {:4.1} %) {:5.2} µs/frame kernel drops at router {} at receiver {}",
                    run + 1,
                    r.kind.name(),
                    p.delivered_pct,
                    p.p50_us,
                    p.p99_us,
                    p.cpu_pct,
                    p.sys_pct,
                    p.cpu_us_per_frame,
                    p.router_drops,
                    p.receiver_drops
                );
                match points
                    .iter_mut()
                    .find(|(k, q, _)| *k == r.kind && *q == rate)
                {
                    Some((_, _, v)) => v.push(p),
                    None => points.push((r.kind, rate, vec![p])),
                }
                std::thread::sleep(Duration::from_millis(200));
            }
        }
    }
    println!();
    println!("| router | offered frames/s | delivered % (each run) | p50 µs (median) | p99 µs (each run) | CPU % (median) | CPU µs per delivered frame (median) | kernel drops at router / receiver (sum) |");
    println!("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    points.sort_by_key(|(k, rate, _)| (*k as u8, *rate));
    for (kind, rate, ps) in &points {
        let each = |f: &dyn Fn(&Point) -> String| ps.iter().map(f).collect::<Vec<_>>().join(" / ");
        let med = |f: &dyn Fn(&Point) -> f64| median(&mut ps.iter().map(f).collect::<Vec<_>>());
        println!(
            "| {} | {rate} | {} | {:.0} | {} | {:.1} | {:.2} | {} / {} |",
            kind.name(),
            each(&|p| format!("{:.2}", p.delivered_pct)),
            med(&|p| p.p50_us),
            each(&|p| format!("{:.0}", p.p99_us)),
            med(&|p| p.cpu_pct),
            med(&|p| p.cpu_us_per_frame),
            ps.iter().map(|p| p.router_drops).sum::<u64>(),
            ps.iter().map(|p| p.receiver_drops).sum::<u64>()
        );
    }
    println!();
    for kind in [Kind::Rovpilot, Kind::RovpilotStale, Kind::RovpilotDeaf] {
        let Some((_, _, ps)) = points.iter().find(|(k, r, _)| *k == kind && *r == 200_000) else {
            continue;
        };
        let ok = ps.iter().filter(|p| p.delivered_pct >= 99.9).count();
        let p99_ok = points
            .iter()
            .filter(|(k, r, _)| *k == kind && *r <= 100_000)
            .all(|(_, _, ps)| ps.iter().all(|p| p.p99_us < 1000.0));
        println!(
            "{}: >= 99.9 % delivered at 200,000/s in {ok} of {} runs; p99 < 1 ms in every run up to 100,000/s: {}",
            kind.name(),
            ps.len(),
            if p99_ok { "yes" } else { "no" }
        );
    }
    drop(routers);
    let _ = std::fs::remove_dir_all(&dir);
}
