//! The default build needs nothing but a Rust toolchain: no crate that
//! compiles C against system libraries (the AVR emulator's `simavr-ffi`, and
//! `bindgen`/`clang-sys`, which need libclang) is in the dependency tree of
//! the default feature set, for the build or at run time. The emulator stays
//! behind the opt-in `emulator` feature, so it cannot come back by accident.

use std::process::Command;

/// The packages `cargo tree` lists for the default features, one name a line.
fn default_tree() -> String {
    let out = Command::new(env!("CARGO"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "tree",
            "--offline",
            "--edges",
            "normal,build",
            "--prefix",
            "none",
            "--format",
            "{p}",
        ])
        .output()
        .expect("run cargo tree");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

#[test]
fn default_features_pull_in_no_system_library_build() {
    let tree = default_tree();
    let names: Vec<&str> = tree
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert!(names.contains(&"tokio"), "no tokio in the tree?\n{tree}");
    for banned in [
        "simavr-ffi",
        "bindgen",
        "clang-sys",
        "libudev-sys",
        "pkg-config",
    ] {
        assert!(
            !names.contains(&banned),
            "`{banned}` is in the default build's dependency tree:\n{tree}"
        );
    }
}

#[test]
fn the_emulator_feature_brings_the_emulator() {
    let out = Command::new(env!("CARGO"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "tree",
            "--offline",
            "--features",
            "emulator",
            "--prefix",
            "none",
            "-i",
            "simavr-ffi",
        ])
        .output()
        .expect("run cargo tree");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("rovpilot"),
        "simavr-ffi is not a dependency with --features emulator: {text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
