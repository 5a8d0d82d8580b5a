//! The board's pinned MAVLink headers (`firmware/rovboard/src/mavlink`, made
//! by `scripts/gen-board-mavlink.sh` from `firmware/mavlink/rovboard.xml`):
//! every message in them has the id and CRC extra the daemon's `mavlink`
//! crate (its ardupilotmega dialect) has, so the board and the daemon agree
//! on every frame; and the pinned copy is what the script makes today from
//! the dialect with the venv's pymavlink (stale headers fail).

use std::path::{Path, PathBuf};
use std::process::Command;

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::Message;

fn pinned() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("firmware/rovboard/src/mavlink")
}

/// `#define MAVLINK_MSG_ID_<NAME><suffix> <value>` from a message header.
fn define(text: &str, name: &str, suffix: &str) -> Option<u32> {
    let key = format!("#define MAVLINK_MSG_ID_{name}{suffix} ");
    text.lines()
        .find_map(|l| l.strip_prefix(&key))
        .and_then(|v| v.trim().parse().ok())
}

#[test]
fn each_pinned_message_has_the_daemons_id_and_crc_extra() {
    let dir = pinned().join("rovboard");
    let mut seen = Vec::new();
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let file = path.file_name().unwrap().to_string_lossy().to_string();
        let Some(stem) = file
            .strip_prefix("mavlink_msg_")
            .and_then(|f| f.strip_suffix(".h"))
        else {
            continue;
        };
        let name = stem.to_uppercase();
        let text = std::fs::read_to_string(&path).unwrap();
        let id = define(&text, &name, "").unwrap_or_else(|| panic!("{file}: no id"));
        let crc = define(&text, &name, "_CRC").unwrap_or_else(|| panic!("{file}: no CRC"));
        assert_eq!(
            MavMessage::message_id_from_name(&name),
            Some(id),
            "{name}: id {id} in the board's headers"
        );
        let theirs = MavMessage::extra_crc(id);
        assert_eq!(
            crc,
            u32::from(theirs),
            "{name} ({id}): CRC extra {crc}, the daemon's {theirs}"
        );
        seen.push(format!("{name} {id} crc {crc}"));
    }
    seen.sort();
    eprintln!("{}", seen.join("\n"));
    // The nine the board sends or takes.
    assert_eq!(seen.len(), 9, "{seen:?}");
}

fn files(dir: &Path, under: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, under, out);
        } else {
            out.push(p.strip_prefix(under).unwrap().to_path_buf());
        }
    }
}

#[test]
#[cfg_attr(
    not(feature = "emulator"),
    ignore = "needs the venv of scripts/setup-venv.sh (pymavlink); scripts/test.sh runs it"
)]
fn the_pinned_headers_are_what_the_script_makes_today() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out_dir =
        std::env::temp_dir().join(format!("rovpilot-board-mavlink-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out_dir);
    let out = Command::new("bash")
        .arg(root.join("scripts/gen-board-mavlink.sh"))
        .arg(&out_dir)
        .output()
        .expect("run scripts/gen-board-mavlink.sh");
    assert!(
        out.status.success(),
        "scripts/gen-board-mavlink.sh failed (scripts/setup-venv.sh makes its venv):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (mut fresh, mut kept) = (Vec::new(), Vec::new());
    files(&out_dir, &out_dir, &mut fresh);
    files(&pinned(), &pinned(), &mut kept);
    fresh.sort();
    kept.sort();
    assert_eq!(
        fresh, kept,
        "the pinned folder's files differ: run scripts/gen-board-mavlink.sh"
    );
    for f in &fresh {
        let a = std::fs::read(out_dir.join(f)).unwrap();
        let b = std::fs::read(pinned().join(f)).unwrap();
        assert!(
            a == b,
            "{} is stale: run scripts/gen-board-mavlink.sh and commit",
            f.display()
        );
    }
    eprintln!("{} pinned files match the generator", fresh.len());
    let _ = std::fs::remove_dir_all(&out_dir);
}
