//! MAVLink routing (pure logic, no I/O): which links a frame goes to.
//!
//! In: frames tagged with the link they came from. Out: the links to forward
//! them to. The router learns which (system, component) lives behind which
//! link from the frames' source fields, then follows MAVLink's rules: a frame
//! with a target goes only towards that target (to the links where its system
//! was seen when the component is 0 or not yet known); a broadcast goes to every
//! link; nothing goes back to the link it came from; a targeted frame whose
//! system was never seen goes nowhere (and is counted).

use crate::mav::Frame;

/// Identifies one link: a serial port, a UDP peer, a TCP client, or the vehicle.
pub type LinkId = u32;

/// The vehicle's own component, handled in-process.
pub const VEHICLE_LINK: LinkId = 0;

/// No route: a (system, component) not heard yet.
const NO_LINK: LinkId = LinkId::MAX;

/// The slot of a (system, component) in the table.
fn slot((sys, comp): (u8, u8)) -> usize {
    (sys as usize) << 8 | comp as usize
}

/// The routing table.
#[derive(Debug)]
pub struct Router {
    /// Link on which each (system, component) was last heard, indexed by
    /// [`slot`]: 65,536 entries (256 KiB), so learning and looking up a
    /// route is one index, with no hashing, on every frame; a system's
    /// components are 256 entries side by side.
    routes: Vec<LinkId>,
    /// Identities that belong to this process and must never be learned from outside.
    local: Vec<(u8, u8)>,
    /// Frames from outside claiming a local identity.
    pub spoofed: u64,
    /// Targeted frames with no known route.
    pub unroutable: u64,
}

impl Default for Router {
    fn default() -> Router {
        Router {
            routes: vec![NO_LINK; 1 << 16],
            local: Vec::new(),
            spoofed: 0,
            unroutable: 0,
        }
    }
}

impl Router {
    pub fn new() -> Router {
        Router::default()
    }

    /// Declares an identity living in this process on `link`.
    pub fn add_local(&mut self, id: (u8, u8), link: LinkId) {
        self.local.push(id);
        self.routes[slot(id)] = link;
    }

    /// Learns the source of a frame that arrived on `link`.
    pub fn learn(&mut self, link: LinkId, frame: &Frame) {
        let id = (frame.sys_id(), frame.comp_id());
        let r = &mut self.routes[slot(id)];
        if *r == link {
            return;
        }
        if self.local.contains(&id) {
            self.spoofed += 1;
            return;
        }
        *r = link;
    }

    /// Forgets every route through a link that went away.
    pub fn forget_link(&mut self, link: LinkId) {
        for (i, l) in self.routes.iter_mut().enumerate() {
            if *l == link && !self.local.contains(&((i >> 8) as u8, i as u8)) {
                *l = NO_LINK;
            }
        }
    }

    /// The link a (system, component) was heard on.
    pub fn route(&self, id: (u8, u8)) -> Option<LinkId> {
        Some(self.routes[slot(id)]).filter(|&l| l != NO_LINK)
    }

    /// Calls `send` once for every link `frame` must go to. `links` lists every
    /// link that exists (the vehicle included).
    pub fn for_each_destination(
        &mut self,
        from: LinkId,
        frame: &Frame,
        links: &[LinkId],
        mut send: impl FnMut(LinkId),
    ) {
        let (ts, tc) = frame.target();
        if ts == 0 {
            for &l in links {
                if l != from {
                    send(l);
                }
            }
            return;
        }
        if tc != 0 {
            if let Some(l) = self.route((ts, tc)) {
                if l != from {
                    send(l);
                }
                return;
            }
        }
        // Component 0 or not yet heard: every link where the system lives.
        let system = &self.routes[slot((ts, 0))..slot((ts, 255)) + 1];
        let mut any = false;
        for &l in links {
            if l != from && system.contains(&l) {
                send(l);
                any = true;
            }
        }
        if !any {
            self.unroutable += 1;
        }
    }
}

/// Message ids of direct actuator commands: RC_CHANNELS_OVERRIDE, MANUAL_CONTROL,
/// SET_ACTUATOR_CONTROL_TARGET.
const ACTUATOR_MSGS: [u32; 3] = [70, 69, 139];
/// Commands (COMMAND_LONG, COMMAND_INT) that move outputs: DO_SET_SERVO,
/// DO_REPEAT_SERVO, DO_SET_ACTUATOR, DO_MOTOR_TEST.
const ACTUATOR_CMDS: [u16; 4] = [183, 184, 187, 209];

/// Whether a frame drives outputs directly (thrusters, servos): what only
/// the vehicle may send to a board, whoever else asks.
pub fn is_actuator_command(frame: &Frame) -> bool {
    let id = frame.msg_id();
    if ACTUATOR_MSGS.contains(&id) {
        return true;
    }
    // COMMAND_LONG (76) and COMMAND_INT (75) carry the command at byte 28.
    if id == 76 || id == 75 {
        let p = frame.payload();
        let cmd = u16::from_le_bytes([
            p.get(28).copied().unwrap_or(0),
            p.get(29).copied().unwrap_or(0),
        ]);
        return ACTUATOR_CMDS.contains(&cmd);
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mav::Encoder;
    use mavlink::dialects::ardupilotmega::*;

    fn hb(sys: u8, comp: u8) -> Frame {
        Encoder::new(sys, comp).encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()))
    }

    fn cmd(sys: u8, comp: u8, ts: u8, tc: u8) -> Frame {
        Encoder::new(sys, comp).encode(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: ts,
            target_component: tc,
            ..Default::default()
        }))
    }

    fn dests(r: &mut Router, from: LinkId, f: &Frame, links: &[LinkId]) -> Vec<LinkId> {
        let mut v = Vec::new();
        r.for_each_destination(from, f, links, |l| v.push(l));
        v
    }

    #[test]
    fn broadcast_goes_everywhere_but_back() {
        let mut r = Router::new();
        assert_eq!(
            dests(&mut r, 2, &hb(255, 190), &[0, 1, 2, 3]),
            vec![0, 1, 3]
        );
    }

    #[test]
    fn targeted_goes_only_to_target() {
        let mut r = Router::new();
        r.add_local((1, 1), VEHICLE_LINK);
        r.learn(2, &hb(255, 190));
        r.learn(3, &hb(254, 190));
        let links = [0, 1, 2, 3];
        assert_eq!(dests(&mut r, 2, &cmd(255, 190, 1, 1), &links), vec![0]);
        assert_eq!(dests(&mut r, 0, &cmd(1, 1, 254, 190), &links), vec![3]);
        // Component 0: every link where system 254 lives.
        assert_eq!(dests(&mut r, 0, &cmd(1, 1, 254, 0), &links), vec![3]);
        // Unknown system: nowhere, counted.
        assert!(dests(&mut r, 0, &cmd(1, 1, 77, 1), &links).is_empty());
        assert_eq!(r.unroutable, 1);
        // Never back to the sender, even when it targets itself.
        assert!(dests(&mut r, 3, &cmd(254, 190, 254, 190), &links).is_empty());
    }

    #[test]
    fn local_identity_is_not_stolen_and_links_are_forgotten() {
        let mut r = Router::new();
        r.add_local((1, 1), VEHICLE_LINK);
        r.learn(5, &hb(1, 1));
        assert_eq!(r.route((1, 1)), Some(VEHICLE_LINK));
        assert_eq!(r.spoofed, 1);
        r.learn(5, &hb(1, 158));
        r.forget_link(5);
        assert_eq!(r.route((1, 158)), None);
        assert_eq!(r.route((1, 1)), Some(VEHICLE_LINK));
    }

    #[test]
    fn actuator_commands_are_recognised() {
        use mavlink::dialects::ardupilotmega::*;
        let mut enc = crate::mav::Encoder::new(255, 190);
        let yes = [
            MavMessage::RC_CHANNELS_OVERRIDE(RC_CHANNELS_OVERRIDE_DATA::default()),
            MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA::default()),
            MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                command: MavCmd::MAV_CMD_DO_SET_SERVO,
                param1: 1.0,
                param2: 1900.0,
                ..Default::default()
            }),
            MavMessage::COMMAND_INT(COMMAND_INT_DATA {
                command: MavCmd::MAV_CMD_DO_MOTOR_TEST,
                ..Default::default()
            }),
        ];
        for m in &yes {
            assert!(is_actuator_command(&enc.encode(m)), "{m:?}");
        }
        let no = [
            MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()),
            MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                ..Default::default()
            }),
            MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA::default()),
        ];
        for m in &no {
            assert!(!is_actuator_command(&enc.encode(m)), "{m:?}");
        }
    }
}
