//! Installed as a service: `scripts/install.sh --root <scratch> --bin <this
//! build's binary> --no-build` and what lands where. The binary, the unit,
//! the udev rule, the sysusers.d file and the config at their paths with
//! their modes; the unit's ExecStart naming the installed binary (rewritten
//! for `--prefix`); a second run leaving a changed config alone; uninstall
//! removing the files and keeping the config. The unit passes
//! `systemd-analyze verify` where that tool exists (its warnings count as
//! failures: it exits 0 on an unknown key) and has the service's keys in any
//! case; the udev rule's lines are well-formed and name the board
//! `/dev/rovboard` for each USB id; the sysusers.d file makes the user in
//! dialout (`systemd-sysusers --root`, where it exists); the script is
//! shellcheck-clean where shellcheck exists.

mod common;

use std::collections::BTreeMap;
use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn script() -> PathBuf {
    repo().join("scripts/install.sh")
}

/// `scripts/install.sh ARGS`, its output; panics with it when it fails.
fn install(args: &[&str]) -> String {
    let out = Command::new("bash")
        .arg(script())
        .args(args)
        .output()
        .expect("run scripts/install.sh");
    let text = both(&out);
    assert!(
        out.status.success(),
        "scripts/install.sh {args:?} failed ({}):\n{text}",
        out.status
    );
    text
}

fn both(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Installs this test's binary into `root` with the extra arguments.
fn install_into(root: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "--root",
        root.to_str().unwrap(),
        "--bin",
        env!("CARGO_BIN_EXE_rovpilot"),
        "--no-build",
    ];
    args.extend_from_slice(extra);
    install(&args)
}

fn mode(p: &Path) -> u32 {
    fs::metadata(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .permissions()
        .mode()
        & 0o7777
}

fn have(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

/// The files the script installs (relative to the root) with their modes,
/// for the default prefix.
const FILES: [(&str, u32); 5] = [
    ("usr/bin/rovpilot", 0o755),
    ("lib/systemd/system/rovpilot.service", 0o644),
    ("lib/udev/rules.d/99-rovboard.rules", 0o644),
    ("usr/lib/sysusers.d/rovpilot.conf", 0o644),
    ("usr/share/doc/rovpilot/install.md", 0o644),
];
const CONFIG: &str = "etc/rovpilot/rovpilot.toml";
const EXEC: &str = " run --config /etc/rovpilot/rovpilot.toml";

#[test]
fn installs_into_a_scratch_root_keeps_the_config_and_uninstalls() {
    let root = common::temp_dir("install-root");
    let said = install_into(&root, &[]);
    for (rel, want) in FILES.iter().chain([(CONFIG, 0o644)].iter()) {
        let p = root.join(rel);
        assert!(p.is_file(), "{rel} not installed:\n{said}");
        assert_eq!(mode(&p), *want, "{rel}'s mode is {:o}", mode(&p));
    }
    assert_eq!(
        fs::read(root.join("usr/bin/rovpilot")).unwrap(),
        fs::read(env!("CARGO_BIN_EXE_rovpilot")).unwrap(),
        "the installed binary is not the one given with --bin"
    );
    for (rel, src) in [
        (
            "lib/udev/rules.d/99-rovboard.rules",
            "dist/99-rovboard.rules",
        ),
        ("usr/lib/sysusers.d/rovpilot.conf", "dist/rovpilot.sysusers"),
        (CONFIG, "dist/rovpilot.toml"),
    ] {
        assert_eq!(
            fs::read_to_string(root.join(rel)).unwrap(),
            fs::read_to_string(repo().join(src)).unwrap(),
            "{rel} is not {src}"
        );
    }
    let unit = parse_unit(&fs::read_to_string(root.join(FILES[1].0)).unwrap()).unwrap();
    let exec = one(&unit, "Service", "ExecStart");
    assert_eq!(exec, format!("/usr/bin/rovpilot{EXEC}"));
    let bin = root.join(exec.split(' ').next().unwrap().trim_start_matches('/'));
    assert!(
        bin.is_file() && mode(&bin) & 0o111 == 0o111,
        "ExecStart's {} is not the installed binary",
        bin.display()
    );
    // No user database written into a scratch root.
    assert!(!root.join("etc/passwd").exists(), "etc/passwd written");

    // The user's config survives a second run; the rest is installed again.
    let mine = "# mine\nboard = \"serial:/dev/ttyUSB3:57600\"\n";
    fs::write(root.join(CONFIG), mine).unwrap();
    fs::remove_file(root.join(FILES[2].0)).unwrap();
    let said = install_into(&root, &[]);
    assert_eq!(fs::read_to_string(root.join(CONFIG)).unwrap(), mine);
    assert!(
        said.contains("kept"),
        "the second run does not say the config is kept:\n{said}"
    );
    for (rel, want) in FILES {
        assert_eq!(mode(&root.join(rel)), want, "{rel} after the second run");
    }

    let said = install(&["--root", root.to_str().unwrap(), "--uninstall"]);
    for (rel, _) in FILES {
        assert!(
            !root.join(rel).exists(),
            "{rel} left by --uninstall:\n{said}"
        );
    }
    assert_eq!(
        fs::read_to_string(root.join(CONFIG)).unwrap(),
        mine,
        "--uninstall touched the config"
    );
    // Uninstalling twice is fine too.
    install(&["--root", root.to_str().unwrap(), "--uninstall"]);
    let _ = fs::remove_dir_all(&root);
}

#[test]
fn a_prefix_moves_the_binary_and_the_units_exec_start() {
    let root = common::temp_dir("install-prefix");
    install_into(&root, &["--prefix", "/usr/local"]);
    let bin = root.join("usr/local/bin/rovpilot");
    assert_eq!(mode(&bin), 0o755);
    assert!(!root.join("usr/bin/rovpilot").exists());
    let text = fs::read_to_string(root.join(FILES[1].0)).unwrap();
    let unit = parse_unit(&text).unwrap();
    assert_eq!(
        one(&unit, "Service", "ExecStart"),
        format!("/usr/local/bin/rovpilot{EXEC}")
    );
    assert_eq!(
        one(&unit, "Unit", "Documentation"),
        "file:///usr/local/share/doc/rovpilot/install.md"
    );
    assert!(root
        .join("usr/local/share/doc/rovpilot/install.md")
        .is_file());
    // Uninstall without --prefix finds the binary through the unit.
    install(&["--root", root.to_str().unwrap(), "--uninstall"]);
    assert!(!bin.exists(), "--uninstall left {}", bin.display());
    assert!(!root.join(FILES[1].0).exists());
    let _ = fs::remove_dir_all(&root);
}

#[test]
fn bad_arguments_are_refused() {
    for args in [
        vec!["--prefix", "usr"],
        vec!["--frobnicate"],
        vec!["--root"],
        vec!["--root", "/tmp/x", "--bin", "/nonexistent/rovpilot"],
    ] {
        let out = Command::new("bash")
            .arg(script())
            .args(&args)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?} accepted:\n{}", both(&out));
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("install.sh: "),
            "{args:?}: no reason given:\n{}",
            both(&out)
        );
    }
}

/// A unit file's sections and their keys' values, in order (a key may
/// repeat). Err names the line that is neither a section, a `Key=value`
/// nor a comment.
type Unit = BTreeMap<String, Vec<(String, String)>>;

fn parse_unit(text: &str) -> Result<Unit, String> {
    let mut unit = Unit::new();
    let mut section: Option<String> = None;
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with(';') {
            continue;
        }
        if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            if !["Unit", "Service", "Install"].contains(&name) {
                return Err(format!("line {}: section [{name}]", n + 1));
            }
            section = Some(name.to_string());
            unit.entry(name.to_string()).or_default();
            continue;
        }
        let Some((k, v)) = line.split_once('=') else {
            return Err(format!("line {}: not Key=value: {line}", n + 1));
        };
        let k = k.trim();
        if k.is_empty() || !k.chars().all(|c| c.is_ascii_alphanumeric()) {
            return Err(format!("line {}: bad key `{k}`", n + 1));
        }
        let Some(s) = &section else {
            return Err(format!("line {}: key before any section", n + 1));
        };
        unit.get_mut(s)
            .unwrap()
            .push((k.to_string(), v.trim().to_string()));
    }
    Ok(unit)
}

/// Every value of `key` in `section`.
fn all<'a>(unit: &'a Unit, section: &str, key: &str) -> Vec<&'a str> {
    unit.get(section)
        .map(|kv| {
            kv.iter()
                .filter(|(k, _)| k == key)
                .map(|(_, v)| v.as_str())
                .collect()
        })
        .unwrap_or_default()
}

/// The one value of `key` in `section`; panics when there is none or more.
fn one(unit: &Unit, section: &str, key: &str) -> String {
    let v = all(unit, section, key);
    assert_eq!(v.len(), 1, "[{section}] {key}: {v:?}");
    v[0].to_string()
}

/// What is wrong with the unit's keys, for rovpilot's service.
fn unit_problems(unit: &Unit) -> Vec<String> {
    let mut bad = Vec::new();
    let mut want = |section: &str, key: &str, ok: &dyn Fn(&str) -> bool, what: &str| {
        let v = all(unit, section, key);
        if v.len() != 1 || !ok(v[0]) {
            bad.push(format!("[{section}] {key}={v:?}, want {what}"));
        }
    };
    let is = |s: &'static str| move |v: &str| v == s;
    let lists = |s: &'static str| move |v: &str| v.split_whitespace().any(|w| w == s);
    want("Unit", "After", &lists("network.target"), "network.target");
    want("Service", "User", &is("rovpilot"), "rovpilot");
    want(
        "Service",
        "SupplementaryGroups",
        &lists("dialout"),
        "dialout",
    );
    want(
        "Service",
        "ExecStart",
        &|v: &str| v.starts_with('/') && v.ends_with(EXEC),
        "/…/bin/rovpilot run --config /etc/rovpilot/rovpilot.toml",
    );
    want("Service", "Restart", &is("on-failure"), "on-failure");
    want("Service", "StateDirectory", &is("rovpilot"), "rovpilot");
    want(
        "Service",
        "WorkingDirectory",
        &is("/var/lib/rovpilot"),
        "/var/lib/rovpilot",
    );
    want("Service", "KillSignal", &is("SIGTERM"), "SIGTERM");
    want(
        "Service",
        "TimeoutStopSec",
        &|v: &str| v.parse::<u32>().is_ok_and(|s| (2..=90).contains(&s)),
        "2 to 90 s",
    );
    want("Service", "NoNewPrivileges", &is("yes"), "yes");
    want("Service", "PrivateTmp", &is("yes"), "yes");
    want("Service", "ProtectSystem", &is("strict"), "strict");
    want(
        "Install",
        "WantedBy",
        &lists("multi-user.target"),
        "multi-user.target",
    );
    // Nothing that takes the serial port away.
    for (key, off) in [("PrivateDevices", "yes"), ("DevicePolicy", "closed")] {
        if all(unit, "Service", key).contains(&off) {
            bad.push(format!("[Service] {key}={off} hides /dev/rovboard"));
        }
    }
    if !all(unit, "Service", "DeviceAllow").is_empty() {
        bad.push("[Service] DeviceAllow= restricts devices (not tried with ttyACM/ttyUSB)".into());
    }
    bad
}

/// `systemd-analyze verify` on `unit_text` with ExecStart pointing at
/// `bin`: its complaints (it exits 0 on an unknown key or a bad value, so
/// its stderr lines about the unit count).
fn systemd_verify(unit_text: &str, bin: &Path, dir: &Path) -> Result<(), String> {
    fs::create_dir_all(dir).unwrap();
    let exec = unit_text
        .lines()
        .find_map(|l| l.strip_prefix("ExecStart="))
        .and_then(|v| v.split(' ').next())
        .expect("ExecStart");
    let text = unit_text.replace(
        &format!("ExecStart={exec} "),
        &format!("ExecStart={} ", bin.display()),
    );
    let path = dir.join("rovpilot.service");
    fs::write(&path, text).unwrap();
    let out = Command::new("systemd-analyze")
        .args(["verify", "--man=no"])
        .arg(&path)
        .output()
        .expect("run systemd-analyze");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let about: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("rovpilot.service"))
        .collect();
    if out.status.success() && about.is_empty() {
        Ok(())
    } else {
        Err(format!("status {}:\n{}", out.status, both(&out)))
    }
}

#[test]
fn the_unit_is_a_systemd_unit_with_the_services_keys() {
    let root = common::temp_dir("install-unit");
    install_into(&root, &[]);
    let text = fs::read_to_string(root.join(FILES[1].0)).unwrap();
    let unit = parse_unit(&text).unwrap_or_else(|e| panic!("the installed unit: {e}"));
    let bad = unit_problems(&unit);
    assert!(bad.is_empty(), "the installed unit:\n{}", bad.join("\n"));

    // The checks can fail: a broken unit is caught by each.
    let broken = text
        .replace("Restart=on-failure", "Restart=sometimes")
        .replace(
            "NoNewPrivileges=yes",
            "NoNewPrivileges=yes\nNoNewPrivilege=yes",
        );
    let broken_unit = parse_unit(&broken).unwrap();
    assert!(!unit_problems(&broken_unit).is_empty());
    assert!(parse_unit("[Service]\nExecStart /usr/bin/x\n").is_err());

    if have("systemd-analyze") {
        let bin = root.join("usr/bin/rovpilot");
        systemd_verify(&text, &bin, &root.join("verify-good"))
            .unwrap_or_else(|e| panic!("systemd-analyze verify on the installed unit: {e}"));
        let caught = systemd_verify(&broken, &bin, &root.join("verify-bad"));
        assert!(
            caught.is_err(),
            "systemd-analyze verify passed a unit with Restart=sometimes and NoNewPrivilege="
        );
    } else {
        eprintln!(
            "systemd-analyze not found (Debian package `systemd`): `systemd-analyze verify` \
             not run; the unit's keys checked by the INI parse only"
        );
    }
    let _ = fs::remove_dir_all(&root);
}

/// The USB ids (vendor, product) the udev rule must name the board for.
const USB_IDS: [(&str, &str); 9] = [
    ("2341", "0010"), // Arduino Mega 2560
    ("2341", "0042"), // Arduino Mega 2560 R3
    ("2a03", "0010"), // Arduino SRL Mega 2560
    ("2a03", "0042"), // Arduino SRL Mega 2560 R3
    ("1a86", "7523"), // CH340
    ("0403", "6001"), // FTDI FT232R
    ("0403", "6015"), // FTDI FT-X
    ("10c4", "ea60"), // Silicon Labs CP210x
    ("067b", "2303"), // Prolific PL2303
];

/// One udev rule line's `KEY OP "VALUE"` pairs; Err says what is malformed.
fn parse_rule(line: &str) -> Result<Vec<(String, String, String)>, String> {
    let mut pairs = Vec::new();
    for part in line.split(',') {
        let part = part.trim();
        let at = part
            .find(['=', '!', '+', ':', '-'])
            .ok_or(format!("no operator in `{part}`"))?;
        let (key, rest) = part.split_at(at);
        let op = ["==", "!=", "+=", "-=", ":=", "="]
            .into_iter()
            .find(|op| rest.starts_with(op))
            .ok_or(format!("bad operator in `{part}`"))?;
        let value = &rest[op.len()..];
        let ok_key = !key.is_empty()
            && key.chars().all(|c| {
                c.is_ascii_uppercase()
                    || c == '_'
                    || c == '{'
                    || c == '}'
                    || c.is_ascii_alphanumeric()
            });
        if !ok_key {
            return Err(format!("bad key `{key}`"));
        }
        let inner = value
            .strip_prefix('"')
            .and_then(|v| v.strip_suffix('"'))
            .ok_or(format!("value not quoted in `{part}`"))?;
        if inner.contains('"') {
            return Err(format!("stray quote in `{part}`"));
        }
        pairs.push((key.to_string(), op.to_string(), inner.to_string()));
    }
    Ok(pairs)
}

#[test]
fn the_udev_rule_names_the_board_for_each_usb_id() {
    let text = fs::read_to_string(repo().join("dist/99-rovboard.rules")).unwrap();
    let mut seen = Vec::new();
    let mut previous = "";
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            previous = line;
            continue;
        }
        let at = format!("dist/99-rovboard.rules line {}", n + 1);
        assert!(
            previous.starts_with("# "),
            "{at}: no comment saying what it is"
        );
        let pairs = parse_rule(line).unwrap_or_else(|e| panic!("{at}: {e}"));
        let get = |key: &str, op: &str| {
            let v: Vec<&str> = pairs
                .iter()
                .filter(|(k, o, _)| k == key && o == op)
                .map(|(_, _, v)| v.as_str())
                .collect();
            assert_eq!(v.len(), 1, "{at}: {key}{op} {v:?}");
            v[0].to_string()
        };
        assert_eq!(get("SUBSYSTEM", "=="), "tty", "{at}");
        assert_eq!(get("SYMLINK", "+="), "rovboard", "{at}");
        assert_eq!(get("GROUP", "="), "dialout", "{at}");
        assert_eq!(get("MODE", "="), "0660", "{at}");
        let vid = get("ATTRS{idVendor}", "==");
        let pid = get("ATTRS{idProduct}", "==");
        for id in [&vid, &pid] {
            assert!(
                id.len() == 4
                    && id
                        .chars()
                        .all(|c| c.is_ascii_digit() || ('a'..='f').contains(&c)),
                "{at}: USB id `{id}` (udev compares lower-case hex)"
            );
        }
        assert!(
            !seen.contains(&(vid.clone(), pid.clone())),
            "{at}: {vid}:{pid} twice"
        );
        seen.push((vid, pid));
        previous = line;
    }
    for (vid, pid) in USB_IDS {
        assert!(
            seen.contains(&(vid.to_string(), pid.to_string())),
            "no rule for {vid}:{pid}"
        );
    }
    // The checks can fail.
    assert!(parse_rule(r#"SUBSYSTEM=="tty", SYMLINK+=rovboard"#).is_err());
    assert!(parse_rule(r#"SUBSYSTEM="tty" ATTRS{idVendor}=="2341""#).is_err());
    // The file says what happens with two boards, and how to pin one.
    assert!(text.contains("ATTRS{serial}") && text.contains("udevadm info"));
}

#[test]
fn the_sysusers_file_makes_a_system_user_in_dialout() {
    let text = fs::read_to_string(repo().join("dist/rovpilot.sysusers")).unwrap();
    let lines: Vec<Vec<&str>> = text
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| l.split_whitespace().collect())
        .collect();
    assert!(lines.iter().any(|l| l[..2] == ["u", "rovpilot"]), "{text}");
    assert!(
        lines.iter().any(|l| l[..] == ["m", "rovpilot", "dialout"]),
        "{text}"
    );
    if !have("systemd-sysusers") {
        eprintln!("systemd-sysusers not found: the sysusers.d file checked by its lines only");
        return;
    }
    let root = common::temp_dir("install-sysusers");
    install_into(&root, &[]);
    fs::create_dir_all(root.join("etc")).unwrap();
    let out = Command::new("systemd-sysusers")
        .arg(format!("--root={}", root.display()))
        .arg("rovpilot.conf")
        .output()
        .unwrap();
    assert!(out.status.success(), "systemd-sysusers: {}", both(&out));
    let passwd = fs::read_to_string(root.join("etc/passwd")).unwrap();
    let user = passwd
        .lines()
        .find(|l| l.starts_with("rovpilot:"))
        .unwrap_or_else(|| panic!("no rovpilot in etc/passwd:\n{passwd}"));
    let f: Vec<&str> = user.split(':').collect();
    assert_eq!(f[5], "/var/lib/rovpilot", "{user}");
    assert!(f[6].ends_with("nologin"), "{user}");
    assert!(
        f[2].parse::<u32>().unwrap() < 1000,
        "not a system user: {user}"
    );
    let group = fs::read_to_string(root.join("etc/group")).unwrap();
    let dialout = group
        .lines()
        .find(|l| l.starts_with("dialout:"))
        .unwrap_or_else(|| panic!("no dialout in etc/group:\n{group}"));
    assert!(
        dialout
            .rsplit(':')
            .next()
            .unwrap()
            .split(',')
            .any(|m| m == "rovpilot"),
        "rovpilot not in dialout: {dialout}"
    );
    let _ = fs::remove_dir_all(&root);
}

#[test]
fn the_service_config_sets_the_services_folders() {
    // The daemon's own check of the file the service reads: every key
    // known and accepted, and the state where the unit lets it write.
    let file = repo().join("dist/rovpilot.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_rovpilot"))
        .args(["config", "check"])
        .arg(&file)
        .env("XDG_DATA_HOME", "/nonexistent-data-home")
        .output()
        .unwrap();
    let text = both(&out);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("all accepted"), "{text}");
    assert!(
        text.contains("parameters: /var/lib/rovpilot/rovpilot.parm"),
        "{text}"
    );
    assert!(
        text.contains("logs:       /var/lib/rovpilot/logs"),
        "{text}"
    );
    let toml = fs::read_to_string(&file).unwrap();
    assert!(toml.contains("\nboard = \"serial:/dev/rovboard:115200\"\n"));
}

#[test]
fn the_script_is_shellcheck_clean() {
    if !have("shellcheck") {
        eprintln!("shellcheck not found: scripts/install.sh not checked");
        return;
    }
    let out = Command::new("shellcheck")
        .arg(script())
        .output()
        .expect("run shellcheck");
    assert!(
        out.status.success(),
        "shellcheck scripts/install.sh:\n{}",
        both(&out)
    );
}
