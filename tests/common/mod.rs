//! Helpers for the integration tests: start the real `rovpilot` binary, find
//! free loopback ports, and talk MAVLink over real sockets.
#![allow(dead_code)]

pub mod gcs;
pub mod load;

use std::net::{TcpStream, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use rovpilot::mav::{Encoder, Frame, Splitter};

/// A running daemon, killed when dropped.
pub struct Daemon {
    pub child: Child,
    pub dir: PathBuf,
}

impl Daemon {
    pub fn start(args: &[&str], dir: &Path) -> Daemon {
        std::fs::create_dir_all(dir).unwrap();
        let child = rovpilot_in(dir)
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::from(
                std::fs::File::create(dir.join("daemon.log")).unwrap(),
            ))
            .spawn()
            .expect("start rovpilot");
        Daemon {
            child,
            dir: dir.to_path_buf(),
        }
    }

    pub fn alive(&mut self) -> bool {
        self.child.try_wait().unwrap().is_none()
    }
}

/// The daemon with its board on the serial port `link` (a pty the test
/// plays), told of a silent board after 200 ms, one ground station on
/// `udpin:127.0.0.1:UDP`, and `extra` arguments after those.
pub fn start_with_board(dir: &Path, link: &Path, udp: u16, extra: &[&str]) -> Daemon {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("p.parm"), "BRD_TIMEOUT_MS 200\n").unwrap();
    let board = format!("serial:{}:115200", link.display());
    let gcs = format!("udpin:127.0.0.1:{udp}");
    let mut args = vec![
        "--log-level",
        "warn",
        "run",
        "--board",
        &board,
        "--gcs",
        &gcs,
        "--params",
        "p.parm",
    ];
    args.extend_from_slice(extra);
    Daemon::start(&args, dir)
}

impl Drop for Daemon {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A fresh temporary folder for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rovpilot-it-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A loopback UDP port nobody is using right now.
pub fn free_udp_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A loopback TCP port nobody is using right now.
pub fn free_tcp_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Something frames can be read from.
pub trait FrameSource {
    fn read_some(&mut self, buf: &mut [u8]) -> Option<usize>;
}

impl FrameSource for UdpSocket {
    fn read_some(&mut self, buf: &mut [u8]) -> Option<usize> {
        self.set_read_timeout(Some(Duration::from_millis(50)))
            .ok()?;
        self.recv(buf).ok()
    }
}

impl FrameSource for TcpStream {
    fn read_some(&mut self, buf: &mut [u8]) -> Option<usize> {
        use std::io::Read;
        self.set_read_timeout(Some(Duration::from_millis(50)))
            .ok()?;
        match self.read(buf) {
            Ok(0) => None,
            Ok(n) => Some(n),
            Err(_) => None,
        }
    }
}

impl FrameSource for std::fs::File {
    fn read_some(&mut self, buf: &mut [u8]) -> Option<usize> {
        use std::io::Read;
        match self.read(buf) {
            Ok(0) => None,
            Ok(n) => Some(n),
            Err(_) => None,
        }
    }
}

/// Reads frames for `dur`, returning every one.
pub fn collect<S: FrameSource>(src: &mut S, splitter: &mut Splitter, dur: Duration) -> Vec<Frame> {
    let mut out = Vec::new();
    let mut buf = [0u8; 65536];
    let end = Instant::now() + dur;
    while Instant::now() < end {
        if let Some(n) = src.read_some(&mut buf) {
            splitter.push(&buf[..n], |f| out.push(f));
        }
    }
    out
}

/// Reads until a frame matches `pred` or `timeout` passes.
pub fn wait_for<S: FrameSource>(
    src: &mut S,
    splitter: &mut Splitter,
    timeout: Duration,
    mut pred: impl FnMut(&Frame) -> bool,
) -> Option<Frame> {
    let mut buf = [0u8; 65536];
    let end = Instant::now() + timeout;
    let mut found = None;
    while Instant::now() < end && found.is_none() {
        if let Some(n) = src.read_some(&mut buf) {
            splitter.push(&buf[..n], |f| {
                if found.is_none() && pred(&f) {
                    found = Some(f);
                }
            });
        }
    }
    found
}

/// Polls `f` until it is true or `timeout` passes.
pub fn eventually(timeout: Duration, mut f: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

/// Runs the `rovpilot` binary in `dir` and waits for it.
pub fn rovpilot(args: &[&str], dir: &Path) -> std::process::Output {
    rovpilot_in(dir).args(args).output().expect("run rovpilot")
}

/// The `rovpilot` binary to run in `dir`, its state folders in `dir` too
/// (`xdg-data/`, `xdg-config/`): no test reads or writes the user's own
/// config, parameters or logs.
pub fn rovpilot_in(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rovpilot"));
    c.current_dir(dir)
        .env("XDG_DATA_HOME", dir.join("xdg-data"))
        .env("XDG_CONFIG_HOME", dir.join("xdg-config"));
    c
}

/// The newest `.tlog` in `dir`: the file the daemon wrote last (it starts
/// a new one at each arming; names sort in the order they were started).
pub fn find_tlog(dir: &Path) -> PathBuf {
    std::fs::read_dir(dir)
        .expect("the log folder")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "tlog"))
        .max()
        .expect("a .tlog")
}

/// Waits (up to 10 s) until a daemon accepts TCP connections on `port`.
pub fn wait_tcp(port: u16) -> bool {
    eventually(Duration::from_secs(10), || {
        TcpStream::connect(("127.0.0.1", port)).is_ok()
    })
}

/// The board firmware (`firmware/build/rovboard.elf`, the default build:
/// H-bridge drivers), built once per test binary by
/// `scripts/build-firmware.sh`.
pub fn firmware_elf() -> PathBuf {
    firmware_build(&[])
}

/// The firmware built for the drivers `outputs` (the build script's
/// `OUTPUTS=` name: `hbridge`, the default build, `pwmdir` or `esc`).
pub fn firmware_for_outputs(outputs: &str) -> PathBuf {
    match outputs {
        "hbridge" => firmware_elf(),
        k => firmware_build(&[("OUTPUTS", k)]),
    }
}

/// A firmware build with the build script's options `opts` (`OUTPUTS=esc`,
/// ...), in its own folder `firmware/build-<options>/`, built once per test
/// binary and options; no options is the default build in `firmware/build`.
pub fn firmware_build(opts: &[(&str, &str)]) -> PathBuf {
    static BUILT: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let name: Vec<String> = opts
        .iter()
        .map(|(k, v)| format!("{k}-{v}").to_lowercase())
        .collect();
    let dir = if opts.is_empty() {
        root.join("firmware/build")
    } else {
        root.join(format!("firmware/build-{}", name.join("-")))
    };
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    let key = dir.display().to_string();
    if !built.contains(&key) {
        let out = std::process::Command::new("bash")
            .arg(root.join("scripts/build-firmware.sh"))
            .env("BUILD", &dir)
            .envs(opts.iter().copied())
            .output()
            .expect("run scripts/build-firmware.sh");
        assert!(
            out.status.success(),
            "scripts/build-firmware.sh {opts:?} failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        built.push(key);
    }
    dir.join("rovboard.elf")
}

/// One counter (`drops`, `held`, ...) summed over the links of `role`
/// (`board`, `gcs`) in the daemon's `--status` file `dir/status.json`.
pub fn status_counter(dir: &Path, role: &str, counter: &str) -> u64 {
    let text = std::fs::read_to_string(dir.join("status.json")).unwrap_or_default();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    v["links"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|l| l["role"] == role)
        .map(|l| l[counter].as_u64().unwrap_or(0))
        .sum()
}

/// A top-level number (`routed`, `log_data_sent`, ...) of the daemon's
/// `--status` file `dir/status.json` (0 while there is none).
pub fn status_number(dir: &Path, field: &str) -> u64 {
    let text = std::fs::read_to_string(dir.join("status.json")).unwrap_or_default();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    v[field].as_u64().unwrap_or(0)
}

/// The value of parameter `name` in the `.parm` text `parm` (a line
/// `NAME VALUE`), if it is there.
pub fn parm_value(parm: &str, name: &str) -> Option<f64> {
    parm.lines().find_map(|l| {
        let mut w = l.split_whitespace();
        (w.next() == Some(name)).then(|| w.next()?.parse().ok())?
    })
}

/// A thruster command for the board (1/158), pulses for channels 1-4, as
/// sent by `from` (system, component): the vehicle is (1, 1).
pub fn board_command(from: (u8, u8), p: [u16; 4]) -> Vec<u8> {
    use mavlink::dialects::ardupilotmega::{MavMessage, RC_CHANNELS_OVERRIDE_DATA};
    Encoder::new(from.0, from.1)
        .encode(&MavMessage::RC_CHANNELS_OVERRIDE(
            RC_CHANNELS_OVERRIDE_DATA {
                chan1_raw: p[0],
                chan2_raw: p[1],
                chan3_raw: p[2],
                chan4_raw: p[3],
                target_system: 1,
                target_component: 158,
                ..Default::default()
            },
        ))
        .bytes()
        .to_vec()
}
