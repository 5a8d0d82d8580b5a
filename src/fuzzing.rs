//! The bodies of the fuzz targets (`fuzz/fuzz_targets/`), one per place
//! bytes from outside enter, kept in the library so that `tests/fuzz_corpus.rs`
//! replays the committed corpus on the stable toolchain at every test run.
//!
//! In: arbitrary bytes. Out: nothing, or a panic when a property breaks.
//! Each target checks more than "no panic": the property a user relies on.

use crate::mav::{Frame, Splitter};
use crate::params::Param;
use crate::params::ParamStore;
use crate::router::Router;
use crate::signing::{SignPolicy, Signer, Verdict};
use crate::vehicle::Vehicle;

/// A fuzz target's body.
pub type Target = fn(&[u8]);

/// Every target by name, as `fuzz/fuzz_targets/NAME.rs` calls it.
pub const TARGETS: &[(&str, Target)] = &[
    ("splitter_router", splitter_router),
    ("endpoint_rx", endpoint_rx),
    ("vehicle", vehicle),
    ("logs", logs),
    ("signing", signing),
    ("parm", parm),
    ("tlog", tlog),
    ("scenario", scenario),
    ("model", model),
    ("csv", csv),
];

fn split_all(data: &[u8]) -> Vec<Frame> {
    let mut frames = Vec::new();
    Splitter::new().push(data, |f| frames.push(f));
    frames
}

/// The splitter and the router: every frame found is a whole frame on its
/// own, and routing never sends a frame back where it came from.
pub fn splitter_router(data: &[u8]) {
    let mut router = Router::new();
    let links = [0, 1, 2, 3];
    for (i, f) in split_all(data).iter().enumerate() {
        let again = split_all(f.bytes());
        assert_eq!(again.len(), 1, "a frame re-split is one frame");
        assert_eq!(again[0].bytes(), f.bytes());
        let from = 1 + (i % 3) as u32;
        router.learn(from, f);
        router.for_each_destination(from, f, &links, |to| {
            assert_ne!(to, from, "routed back to its sender");
        });
    }
}

/// An endpoint's receive path: however the bytes are cut into reads (a
/// serial port's, a TCP stream's), the same frames come out, and the bytes
/// held waiting stay bounded.
pub fn endpoint_rx(data: &[u8]) {
    let Some((&seed, rest)) = data.split_first() else {
        return;
    };
    let whole: Vec<Vec<u8>> = split_all(rest).iter().map(|f| f.bytes().to_vec()).collect();
    let mut s = Splitter::new();
    let mut cut = Vec::new();
    let mut at = 0;
    let mut k = seed as usize;
    while at < rest.len() {
        k = k.wrapping_mul(1_103_515_245).wrapping_add(12_345);
        let n = 1 + (k >> 8) % 64;
        let end = (at + n).min(rest.len());
        s.push(&rest[at..end], |f| cut.push(f.bytes().to_vec()));
        assert!(
            s.pending() <= crate::mav::MAX_FRAME_LEN,
            "held {}",
            s.pending()
        );
        at = end;
    }
    assert_eq!(cut, whole, "frames depend on how the stream was cut");
}

/// The vehicle's message handlers, fed frames as from a ground station and
/// from the board: thruster outputs stay within the PWM limits.
pub fn vehicle(data: &[u8]) {
    let mut v = Vehicle::new(ParamStore::default());
    let (lo, hi) = (
        v.params().value(Param::MOT_PWM_MIN) as u16,
        v.params().value(Param::MOT_PWM_MAX) as u16,
    );
    let mut now_us = 0;
    for (i, f) in split_all(data).iter().enumerate() {
        now_us += 20_000;
        v.handle_frame(f, i % 2 == 1, now_us);
        v.tick(now_us);
        for pwm in v.outputs() {
            assert!((lo..=hi).contains(&pwm), "output {pwm} outside {lo}..{hi}");
        }
        let _ = v.take_frames().count();
        let _ = v.take_persist().count();
    }
}

/// The log folder of [`logs`]: two logs whose byte at offset `o` is
/// `o % 251`, the second the current one (made again when erased).
fn fuzz_log_dir() -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rovpilot-fuzz-logs-{}", std::process::id()));
    for (name, size) in [(FUZZ_LOGS[0], 1000), (FUZZ_LOGS[1], 2000)] {
        let path = dir.join(name);
        if !path.exists() {
            let _ = std::fs::create_dir_all(&dir);
            let bytes: Vec<u8> = (0..size).map(|o| (o % 251) as u8).collect();
            let _ = std::fs::write(&path, bytes);
        }
    }
    dir
}

const FUZZ_LOGS: [&str; 2] = [
    "rovpilot-20240101-000000.tlog",
    "rovpilot-20240102-000000.tlog",
];

/// The log server, fed frames from three links over a folder of two logs:
/// what it sends goes to a link that sent something, and every LOG_DATA
/// carries the log's own bytes at its offset, at most 90 and never past the
/// largest log (count 0 may name any offset).
pub fn logs(data: &[u8]) {
    use crate::logs::LogServer;
    use mavlink::dialects::ardupilotmega::MavMessage;
    let dir = fuzz_log_dir();
    let mut s = LogServer::new(Some(dir.clone()), Some(&dir.join(FUZZ_LOGS[1])), 1, 1);
    let mut heard = [false; 4];
    let check = |s: &mut LogServer, heard: &[bool; 4]| {
        for (to, f) in s.take_frames() {
            assert!(
                heard[to as usize],
                "a frame for link {to}, which said nothing"
            );
            if let Ok(MavMessage::LOG_DATA(d)) = f.decode() {
                let n = d.count as usize;
                // Count 0 ("nothing here") echoes any offset asked for.
                assert!(
                    n <= 90 && (n == 0 || d.ofs as usize + n <= 2000),
                    "{n} at {}",
                    d.ofs
                );
                for (j, b) in d.data[..n].iter().enumerate() {
                    assert_eq!(
                        *b,
                        ((d.ofs as usize + j) % 251) as u8,
                        "byte {}",
                        d.ofs as usize + j
                    );
                }
            }
        }
    };
    let mut now_us = 0;
    for (i, f) in split_all(data).iter().enumerate() {
        let link = 1 + i % 3;
        heard[link] = true;
        now_us += 3_000;
        s.handle(link as u32, f, now_us);
        s.pump(now_us, 16);
        check(&mut s, &heard);
    }
    for _ in 0..300 {
        if !s.busy() {
            break;
        }
        now_us += 10_000;
        s.pump(now_us, 16);
        check(&mut s, &heard);
    }
}

/// The signing gate: under `required` nothing unsigned gets in, and a frame
/// let in once is refused the second time.
pub fn signing(data: &[u8]) {
    let key = [0x11; 32];
    let mut s = Signer::new(Some(key), 0);
    let now = 100_000_000_000;
    for f in split_all(data) {
        let v = s.admit(SignPolicy::Required, &f, now);
        if !f.is_signed() {
            assert_eq!(v, Verdict::Unsigned);
        }
        if v == Verdict::Accept {
            assert!(f.signature_matches(&key));
            assert_eq!(s.admit(SignPolicy::Required, &f, now), Verdict::Replay);
        }
        // Signing what came in never fails on a frame it can sign.
        if let Some(g) = s.sign(&f, 3, now) {
            assert!(g.signature_matches(&key));
        }
    }
}

/// The `.parm` reader: what it accepts, written back and read again, is
/// the same table.
pub fn parm(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = std::path::Path::new("fuzz.parm");
    let mut store = ParamStore::default();
    if crate::params::file::parse_into(&mut store, text, path).is_ok() {
        let mut again = ParamStore::default();
        let rendered = crate::params::file::render(&store);
        crate::params::file::parse_into(&mut again, &rendered, path)
            .expect("a rendered file parses");
        assert_eq!(crate::params::file::render(&again), rendered);
    }
}

/// The `.tlog` reader: streaming and collecting agree, and identification
/// input from any log is an answer or an error.
pub fn tlog(data: &[u8]) {
    let all = crate::tlog::parse(data);
    let mut n = 0;
    crate::tlog::for_each(data, |_, _| n += 1);
    assert_eq!(n, all.len());
    let _ = crate::ident::data::from_tlog(&all, 0.02);
}

/// The scenario reader: an answer or an error naming the line.
pub fn scenario(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Err(e) = crate::scenario::Scenario::parse(text, "fuzz.scenario") {
            assert!(e.to_string().contains("fuzz.scenario"), "{e}");
        }
    }
}

/// The model file reader (`--plant FILE`): an answer or an error naming the
/// file; an accepted model builds a plant or says why not.
pub fn model(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        match crate::model::plants::Model::from_file_text(text, "fuzz.model") {
            Ok(m) => {
                let spec = crate::model::plants::PlantSpec {
                    model: m,
                    ..Default::default()
                };
                let _ = spec.build(0.02, 1);
            }
            Err(e) => assert!(e.contains("fuzz.model"), "{e}"),
        }
    }
}

/// The CSV reader of `identify`: an answer or an error naming the file.
pub fn csv(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Err(e) = crate::ident::data::from_csv(text, "fuzz.csv", 0.02) {
            assert!(e.to_string().contains("fuzz.csv"), "{e}");
        }
    }
}
