// The gains view: the heading PI's YAW_KP and YAW_KI, the step response
// and margins they give on the daemon's plant, redrawn while a gain is
// edited and before it is sent, against the response of the gains the
// vehicle has now.
//
// In: the vehicle's YAW_KP, YAW_KI, YAW_IMAX, THR_LIMIT, YAW_INPUT_TC (the parameter
// store); /api/gains (the code `rovpilot analyze` runs). Out: PARAM_SET of
// both gains on "Send to vehicle". The drawn gains are on the plot's canvas
// as data-kp and data-ki.

import { values, onParam, setParam } from "./params.js";
import { draw, extent, COLORS } from "./chart.js";

const $ = (id) => document.getElementById(id);
const DEG = 180 / Math.PI;

let edited = false;
let timer = null;
let inflight = null;
let current = null;
let reference = null;
let visible = false;

function vehicle(name) {
  return values.get(name);
}

function query(kp, ki) {
  const q = new URLSearchParams({ kp, ki });
  for (const [key, name] of [["imax", "YAW_IMAX"], ["limit", "THR_LIMIT"], ["tc", "YAW_INPUT_TC"]]) {
    if (vehicle(name) !== undefined) q.set(key, vehicle(name));
  }
  return `/api/gains?${q}`;
}

async function analyse(kp, ki, signal) {
  const r = await fetch(query(kp, ki), { signal });
  if (!r.ok) throw new Error(await r.text());
  return r.json();
}

const fmt = (v, digits, unit = "") => (v === null || v === undefined || Number.isNaN(v) ? "—" : `${v.toFixed(digits)}${unit}`);

function figures(g) {
  const m = g.metrics;
  const a = g.analysis;
  const poles = a.poles.map(([re, im]) => (Math.abs(im) < 1e-9 ? re.toFixed(3) : `${re.toFixed(3)}${im < 0 ? "−" : "+"}${Math.abs(im).toFixed(3)}j`));
  const rows = [
    ["Peak time", fmt(m.tp_s, 2, " s"), "tp_s"],
    ["Overshoot", fmt(m.overshoot_pct, 1, " %"), "overshoot_pct"],
    ["Settling (2 %)", fmt(m.ts2_s, 2, " s"), "ts2_s"],
    ["Settling (5 %)", fmt(m.ts5_s, 2, " s"), "ts5_s"],
    ["Rise (10–90 %)", fmt(m.rise_s, 2, " s"), "rise_s"],
    ["Peak effort", fmt(m.peak_effort_pwm, 0, " PWM"), "peak_effort_pwm"],
    ["ITAE", fmt(m.itae, 3), "itae"],
    ["Gain margin", a.gain_margin_db === null ? "∞" : fmt(a.gain_margin_db, 2, " dB"), "gain_margin_db"],
    ["Phase margin", a.phase_margin_deg === null ? "none" : fmt(a.phase_margin_deg, 1, "°"), "phase_margin_deg"],
    ["Closed loop as a loop gain (table 7)", `${a.cl_gain_margin_db === null ? "∞" : fmt(a.cl_gain_margin_db, 2, " dB")}, ${a.cl_phase_margin_deg === null ? "none" : fmt(a.cl_phase_margin_deg, 1, "°")}`, "cl"],
    ["Closed-loop poles", poles.join(", "), "poles"],
  ];
  const dl = $("gains-figures");
  dl.replaceChildren();
  for (const [label, text, key] of rows) {
    const dt = document.createElement("dt");
    dt.textContent = label;
    const dd = document.createElement("dd");
    dd.textContent = text;
    dd.dataset.key = key;
    dl.append(dt, dd);
  }
  // A float parameter arrives as f32 (0.9 is 0.8999999761...): shown to 3 digits.
  const shaping = g.input_tc_s > 0 ? `step shaped, YAW_INPUT_TC ${Number(g.input_tc_s.toPrecision(3))} s` : "step unshaped (the paper's loop)";
  $("gains-plant").textContent = `plant ${g.plant}, dt ${g.dt_s} s, ${shaping}`;
}

function plot() {
  if (!visible || !current) return;
  const s = current.series;
  const series = [];
  if (reference && !(reference.kp === current.kp && reference.ki === current.ki)) {
    series.push({ x: reference.series.t_s, y: reference.series.yaw_rad.map((y) => y * DEG), color: COLORS.reference, label: `vehicle's ${reference.kp}/${reference.ki}`, dash: [5, 4] });
  }
  series.push({ x: s.t_s, y: s.target_rad.map((y) => y * DEG), color: COLORS.setpoint, label: "target", width: 1.5 });
  series.push({ x: s.t_s, y: s.yaw_rad.map((y) => y * DEG), color: COLORS.heading, label: `heading, ${current.kp}/${current.ki}` });
  const [lo, hi] = extent(series.map((x) => x.y));
  const canvas = $("gains-plot");
  draw(canvas, { x: { min: 0, max: s.t_s[s.t_s.length - 1], label: "s" }, y: { min: Math.min(0, lo), max: hi, label: "deg" }, series });
  canvas.dataset.kp = String(current.kp);
  canvas.dataset.ki = String(current.ki);
  canvas.dataset.overshoot = String(current.metrics.overshoot_pct);
  const [ulo, uhi] = extent([s.u_pwm]);
  draw($("gains-effort"), {
    x: { min: 0, max: s.t_s[s.t_s.length - 1], label: "s" },
    y: { min: Math.min(0, ulo), max: Math.max(0, uhi), label: "differential PWM" },
    series: [{ x: s.t_s, y: s.u_pwm, color: COLORS.effort, label: "controller output" }],
  });
}

function schedule() {
  clearTimeout(timer);
  timer = setTimeout(update, 120);
}

async function update() {
  const kp = Number($("kp").value);
  const ki = Number($("ki").value);
  if (inflight) inflight.abort();
  inflight = new AbortController();
  try {
    current = await analyse(kp, ki, inflight.signal);
  } catch (e) {
    if (e.name === "AbortError") return;
    $("gains-warn").textContent = String(e.message ?? e);
    return;
  }
  $("gains-warn").textContent = current.vehicle_accepts
    ? ""
    : "The vehicle will refuse these: YAW_KP and YAW_KI are 0 … 2000.";
  figures(current);
  plot();
}

async function loadReference() {
  const kp = vehicle("YAW_KP");
  const ki = vehicle("YAW_KI");
  if (kp === undefined || ki === undefined) return;
  $("gains-vehicle").textContent =
    `On the vehicle: YAW_KP ${kp}, YAW_KI ${ki}` +
    (vehicle("YAW_IMAX") !== undefined ? `, YAW_IMAX ${vehicle("YAW_IMAX")}, THR_LIMIT ${vehicle("THR_LIMIT")}` : "") +
    (vehicle("YAW_INPUT_TC") !== undefined ? `, YAW_INPUT_TC ${Number(vehicle("YAW_INPUT_TC").toPrecision(3))}` : "");
  try {
    reference = await analyse(kp, ki);
  } catch (e) {
    reference = null;
  }
  plot();
}

function fromVehicle() {
  if (vehicle("YAW_KP") === undefined) return;
  setInputs(vehicle("YAW_KP"), vehicle("YAW_KI") ?? 0);
  edited = false;
  schedule();
}

function setInputs(kp, ki) {
  $("kp").value = String(Number(kp.toPrecision(6)));
  $("ki").value = String(Number(ki.toPrecision(6)));
  $("kp-range").value = $("kp").value;
  $("ki-range").value = $("ki").value;
}

async function send() {
  const res = $("gains-result");
  res.className = "result";
  res.dataset.state = "pending";
  res.textContent = "sending…";
  const out = [];
  let ok = true;
  for (const [name, id] of [["YAW_KP", "kp"], ["YAW_KI", "ki"]]) {
    const r = await setParam(name, Number($(id).value));
    ok = ok && r.state === "saved";
    out.push(r.state === "saved" ? `${name} saved: ${r.value}` : `${name} ${r.state}: ${r.texts.join(" — ") || "no reason given"} (still ${r.value})`);
  }
  res.className = `result ${ok ? "ok" : "bad"}`;
  res.dataset.state = ok ? "saved" : "refused";
  res.textContent = out.join("; ");
  if (ok) edited = false;
}

export function init() {
  let refTimer = null;
  onParam((name) => {
    if (!["YAW_KP", "YAW_KI", "YAW_IMAX", "THR_LIMIT", "YAW_INPUT_TC"].includes(name)) return;
    if (!edited) fromVehicle();
    clearTimeout(refTimer);
    refTimer = setTimeout(loadReference, 150);
  });
  for (const id of ["kp", "ki"]) {
    $(id).oninput = () => {
      edited = true;
      $(`${id}-range`).value = $(id).value;
      schedule();
    };
    $(`${id}-range`).oninput = () => {
      edited = true;
      $(id).value = $(`${id}-range`).value;
      schedule();
    };
  }
  $("gains-send").onclick = send;
  $("gains-reset").onclick = fromVehicle;
  window.addEventListener("resize", plot);
  // Before the vehicle is heard: the table's defaults.
  setInputs(260, 70);
  schedule();
}

export function show() {
  visible = true;
  plot();
}

export function hide() {
  visible = false;
}
