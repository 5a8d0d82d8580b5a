//! A ground station for the firmware-in-the-loop tests: a pymavlink-like
//! client over UDP that sends its heartbeat, follows the vehicle's mode,
//! arming and STATUSTEXTs, and sets modes.

use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use rovpilot::gcs_client::Client;

/// The pilot's view of the vehicle.
pub struct Gcs {
    pub c: Client,
    pub mode: Option<u32>,
    pub armed: bool,
    pub texts: Vec<String>,
    /// Sticks sent as MANUAL_CONTROL at 25 Hz, as QGroundControl's
    /// joystick does (x, y, z, r; None: no joystick).
    pub sticks: Option<[i16; 4]>,
    /// The vehicle's last VFR_HUD altitude (m, negative down) and the
    /// simulation's true one (SIM_STATE `alt`).
    pub alt_m: Option<f32>,
    pub true_alt_m: Option<f32>,
    next_hb: Instant,
    next_sticks: Instant,
}

impl Gcs {
    pub fn open(udp: u16) -> Gcs {
        let mut c = Client::open(&format!("udpout:127.0.0.1:{udp}")).unwrap();
        let up = (0..20).any(|_| c.wait_vehicle(Duration::from_millis(500)).is_ok());
        assert!(up, "no vehicle");
        Gcs {
            c,
            mode: None,
            armed: false,
            texts: Vec::new(),
            sticks: None,
            alt_m: None,
            true_alt_m: None,
            next_hb: Instant::now(),
            next_sticks: Instant::now(),
        }
    }

    pub fn pump(&mut self, dur: Duration, mut done: impl FnMut(&mut Gcs) -> bool) -> bool {
        let end = Instant::now() + dur;
        while Instant::now() < end {
            if Instant::now() >= self.next_hb {
                self.next_hb = Instant::now() + Duration::from_millis(500);
                let _ = self.c.send(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                    mavtype: MavType::MAV_TYPE_GCS,
                    autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                    mavlink_version: 3,
                    ..Default::default()
                }));
            }
            if let Some([x, y, z, r]) = self.sticks {
                if Instant::now() >= self.next_sticks {
                    self.next_sticks = Instant::now() + Duration::from_millis(40);
                    let _ = self
                        .c
                        .send(&MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
                            x,
                            y,
                            z,
                            r,
                            target: 1,
                            ..Default::default()
                        }));
                }
            }
            let (mode, armed, texts) = (&mut self.mode, &mut self.armed, &mut self.texts);
            let (alt, true_alt) = (&mut self.alt_m, &mut self.true_alt_m);
            self.c.poll(|f| {
                if f.comp_id() != 1 {
                    return;
                }
                match f.decode() {
                    Ok(MavMessage::HEARTBEAT(h)) => {
                        *mode = Some(h.custom_mode);
                        *armed = h
                            .base_mode
                            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                    }
                    Ok(MavMessage::STATUSTEXT(t)) => {
                        texts.push(t.text.to_str().unwrap_or("").to_string());
                    }
                    Ok(MavMessage::VFR_HUD(v)) => *alt = Some(v.alt),
                    Ok(MavMessage::SIM_STATE(s)) => *true_alt = Some(s.alt),
                    _ => {}
                }
            });
            if done(self) {
                return true;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        false
    }

    /// Arms the vehicle (asking until it says armed, up to 10 s: the
    /// firmware boots in about 0.7 s, measuring its gyro bias while still).
    pub fn arm(&mut self) {
        let armed = self.pump(Duration::from_secs(10), |g| {
            g.armed || {
                let _ =
                    g.c.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]);
                false
            }
        });
        assert!(armed, "could not arm: {:?}", self.texts);
    }

    pub fn set_mode(&mut self, m: u32) -> u8 {
        self.c
            .command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, m as f32, 0.0, 0.0])
            .unwrap_or(255)
    }
}
