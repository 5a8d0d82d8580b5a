// The logs view: the daemon's .tlog recordings with size, duration and a
// download link, and one of them plotted: the vehicle's heading (with its
// setpoint while it held one) and the thruster commands.
//
// In: /api/logs (a null dir: the daemon is not recording, and the view
// says so), /api/logs/NAME/series. Out: links to /api/logs/NAME. The
// plotted log's name is on the heading canvas as data-log.

import { draw, extent, COLORS, unwrapDeg, alignDeg, headingAxis } from "./chart.js";

const $ = (id) => document.getElementById(id);

let shown = null;
let series = null;
let visible = false;

function size(bytes) {
  if (bytes < 1024) return `${bytes} B`;
  if (bytes < 1024 * 1024) return `${(bytes / 1024).toFixed(1)} KiB`;
  return `${(bytes / 1024 / 1024).toFixed(1)} MiB`;
}

function duration(s) {
  if (s === null || s === undefined) return "—";
  const m = Math.floor(s / 60);
  const r = s - m * 60;
  return m ? `${m} min ${r.toFixed(0)} s` : `${r.toFixed(1)} s`;
}

async function list() {
  let r;
  try {
    r = await (await fetch("/api/logs")).json();
  } catch (e) {
    $("logs-none").hidden = false;
    $("logs-none").textContent = `No answer from the daemon: ${e}`;
    return;
  }
  const none = $("logs-none");
  const body = $("logs-table").tBodies[0];
  body.replaceChildren();
  if (r.dir === null) {
    none.hidden = false;
    none.dataset.reason = "no-dir";
    none.textContent = "Not recording: this daemon was started with --log off (or log = \"off\" in its config file). Without it every frame is recorded to rovpilot-*.tlog files, a new one per start and per arming, and the recordings show here.";
    $("logs-dir").textContent = "";
    return;
  }
  $("logs-dir").textContent = r.dir;
  none.hidden = r.logs.length > 0;
  none.dataset.reason = r.logs.length ? "" : "empty";
  none.textContent = "No .tlog in the log folder yet.";
  for (const l of r.logs) {
    const tr = document.createElement("tr");
    tr.dataset.name = l.name;
    const started = l.start_unix_s ? new Date(l.start_unix_s * 1000).toLocaleString() : "—";
    if (l.current) tr.dataset.current = "1";
    const name = l.current ? `${l.name} (recording)` : l.name;
    for (const [text, cls] of [[String(l.id), "num"], [name, ""], [size(l.bytes), "num"], [duration(l.duration_s), "num"], [started, "num"]]) {
      const td = document.createElement("td");
      td.textContent = text;
      if (cls) td.className = cls;
      tr.append(td);
    }
    const td = document.createElement("td");
    const a = document.createElement("a");
    a.href = `/api/logs/${encodeURIComponent(l.name)}`;
    a.download = l.name;
    a.textContent = "download";
    const b = document.createElement("button");
    b.textContent = "Plot";
    b.onclick = () => plotLog(l.name);
    td.append(b, " ", a);
    tr.append(td);
    body.append(tr);
  }
  if (!shown && r.logs.length) plotLog(r.logs[0].name);
}

async function plotLog(name) {
  shown = name;
  $("log-name").textContent = `${name}, loading…`;
  try {
    const r = await fetch(`/api/logs/${encodeURIComponent(name)}/series`);
    if (!r.ok) throw new Error(await r.text());
    series = await r.json();
  } catch (e) {
    $("log-name").textContent = `${name}: ${e.message ?? e}`;
    return;
  }
  $("log-name").textContent = `${name}, ${duration(series.duration_s)}`;
  draws();
}

function draws() {
  if (!visible || !series) return;
  const h = series.heading;
  const t = series.target;
  const end = Math.max(series.duration_s, 1);
  const canvas = $("log-heading");
  const hu = unwrapDeg(h.deg);
  const tu = alignDeg(t.t_s ?? [], t.deg ?? [], h.t_s, hu);
  draw(canvas, {
    x: { min: 0, max: end, label: "s" },
    y: headingAxis([hu, tu]),
    series: [
      { x: h.t_s, y: hu, color: COLORS.heading, label: "heading" },
      // A setpoint is held only in stretches: a gap of a second breaks it.
      { x: t.t_s ?? [], y: tu, color: COLORS.setpoint, label: "setpoint", dash: [6, 4], width: 1.5, gap: 1 },
    ],
  });
  canvas.dataset.log = shown;
  canvas.dataset.points = String(h.t_s.length);
  const th = series.thrusters.series;
  $("log-source").textContent = `from ${series.thrusters.source}`;
  const cols = [["port_pwm", "port rear", COLORS.port], ["starboard_pwm", "starboard rear", COLORS.starboard], ["vertical_pwm", "vertical", COLORS.vertical]];
  const [lo, hi] = extent(cols.map(([k]) => th[k] ?? []));
  draw($("log-thrust"), {
    x: { min: 0, max: end, label: "s" },
    y: { min: Math.min(lo, 1400), max: Math.max(hi, 1600), label: "PWM" },
    series: cols.map(([k, label, color]) => ({ x: th.t_s, y: th[k] ?? [], color, label, width: 1.5 })),
  });
}

export function init() {
  window.addEventListener("resize", draws);
}

export function show() {
  visible = true;
  list();
  draws();
}

export function hide() {
  visible = false;
}
