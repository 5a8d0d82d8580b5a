//! A loaded computer and the three kinds of board, for the control loop's
//! timing under load (`tests/control_load.rs`, `benches/control_load.rs`):
//! two busy processes per core at the normal priority with a build beside
//! them (the C compiler on a generated file, over and over), and a daemon
//! whose board is the built-in SITL, the SITL as its own process on a
//! serial line (a pty), or the board's firmware in the emulated ATmega2560
//! on a serial line. The daemon's status file says how its cycles came.
#![allow(dead_code)]

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The machine kept busy until dropped.
pub struct Load {
    children: Vec<Child>,
    /// Whether the build runs (a C compiler was found).
    pub building: bool,
}

impl Load {
    pub fn start(dir: &Path) -> Load {
        let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
        let mut children = Vec::new();
        for _ in 0..2 * cores {
            children.push(
                Command::new("sh")
                    .args(["-c", "while :; do :; done"])
                    .spawn()
                    .expect("sh"),
            );
        }
        let src = dir.join("load.c");
        let mut c = String::new();
        for i in 0..3000 {
            c.push_str(&format!(
                "int f{i}(int x){{int s=0;for(int j=0;j<x;j++)s+=j*{i}%7;return s;}}\n"
            ));
        }
        std::fs::write(&src, c).unwrap();
        let building = Command::new("cc")
            .arg("--version")
            .stdout(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if building {
            let cmd = format!(
                "while :; do cc -O2 -c {} -o {}; done",
                src.display(),
                dir.join("load.o").display()
            );
            // A group of its own, so the compiler goes with its shell.
            children.push(
                Command::new("sh")
                    .args(["-c", &cmd])
                    .process_group(0)
                    .spawn()
                    .expect("sh"),
            );
        }
        Load { children, building }
    }
}

impl Drop for Load {
    fn drop(&mut self) {
        for c in &mut self.children {
            // The build's shell leads its group (with its compiler); the
            // busy loops are their own.
            let _ = nix::sys::signal::killpg(
                nix::unistd::Pid::from_raw(c.id() as i32),
                nix::sys::signal::Signal::SIGKILL,
            );
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Which board the daemon flies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Board {
    /// `run --sitl`: the board in the daemon's own hub.
    BuiltIn,
    /// `rovpilot sitl --link pty:...` and `run --board serial:...`.
    Serial,
    /// `rovpilot sitl --firmware ELF --link pty:...` and `run --board serial:...`.
    Emulated,
}

impl Board {
    pub fn name(self) -> &'static str {
        match self {
            Board::BuiltIn => "built-in SITL",
            Board::Serial => "serial board (SITL process on a pty)",
            Board::Emulated => "emulated board (firmware in the ATmega2560)",
        }
    }
}

/// A daemon and its board's process, killed when dropped.
pub struct Rig {
    procs: Vec<Child>,
    pub dir: PathBuf,
}

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_rovpilot")
}

fn spawn(dir: &Path, args: &[&str], log: &str) -> Child {
    Command::new(bin())
        .args(args)
        .current_dir(dir)
        .env("XDG_DATA_HOME", dir.join("xdg-data"))
        .env("XDG_CONFIG_HOME", dir.join("xdg-config"))
        .stdout(Stdio::null())
        .stderr(Stdio::from(std::fs::File::create(dir.join(log)).unwrap()))
        .spawn()
        .expect("start rovpilot")
}

impl Rig {
    /// Starts `board` and a daemon on it at `rt_priority` (both processes).
    pub fn start(board: Board, dir: &Path, rt_priority: u8, elf: Option<&Path>) -> Rig {
        let _ = std::fs::remove_dir_all(dir);
        std::fs::create_dir_all(dir).unwrap();
        let rt = rt_priority.to_string();
        let udp = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        let gcs = format!("udpin:{}", udp.local_addr().unwrap());
        drop(udp);
        let mut procs = Vec::new();
        let tty = dir.join("board-tty");
        let serial = format!("serial:{}:115200", tty.display());
        let link = format!("pty:{}", tty.display());
        let elf = elf.map(|e| e.display().to_string()).unwrap_or_default();
        let board_args: Vec<&str> = match board {
            Board::BuiltIn => vec!["--sitl"],
            Board::Serial | Board::Emulated => {
                let mut a = vec!["sitl", "--link", &link, "--rt-priority", &rt];
                if board == Board::Emulated {
                    a.extend(["--firmware", &elf]);
                }
                procs.push(spawn(dir, &a, "board.log"));
                let end = Instant::now() + Duration::from_secs(10);
                while !tty.exists() && Instant::now() < end {
                    std::thread::sleep(Duration::from_millis(20));
                }
                vec!["--board", &serial]
            }
        };
        let mut args = vec!["run"];
        args.extend(board_args);
        args.extend([
            "--gcs",
            &gcs,
            "--web",
            "off",
            "--log",
            "off",
            "--params",
            "p.parm",
            "--status",
            "status.json",
            "--rt-priority",
            &rt,
        ]);
        procs.push(spawn(dir, &args, "daemon.log"));
        Rig {
            procs,
            dir: dir.to_path_buf(),
        }
    }

    /// The status file's `control` object, once it is there.
    pub fn control(&self) -> Option<serde_json::Value> {
        let text = std::fs::read_to_string(self.dir.join("status.json")).ok()?;
        let v: serde_json::Value = serde_json::from_str(&text).ok()?;
        Some(v["control"].clone())
    }

    /// Waits until the loop has run `n` cycles.
    pub fn wait_cycles(&self, n: u64, timeout: Duration) -> bool {
        let end = Instant::now() + timeout;
        while Instant::now() < end {
            if self
                .control()
                .is_some_and(|c| c["cycles"].as_u64().unwrap_or(0) >= n)
            {
                return true;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        false
    }

    /// What the loop did over the next `dur`: cycles, samples missed, the
    /// longest gap between two cycles (ms), gaps over 40 ms.
    pub fn measure(&self, dur: Duration) -> Window {
        let before = self.control().expect("status");
        let mut longest = 0.0f64;
        let end = Instant::now() + dur;
        // The status is rewritten every second with the longest gap since
        // the last; read it more often than that.
        while Instant::now() < end {
            std::thread::sleep(Duration::from_millis(200));
            if let Some(c) = self.control() {
                longest = longest.max(c["window_max_gap_ms"].as_f64().unwrap_or(0.0));
            }
        }
        std::thread::sleep(Duration::from_millis(1100));
        let after = self.control().expect("status");
        longest = longest.max(after["window_max_gap_ms"].as_f64().unwrap_or(0.0));
        let d = |k: &str| after[k].as_u64().unwrap_or(0) - before[k].as_u64().unwrap_or(0);
        let over = |i: usize| {
            after["gaps_over_ms"][i].as_u64().unwrap_or(0)
                - before["gaps_over_ms"][i].as_u64().unwrap_or(0)
        };
        Window {
            cycles: d("cycles"),
            missed: d("missed"),
            longest_gap_ms: longest,
            gaps_over_25ms: over(0),
            gaps_over_40ms: over(2),
        }
    }

    /// The daemon's log (what it said of its priority, among the rest).
    pub fn log(&self) -> String {
        std::fs::read_to_string(self.dir.join("daemon.log")).unwrap_or_default()
    }
}

impl Drop for Rig {
    fn drop(&mut self) {
        for p in self.procs.iter_mut().rev() {
            let _ = p.kill();
            let _ = p.wait();
        }
    }
}

/// One stretch of the loop's life.
#[derive(Debug, Clone, Copy)]
pub struct Window {
    pub cycles: u64,
    pub missed: u64,
    pub longest_gap_ms: f64,
    pub gaps_over_25ms: u64,
    pub gaps_over_40ms: u64,
}
