// The page's MAVLink link: one WebSocket to the daemon's /v1/ws/mavlink in
// mavlink2rest's legacy JSON, as Cockpit speaks it.
//
// In: the vehicle's frames as JSON (the types in WANTED), the socket's
// answers ("Ok(N)" or why a frame was refused). Out: a ground station's
// HEARTBEAT at 1 Hz (system 255, component 190 as QGroundControl; the page's
// ?component=N changes it), TIMESYNC every 2 s for the round trip, and the
// views' frames (commands, parameter requests). A refused frame is a
// console error: the page must never send what the daemon cannot read.

const WANTED = [
  "HEARTBEAT", "ATTITUDE", "SERVO_OUTPUT_RAW", "SYS_STATUS", "BATTERY_STATUS",
  "NAMED_VALUE_FLOAT", "STATUSTEXT", "PARAM_VALUE", "COMMAND_ACK", "TIMESYNC",
];

const query = new URLSearchParams(location.search);
const component = Number(query.get("component") || 190);

/// Characters of a legacy char array (or a string), cut at the first NUL.
export function chars(v) {
  const s = Array.isArray(v) ? v.join("") : String(v ?? "");
  const nul = s.indexOf("\u0000");
  return nul < 0 ? s : s.slice(0, nul);
}

/// A string as a legacy char array of `n` characters.
export function charArray(s, n) {
  const out = Array.from(s).slice(0, n);
  while (out.length < n) out.push("\u0000");
  return out;
}

/// An enum value as the legacy schema writes it.
export const en = (name) => ({ type: name });

function nowNs() {
  return Math.round((performance.timeOrigin + performance.now()) * 1e6);
}

class Mav {
  constructor() {
    this.handlers = new Map();
    this.stateHandlers = [];
    this.seq = 0;
    this.ws = null;
    this.open = false;
    /// The vehicle's system id, from its HEARTBEAT (component 1).
    this.sysid = null;
    /// Frames the daemon refused, counted.
    this.refused = 0;
    /// STATUSTEXTs with the page's time of arrival (ms), newest last.
    this.texts = [];
    /// TIMESYNC ts1 values this page sent, for matching echoes.
    this.pending = new Set();
    this.rttMs = null;
    this.lastHeartbeat = 0;
    this.backoff = 500;
    this.on("HEARTBEAT", (m, h) => {
      if (h.component_id === 1 && m.mavtype?.type !== "MAV_TYPE_GCS") {
        const first = this.sysid === null;
        this.sysid = h.system_id;
        this.lastHeartbeat = performance.now();
        if (first) this.emitState();
      }
    });
    this.on("STATUSTEXT", (m, h) => {
      if (h.system_id !== this.sysid && this.sysid !== null) return;
      this.texts.push({ at: performance.now(), text: chars(m.text), severity: m.severity?.type ?? "" });
      if (this.texts.length > 200) this.texts.shift();
    });
    this.on("TIMESYNC", (m) => {
      // Our own request comes back with tc1 != 0 and our ts1.
      if (!m.tc1 || !this.pending.has(m.ts1)) return;
      this.pending.delete(m.ts1);
      this.rttMs = (nowNs() - m.ts1) / 1e6;
      this.emit("rtt", this.rttMs);
    });
    setInterval(() => this.heartbeat(), 1000);
    setInterval(() => this.timesync(), 2000);
    this.connect();
  }

  connect() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    const filter = encodeURIComponent(`^(${WANTED.join("|")})$`);
    const ws = new WebSocket(`${proto}//${location.host}/v1/ws/mavlink?filter=${filter}`);
    this.ws = ws;
    ws.onopen = () => {
      this.open = true;
      this.backoff = 500;
      this.emitState();
      this.heartbeat();
      this.timesync();
    };
    ws.onmessage = (ev) => this.receive(ev.data);
    ws.onclose = () => {
      const was = this.open;
      this.open = false;
      this.sysid = null;
      if (was) this.emitState();
      // The daemon restarted or went away: try again, more slowly each time.
      setTimeout(() => this.connect(), this.backoff);
      this.backoff = Math.min(this.backoff * 2, 4000);
    };
    // A failed connection also closes: onclose retries.
    ws.onerror = () => {};
  }

  receive(text) {
    if (text.startsWith("Ok(")) return;
    if (!text.startsWith("{")) {
      this.refused += 1;
      console.error(`rovpilot: the daemon refused a frame from the page: ${text}`);
      return;
    }
    let f;
    try {
      f = JSON.parse(text);
    } catch (e) {
      console.error(`rovpilot: unreadable frame: ${e}`);
      return;
    }
    const m = f.message;
    for (const fn of [...(this.handlers.get(m.type) ?? [])]) fn(m, f.header);
  }

  /// Calls `fn(message, header)` for every frame of `type`; also the page's
  /// own events ("rtt"). Returns a function that stops it.
  on(type, fn) {
    if (!this.handlers.has(type)) this.handlers.set(type, []);
    this.handlers.get(type).push(fn);
    return () => {
      const list = this.handlers.get(type);
      const i = list.indexOf(fn);
      if (i >= 0) list.splice(i, 1);
    };
  }

  emit(type, v) {
    for (const fn of [...(this.handlers.get(type) ?? [])]) fn(v);
  }

  onState(fn) {
    this.stateHandlers.push(fn);
  }

  emitState() {
    for (const fn of this.stateHandlers) fn(this.open, this.sysid);
  }

  /// Sends one message (legacy JSON, with `type`) as this ground station.
  send(message) {
    if (!this.open) return false;
    const header = { system_id: 255, component_id: component, sequence: this.seq };
    this.seq = (this.seq + 1) & 255;
    this.ws.send(JSON.stringify({ header, message }));
    return true;
  }

  heartbeat() {
    this.send({
      type: "HEARTBEAT", custom_mode: 0, mavtype: en("MAV_TYPE_GCS"),
      autopilot: en("MAV_AUTOPILOT_INVALID"), base_mode: { bits: 0 },
      system_status: en("MAV_STATE_ACTIVE"), mavlink_version: 3,
    });
  }

  timesync() {
    if (this.sysid === null) return;
    const ts1 = nowNs();
    this.pending.add(ts1);
    if (this.pending.size > 10) this.pending.delete(this.pending.values().next().value);
    this.send({ type: "TIMESYNC", tc1: 0, ts1, target_system: this.sysid, target_component: 1 });
  }

  target() {
    return this.sysid ?? 1;
  }

  /// COMMAND_LONG to the autopilot; resolves with the COMMAND_ACK's result
  /// name ("MAV_RESULT_ACCEPTED", ..., or "no answer") and the STATUSTEXTs
  /// that came with it (from the send until shortly after the ack).
  command(name, params = []) {
    const p = [...params, 0, 0, 0, 0, 0, 0, 0].slice(0, 7);
    const sentAt = performance.now();
    return new Promise((resolve) => {
      let done = false;
      let off = () => {};
      const finish = (result) => {
        if (done) return;
        done = true;
        off();
        // Reasons sent just after the ack still belong to it.
        setTimeout(() => resolve({ result, texts: this.textsSince(sentAt) }), 300);
      };
      off = this.on("COMMAND_ACK", (m, h) => {
        if (h.system_id === this.target() && m.command?.type === name) finish(m.result?.type ?? "?");
      });
      setTimeout(() => finish("no answer"), 3000);
      const sent = this.send({
        type: "COMMAND_LONG", target_system: this.target(), target_component: 1,
        command: en(name), confirmation: 0,
        param1: p[0], param2: p[1], param3: p[2], param4: p[3],
        param5: p[4], param6: p[5], param7: p[6],
      });
      if (!sent) finish("not connected");
    });
  }

  /// The STATUSTEXTs received since `t` (performance.now() ms).
  textsSince(t) {
    return this.texts.filter((x) => x.at >= t).map((x) => x.text);
  }
}

export const mav = new Mav();
