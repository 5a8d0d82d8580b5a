use super::*;
use crate::mav::Encoder;
use mavlink::dialects::ardupilotmega::*;

const KEY: SecretKey = [0x42; 32];
const NOW: u64 = 60_000_000_000;

fn frame_from(sys: u8) -> Frame {
    Encoder::new(sys, 190).encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()))
}

fn signed(key: &SecretKey, link: u8, ts: u64) -> Frame {
    frame_from(255).signed(key, link, ts).unwrap()
}

#[test]
fn policies_let_in_what_they_say() {
    let mut s = Signer::new(Some(KEY), 0);
    let plain = frame_from(255);
    let good = signed(&KEY, 1, NOW);
    let wrong = signed(&[1; 32], 1, NOW + 1);
    assert_eq!(s.admit(SignPolicy::Off, &plain, NOW), Verdict::Accept);
    assert_eq!(s.admit(SignPolicy::Off, &wrong, NOW), Verdict::Accept);
    assert_eq!(s.admit(SignPolicy::Optional, &plain, NOW), Verdict::Accept);
    assert_eq!(
        s.admit(SignPolicy::Optional, &wrong, NOW),
        Verdict::BadSignature
    );
    assert_eq!(
        s.admit(SignPolicy::Required, &plain, NOW),
        Verdict::Unsigned
    );
    assert_eq!(
        s.admit(SignPolicy::Required, &wrong, NOW),
        Verdict::BadSignature
    );
    assert_eq!(s.admit(SignPolicy::Required, &good, NOW), Verdict::Accept);
}

#[test]
fn without_a_key_required_lets_nothing_in() {
    let mut s = Signer::new(None, 0);
    assert_eq!(
        s.admit(SignPolicy::Required, &frame_from(255), NOW),
        Verdict::Unsigned
    );
    assert_eq!(
        s.admit(SignPolicy::Required, &signed(&KEY, 0, NOW), NOW),
        Verdict::BadSignature
    );
    assert_eq!(
        s.admit(SignPolicy::Optional, &frame_from(255), NOW),
        Verdict::Accept
    );
    assert!(s.sign(&frame_from(1), 1, NOW).is_none());
}

#[test]
fn a_replayed_or_older_frame_is_refused_per_stream() {
    let mut s = Signer::new(Some(KEY), 0);
    let first = signed(&KEY, 1, NOW);
    assert_eq!(s.admit(SignPolicy::Required, &first, NOW), Verdict::Accept);
    assert_eq!(s.admit(SignPolicy::Required, &first, NOW), Verdict::Replay);
    let older = signed(&KEY, 1, NOW - 1);
    assert_eq!(s.admit(SignPolicy::Required, &older, NOW), Verdict::Replay);
    // Another link id is another stream: its own first frame is fine.
    let other = signed(&KEY, 2, NOW - 1);
    assert_eq!(s.admit(SignPolicy::Required, &other, NOW), Verdict::Accept);
    let newer = signed(&KEY, 1, NOW + 1);
    assert_eq!(s.admit(SignPolicy::Required, &newer, NOW), Verdict::Accept);
}

#[test]
fn a_new_stream_from_over_a_minute_ago_is_a_replay() {
    let mut s = Signer::new(Some(KEY), 0);
    let stale = signed(&KEY, 5, NOW - NEW_STREAM_WINDOW - 1);
    assert_eq!(s.admit(SignPolicy::Required, &stale, NOW), Verdict::Replay);
    let recent = signed(&KEY, 5, NOW - NEW_STREAM_WINDOW + 1);
    assert_eq!(s.admit(SignPolicy::Required, &recent, NOW), Verdict::Accept);
}

#[test]
fn outgoing_timestamps_only_grow_even_with_a_clock_that_stops_or_steps_back() {
    let mut s = Signer::new(Some(KEY), 0);
    let mut last = 0;
    for now in [NOW, NOW, NOW - 1000, NOW + 5, 0, NOW + 5] {
        let f = s.sign(&frame_from(1), 7, now).unwrap();
        let sig = f.signature().unwrap();
        assert!(sig.timestamp > last, "{} after {last}", sig.timestamp);
        assert!(sig.timestamp >= now);
        assert_eq!(sig.link_id, 7);
        assert!(f.signature_matches(&KEY));
        last = sig.timestamp;
    }
    // Accepting a newer frame moves the clock too.
    let ahead = signed(&KEY, 1, NOW + 1_000_000);
    assert_eq!(s.admit(SignPolicy::Required, &ahead, NOW), Verdict::Accept);
    let f = s.sign(&frame_from(1), 7, NOW).unwrap();
    assert!(f.signature().unwrap().timestamp > NOW + 1_000_000);
}

#[test]
fn a_restart_continues_above_the_reservation() {
    let mut s = Signer::new(Some(KEY), 0);
    s.sign(&frame_from(1), 1, NOW).unwrap();
    let r = s.take_reservation().expect("first reservation");
    assert_eq!(r, NOW + RESERVATION);
    assert!(s.take_reservation().is_none(), "not again until needed");
    // Use timestamps up to just before the reservation (a stuck clock).
    for _ in 0..3 {
        s.sign(&frame_from(1), 1, NOW + RESERVATION / 2 + 10)
            .unwrap();
    }
    let r2 = s.take_reservation().expect("renewed at half way");
    assert!(r2 > r);
    let used = s.timestamp();
    assert!(used < r2);
    // After a restart with a clock that went back, timestamps start at the
    // reservation: above everything used before.
    let mut t = Signer::new(Some(KEY), r2);
    let f = t.sign(&frame_from(1), 1, 0).unwrap();
    assert!(f.signature().unwrap().timestamp > used);
}

#[test]
fn streams_are_bounded() {
    let mut s = Signer::new(Some(KEY), 0);
    for i in 0..(MAX_STREAMS as u64 + 50) {
        let f = frame_from((i % 250) as u8 + 1)
            .signed(&KEY, (i / 250) as u8, NOW + i)
            .unwrap();
        assert_eq!(s.admit(SignPolicy::Required, &f, NOW), Verdict::Accept);
    }
    assert!(s.streams.len() <= MAX_STREAMS);
}

#[test]
fn policies_parse_and_print() {
    for p in ["off", "optional", "required"] {
        assert_eq!(p.parse::<SignPolicy>().unwrap().to_string(), p);
    }
    assert!("on".parse::<SignPolicy>().is_err());
}

#[test]
fn the_clock_is_in_ten_microsecond_ticks_since_2015() {
    // 2026 is 11-12 years after 2015.
    let years = now_ticks() as f64 / TICKS_PER_S as f64 / (365.25 * 86_400.0);
    assert!((10.0..100.0).contains(&years), "{years}");
}
