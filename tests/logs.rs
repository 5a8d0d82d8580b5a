//! Log download over MAVLink against the real daemon: `rovpilot run --sitl
//! --log DIR` with `.tlog`s already in DIR, a UDP client speaking the LOG_*
//! protocol as MAVProxy and MAVSDK do. The listing is oldest first with the
//! file being written last; downloads are byte for byte, the current file's
//! a prefix of it made of whole records; bad requests get an answer; a
//! second station is told a download is in progress; LOG_REQUEST_END stops
//! one; LOG_ERASE keeps the current file. With the board on a pty played in
//! real time, heading hold and the telemetry a client sees are measured
//! with and without a download in one run.

mod common;

use std::io::{Read, Write};
use std::os::fd::{AsFd, AsRawFd};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use common::{free_udp_port, temp_dir, Daemon};
use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;
use nix::fcntl::{fcntl, FcntlArg, OFlag};
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use rovpilot::gcs_client::{gcs_heartbeat, Client};
use rovpilot::mav::{Frame, Splitter};
use rovpilot::sitl::board::{BoardConfig, SitlBoard};
use rovpilot::sitl::pty::{open_pty, Pty};

/// The tests of this file one at a time: the measurement must not share
/// the machine's two cores with another daemon's download.
static SERIAL: Mutex<()> = Mutex::new(());

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// Bytes that are not all alike, so a misplaced chunk shows.
fn pattern(n: usize, seed: u32) -> Vec<u8> {
    let mut x = seed.wrapping_mul(2_654_435_761) | 1;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            x as u8
        })
        .collect()
}

/// `rovpilot run --sitl` with one ground-station endpoint, `udpin:` on the
/// first port returned and `tcpin:` on the second, writing
/// `DIR/status.json`, recording to `DIR/logs` if `log`.
fn start(dir: &Path, log: bool) -> (Daemon, u16, u16) {
    let (udp, tcp_port) = (free_udp_port(), common::free_tcp_port());
    let gcs = format!("udpin:127.0.0.1:{udp}");
    let tcp = format!("tcpin:127.0.0.1:{tcp_port}");
    let mut args = vec![
        "--log-level",
        "warn",
        "run",
        "--sitl",
        "--gcs",
        &gcs,
        "--gcs",
        &tcp,
        "--params",
        "p.parm",
        "--status",
        "status.json",
    ];
    args.extend(["--log", if log { "logs" } else { "off" }]);
    (Daemon::start(&args, dir), udp, tcp_port)
}

fn client(udp: u16) -> Client {
    let mut c = Client::open(&format!("udpout:127.0.0.1:{udp}")).unwrap();
    assert!(
        (0..20).any(|_| c.wait_vehicle(Duration::from_millis(500)).is_ok()),
        "no vehicle"
    );
    c
}

fn list_request() -> MavMessage {
    MavMessage::LOG_REQUEST_LIST(LOG_REQUEST_LIST_DATA {
        start: 0,
        end: 0xFFFF,
        target_system: 1,
        target_component: 1,
    })
}

fn data_request(id: u16, ofs: u32, count: u32) -> MavMessage {
    MavMessage::LOG_REQUEST_DATA(LOG_REQUEST_DATA_DATA {
        ofs,
        count,
        id,
        target_system: 1,
        target_component: 1,
    })
}

/// LOG_REQUEST_LIST, and the entries until num_logs of them came.
fn list(c: &mut Client) -> Vec<LOG_ENTRY_DATA> {
    c.drain();
    c.send(&list_request()).unwrap();
    let mut got: Vec<LOG_ENTRY_DATA> = Vec::new();
    c.wait(Duration::from_secs(5), |f| {
        if let Ok(MavMessage::LOG_ENTRY(e)) = f.decode() {
            got.push(e);
        }
        got.last()
            .is_some_and(|e| got.len() >= (e.num_logs as usize).max(1))
    })
    .unwrap();
    got
}

/// LOG_DATA for log `id` until the transfer of `[ofs, ofs + count)` of a
/// log of `size` bytes is over (a short chunk, or every byte there).
fn download(c: &mut Client, id: u16, ofs: u32, count: u32, size: u32) -> (Vec<u8>, Duration) {
    c.drain();
    let t0 = Instant::now();
    c.send(&data_request(id, ofs, count)).unwrap();
    let want = size.saturating_sub(ofs).min(count) as usize;
    let mut bytes = vec![0u8; want];
    let mut have = 0;
    c.wait(Duration::from_secs(30), |f| {
        let Ok(MavMessage::LOG_DATA(d)) = f.decode() else {
            return false;
        };
        assert_eq!(d.id, id);
        let at = (d.ofs - ofs) as usize;
        bytes[at..at + d.count as usize].copy_from_slice(&d.data[..d.count as usize]);
        have += d.count as usize;
        d.count < 90 || have >= want
    })
    .unwrap();
    (bytes[..have].to_vec(), t0.elapsed())
}

fn statustexts(frames: &[Frame]) -> Vec<String> {
    frames
        .iter()
        .filter_map(|f| match f.decode() {
            Ok(MavMessage::STATUSTEXT(t)) if f.comp_id() == 1 => {
                Some(t.text.to_str().unwrap_or("?").to_string())
            }
            _ => None,
        })
        .collect()
}

/// Every frame heard for `dur`.
fn hear(c: &mut Client, dur: Duration) -> Vec<Frame> {
    let mut all = Vec::new();
    c.wait(dur, |f| {
        all.push(f.clone());
        false
    })
    .unwrap();
    all
}

fn current_log(logs: &Path, premade: &[&str]) -> PathBuf {
    std::fs::read_dir(logs)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            let n = p.file_name().unwrap().to_str().unwrap();
            n.ends_with(".tlog") && !premade.contains(&n)
        })
        .expect("the daemon's own .tlog")
}

#[test]
fn logs_are_listed_downloaded_and_erased_over_udp() {
    let _one = one_at_a_time();
    let dir = temp_dir("logs-premade");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    let premade = ["flight.tlog", "rovpilot-20240101-120000.tlog"];
    // 9,000 bytes, a multiple of 90, from another tool (its time is its
    // mtime, 2023-06-01); 100,003 bytes named as the daemon names its own.
    let flight = pattern(9_000, 1);
    let older = pattern(100_003, 2);
    std::fs::write(logs.join(premade[0]), &flight).unwrap();
    std::fs::File::options()
        .write(true)
        .open(logs.join(premade[0]))
        .unwrap()
        .set_modified(UNIX_EPOCH + Duration::from_secs(1_685_577_600))
        .unwrap();
    std::fs::write(logs.join(premade[1]), &older).unwrap();
    let (mut d, udp, _) = start(&dir, true);
    let mut c = client(udp);
    let e = list(&mut c);
    assert_eq!(e.len(), 3, "{e:?}");
    assert_eq!(e.iter().map(|e| e.id).collect::<Vec<_>>(), [1, 2, 3]);
    assert!(e.iter().all(|e| e.num_logs == 3 && e.last_log_num == 3));
    assert_eq!((e[0].size, e[0].time_utc), (9_000, 1_685_577_600));
    // 2024-01-01 12:00:00 UTC, from the name.
    assert_eq!((e[1].size, e[1].time_utc), (100_003, 1_704_110_400));
    let now_s = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs() as u32;
    assert!(now_s.abs_diff(e[2].time_utc) < 60, "the current one is now");
    assert!(e[2].size > 0);

    // Byte for byte; the short last chunk ends the odd size, the full one
    // the multiple of 90.
    let (got, took) = download(&mut c, 2, 0, 0xFFFF_FFFF, 100_003);
    assert!(got == older, "log 2 differs from the file");
    let kb_s = got.len() as f64 / took.as_secs_f64() / 1000.0;
    eprintln!("log 2: {} bytes in {took:.2?}: {kb_s:.1} kB/s", got.len());
    // 500 LOG_DATA a second at most: 45 kB/s, plus one burst.
    assert!((25.0..=46.5).contains(&kb_s), "{kb_s:.1} kB/s");
    let (got, _) = download(&mut c, 1, 0, 0xFFFF_FFFF, 9_000);
    assert!(got == flight, "log 1 differs");
    // What MAVProxy asks next for a multiple of 90: count 0 at the end.
    let (got, _) = download(&mut c, 1, 9_000, 0xFFFF_FFFF, 9_000);
    assert!(got.is_empty());

    // The file being written: a prefix of it, whole records.
    let listed = e[2].size;
    let (got, _) = download(&mut c, 3, 0, 0xFFFF_FFFF, listed);
    let disk = std::fs::read(current_log(&logs, &premade)).unwrap();
    assert_eq!(got.len(), listed as usize);
    assert!(disk.len() >= got.len() && disk[..got.len()] == got[..]);
    let records: usize = rovpilot::tlog::parse(&got)
        .iter()
        .map(|(_, f)| 8 + f.bytes().len())
        .sum();
    assert_eq!(records, got.len(), "the prefix ends on a whole record");
    // Listed again later, it has grown.
    std::thread::sleep(Duration::from_millis(1500));
    let again = list(&mut c);
    assert!(again[2].size > listed, "{} then {}", listed, again[2].size);
    eprintln!(
        "the daemon records at {:.1} kB/s ({} bytes after {} bytes)",
        (again[2].size - listed) as f64 / 1.5 / 1000.0,
        again[2].size,
        listed
    );

    // Bad requests: an unknown id, an offset past the end, a zero count.
    c.drain();
    c.send(&data_request(99, 0, 90)).unwrap();
    let heard = hear(&mut c, Duration::from_millis(500));
    let zero = heard.iter().find_map(|f| match f.decode() {
        Ok(MavMessage::LOG_DATA(d)) => Some(d),
        _ => None,
    });
    assert!(zero.is_some_and(|z| z.id == 99 && z.count == 0));
    assert!(statustexts(&heard).contains(&"No log 99 (3 logs)".to_string()));
    for (ofs, count) in [(1_000_000, 0xFFFF_FFFF), (0, 0)] {
        c.drain();
        c.send(&data_request(2, ofs, count)).unwrap();
        let heard = hear(&mut c, Duration::from_millis(300));
        let d: Vec<_> = heard
            .iter()
            .filter_map(|f| match f.decode() {
                Ok(MavMessage::LOG_DATA(d)) => Some(d),
                _ => None,
            })
            .collect();
        assert_eq!(d.len(), 1, "ofs {ofs} count {count}");
        assert_eq!((d[0].ofs, d[0].count), (ofs, 0));
    }

    // A second station is told a download is in progress; LOG_REQUEST_END
    // stops it.
    let mut other = client(udp);
    c.drain();
    c.send(&data_request(2, 0, 0xFFFF_FFFF)).unwrap();
    let mut n = 0;
    c.wait(Duration::from_secs(2), |f| {
        n += (f.msg_id() == LOG_DATA_DATA::ID) as usize;
        n >= 20
    })
    .unwrap();
    other.drain();
    other.send(&list_request()).unwrap();
    let told = hear(&mut other, Duration::from_millis(300));
    assert!(statustexts(&told).contains(&"Log download in progress".to_string()));
    assert!(told.iter().all(|f| f.msg_id() != LOG_DATA_DATA::ID));
    // What came before the end is read first: what follows came after.
    c.drain();
    c.send(&MavMessage::LOG_REQUEST_END(LOG_REQUEST_END_DATA {
        target_system: 1,
        target_component: 1,
    }))
    .unwrap();
    let t_end = Instant::now();
    let after = hear(&mut c, Duration::from_millis(500));
    let late: Vec<_> = after
        .iter()
        .filter(|f| f.msg_id() == LOG_DATA_DATA::ID)
        .collect();
    assert!(late.len() <= 10, "{} LOG_DATA after the end", late.len());
    eprintln!(
        "LOG_REQUEST_END: {} LOG_DATA after it (within {:?})",
        late.len(),
        t_end.elapsed()
    );
    // And the daemon has stopped sending, not just this client hearing:
    // the status file (rewritten every second) a second on and two.
    let sent = || common::status_number(&dir, "log_data_sent");
    std::thread::sleep(Duration::from_millis(1100));
    let before = sent();
    std::thread::sleep(Duration::from_millis(1100));
    let after = sent();
    assert_eq!(after, before, "LOG_DATA still going out");
    assert!(before >= 1112 + 100 + 20, "{before} LOG_DATA sent in all");

    // LOG_ERASE: the old logs go, the current one stays.
    c.drain();
    c.send(&MavMessage::LOG_ERASE(LOG_ERASE_DATA {
        target_system: 1,
        target_component: 1,
    }))
    .unwrap();
    let heard = hear(&mut c, Duration::from_millis(500));
    let said = statustexts(&heard);
    assert!(
        said.contains(&"Erased 2 logs, kept the current one".to_string()),
        "{said:?}"
    );
    for p in premade {
        assert!(!logs.join(p).exists(), "{p} is still there");
    }
    assert!(current_log(&logs, &premade).exists());
    let e = list(&mut c);
    assert_eq!(e.len(), 1);
    assert_eq!((e[0].id, e[0].num_logs), (1, 1));
    assert!(d.alive());
}

#[test]
fn without_a_log_folder_the_list_says_no_logs() {
    let _one = one_at_a_time();
    let dir = temp_dir("logs-none");
    let (mut d, udp, _) = start(&dir, false);
    let mut c = client(udp);
    let e = list(&mut c);
    assert_eq!(e.len(), 1);
    assert_eq!((e[0].id, e[0].num_logs, e[0].last_log_num), (0, 0, 0));
    c.send(&data_request(1, 0, 0xFFFF_FFFF)).unwrap();
    let heard = hear(&mut c, Duration::from_millis(300));
    assert!(statustexts(&heard).contains(&"No log 1 (0 logs)".to_string()));
    assert!(d.alive());
}

/// What the board saw of one control cycle.
struct Cycle {
    phase: u8,
    /// IMU sample to thruster command, us (`None`: none within 100 ms).
    latency_us: Option<f64>,
    yaw_rad: f64,
}

const WARMUP: u8 = 0;
const IDLE: u8 = 1;
const DOWNLOAD: u8 = 2;
const STOP: u8 = 3;

/// The board on the pty master, in real time: a sample every period, and
/// the time until its thruster command came back, for each cycle, labelled
/// with the phase the test is in.
fn play_board(pty: Pty, phase: Arc<AtomicU8>) -> std::thread::JoinHandle<Vec<Cycle>> {
    std::thread::spawn(move || {
        // A board keeps its pace whatever else the computer does (this one
        // plays the hardware): at the daemon's real-time priority, a loaded
        // machine cannot stall it past BRD_TIMEOUT_MS and drop the vehicle
        // to MANUAL.
        rovpilot::realtime::raise(rovpilot::realtime::DEFAULT_RT_PRIORITY);
        let (mut master, _slave) = (pty.master, pty.slave);
        let fl = fcntl(master.as_raw_fd(), FcntlArg::F_GETFL).unwrap();
        fcntl(
            master.as_raw_fd(),
            FcntlArg::F_SETFL(OFlag::from_bits_truncate(fl) | OFlag::O_NONBLOCK),
        )
        .unwrap();
        let mut board = SitlBoard::new(BoardConfig::default()).unwrap();
        let period = Duration::from_micros(board.period_us());
        let mut split = Splitter::new();
        let mut buf = [0u8; 8192];
        let mut cycles = Vec::new();
        let mut next = Instant::now();
        loop {
            let p = phase.load(Ordering::Relaxed);
            if p == STOP {
                return cycles;
            }
            let t0 = Instant::now();
            for f in board.step() {
                let _ = master.write_all(f.bytes());
            }
            let deadline = t0 + Duration::from_millis(100);
            let mut answered = None;
            while answered.is_none() && Instant::now() < deadline {
                match master.read(&mut buf) {
                    Ok(k) if k > 0 => split.push(&buf[..k], |g| {
                        board.handle(&g);
                        if g.msg_id() == RC_CHANNELS_OVERRIDE_DATA::ID && answered.is_none() {
                            answered = Some(t0.elapsed().as_nanos() as f64 / 1000.0);
                        }
                    }),
                    _ => {
                        let mut fds = [PollFd::new(master.as_fd(), PollFlags::POLLIN)];
                        let _ = poll(&mut fds, PollTimeout::from(20u16));
                    }
                }
            }
            cycles.push(Cycle {
                phase: p,
                latency_us: answered,
                yaw_rad: board.yaw_rad(),
            });
            next += period;
            match next.checked_duration_since(Instant::now()) {
                Some(wait) => std::thread::sleep(wait),
                None => next = Instant::now(),
            }
        }
    })
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

/// The pilot's heartbeat and neutral sticks, every 100 ms (the pilot-input
/// failsafe would disarm after 3 s without them).
struct Pilot(Instant);

impl Pilot {
    fn keep_up(&mut self, c: &mut Client) {
        if self.0.elapsed() >= Duration::from_millis(100) {
            self.0 = Instant::now();
            c.send(&gcs_heartbeat()).unwrap();
            c.send(&MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
                target: 1,
                z: 500,
                ..Default::default()
            }))
            .unwrap();
        }
    }
}

#[test]
fn a_download_leaves_heading_hold_and_telemetry_alone() {
    let _one = one_at_a_time();
    let dir = temp_dir("logs-hold");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    let size = 270_000;
    let log = pattern(size, 3);
    std::fs::write(logs.join("rovpilot-20240101-000000.tlog"), &log).unwrap();
    let pty = open_pty().unwrap();
    let udp = free_udp_port();
    let mut d = common::start_with_board(
        &dir,
        &pty.slave_path,
        udp,
        &["--log", "logs", "--status", "status.json"],
    );
    let phase = Arc::new(AtomicU8::new(WARMUP));
    let board = play_board(pty, phase.clone());
    let mut c = client(udp);
    // Armed in STABILIZE, holding the heading; ATTITUDE asked at 50 Hz.
    let armed = (0..20).any(|_| {
        std::thread::sleep(Duration::from_millis(200));
        c.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0])
            .is_ok_and(|r| r == 0)
    });
    assert!(armed, "{:?}", c.statustexts);
    let mut pilot = Pilot(Instant::now());
    assert_eq!(
        c.command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 0.0, 0.0, 0.0])
            .unwrap(),
        0
    );
    assert_eq!(
        c.command(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [30.0, 20_000.0, 0.0, 0.0]
        )
        .unwrap(),
        0
    );
    pilot.keep_up(&mut c);
    std::thread::sleep(Duration::from_millis(500));

    // A second without a download, then a second or so with one (a chunk
    // of 46,080 bytes, as MAVSDK asks for them), in turn until the whole
    // log is in: noise on the machine falls on both alike.
    let mut attitude = [0usize; 3];
    let mut secs = [0.0f64; 3];
    let count = |f: &Frame, n: &mut usize| {
        *n += (f.msg_id() == ATTITUDE_DATA::ID && f.comp_id() == 1) as usize;
    };
    let chunk = 512 * 90;
    let mut got = vec![0u8; size];
    let mut have = 0;
    let t_all = Instant::now();
    while have < size && t_all.elapsed() < Duration::from_secs(60) {
        c.drain();
        phase.store(IDLE, Ordering::Relaxed);
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(1) {
            pilot.keep_up(&mut c);
            c.poll(|f| count(f, &mut attitude[IDLE as usize]));
            std::thread::sleep(Duration::from_millis(2));
        }
        secs[IDLE as usize] += t.elapsed().as_secs_f64();
        c.drain();
        phase.store(DOWNLOAD, Ordering::Relaxed);
        let t = Instant::now();
        let want = (have + chunk).min(size);
        c.send(&data_request(1, have as u32, chunk as u32)).unwrap();
        while have < want && t.elapsed() < Duration::from_secs(5) {
            pilot.keep_up(&mut c);
            c.poll(|f| {
                count(f, &mut attitude[DOWNLOAD as usize]);
                if let Ok(MavMessage::LOG_DATA(d)) = f.decode() {
                    let at = d.ofs as usize;
                    got[at..at + d.count as usize].copy_from_slice(&d.data[..d.count as usize]);
                    have = have.max(at + d.count as usize);
                }
            });
            std::thread::sleep(Duration::from_millis(2));
        }
        secs[DOWNLOAD as usize] += t.elapsed().as_secs_f64();
    }
    // The status file a second on, the board still running: still holding?
    phase.store(WARMUP, Ordering::Relaxed);
    let t = Instant::now();
    while t.elapsed() < Duration::from_millis(1100) {
        pilot.keep_up(&mut c);
        c.drain();
        std::thread::sleep(Duration::from_millis(10));
    }
    let st: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("status.json")).unwrap()).unwrap();
    phase.store(STOP, Ordering::Relaxed);
    let cycles = board.join().unwrap();
    assert!(d.alive());
    assert_eq!(have, size, "the download stopped at {have} bytes");
    assert!(got == log, "the download differs from the file");

    let (idle_s, download_s) = (secs[IDLE as usize], secs[DOWNLOAD as usize]);
    let kb_s = size as f64 / download_s / 1000.0;
    let mut rows = Vec::new();
    for (p, name, secs) in [
        (IDLE, "no download", idle_s),
        (DOWNLOAD, "download", download_s),
    ] {
        let mine: Vec<&Cycle> = cycles.iter().filter(|c| c.phase == p).collect();
        let mut lat: Vec<f64> = mine.iter().filter_map(|c| c.latency_us).collect();
        let missed = mine.len() - lat.len();
        let worst = mine.iter().map(|c| c.yaw_rad.abs()).fold(0.0, f64::max);
        let att_hz = attitude[p as usize] as f64 / secs;
        let (p50, p99, max) = (pct(&mut lat, 0.5), pct(&mut lat, 0.99), pct(&mut lat, 1.0));
        rows.push((name, att_hz, mine.len(), missed, p50, p99, max, worst));
    }
    eprintln!(
        "\n| | ATTITUDE seen | cycles | missed | IMU-to-thruster p50 | p99 | max | worst heading error |"
    );
    eprintln!("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    for (name, att, n, missed, p50, p99, max, worst) in &rows {
        eprintln!(
            "| {name} | {att:.1} Hz | {n} | {missed} | {p50:.0} us | {p99:.0} us | {max:.0} us | {worst:.4} rad |"
        );
    }
    eprintln!("download: {size} bytes in {download_s:.2} s, {kb_s:.1} kB/s\n");
    assert_eq!(st["mode"], "STABILIZE", "{st}");
    assert_eq!(st["armed"], true, "{st}");
    let (idle, dl) = (&rows[0], &rows[1]);
    assert!(
        idle.1 >= 40.0,
        "ATTITUDE at {:.1} Hz without a download",
        idle.1
    );
    assert!(
        dl.1 >= 0.9 * idle.1,
        "ATTITUDE {:.1} Hz, {:.1} Hz without",
        dl.1,
        idle.1
    );
    assert_eq!((idle.3, dl.3), (0, 0), "control cycles missed");
    // The machine is shared: its own stalls reach milliseconds and fall on
    // either row. A download that held up the hub would show at the median
    // (a tick every 10 ms) and in the tail.
    assert!(
        dl.4 <= 1.5 * idle.4 + 300.0,
        "p50 {:.0} us with a download, {:.0} us without",
        dl.4,
        idle.4
    );
    assert!(
        dl.5 <= 2.0 * idle.5 + 4_000.0 && dl.6 <= 50_000.0,
        "p99 {:.0} us and max {:.0} us with a download, p99 {:.0} us without",
        dl.5,
        dl.6,
        idle.5
    );
    assert!((25.0..=46.5).contains(&kb_s), "{kb_s:.1} kB/s");
}

#[test]
fn a_tcp_client_downloads_at_the_same_pace() {
    let _one = one_at_a_time();
    let dir = temp_dir("logs-tcp");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    let log = pattern(45_000, 4);
    std::fs::write(logs.join("rovpilot-20240101-000000.tlog"), &log).unwrap();
    let (mut d, _, port) = start(&dir, true);
    assert!(common::wait_tcp(port));
    // A queue link: frames go out as its writer task takes them, and the
    // download adds to it only while fewer than 16 wait.
    let mut c = Client::connect(&format!("tcp:127.0.0.1:{port}")).unwrap();
    let e = list(&mut c);
    assert_eq!((e.len(), e[0].size), (2, 45_000));
    let (got, took) = download(&mut c, 1, 0, 0xFFFF_FFFF, 45_000);
    assert!(got == log, "the TCP download differs");
    let kb_s = got.len() as f64 / took.as_secs_f64() / 1000.0;
    eprintln!("TCP: {} bytes in {took:.2?}: {kb_s:.1} kB/s", got.len());
    assert!((25.0..=46.5).contains(&kb_s), "{kb_s:.1} kB/s");
    // 45,000 bytes are 500 LOG_DATA, none lost or sent twice.
    std::thread::sleep(Duration::from_millis(1100));
    assert_eq!(common::status_number(&dir, "log_data_sent"), 500);
    assert!(d.alive());
}
