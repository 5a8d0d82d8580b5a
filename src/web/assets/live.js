// The live view: armed state and mode with arm/disarm and a mode selector
// (and the vehicle's reason when it refuses), heading and its setpoint as
// a scrolling plot, thruster outputs, supply voltage, turbidity, the links'
// health, the page's round trip, and the vehicle's messages.
//
// In: the vehicle's HEARTBEAT, ATTITUDE, NAMED_VALUE_FLOAT (HDG_TGT,
// TURB_NTU, TURB_V), SERVO_OUTPUT_RAW, SYS_STATUS, BATTERY_STATUS,
// STATUSTEXT, COMMAND_ACK; /api/modes once, /api/status every second.
// Out: COMMAND_LONG (COMPONENT_ARM_DISARM, DO_SET_MODE). The plot's last
// values are on its canvas as data-heading-deg, data-setpoint-deg and
// data-samples, for tests and scripts.

import { mav, chars } from "./mav.js";
import { draw, COLORS, unwrapDeg, nearDeg, headingAxis } from "./chart.js";

const $ = (id) => document.getElementById(id);
const WINDOW_S = 60;
/// A setpoint older than this is no longer held.
const SETPOINT_STALE_MS = 1000;

let modes = [];
let visible = false;
let dirty = false;
const samples = [];
const v = { setpoint: null, setpointAt: 0, statusTimer: null };

function modeName(n) {
  return modes.find((m) => m.number === n)?.name ?? `mode ${n}`;
}

function fromVehicle(h) {
  return h.component_id === 1 && (mav.sysid === null || h.system_id === mav.sysid);
}

async function loadModes() {
  try {
    modes = (await (await fetch("/api/modes")).json()).modes;
  } catch (e) {
    console.warn(`rovpilot: /api/modes: ${e}`);
    return;
  }
  const sel = $("mode-select");
  sel.replaceChildren();
  const flown = document.createElement("optgroup");
  flown.label = "this vehicle flies";
  const other = document.createElement("optgroup");
  other.label = "not on this vehicle";
  for (const m of modes) {
    const o = new Option(`${m.name} (${m.number})`, String(m.number));
    (m.flown ? flown : other).append(o);
  }
  sel.append(flown, other);
}

function showResult(what, r) {
  const el = $("cmd-result");
  const ok = r.result === "MAV_RESULT_ACCEPTED";
  el.className = `result ${ok ? "ok" : "bad"}`;
  el.dataset.result = r.result;
  el.textContent = `${what}: ${r.result.replace("MAV_RESULT_", "")}`;
  if (r.texts.length) {
    const why = document.createElement("span");
    why.className = "why";
    why.textContent = r.texts.join(" — ");
    el.append(why);
  }
}

async function command(what, name, params) {
  const el = $("cmd-result");
  el.className = "result";
  el.dataset.result = "pending";
  el.textContent = `${what}…`;
  showResult(what, await mav.command(name, params));
}

function onHeartbeat(m, h) {
  if (!fromVehicle(h) || m.mavtype?.type === "MAV_TYPE_GCS") return;
  const armed = (m.base_mode.bits & 128) !== 0;
  const pill = $("armed");
  pill.textContent = armed ? "ARMED" : "DISARMED";
  pill.className = `pill ${armed ? "armed" : "off"}`;
  pill.dataset.armed = String(armed);
  const mode = $("mode");
  mode.textContent = modeName(m.custom_mode);
  mode.dataset.mode = modeName(m.custom_mode);
  const sel = $("mode-select");
  if (document.activeElement !== sel) sel.value = String(m.custom_mode);
}

function onAttitude(m, h) {
  if (!fromVehicle(h)) return;
  const now = performance.now();
  // Tenths of a degree, 0 to 359.9 (a yaw just below 0 is 359.9, not 360.0).
  const hdg = ((Math.round((m.yaw * 1800) / Math.PI) % 3600) + 3600) % 3600 / 10;
  const held = v.setpoint !== null && now - v.setpointAt < SETPOINT_STALE_MS;
  samples.push({ t: now / 1000, hdg, tgt: held ? v.setpoint : NaN });
  while (samples.length && samples[0].t < now / 1000 - WINDOW_S) samples.shift();
  $("heading").textContent = `${hdg.toFixed(1)}°`;
  if (!held) $("setpoint").textContent = "— (not holding)";
  const plot = $("heading-plot");
  plot.dataset.headingDeg = hdg.toFixed(2);
  plot.dataset.setpointDeg = held ? v.setpoint.toFixed(2) : "";
  plot.dataset.samples = String(samples.length);
  dirty = true;
}

function onNamedFloat(m, h) {
  if (!fromVehicle(h)) return;
  const name = chars(m.name);
  if (name === "HDG_TGT") {
    v.setpoint = m.value;
    v.setpointAt = performance.now();
    $("setpoint").textContent = `${m.value.toFixed(1)}°`;
  } else if (name === "TURB_NTU") {
    $("turbidity").textContent = `${m.value.toFixed(0)} NTU`;
    $("turbidity").dataset.ntu = String(m.value);
  } else if (name === "TURB_V") {
    $("turbidity").title = `sensor ${m.value.toFixed(3)} V`;
  }
}

const THRUSTERS = [["servo1_raw", "Port rear"], ["servo2_raw", "Starboard rear"], ["servo3_raw", "Vertical"]];

function buildThrusters() {
  const box = $("thrusters");
  for (const [key, label] of THRUSTERS) {
    const row = document.createElement("div");
    row.className = "thruster";
    row.innerHTML = `<span></span><div class="bar"><div class="fill"></div></div><span class="pwm">—</span>`;
    row.firstChild.textContent = label;
    row.dataset.channel = key;
    box.append(row);
  }
}

function onServos(m, h) {
  if (!fromVehicle(h)) return;
  for (const row of $("thrusters").children) {
    const pwm = m[row.dataset.channel];
    const f = Math.max(-1, Math.min(1, (pwm - 1500) / 400));
    const fill = row.querySelector(".fill");
    fill.style.left = `${50 + Math.min(0, f) * 50}%`;
    fill.style.width = `${Math.abs(f) * 50}%`;
    row.querySelector(".pwm").textContent = String(pwm);
    row.dataset.pwm = String(pwm);
  }
}

function showVolts(mv) {
  if (mv > 0 && mv < 65535) $("voltage").textContent = `${(mv / 1000).toFixed(2)} V`;
}

function onStatusText(m, h) {
  if (!fromVehicle(h)) return;
  const li = document.createElement("li");
  const sev = (m.severity?.type ?? "").replace("MAV_SEVERITY_", "").toLowerCase();
  li.className = `sev-${sev}`;
  const t = document.createElement("time");
  t.textContent = new Date().toLocaleTimeString();
  const s = document.createElement("span");
  s.textContent = chars(m.text);
  li.append(t, s);
  const list = $("messages");
  list.prepend(li);
  while (list.children.length > 100) list.lastChild.remove();
}

function drawPlot() {
  if (!visible || !dirty) return;
  dirty = false;
  const now = performance.now() / 1000;
  const x = samples.map((s) => s.t - now);
  const hdg = unwrapDeg(samples.map((s) => s.hdg));
  const tgt = samples.map((s, i) => nearDeg(s.tgt, hdg[i]));
  draw($("heading-plot"), {
    x: { min: -WINDOW_S, max: 0, label: "s" },
    y: headingAxis([hdg, tgt]),
    series: [
      { x, y: hdg, color: COLORS.heading, label: "heading" },
      { x, y: tgt, color: COLORS.setpoint, label: "setpoint", dash: [6, 4] },
    ],
  });
}

const fmtRate = (x, k = 1) => (x === null || x === undefined ? "—" : (x / k).toFixed(k > 1 ? 1 : 0));

async function pollStatus() {
  let s;
  try {
    const r = await fetch("/api/status");
    if (!r.ok) {
      $("links-note").textContent = await r.text();
      return;
    }
    s = await r.json();
  } catch (e) {
    $("links-note").textContent = "no answer from the daemon";
    return;
  }
  const body = $("links-table").tBodies[0];
  body.replaceChildren();
  for (const l of s.links ?? []) {
    const tr = document.createElement("tr");
    const r = l.rate ?? {};
    const cells = [
      l.name, l.role, fmtRate(r.frames_in), fmtRate(r.frames_out),
      fmtRate(r.bytes_in, 1000), fmtRate(r.bytes_out, 1000),
      `${l.drops}${l.loss_pct ? ` (${l.loss_pct.toFixed(1)} %)` : ""}`,
      `${l.crc_errors}${l.error_pct ? ` (${l.error_pct.toFixed(1)} %)` : ""}`,
    ];
    cells.forEach((c, i) => {
      const td = document.createElement("td");
      td.textContent = c;
      if (i >= 2) td.className = "num";
      tr.append(td);
    });
    if (l.loss_pct > 1 || l.error_pct > 1) tr.className = "bad";
    body.append(tr);
  }
  $("links-note").textContent =
    `${s.routed ?? 0} frames routed, ${s.unroutable ?? 0} unroutable; signing ${s.signing ? "on" : "off"}`;
}

export function init() {
  buildThrusters();
  loadModes();
  mav.on("HEARTBEAT", onHeartbeat);
  mav.on("ATTITUDE", onAttitude);
  mav.on("NAMED_VALUE_FLOAT", onNamedFloat);
  mav.on("SERVO_OUTPUT_RAW", onServos);
  mav.on("SYS_STATUS", (m, h) => fromVehicle(h) && showVolts(m.voltage_battery));
  mav.on("BATTERY_STATUS", (m, h) => fromVehicle(h) && m.id === 0 && showVolts(m.voltages?.[0]));
  mav.on("STATUSTEXT", onStatusText);
  mav.on("rtt", (ms) => {
    $("rtt").textContent = `${ms.toFixed(1)} ms`;
    $("rtt").dataset.ms = String(ms);
  });
  mav.onState((open) => {
    if (!open) {
      $("armed").textContent = "—";
      $("armed").className = "pill off";
      $("armed").dataset.armed = "";
    }
  });
  $("arm").onclick = () => command("Arm", "MAV_CMD_COMPONENT_ARM_DISARM", [1]);
  $("disarm").onclick = () => command("Disarm", "MAV_CMD_COMPONENT_ARM_DISARM", [0]);
  $("mode-set").onclick = () => {
    const n = Number($("mode-select").value);
    command(`Mode ${modeName(n)}`, "MAV_CMD_DO_SET_MODE", [1, n]);
  };
  setInterval(drawPlot, 100);
  window.addEventListener("resize", () => {
    dirty = true;
  });
}

export function show() {
  visible = true;
  dirty = true;
  pollStatus();
  v.statusTimer = setInterval(pollStatus, 1000);
}

export function hide() {
  visible = false;
  clearInterval(v.statusTimer);
}
