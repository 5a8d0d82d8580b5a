//! The layering the crate root promises, checked on the source:
//! - the maths (`model/`, `control/`, `tune/`, `sensors/`, `mixer`)
//!   imports nothing of the daemon, the wire, the files, the vehicle or the
//!   tools, and no tokio, so it can be tested and benchmarked without sockets;
//! - the engineering workflow (`ident/`, `plot/`) may read logs (the wire's
//!   frames, `.tlog`s) but nothing of the daemon or the vehicle;
//! - the wire (`mav/`, `router`) imports only the maths' neighbours it
//!   needs (no daemon, no vehicle, no tokio);
//! - the log server (`logs/`) and the recorder are synchronous, file I/O only: no daemon, no
//!   tokio, no vehicle, and no clock of its own (it is handed the daemon's
//!   time, so its pacing replays the same in a test);
//! - the vehicle (`vehicle/`) is a pure state machine: no daemon, no tokio,
//!   and no clock of its own (it is handed the daemon's time and the wall
//!   time), so every behaviour replays the same in a test;
//! - inside `tune/`, imports go one way (no two files import each other);
//! - out-of-line unit tests are named `*_tests.rs`; they may use what the
//!   code they test may not (a vehicle test flies the SITL board).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The daemon's modules, and tokio.
const DAEMON: &[&str] = &[
    "crate::sitl",
    "crate::hub",
    "crate::endpoint",
    "crate::daemon",
    "crate::web",
    "crate::scenario",
    "crate::gcs_client",
    "crate::link",
    "crate::workflow",
    "tokio",
];

/// Reading a clock: what the vehicle must be handed instead.
const CLOCKS: &[&str] = &["Instant::now", "SystemTime::now", "SystemTime::UNIX_EPOCH"];

struct Layer {
    name: &'static str,
    /// Folders or `.rs` files under `src/`.
    modules: &'static [&'static str],
    forbidden: &'static [&'static [&'static str]],
}

const LAYERS: &[Layer] = &[
    Layer {
        name: "maths",
        modules: &["model", "control", "tune", "sensors", "mixer.rs"],
        forbidden: &[
            DAEMON,
            &[
                "crate::vehicle",
                "crate::mav",
                "crate::router",
                "crate::params",
                "crate::signing",
                "crate::tlog",
            ],
        ],
    },
    Layer {
        name: "workflow",
        modules: &["ident", "plot"],
        forbidden: &[DAEMON, &["crate::vehicle"]],
    },
    Layer {
        name: "wire",
        modules: &["mav", "router.rs"],
        forbidden: &[DAEMON, &["crate::vehicle", "crate::params"]],
    },
    Layer {
        name: "log server and recorder",
        modules: &["logs", "recorder"],
        forbidden: &[
            DAEMON,
            &["crate::vehicle", "Instant::now", "SystemTime::now"],
        ],
    },
    Layer {
        name: "vehicle",
        modules: &["vehicle"],
        forbidden: &[DAEMON, CLOCKS],
    },
];

fn rust_files(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_file() {
        out.push(path.to_path_buf());
        return;
    }
    for e in std::fs::read_dir(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())) {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn is_test_file(p: &Path) -> bool {
    p.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.ends_with("_tests.rs"))
}

/// The code of a file's lines (comments cut), with their numbers, up to its
/// inline `#[cfg(test)]` module.
fn code_lines(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("#[cfg(test)]") && !line.starts_with(' ') {
            break;
        }
        let code = line.split("//").next().unwrap_or("");
        out.push((i + 1, code.to_string()));
    }
    out
}

#[test]
fn every_layer_imports_only_what_it_may() {
    let mut offences = Vec::new();
    for layer in LAYERS {
        let mut files = Vec::new();
        for m in layer.modules {
            rust_files(&src().join(m), &mut files);
        }
        assert!(!files.is_empty(), "layer {} has no files", layer.name);
        for f in files.iter().filter(|f| !is_test_file(f)) {
            let text = std::fs::read_to_string(f).unwrap();
            for (n, code) in code_lines(&text) {
                for bad in layer.forbidden.iter().flat_map(|l| l.iter()) {
                    if code.contains(bad) {
                        offences.push(format!(
                            "{} layer: {}:{n}: `{bad}` in {}",
                            layer.name,
                            f.display(),
                            code.trim()
                        ));
                    }
                }
            }
        }
    }
    assert!(offences.is_empty(), "{}", offences.join("\n"));
}

#[test]
fn the_checks_see_what_they_check() {
    // A forbidden word in code is found, in a comment it is not, and an
    // inline test module is left out.
    let text = "use crate::sitl::board; // tokio\n#[cfg(test)]\nmod tests { use tokio; }\n";
    let lines = code_lines(text);
    assert_eq!(lines.len(), 1);
    assert!(lines[0].1.contains("crate::sitl") && !lines[0].1.contains("tokio"));
    assert!(is_test_file(Path::new("src/vehicle/hold_tests.rs")));
    assert!(!is_test_file(Path::new("src/vehicle/heading.rs")));
}

#[test]
fn the_tuners_files_import_one_way() {
    let dir = src().join("tune");
    let mut files = Vec::new();
    rust_files(&dir, &mut files);
    let names: BTreeSet<String> = files
        .iter()
        .filter_map(|f| f.file_stem()?.to_str().map(str::to_string))
        .filter(|n| n != "mod")
        .collect();
    let mut uses: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let me = f.file_stem().unwrap().to_str().unwrap().to_string();
        if me == "mod" || is_test_file(f) {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        for (_, code) in code_lines(&text) {
            for other in &names {
                let a = format!("super::{other}");
                let b = format!("crate::tune::{other}");
                let hit = |pat: &str| {
                    code.match_indices(pat).any(|(i, _)| {
                        let next = code[i + pat.len()..].chars().next();
                        !next.is_some_and(|c| c.is_alphanumeric() || c == '_')
                    })
                };
                if *other != me && (hit(&a) || hit(&b)) {
                    uses.entry(me.clone()).or_default().insert(other.clone());
                }
            }
        }
    }
    assert!(uses.contains_key("ga"), "found no imports at all: {uses:?}");
    let mut cycles = Vec::new();
    for (a, used) in &uses {
        for b in used {
            if uses.get(b).is_some_and(|u| u.contains(a)) && a < b {
                cycles.push(format!("{a} <-> {b}"));
            }
        }
    }
    assert!(cycles.is_empty(), "import cycles in tune/: {cycles:?}");
}

#[test]
fn unit_test_files_follow_one_naming_convention() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let bad: Vec<String> = files
        .iter()
        .filter(|f| {
            let n = f.file_name().unwrap().to_str().unwrap();
            n.contains("test") && !n.ends_with("_tests.rs")
        })
        .map(|f| f.display().to_string())
        .collect();
    assert!(
        bad.is_empty(),
        "unit-test files are named <subject>_tests.rs: {bad:?}"
    );
}
