//! The layering the crate root promises, checked on the source: the pure
//! maths (`model/`, `control/`, `tune/`, `ident/`, `plot/`) imports nothing
//! of the daemon (the simulator, the hub, the transports, the daemon) and no
//! tokio, so it can be tested and benchmarked without sockets.

use std::path::{Path, PathBuf};

const PURE: &[&str] = &["model", "control", "tune", "ident", "plot"];
const FORBIDDEN: &[&str] = &[
    "crate::sitl",
    "crate::hub",
    "crate::endpoint",
    "crate::daemon",
    "crate::scenario",
    "crate::gcs_client",
    "crate::link",
    "tokio",
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn pure_modules_import_nothing_of_the_daemon() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut offences = Vec::new();
    let mut files = Vec::new();
    for m in PURE {
        rust_files(&src.join(m), &mut files);
    }
    assert!(files.len() >= 20, "found only {} files", files.len());
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (i, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for bad in FORBIDDEN {
                if code.contains(bad) {
                    offences.push(format!("{}:{}: {}", f.display(), i + 1, line.trim()));
                }
            }
        }
    }
    assert!(offences.is_empty(), "{}", offences.join("\n"));
}
