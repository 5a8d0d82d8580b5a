//! The board stays behind the vehicle, over real loopback sockets: the test
//! plays the board (system 1, component 158: HEARTBEAT, SCALED_IMU and
//! SERVO_OUTPUT_RAW at 50 Hz) on the daemon's `--board udpin:` link, and two
//! ground stations count frames by component: on a plain TCP link nothing
//! comes from component 158, while the vehicle's own SCALED_IMU (the
//! board's sample) arrives at the rate asked; on a `,board=forward` link the
//! board's 50 Hz frames arrive as well. Frames a ground station addresses to
//! the board reach it only when the board's URL says `gcs=forward`, and
//! never a thruster command; and the daemon says nothing to a board that
//! has not spoken yet or has gone silent (its bootloader must hear nothing).

mod common;

use std::collections::BTreeMap;
use std::net::{TcpStream, UdpSocket};
use std::time::{Duration, Instant};

use common::*;
use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;
use rovpilot::mav::{Encoder, Frame, Splitter};

/// Frames per second by (component, message id).
type Counts = BTreeMap<(u8, u32), f64>;

struct Gcs {
    sock: TcpStream,
    split: Splitter,
    enc: Encoder,
}

impl Gcs {
    fn connect(port: u16, sys: u8) -> Gcs {
        assert!(wait_tcp(port));
        Gcs {
            sock: TcpStream::connect(("127.0.0.1", port)).unwrap(),
            split: Splitter::new(),
            enc: Encoder::new(sys, 190),
        }
    }

    fn send(&mut self, m: &MavMessage) {
        use std::io::Write;
        let f = self.enc.encode(m);
        self.sock.write_all(f.bytes()).unwrap();
    }

    /// Whatever has arrived, without waiting.
    fn read_now(&mut self) -> Vec<Frame> {
        use std::io::Read;
        let mut out = Vec::new();
        let mut buf = [0u8; 65536];
        self.sock.set_nonblocking(true).unwrap();
        while let Ok(n) = self.sock.read(&mut buf) {
            if n == 0 {
                break;
            }
            self.split.push(&buf[..n], |f| out.push(f));
        }
        self.sock.set_nonblocking(false).unwrap();
        out
    }

    fn command(&mut self, command: MavCmd, p1: f32, p2: f32) {
        self.command_to(1, command, p1, p2)
    }

    fn command_to(&mut self, comp: u8, command: MavCmd, p1: f32, p2: f32) {
        self.send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: 1,
            target_component: comp,
            command,
            param1: p1,
            param2: p2,
            ..Default::default()
        }));
    }
}

/// What a board sends in its `k`-th 20 ms cycle at `ms`: the pulses
/// applied, the IMU sample, and a heartbeat once a second.
fn sample(ms: u32, k: u32) -> Vec<MavMessage> {
    let mut msgs = vec![
        MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
            time_usec: ms * 1000,
            servo1_raw: 1500,
            servo2_raw: 1500,
            servo3_raw: 1500,
            ..Default::default()
        }),
        MavMessage::SCALED_IMU(SCALED_IMU_DATA {
            time_boot_ms: ms,
            zacc: -1000,
            zgyro: 17,
            ..Default::default()
        }),
    ];
    if k.is_multiple_of(50) {
        msgs.push(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            mavlink_version: 3,
            ..Default::default()
        }));
    }
    msgs
}

/// The board's side: a UDP socket sending to the daemon's board port.
struct Board {
    sock: UdpSocket,
    enc: Encoder,
    t0: Instant,
    split: Splitter,
    /// Frames the board received.
    received: Vec<Frame>,
    /// Samples sent so far.
    k: u32,
}

impl Board {
    fn new(sock: UdpSocket) -> Board {
        Board {
            sock,
            enc: Encoder::new(1, 158),
            t0: Instant::now(),
            split: Splitter::new(),
            received: Vec::new(),
            k: 0,
        }
    }

    /// Plays the board for `dur`, reading what reaches it.
    fn play(&mut self, dur: Duration) {
        let end = Instant::now() + dur;
        let mut next = Instant::now();
        let mut buf = [0u8; 4096];
        while Instant::now() < end {
            let ms = self.t0.elapsed().as_millis() as u32;
            let msgs = sample(ms, self.k);
            for m in msgs {
                let _ = self.sock.send(self.enc.encode(&m).bytes());
            }
            self.k += 1;
            next += Duration::from_millis(20);
            self.sock
                .set_read_timeout(Some(Duration::from_millis(2)))
                .unwrap();
            while Instant::now() < next {
                if let Ok(n) = self.sock.recv(&mut buf) {
                    let received = &mut self.received;
                    self.split.push(&buf[..n], |f| received.push(f));
                }
            }
        }
    }
}

/// Frames per second by (component, message) on each station while the
/// board plays for `dur`.
fn count(board: &mut Board, gcs: &mut [&mut Gcs], dur: Duration) -> Vec<Counts> {
    let mut all: Vec<Vec<Frame>> = gcs.iter().map(|_| Vec::new()).collect();
    let t = Instant::now();
    while t.elapsed() < dur {
        board.play(Duration::from_millis(100));
        for (g, out) in gcs.iter_mut().zip(all.iter_mut()) {
            out.extend(g.read_now());
        }
    }
    let secs = t.elapsed().as_secs_f64();
    all.iter()
        .map(|frames| {
            let mut c = Counts::new();
            for f in frames {
                *c.entry((f.comp_id(), f.msg_id())).or_default() += 1.0 / secs;
            }
            c
        })
        .collect()
}

fn from_comp(c: &Counts, comp: u8) -> f64 {
    c.iter()
        .filter(|((k, _), _)| *k == comp)
        .map(|(_, v)| v)
        .sum()
}

#[test]
fn only_a_board_forward_link_sees_the_boards_frames() {
    let dir = temp_dir("board-behind");
    let board_port = free_udp_port();
    let (plain_port, fwd_port) = (free_tcp_port(), free_tcp_port());
    let mut d = Daemon::start(
        &[
            "--log-level",
            "warn",
            "run",
            "--board",
            &format!("udpin:127.0.0.1:{board_port}"),
            "--gcs",
            &format!("tcpin:127.0.0.1:{plain_port}"),
            "--gcs",
            &format!("tcpin:127.0.0.1:{fwd_port},board=forward"),
            "--params",
            "p.parm",
        ],
        &dir,
    );
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.connect(("127.0.0.1", board_port)).unwrap();
    let mut board = Board::new(sock);
    board.play(Duration::from_millis(300));
    let mut plain = Gcs::connect(plain_port, 201);
    let mut fwd = Gcs::connect(fwd_port, 202);
    // QGroundControl's RAW_SENSORS request: the vehicle's SCALED_IMU at 2 Hz.
    #[allow(deprecated)]
    plain.send(&MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
        target_system: 1,
        target_component: 1,
        req_stream_id: MavDataStream::MAV_DATA_STREAM_RAW_SENSORS,
        req_message_rate: 2,
        start_stop: 1,
    }));
    board.play(Duration::from_millis(300));
    let c = count(
        &mut board,
        &mut [&mut plain, &mut fwd],
        Duration::from_secs(3),
    );
    let (p, f) = (&c[0], &c[1]);
    eprintln!("plain link, frames/s by (component, message): {p:?}");
    eprintln!("board=forward link: {f:?}");
    assert_eq!(from_comp(p, 158), 0.0, "the board's frames leaked: {p:?}");
    let imu = p.get(&(1, 26)).copied().unwrap_or(0.0);
    assert!((1.4..=2.8).contains(&imu), "vehicle SCALED_IMU {imu}/s");
    assert!(p.get(&(1, 0)).copied().unwrap_or(0.0) >= 0.6);
    for (msg, lo) in [(26, 40.0), (36, 40.0), (0, 0.6)] {
        let r = f.get(&(158, msg)).copied().unwrap_or(0.0);
        assert!(r >= lo, "board message {msg} at {r}/s on the forward link");
    }

    // SET_MESSAGE_INTERVAL and REQUEST_MESSAGE for the vehicle's SCALED_IMU,
    // filled from the board's latest sample (zgyro 17 mrad/s).
    plain.command(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, 26.0, 50_000.0);
    board.play(Duration::from_millis(300));
    let c = count(&mut board, &mut [&mut plain], Duration::from_secs(2));
    let imu = c[0].get(&(1, 26)).copied().unwrap_or(0.0);
    assert!((15.0..=25.0).contains(&imu), "SCALED_IMU at 20 Hz: {imu}/s");
    assert_eq!(from_comp(&c[0], 158), 0.0);
    plain.command(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, 26.0, -1.0);
    board.play(Duration::from_millis(300));
    let _ = plain.read_now();
    plain.command(MavCmd::MAV_CMD_REQUEST_MESSAGE, 26.0, 0.0);
    let got = wait_for(
        &mut plain.sock,
        &mut plain.split,
        Duration::from_secs(2),
        |f| f.msg_id() == 26,
    )
    .expect("REQUEST_MESSAGE(SCALED_IMU) answered");
    assert_eq!((got.sys_id(), got.comp_id()), (1, 1));
    match got.decode() {
        Ok(MavMessage::SCALED_IMU(m)) => assert_eq!((m.zgyro, m.zacc), (17, -1000)),
        other => panic!("{other:?}"),
    }

    // Frames a ground station addresses to the board do not reach it: the
    // board's URL did not ask for them (`gcs=forward`).
    let to_board = |marker: f32| {
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: 1,
            target_component: 158,
            command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
            param1: marker,
            ..Default::default()
        })
    };
    plain.send(&to_board(7001.0));
    fwd.send(&to_board(7002.0));
    board.play(Duration::from_millis(500));
    assert_eq!(pings(&board.received), Vec::<f32>::new());
    assert!(d.alive());
}

/// The markers of the COMMAND_LONGs for the board among `frames`.
fn pings(frames: &[Frame]) -> Vec<f32> {
    frames
        .iter()
        .filter_map(|f| match f.decode() {
            Ok(MavMessage::COMMAND_LONG(c)) if c.target_component == 158 => Some(c.param1),
            _ => None,
        })
        .collect()
}

/// The board's frames received from `from` (system, component) in `frames`.
fn overrides(frames: &[Frame]) -> Vec<(u8, u8)> {
    frames
        .iter()
        .filter(|f| f.msg_id() == RC_CHANNELS_OVERRIDE_DATA::ID)
        .map(|f| (f.sys_id(), f.comp_id()))
        .collect()
}

/// A board on the far end of a TCP connection the daemon made (as it opens
/// a serial port: it may write before the board has said anything).
struct TcpBoard {
    sock: std::net::TcpStream,
    enc: Encoder,
    t0: Instant,
    split: Splitter,
    received: Vec<Frame>,
    k: u32,
}

impl TcpBoard {
    fn new(sock: std::net::TcpStream) -> TcpBoard {
        TcpBoard {
            sock,
            enc: Encoder::new(1, 158),
            t0: Instant::now(),
            split: Splitter::new(),
            received: Vec::new(),
            k: 0,
        }
    }

    /// Whatever arrives within `dur`, without sending.
    fn listen(&mut self, dur: Duration) -> Vec<(Duration, Frame)> {
        use std::io::Read;
        let t = Instant::now();
        let mut out = Vec::new();
        let mut buf = [0u8; 4096];
        self.sock
            .set_read_timeout(Some(Duration::from_millis(10)))
            .unwrap();
        while t.elapsed() < dur {
            if let Ok(n) = self.sock.read(&mut buf) {
                let at = t.elapsed();
                self.split.push(&buf[..n], |f| out.push((at, f)));
            }
        }
        out
    }

    /// Plays the board (50 Hz samples, a heartbeat a second) for `dur`.
    fn play(&mut self, dur: Duration) {
        use std::io::Write;
        let end = Instant::now() + dur;
        while Instant::now() < end {
            let ms = self.t0.elapsed().as_millis() as u32;
            let msgs = sample(ms, self.k);
            for m in msgs {
                let f = self.enc.encode(&m);
                self.sock.write_all(f.bytes()).unwrap();
            }
            self.k += 1;
            let got = self.listen(Duration::from_millis(20));
            self.received.extend(got.into_iter().map(|(_, f)| f));
        }
    }
}

#[test]
fn a_board_hears_only_the_vehicle_and_only_once_it_has_spoken() {
    let dir = temp_dir("board-quiet");
    // The daemon connects to the board (tcpout) and may write from the
    // start, as it does to a serial port: what it sends before the board
    // speaks is what a bootloader would hear.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let board_port = listener.local_addr().unwrap().port();
    let gcs_port = free_tcp_port();
    let mut d = Daemon::start(
        &[
            "--log-level",
            "warn",
            "run",
            "--board",
            &format!("tcpout:127.0.0.1:{board_port},gcs=forward"),
            "--gcs",
            &format!("tcpin:127.0.0.1:{gcs_port}"),
            "--params",
            "p.parm",
            "--status",
            "status.json",
        ],
        &dir,
    );
    let (sock, _) = listener.accept().unwrap();
    let mut board = TcpBoard::new(sock);
    let mut gcs = Gcs::connect(gcs_port, 201);
    // 1.5 s of a silent board: the vehicle's heartbeat (1 Hz) and its
    // neutral commands (10 Hz) are held back.
    let early = board.listen(Duration::from_millis(1500));
    assert!(
        early.is_empty(),
        "sent to a board that has not spoken: {early:?}"
    );
    let held = || status_counter(&dir, "board", "held");
    assert!(
        eventually(Duration::from_secs(3), || held() >= 2),
        "held {}: {}",
        held(),
        std::fs::read_to_string(dir.join("status.json")).unwrap_or_default()
    );

    // The board speaks: the daemon answers, and a ground station's frame for
    // the board gets through (the URL opts in), but its thruster command,
    // servo command and motor test do not.
    board.play(Duration::from_millis(500));
    assert!(!board.received.is_empty(), "nothing after the board spoke");
    let override_from_gcs = MavMessage::RC_CHANNELS_OVERRIDE(RC_CHANNELS_OVERRIDE_DATA {
        target_system: 1,
        target_component: 158,
        chan1_raw: 1900,
        chan2_raw: 1100,
        ..Default::default()
    });
    for _ in 0..20 {
        gcs.send(&override_from_gcs);
        gcs.command_to(158, MavCmd::MAV_CMD_DO_SET_SERVO, 1.0, 1900.0);
        gcs.command_to(158, MavCmd::MAV_CMD_DO_MOTOR_TEST, 1.0, 1.0);
        gcs.send(&MavMessage::RC_CHANNELS_OVERRIDE(
            RC_CHANNELS_OVERRIDE_DATA {
                target_system: 1,
                target_component: 0,
                chan1_raw: 1900,
                ..Default::default()
            },
        ));
        board.play(Duration::from_millis(20));
    }
    gcs.send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        target_system: 1,
        target_component: 158,
        command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
        param1: 7003.0,
        ..Default::default()
    }));
    board.play(Duration::from_millis(300));
    assert_eq!(pings(&board.received), vec![7003.0]);
    let from: std::collections::BTreeSet<(u8, u8)> =
        overrides(&board.received).into_iter().collect();
    assert_eq!(
        from,
        [(1, 1)].into_iter().collect(),
        "thruster commands from another sender reached the board"
    );
    let servo = board.received.iter().any(|f| {
        matches!(f.decode(), Ok(MavMessage::COMMAND_LONG(c))
            if matches!(c.command, MavCmd::MAV_CMD_DO_SET_SERVO | MavCmd::MAV_CMD_DO_MOTOR_TEST))
    });
    assert!(!servo, "a servo command or motor test reached the board");

    // The board falls silent (a reset): within the quiet time the daemon
    // stops, and stays silent until the board speaks again.
    let after = board.listen(Duration::from_millis(2000));
    let quiet_after = after.last().map(|(t, _)| *t).unwrap_or_default();
    eprintln!(
        "the daemon sent {} frames in the {quiet_after:?} after the board's last frame, then nothing",
        after.len()
    );
    assert!(quiet_after < Duration::from_millis(200), "{quiet_after:?}");
    board.received.clear();
    board.play(Duration::from_millis(300));
    assert!(
        overrides(&board.received).len() >= 5,
        "the daemon did not resume: {} frames",
        board.received.len()
    );
    assert!(d.alive());
}
