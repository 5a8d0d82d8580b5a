//! The LOG_* protocol against a real folder, without sockets: listings,
//! downloads byte for byte, the edges ArduPilot answers, pacing, erase.

use super::*;
use rand::{Rng, SeedableRng};

const GCS: LinkId = 7;
const OTHER: LinkId = 8;

struct Dir(PathBuf);

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A folder with `files` (name, bytes), the last one the current recording.
fn folder(name: &str, files: &[(&str, Vec<u8>)]) -> (Dir, LogServer) {
    let dir = std::env::temp_dir().join(format!("rovpilot-logs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (n, b) in files {
        std::fs::write(dir.join(n), b).unwrap();
    }
    let current = files.last().map(|(n, _)| dir.join(n));
    let s = LogServer::new(Some(dir.clone()), current.as_deref(), 1, 1);
    (Dir(dir), s)
}

fn bytes(n: usize, seed: u8) -> Vec<u8> {
    (0..n).map(|i| (i as u8).wrapping_mul(31) ^ seed).collect()
}

fn req(m: MavMessage) -> Frame {
    Encoder::new(255, 190).encode(&m)
}

fn list() -> Frame {
    req(MavMessage::LOG_REQUEST_LIST(LOG_REQUEST_LIST_DATA {
        start: 0,
        end: 0xFFFF,
        target_system: 1,
        target_component: 1,
    }))
}

fn data(id: u16, ofs: u32, count: u32) -> Frame {
    req(MavMessage::LOG_REQUEST_DATA(LOG_REQUEST_DATA_DATA {
        ofs,
        count,
        id,
        target_system: 1,
        target_component: 1,
    }))
}

/// Pumps every 10 ms from `t_us` until the transfer ends (at most `max_s`
/// seconds); returns what came out, decoded, and the time it ended.
fn run(s: &mut LogServer, mut t_us: u64, max_s: u64) -> (Vec<(LinkId, MavMessage)>, u64) {
    let end = t_us + max_s * 1_000_000;
    let mut out = collect(s);
    while s.busy() && t_us < end {
        t_us += LOG_TICK_US;
        s.pump(t_us, 64);
        out.extend(collect(s));
    }
    (out, t_us)
}

fn collect(s: &mut LogServer) -> Vec<(LinkId, MavMessage)> {
    s.take_frames()
        .map(|(l, f)| (l, f.decode().unwrap()))
        .collect()
}

fn entries(out: &[(LinkId, MavMessage)]) -> Vec<LOG_ENTRY_DATA> {
    out.iter()
        .filter_map(|(_, m)| match m {
            MavMessage::LOG_ENTRY(e) => Some(e.clone()),
            _ => None,
        })
        .collect()
}

fn chunks(out: &[(LinkId, MavMessage)]) -> Vec<LOG_DATA_DATA> {
    out.iter()
        .filter_map(|(_, m)| match m {
            MavMessage::LOG_DATA(d) => Some(d.clone()),
            _ => None,
        })
        .collect()
}

fn texts(out: &[(LinkId, MavMessage)]) -> Vec<String> {
    out.iter()
        .filter_map(|(_, m)| match m {
            MavMessage::STATUSTEXT(t) => Some(t.text.to_str().unwrap_or("?").to_string()),
            _ => None,
        })
        .collect()
}

/// The bytes of a download, each chunk at its offset.
fn assemble(d: &[LOG_DATA_DATA]) -> Vec<u8> {
    let mut v = Vec::new();
    for c in d {
        let end = c.ofs as usize + c.count as usize;
        if v.len() < end {
            v.resize(end, 0);
        }
        v[c.ofs as usize..end].copy_from_slice(&c.data[..c.count as usize]);
    }
    v
}

#[test]
fn without_a_folder_the_list_is_one_entry_saying_no_logs() {
    let mut s = LogServer::new(None, None, 1, 1);
    s.handle(GCS, &list(), 0);
    s.pump(0, 64);
    let (out, _) = run(&mut s, 0, 1);
    let e = entries(&out);
    assert_eq!(e.len(), 1);
    assert_eq!(
        (e[0].id, e[0].num_logs, e[0].last_log_num, e[0].size),
        (0, 0, 0, 0)
    );
    assert!(out.iter().all(|(l, _)| *l == GCS));
    s.handle(GCS, &data(1, 0, 90), 0);
    let out = collect(&mut s);
    assert_eq!(chunks(&out)[0].count, 0);
    assert_eq!(texts(&out), ["No log 1 (0 logs)"]);
}

#[test]
fn lists_oldest_first_and_downloads_byte_for_byte() {
    let a = bytes(1000, 1);
    let b = bytes(900, 2);
    let (_d, mut s) = folder(
        "list",
        &[
            ("rovpilot-20240101-000000.tlog", a.clone()),
            ("rovpilot-20240102-000000.tlog", b.clone()),
            ("rovpilot-20240103-000000.tlog", bytes(50, 3)),
        ],
    );
    s.handle(GCS, &list(), 0);
    s.pump(0, 64);
    let (out, t) = run(&mut s, 0, 1);
    let e = entries(&out);
    assert_eq!(e.iter().map(|e| e.id).collect::<Vec<_>>(), [1, 2, 3]);
    assert!(e.iter().all(|e| e.num_logs == 3 && e.last_log_num == 3));
    assert_eq!(
        e.iter().map(|e| e.size).collect::<Vec<_>>(),
        [1000, 900, 50]
    );
    assert_eq!(e[0].time_utc, 1_704_067_200);
    assert_eq!(e[1].time_utc, 1_704_067_200 + 86_400);

    // Not a multiple of 90: the last chunk is short and ends it.
    s.handle(GCS, &data(1, 0, 0xFFFF_FFFF), t);
    let (out, t) = run(&mut s, t, 5);
    let d = chunks(&out);
    assert_eq!(d.len(), 12);
    assert_eq!(d.last().unwrap().count as usize, 1000 - 11 * 90);
    assert!(d.iter().all(|c| c.id == 1 && c.ofs % 90 == 0));
    assert_eq!(assemble(&d), a);
    assert!(!s.busy());

    // A multiple of 90: it ends with the last full chunk, and a request at
    // the end gets one LOG_DATA with count 0 (what MAVProxy asks next).
    s.handle(GCS, &data(2, 0, 0xFFFF_FFFF), t);
    let (out, t) = run(&mut s, t, 5);
    let d = chunks(&out);
    assert_eq!((d.len(), d.last().unwrap().count), (10, 90));
    assert_eq!(assemble(&d), b);
    for ofs in [900, 5000] {
        s.handle(GCS, &data(2, ofs, 0xFFFF_FFFF), t);
        let (out, _) = run(&mut s, t, 1);
        let d = chunks(&out);
        assert_eq!(d.len(), 1);
        assert_eq!((d[0].ofs, d[0].count, d[0].id), (ofs, 0, 2));
    }
    // A part in the middle, as MAVSDK and MAVProxy's gap filling ask.
    s.handle(GCS, &data(1, 180, 200), t);
    let (out, _) = run(&mut s, t, 1);
    let d = chunks(&out);
    assert_eq!(d.iter().map(|c| c.count).collect::<Vec<_>>(), [90, 90, 20]);
    assert_eq!(assemble(&d)[180..], a[180..380]);
}

#[test]
fn bad_requests_get_a_clear_answer() {
    let (_d, mut s) = folder("bad", &[("a.tlog", bytes(100, 1))]);
    for id in [0, 2, 0xFFFF] {
        s.handle(GCS, &data(id, 0, 90), 0);
        let out = collect(&mut s);
        let d = chunks(&out);
        assert_eq!((d.len(), d[0].id, d[0].count), (1, id, 0));
        assert_eq!(texts(&out), [format!("No log {id} (1 logs)")]);
        assert!(!s.busy());
    }
    // An empty range lists nothing, and says so.
    s.handle(
        GCS,
        &req(MavMessage::LOG_REQUEST_LIST(LOG_REQUEST_LIST_DATA {
            start: 5,
            end: 9,
            target_system: 0,
            target_component: 0,
        })),
        0,
    );
    let out = collect(&mut s);
    assert!(entries(&out).is_empty());
    assert_eq!(texts(&out), ["No logs in 5..9 (1 logs)"]);
    // Frames for another system or component are not ours.
    for (ts, tc) in [(2, 1), (1, 158)] {
        s.handle(
            GCS,
            &req(MavMessage::LOG_REQUEST_LIST(LOG_REQUEST_LIST_DATA {
                start: 0,
                end: 0xFFFF,
                target_system: ts,
                target_component: tc,
            })),
            0,
        );
        assert!(!s.busy() && collect(&mut s).is_empty());
    }
    // Random payloads in every request never panic.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut enc = Encoder::new(255, 190);
    for i in 0..4000u64 {
        let id = [117, 119, 121, 122][(i % 4) as usize];
        let len = rng.random_range(0..14);
        let p: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        s.handle(GCS, &enc.encode_raw(id, &p), i * 100);
        s.pump(i * 100, 64);
        s.take_frames().for_each(drop);
    }
}

#[test]
fn one_transfer_at_a_time_and_end_stops_it() {
    let (_d, mut s) = folder("busy", &[("a.tlog", bytes(90_000, 1))]);
    s.handle(GCS, &data(1, 0, 0xFFFF_FFFF), 0);
    s.pump(0, 64);
    assert_eq!(chunks(&collect(&mut s)).len(), LOG_BURST_FRAMES as usize);
    // Another link is told; the same link's extra request is dropped.
    s.handle(OTHER, &data(1, 0, 90), 0);
    s.handle(OTHER, &list(), 0);
    let out = collect(&mut s);
    assert!(out.iter().all(|(l, _)| *l == OTHER));
    assert_eq!(texts(&out), ["Log download in progress"; 2]);
    s.handle(GCS, &data(1, 450, 90), 0);
    assert!(collect(&mut s).is_empty());
    s.pump(20_000, 64);
    let d = chunks(&collect(&mut s));
    assert_eq!(d[0].ofs, 900, "the first transfer goes on");
    // LOG_REQUEST_END, from any link, stops it.
    s.handle(
        OTHER,
        &req(MavMessage::LOG_REQUEST_END(LOG_REQUEST_END_DATA {
            target_system: 1,
            target_component: 1,
        })),
        20_000,
    );
    assert!(!s.busy());
    s.pump(1_000_000, 64);
    assert!(collect(&mut s).is_empty());
    // A link that goes away ends its transfer too.
    s.handle(GCS, &data(1, 0, 0xFFFF_FFFF), 2_000_000);
    assert!(s.busy());
    s.forget_link(GCS);
    assert!(!s.busy());
}

#[test]
fn pacing_holds_the_rate_and_the_links_room() {
    let (_d, mut s) = folder("pace", &[("a.tlog", bytes(200_000, 1))]);
    s.handle(GCS, &data(1, 0, 0xFFFF_FFFF), 0);
    // No room on the link: nothing goes, the credit waits.
    s.pump(5_000, 0);
    assert!(collect(&mut s).is_empty());
    let mut sent = 0;
    let mut most = 0;
    // One second of 10 ms ticks, some 10 ms late (the hub had work): the
    // credit of a late tick is kept, up to a burst.
    let mut t = 5_000;
    while t < 1_005_000 {
        t += if t % 70_000 < 10_000 { 20_000 } else { 10_000 };
        s.pump(t, 64);
        let n = chunks(&collect(&mut s)).len();
        most = most.max(n);
        sent += n;
    }
    assert!(most <= LOG_BURST_FRAMES as usize, "a burst of {most}");
    let per_s = LOG_FRAMES_PER_S as usize;
    assert!(
        (per_s - 10..=per_s + LOG_BURST_FRAMES as usize).contains(&sent),
        "{sent} frames in 1 s"
    );
    // A link with room for 3 gets 3; a long wait earns one burst, no more.
    s.pump(t + 100_000, 3);
    assert_eq!(chunks(&collect(&mut s)).len(), 3);
    s.pump(t + 2_000_000, 64);
    assert_eq!(chunks(&collect(&mut s)).len(), LOG_BURST_FRAMES as usize);
}

#[test]
fn the_current_file_is_served_as_listed_and_never_erased() {
    let (d, mut s) = folder(
        "erase",
        &[
            ("rovpilot-20240101-000000.tlog", bytes(300, 1)),
            ("rovpilot-20240102-000000.tlog", bytes(200, 2)),
            ("rovpilot-20240103-000000.tlog", bytes(500, 3)),
        ],
    );
    let current = d.0.join("rovpilot-20240103-000000.tlog");
    s.handle(GCS, &list(), 0);
    let (out, t) = run(&mut s, 0, 1);
    assert_eq!(entries(&out)[2].size, 500);
    // The recording grows after the listing: its download stops at 500.
    let mut more = bytes(500, 3);
    more.extend(bytes(400, 4));
    std::fs::write(&current, &more).unwrap();
    s.handle(GCS, &data(3, 0, 0xFFFF_FFFF), t);
    let (out, t) = run(&mut s, t, 5);
    let got = assemble(&chunks(&out));
    assert_eq!(got, more[..500]);
    // Listed again (the folder is read again after RELIST_US), it is bigger.
    let t = t + RELIST_US;
    s.handle(GCS, &list(), t);
    let (out, t) = run(&mut s, t, 1);
    assert_eq!(entries(&out)[2].size, 900);
    s.handle(GCS, &data(1, 0, 0xFFFF_FFFF), t);
    s.handle(
        GCS,
        &req(MavMessage::LOG_ERASE(LOG_ERASE_DATA {
            target_system: 1,
            target_component: 0,
        })),
        t,
    );
    assert!(!s.busy(), "an erase ends the download");
    let out = collect(&mut s);
    assert_eq!(texts(&out), ["Erased 2 logs, kept the current one"]);
    assert!(current.exists());
    s.handle(GCS, &list(), t);
    let (out, _) = run(&mut s, t, 1);
    let e = entries(&out);
    assert_eq!((e.len(), e[0].id, e[0].size), (1, 1, 900));
}

#[test]
fn the_folder_is_read_at_most_five_times_a_second() {
    let (d, mut s) = folder("relist", &[("b.tlog", bytes(10, 1))]);
    let n_listed = |s: &mut LogServer, t: u64| {
        s.handle(GCS, &list(), t);
        s.pump(t, 64);
        let e = entries(&collect(s));
        e.first().map_or(0, |e| e.num_logs)
    };
    assert_eq!(n_listed(&mut s, 0), 1);
    std::fs::write(d.0.join("a.tlog"), bytes(5, 2)).unwrap();
    // An empty range answered at once, again and again: no new read.
    for i in 1..50 {
        s.handle(
            GCS,
            &req(MavMessage::LOG_REQUEST_LIST(LOG_REQUEST_LIST_DATA {
                start: 9,
                end: 9,
                target_system: 1,
                target_component: 1,
            })),
            i * 1_000,
        );
        assert_eq!(texts(&collect(&mut s)), ["No logs in 9..9 (1 logs)"]);
    }
    assert_eq!(n_listed(&mut s, 150_000), 1, "read 150 ms ago");
    assert_eq!(n_listed(&mut s, 250_000), 2, "read again after 200 ms");
}
