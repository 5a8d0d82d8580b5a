//! Replays the committed fuzz corpus (`fuzz/corpus/TARGET/`) through each
//! target's body on the stable toolchain, so every input the fuzzer ever
//! kept (crashes it found included, once fixed) stays a regression test.

use std::path::Path;

#[test]
fn every_corpus_input_passes_its_target() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus");
    let mut total = 0;
    for (name, target) in rovpilot::fuzzing::TARGETS {
        let dir = root.join(name);
        let files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file())
            .collect();
        assert!(!files.is_empty(), "{name}: no corpus");
        for f in &files {
            let data = std::fs::read(f).unwrap();
            let r = std::panic::catch_unwind(|| target(&data));
            assert!(r.is_ok(), "{name}: {} fails", f.display());
        }
        total += files.len();
    }
    assert!(total >= rovpilot::fuzzing::TARGETS.len());
}

#[test]
fn every_target_has_a_fuzz_binary() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    for (name, _) in rovpilot::fuzzing::TARGETS {
        let src = root.join("fuzz_targets").join(format!("{name}.rs"));
        let body = std::fs::read_to_string(&src).unwrap();
        assert!(
            body.contains(&format!("rovpilot::fuzzing::{name}(")),
            "{}",
            src.display()
        );
        assert!(
            manifest.contains(&format!("name = \"{name}\"")),
            "{name} not in fuzz/Cargo.toml"
        );
    }
}
