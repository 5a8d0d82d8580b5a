//! Power loss during parameter writes: a storm of PARAM_SET (YAW_KP and
//! YAW_KI counting up, sent without waiting), the daemon killed with SIGKILL
//! at a random moment while writes are in flight, 200 times. After every
//! kill the file loads, and each parameter holds at least the highest value
//! the vehicle acknowledged before the kill (and no more than was sent):
//! nothing acknowledged is lost, nothing half-written is read.

mod common;

use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use rand::{Rng, SeedableRng};
use rovpilot::mav::{Encoder, Splitter};

const NAMES: [&str; 2] = ["YAW_KP", "YAW_KI"];

fn param_set(enc: &mut Encoder, name: &str, value: f32) -> Vec<u8> {
    enc.encode(&MavMessage::PARAM_SET(PARAM_SET_DATA {
        target_system: 1,
        target_component: 1,
        param_id: name.into(),
        param_value: value,
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }))
    .bytes()
    .to_vec()
}

#[test]
fn acknowledged_sets_survive_sigkill_200_times() {
    let dir = common::temp_dir("power-loss");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let params = dir.join("p.parm");
    let mut base = 0.0f32;
    let mut total_acked = 0usize;
    for round in 0..200 {
        let port = common::free_udp_port();
        let gcs = format!("udpin:127.0.0.1:{port}");
        let mut d = common::Daemon::start(
            &[
                "--log-level",
                "warn",
                "run",
                "--gcs",
                &gcs,
                "--params",
                "p.parm",
            ],
            &dir,
        );
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        sock.connect(("127.0.0.1", port)).unwrap();
        sock.set_read_timeout(Some(Duration::from_millis(20)))
            .unwrap();
        let mut enc = Encoder::new(255, 190);
        // Wait until the daemon answers (it may still be binding).
        let start = Instant::now();
        let mut split = Splitter::new();
        let mut buf = [0u8; 4096];
        'up: loop {
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "round {round}: no answer"
            );
            let _ = sock.send(&param_set(&mut enc, "YAW_IMAX", 200.0));
            if let Ok(n) = sock.recv(&mut buf) {
                let mut got = false;
                split.push(&buf[..n], |f| got |= f.msg_id() == 22);
                if got {
                    break 'up;
                }
            }
        }
        // Echoes, collected while the storm runs.
        let acked: Arc<Mutex<[f32; 2]>> = Arc::new(Mutex::new([f32::MIN; 2]));
        let stop = Arc::new(AtomicBool::new(false));
        let reader = {
            let (sock, acked, stop) = (sock.try_clone().unwrap(), acked.clone(), stop.clone());
            std::thread::spawn(move || {
                let mut split = Splitter::new();
                let mut buf = [0u8; 65536];
                while !stop.load(Ordering::Relaxed) {
                    let Ok(n) = sock.recv(&mut buf) else { continue };
                    split.push(&buf[..n], |f| {
                        if let Ok(MavMessage::PARAM_VALUE(p)) = f.decode() {
                            if let Some(i) =
                                NAMES.iter().position(|n| p.param_id.to_str() == Ok(*n))
                            {
                                let mut a = acked.lock().unwrap();
                                a[i] = a[i].max(p.param_value);
                            }
                        }
                    });
                }
            })
        };
        let kill_after = Duration::from_millis(rng.random_range(5..80));
        let storm = Instant::now();
        let mut sent = [f32::MIN; 2];
        let mut k = 0u32;
        while storm.elapsed() < kill_after {
            let i = (k % 2) as usize;
            let v = base + 1.0 + (k / 2) as f32;
            let _ = sock.send(&param_set(&mut enc, NAMES[i], v));
            sent[i] = v;
            k += 1;
            std::thread::sleep(Duration::from_micros(300));
        }
        let _ = d.child.kill(); // SIGKILL, writes in flight
        let _ = d.child.wait();
        // Echoes sent before the kill are in the socket's buffer by now.
        std::thread::sleep(Duration::from_millis(30));
        stop.store(true, Ordering::Relaxed);
        reader.join().unwrap();
        drop(d);
        let acked = *acked.lock().unwrap();
        let store = rovpilot::params::file::load(&params)
            .unwrap_or_else(|e| panic!("round {round}: the file does not load: {e}"));
        for (i, name) in NAMES.iter().enumerate() {
            let on_disk = store.get(name).expect("a parameter of the table");
            if acked[i] > f32::MIN {
                total_acked += 1;
                assert!(
                    on_disk >= acked[i] && on_disk <= sent[i],
                    "round {round}: {name} = {on_disk} on disk, acknowledged up to {}, sent up to {}",
                    acked[i],
                    sent[i]
                );
            }
        }
        // Values keep rising across rounds (within the 0..2000 range).
        base = (sent[0].max(sent[1]) + 1.0) % 1500.0;
        if base < 1.0 {
            base = 0.0;
        }
    }
    assert!(
        total_acked > 300,
        "only {total_acked} acknowledged parameters checked"
    );
}
