//! The board firmware builds with Debian's AVR toolchain through
//! `scripts/build-firmware.sh`, and fits the budget: flash under 64 KB,
//! static RAM under 5 KB of the ATmega2560's 8 KB (the figures avr-size
//! gives, as the script prints them).

use std::process::Command;

fn figure(out: &str, word: &str) -> u64 {
    let at = out
        .find(word)
        .unwrap_or_else(|| panic!("no `{word}` in {out}"));
    out[at + word.len()..]
        .split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no number after `{word}` in {out}"))
}

#[test]
fn firmware_builds_within_its_flash_and_ram_budget() {
    let root = env!("CARGO_MANIFEST_DIR");
    let out = Command::new("bash")
        .arg(format!("{root}/scripts/build-firmware.sh"))
        .output()
        .expect("run scripts/build-firmware.sh");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "build failed:\n{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let flash = figure(&text, "flash");
    let ram = figure(&text, "static RAM");
    eprintln!("firmware: flash {flash} bytes, static RAM {ram} bytes");
    assert!(flash < 64 * 1024, "flash {flash}");
    assert!(ram < 5 * 1024, "RAM {ram}");
    for f in ["rovboard.elf", "rovboard.hex"] {
        assert!(std::path::Path::new(root)
            .join("firmware/build")
            .join(f)
            .is_file());
    }
}
