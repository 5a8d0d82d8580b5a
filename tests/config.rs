//! The config file, the state folders and the logs that are always there,
//! as a user meets them through the real binary: which file is read and
//! what wins, errors naming the file, the line and the key, gains kept in
//! the data folder whatever folder the daemon starts from, and recordings
//! per start and per arming within the folder's cap.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::Duration;

use common::{free_udp_port, rovpilot_in, temp_dir};
use rovpilot::gcs_client::Client;

/// A daemon started as a user would (`rovpilot run ARGS` in `cwd`), with
/// its state folders under `home`; killed when dropped.
struct Run {
    child: Child,
    log: PathBuf,
}

impl Run {
    fn start(cwd: &Path, home: &Path, args: &[&str]) -> Run {
        std::fs::create_dir_all(cwd).unwrap();
        let log = cwd.join(format!("daemon-{}.log", free_udp_port()));
        let child = rovpilot_in(cwd)
            .env("XDG_DATA_HOME", home.join("data"))
            .env("XDG_CONFIG_HOME", home.join("config"))
            .args(["run", "--web", "off"])
            .args(args)
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .unwrap();
        Run { child, log }
    }

    fn text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Stops it as systemd does (SIGTERM) and waits for the clean stop.
    fn stop(mut self) -> String {
        let pid = nix::unistd::Pid::from_raw(self.child.id() as i32);
        let _ = nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM);
        let _ = self.child.wait();
        self.text()
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A ground station on `udpin` port `port` (the daemon sends to it), once
/// a vehicle's heartbeat arrives within 10 s.
fn station(port: u16) -> Option<Client> {
    station_within(port, Duration::from_secs(10))
}

fn station_within(port: u16, wait: Duration) -> Option<Client> {
    let mut c = Client::open(&format!("udpin:127.0.0.1:{port}")).ok()?;
    c.wait_vehicle(wait).ok().map(|_| c)
}

fn write(path: &Path, text: &str) -> PathBuf {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
    path.to_path_buf()
}

fn gcs_line(port: u16) -> String {
    format!("gcs = [\"udpout:127.0.0.1:{port}\"]\nsitl = true\n")
}

#[test]
fn the_lookup_order_and_flags_over_keys() {
    let home = temp_dir("cfg-order");
    let cwd = home.join("work");
    let (p_user, p_cwd, p_named, p_flag) = (
        free_udp_port(),
        free_udp_port(),
        free_udp_port(),
        free_udp_port(),
    );
    let user = write(
        &home.join("config/rovpilot/rovpilot.toml"),
        &gcs_line(p_user),
    );
    std::fs::create_dir_all(&cwd).unwrap();

    // Only the user's file: it is read.
    let r = Run::start(&cwd, &home, &[]);
    assert!(station(p_user).is_some(), "{}", r.text());
    let text = r.stop();
    assert!(
        text.contains(&format!("config from {}", user.display())),
        "{text}"
    );

    // ./rovpilot.toml comes before it.
    write(&cwd.join("rovpilot.toml"), &gcs_line(p_cwd));
    let r = Run::start(&cwd, &home, &[]);
    assert!(station(p_cwd).is_some(), "{}", r.text());
    assert!(r.stop().contains("config from ./rovpilot.toml"));

    // --config FILE before both; a flag on the command line over its key.
    let named = write(&home.join("elsewhere.toml"), &gcs_line(p_named));
    let r = Run::start(&cwd, &home, &["--config", named.to_str().unwrap()]);
    assert!(station(p_named).is_some(), "{}", r.text());
    drop(r);
    let flag = format!("udpout:127.0.0.1:{p_flag}");
    let r = Run::start(
        &cwd,
        &home,
        &["--config", named.to_str().unwrap(), "--gcs", &flag],
    );
    assert!(station(p_flag).is_some(), "{}", r.text());
    assert!(
        station_within(p_named, Duration::from_secs(2)).is_none(),
        "the file's gcs is replaced by the flag's, not added to it"
    );
    drop(r);

    // --no-config: none of them.
    let r = Run::start(
        &cwd,
        &home,
        &["--no-config", "--sitl", "--gcs", &flag, "--log", "off"],
    );
    assert!(station(p_flag).is_some(), "{}", r.text());
    assert!(r.stop().contains("no config file (--no-config)"));
}

#[test]
fn bad_files_are_refused_naming_the_file_line_and_key() {
    let dir = temp_dir("cfg-errors");
    let cases: &[(&str, &[&str])] = &[
        (
            "sitl = true\nplnat = \"tf\"\n",
            &[
                ":2: unknown key \"plnat\"",
                "did you mean \"plant\"",
                "board, sitl",
            ],
        ),
        (
            "\n# the tether\nboard = \"serial\"\n",
            &[":3: board:", "serial:PATH[:BAUD]", "udpin:ADDR:PORT"],
        ),
        (
            "gcs = [\"udpout:127.0.0.1:14550\", \"tcpx:5760\"]\n",
            &[":1: gcs:", "`tcpx:5760`", "tcpin:ADDR:PORT"],
        ),
        (
            "board_sends = \"raw\"\n",
            &[":1: board_sends:", "expected imu or attitude"],
        ),
        ("log_max_mb = \"lots\"\n", &[":1: log_max_mb:", "'lots'"]),
        (
            "web_insecure = \"yes\"\n",
            &[":1: web_insecure: expected true or false"],
        ),
        ("web = \"0.0.0.0:http\"\n", &[":1: web:", "or off"]),
        (
            "plant = \"tf\"\nquadratic_drag = 0.1\n",
            &[":2: quadratic_drag:", "first-principles only"],
        ),
        ("sitl = tru\n", &[":1:"]),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let file = write(&dir.join(format!("bad{i}.toml")), text);
        let started = std::time::Instant::now();
        let o = rovpilot_in(&dir)
            .args(["run", "--config", file.to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{text:?} was accepted");
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "refused at start"
        );
        assert!(err.contains(&format!("bad{i}.toml:")), "{text:?}: {err}");
        for w in *want {
            assert!(err.contains(w), "{text:?}: {w:?} not in {err}");
        }
        // `config check` says the same.
        let o = rovpilot_in(&dir)
            .args(["config", "check", file.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(!o.status.success());
        assert!(String::from_utf8_lossy(&o.stderr).contains(want[0]));
    }
    // A named file that is not there.
    let o = rovpilot_in(&dir)
        .args(["run", "--config", "nowhere.toml"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nowhere.toml: No such file"));
}

#[test]
fn the_example_has_every_option_and_is_a_valid_file() {
    let dir = temp_dir("cfg-example");
    let o = rovpilot_in(&dir)
        .args(["config", "example"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let example = String::from_utf8(o.stdout).unwrap();
    // Every flag of `run --help` is there as a key.
    let help = rovpilot_in(&dir).args(["run", "--help"]).output().unwrap();
    let help = String::from_utf8(help.stdout).unwrap();
    // Each option's line starts with its flags: `-x, --name <V>` or `--name`.
    let flags: Vec<String> = help
        .lines()
        .map(str::trim_start)
        .filter(|l| l.starts_with('-'))
        .filter_map(|l| l.split_whitespace().find(|w| w.starts_with("--")))
        .map(|w| {
            w.trim_start_matches("--")
                .trim_end_matches(',')
                .trim_end_matches("...")
                .replace('-', "_")
        })
        // (-v is the command line's verbosity, not a setting.)
        .filter(|f| !["help", "config", "no_config", "verbose"].contains(&f.as_str()))
        .collect();
    assert!(flags.len() > 30, "{flags:?}");
    for f in &flags {
        assert!(
            example.contains(&format!("\n#{f} = ")),
            "{f} missing from the example"
        );
    }
    // Commented out, it reads as an empty file; uncommented, every value
    // is accepted (but the first-principles-only drag, with the tf plant).
    let file = write(&dir.join("example.toml"), &example);
    let o = rovpilot_in(&dir)
        .args(["config", "check", file.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let all: String = example
        .lines()
        .filter(|l| !l.starts_with("#quadratic_drag"))
        .map(|l| match l.strip_prefix('#') {
            Some(rest) if rest.contains(" = ") && !rest.starts_with(' ') => rest.to_string(),
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    let file = write(&dir.join("all.toml"), &all);
    let o = rovpilot_in(&dir)
        .args(["config", "check", file.to_str().unwrap()])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("all accepted"), "{out}");
    assert!(
        out.contains("parameters: /var/lib/rovpilot/rovpilot.parm"),
        "{out}"
    );
}

/// A gain set by a ground station in one folder is there when the daemon
/// starts again from another, and says so.
#[test]
fn gains_live_in_the_data_folder_whatever_the_working_folder() {
    let home = temp_dir("cfg-state");
    let port = free_udp_port();
    let gcs = format!("udpout:127.0.0.1:{port}");
    let parm = home.join("data/rovpilot/rovpilot.parm");

    let r = Run::start(&home.join("a"), &home, &["--sitl", "--gcs", &gcs]);
    let mut c = station(port).expect("a vehicle");
    // The log is written by a thread of its own: the line may follow the
    // vehicle's first heartbeat.
    let said = format!(
        "no parameter file yet at {}: defaults, created on the first PARAM_SET",
        parm.display()
    );
    assert!(
        common::eventually(Duration::from_secs(5), || r.text().contains(&said)),
        "{}",
        r.text()
    );
    assert_eq!(c.set_param("YAW_KP", 321.0).unwrap(), 321.0);
    drop(c);
    r.stop();
    assert!(std::fs::read_to_string(&parm).unwrap().contains("YAW_KP"));

    let r = Run::start(&home.join("b/c"), &home, &["--sitl", "--gcs", &gcs]);
    let mut c = station(port).expect("a vehicle");
    assert_eq!(c.get_param("YAW_KP").unwrap(), 321.0);
    drop(c);
    let text = r.stop();
    assert!(
        text.contains(&format!("parameters from {}", parm.display())),
        "{text}"
    );
    // Nothing was written where it was started.
    for d in ["a", "b/c"] {
        let left: Vec<_> = std::fs::read_dir(home.join(d))
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| !n.starts_with("daemon-") && !n.starts_with("xdg-"))
            .collect();
        assert!(left.is_empty(), "{d}: {left:?}");
    }
    // A checkout's params/ keeps working when it is named, in the config.
    let checkout = home.join("checkout");
    write(&checkout.join("params/rovpilot.parm"), "YAW_KP 111\n");
    write(
        &checkout.join("rovpilot.toml"),
        &format!("params = \"params/rovpilot.parm\"\n{}", gcs_line(port)),
    );
    let r = Run::start(&checkout, &home, &[]);
    let mut c = station(port).expect("a vehicle");
    assert_eq!(c.get_param("YAW_KP").unwrap(), 111.0);
    drop(r);
}

fn tlogs(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".tlog"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Recording is on by default, a file per start and per arming; the
/// folder is kept within the cap and the age, the oldest going first, the
/// user's other files never.
#[test]
fn a_dive_is_recorded_without_asking_within_the_cap() {
    let home = temp_dir("cfg-logs");
    let logs = home.join("data/rovpilot/logs");
    std::fs::create_dir_all(&logs).unwrap();
    // Old recordings of ours: 3 of 400 kB, a year ago and last week; and a
    // file of the user's.
    let week = rovpilot::recorder::utc_stamp(
        std::time::SystemTime::now() - Duration::from_secs(7 * 86_400),
    );
    for name in [
        "rovpilot-20251201-100000.tlog".to_string(),
        "rovpilot-20251202-100000.tlog".to_string(),
        format!("rovpilot-{week}.tlog"),
    ] {
        std::fs::write(logs.join(name), vec![0u8; 400_000]).unwrap();
    }
    std::fs::write(logs.join("survey.tlog"), vec![0u8; 900_000]).unwrap();

    let port = free_udp_port();
    let gcs = format!("udpout:127.0.0.1:{port}");
    let cfg = write(
        &home.join("config/rovpilot/rovpilot.toml"),
        "log_max_mb = 1\nlog_keep_days = 30\n",
    );
    let r = Run::start(&home.join("w"), &home, &["--sitl", "--gcs", &gcs]);
    let mut c = station(port).expect("a vehicle");
    let said = format!("config from {}", cfg.display());
    assert!(
        common::eventually(Duration::from_secs(5), || r.text().contains(&said)),
        "{}",
        r.text()
    );
    let at_start = tlogs(&logs);
    // The year-old ones went (age); last week's and the new one fit in 1 MB.
    assert!(
        !at_start.contains(&"rovpilot-20251201-100000.tlog".to_string())
            && !at_start.contains(&"rovpilot-20251202-100000.tlog".to_string()),
        "{at_start:?}"
    );
    assert!(at_start.contains(&format!("rovpilot-{week}.tlog")));
    assert!(
        at_start.contains(&"survey.tlog".to_string()),
        "never ours to delete"
    );
    assert_eq!(at_start.len(), 3, "{at_start:?}");

    // Arming starts the dive's own file.
    use mavlink::dialects::ardupilotmega::MavCmd;
    std::thread::sleep(Duration::from_millis(1100));
    let ack = c
        .command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0])
        .unwrap();
    assert_eq!(ack, 0, "armed");
    std::thread::sleep(Duration::from_millis(1500));
    drop(c);
    let text = r.stop();
    let after = tlogs(&logs);
    assert_eq!(after.len(), 4, "{after:?}\n{text}");
    assert!(text.contains("armed: recording to"), "{text}");
    let dive = logs.join(after.iter().rfind(|n| n.starts_with("rovpilot-")).unwrap());
    let frames = rovpilot::tlog::read(&dive).unwrap();
    assert!(frames.len() > 50, "the dive's frames are in its own file");
    assert!(
        frames.iter().any(|(_, f)| f.msg_id() == 0
            && f.comp_id() == 1
            && f.payload().get(6).is_some_and(|b| b & 128 != 0)),
        "an armed HEARTBEAT in the dive's file"
    );

    // `log = "off"`: nothing more.
    write(&home.join("w/rovpilot.toml"), "log = \"off\"\n");
    let r = Run::start(&home.join("w"), &home, &["--sitl", "--gcs", &gcs]);
    assert!(station(port).is_some());
    let text = r.stop();
    assert!(text.contains("not recording (log off)"), "{text}");
    assert_eq!(tlogs(&logs), after);
}
