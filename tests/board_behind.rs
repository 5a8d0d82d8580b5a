//! The board stays behind the vehicle, over real loopback sockets: the test
//! plays the board (system 1, component 158: HEARTBEAT, SCALED_IMU and
//! SERVO_OUTPUT_RAW at 50 Hz) on the daemon's `--board udpin:` link, and two
//! ground stations count frames by component: on a plain TCP link nothing
//! comes from component 158, while the vehicle's own SCALED_IMU (the
//! board's sample) arrives at the rate asked; on a `,board=forward` link the
//! board's 50 Hz frames arrive as well. Frames a ground station addresses to
//! the board still reach it.

mod common;

use std::collections::BTreeMap;
use std::net::{TcpStream, UdpSocket};
use std::time::{Duration, Instant};

use common::*;
use mavlink::dialects::ardupilotmega::*;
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
        self.send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: 1,
            target_component: 1,
            command,
            param1: p1,
            param2: p2,
            ..Default::default()
        }));
    }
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
    /// Plays the board for `dur`, reading what reaches it.
    fn play(&mut self, dur: Duration) {
        let end = Instant::now() + dur;
        let mut next = Instant::now();
        let mut buf = [0u8; 4096];
        while Instant::now() < end {
            let ms = self.t0.elapsed().as_millis() as u32;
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
            if self.k.is_multiple_of(50) {
                msgs.push(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                    mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                    autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                    mavlink_version: 3,
                    ..Default::default()
                }));
            }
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
    let mut board = Board {
        sock,
        enc: Encoder::new(1, 158),
        t0: Instant::now(),
        split: Splitter::new(),
        received: Vec::new(),
        k: 0,
    };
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

    // A frame a ground station addresses to the board still reaches it.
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
    let pings: Vec<f32> = board
        .received
        .iter()
        .filter_map(|f| match f.decode() {
            Ok(MavMessage::COMMAND_LONG(c)) if c.target_component == 158 => Some(c.param1),
            _ => None,
        })
        .collect();
    assert!(
        pings.contains(&7001.0) && pings.contains(&7002.0),
        "{pings:?}"
    );
    assert!(d.alive());
}
