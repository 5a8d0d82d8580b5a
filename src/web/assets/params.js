// The parameters view, and the page's parameter store the gains view uses:
// the whole list from the vehicle (PARAM_REQUEST_LIST), joined to the
// table's units, ranges and descriptions (/api/params), searchable, each
// editable.
//
// In: PARAM_VALUE from the vehicle; /api/params; STATUSTEXT (a refusal's
// reason). Out: PARAM_REQUEST_LIST when the vehicle is first heard (and
// again after the daemon comes back), PARAM_SET on an edit. A value the
// vehicle refuses comes back unchanged with a STATUSTEXT: the row shows
// both (data-state "refused"), and the value stays the vehicle's.

import { mav, chars, charArray, en } from "./mav.js";

const $ = (id) => document.getElementById(id);

const TYPES = {
  Int8: "MAV_PARAM_TYPE_INT8",
  Int16: "MAV_PARAM_TYPE_INT16",
  Int32: "MAV_PARAM_TYPE_INT32",
  Float: "MAV_PARAM_TYPE_REAL32",
};

/// The table's declarations by name, in index order.
const defs = new Map();
/// The vehicle's values by name.
export const values = new Map();
let count = null;
const listeners = [];
const rows = new Map();

/// Calls `fn(name, value)` for every PARAM_VALUE.
export function onParam(fn) {
  listeners.push(fn);
}

export function def(name) {
  return defs.get(name);
}

export function requestList() {
  mav.send({ type: "PARAM_REQUEST_LIST", target_system: mav.target(), target_component: 0 });
}

/// PARAM_SET, then the vehicle's answer: `{state: "saved"|"refused"|"error",
/// value, texts}` (value: the vehicle's, after the set).
export function setParam(name, value) {
  const d = defs.get(name);
  const sentAt = performance.now();
  return new Promise((resolve) => {
    if (!Number.isFinite(value)) {
      resolve({ state: "error", value: values.get(name), texts: ["not a number"] });
      return;
    }
    let off = () => {};
    const timer = setTimeout(() => {
      off();
      resolve({ state: "error", value: values.get(name), texts: ["no answer from the vehicle", ...mav.textsSince(sentAt)] });
    }, 5000);
    off = mav.on("PARAM_VALUE", (m) => {
      if (chars(m.param_id) !== name) return;
      off();
      clearTimeout(timer);
      const ok = m.param_value === Math.fround(value);
      resolve({ state: ok ? "saved" : "refused", value: m.param_value, texts: mav.textsSince(sentAt) });
    });
    const sent = mav.send({
      type: "PARAM_SET", target_system: mav.target(), target_component: 1,
      param_id: charArray(name, 16), param_value: value,
      param_type: en(TYPES[d?.kind] ?? "MAV_PARAM_TYPE_REAL32"),
    });
    if (!sent) {
      off();
      clearTimeout(timer);
      resolve({ state: "error", value: values.get(name), texts: ["not connected"] });
    }
  });
}

function fmtValue(name, v) {
  const d = defs.get(name);
  if (d && d.kind !== "Float") return String(Math.round(v));
  return String(Number(v.toPrecision(7)));
}

function buildRow(name) {
  const d = defs.get(name) ?? { name, units: "", min: "", max: "", default: "", description: "" };
  const tr = document.createElement("tr");
  tr.dataset.name = name;
  const cell = (text, cls) => {
    const td = document.createElement("td");
    td.textContent = text;
    if (cls) td.className = cls;
    tr.append(td);
    return td;
  };
  cell(name, "name");
  const vc = cell("", "value");
  const input = document.createElement("input");
  input.type = "text";
  input.inputMode = "decimal";
  input.setAttribute("aria-label", name);
  input.placeholder = "…";
  const btn = document.createElement("button");
  btn.textContent = "Set";
  const state = document.createElement("span");
  state.className = "state";
  vc.append(input, btn, state);
  cell(d.units, "num");
  cell(d.min === "" ? "" : `${d.min} … ${d.max}`, "num");
  cell(String(d.default), "num");
  cell(d.description, "desc");
  const set = async () => {
    const want = Number(input.value.trim());
    if (input.value.trim() === "" || !Number.isFinite(want)) {
      tr.dataset.state = "error";
      state.textContent = `“${input.value}” is not a number`;
      return;
    }
    tr.dataset.state = "pending";
    state.textContent = "sending…";
    input.dataset.dirty = "";
    const r = await setParam(name, want);
    tr.dataset.state = r.state;
    const shown = r.value === undefined ? "?" : fmtValue(name, r.value);
    if (r.state === "saved") state.textContent = `saved: ${shown}`;
    else state.textContent = `${r.state === "refused" ? "refused" : "failed"}: ${r.texts.join(" — ") || "no reason given"} (still ${shown})`;
    if (r.value !== undefined) input.value = shown;
  };
  btn.onclick = set;
  input.onkeydown = (e) => {
    if (e.key === "Enter") set();
  };
  input.oninput = () => {
    input.dataset.dirty = "1";
  };
  rows.set(name, { tr, input });
  return tr;
}

let defsLoaded = false;

function ensureRow(name) {
  if (!rows.has(name)) $("params-table").tBodies[0].append(buildRow(name));
  return rows.get(name);
}

function showValue(name, v) {
  const row = ensureRow(name);
  row.tr.dataset.value = String(v);
  if (!(document.activeElement === row.input && row.input.dataset.dirty)) {
    row.input.value = fmtValue(name, v);
  }
}

function onValue(m, h) {
  if (h.component_id !== 1 || (mav.sysid !== null && h.system_id !== mav.sysid)) return;
  const name = chars(m.param_id);
  values.set(name, m.param_value);
  count = m.param_count;
  // Before the table's declarations are in, the value waits in `values`.
  if (defsLoaded) showValue(name, m.param_value);
  for (const fn of listeners) fn(name, m.param_value);
  showCount();
}

function showCount() {
  const el = $("param-count");
  el.textContent = count === null ? "waiting for the vehicle" : `${values.size} of ${count} received`;
  el.dataset.received = String(values.size);
  el.dataset.count = String(count ?? "");
}

function filter() {
  const q = $("param-search").value.trim().toLowerCase();
  for (const [name, { tr }] of rows) {
    const d = defs.get(name);
    const hay = `${name} ${d?.units ?? ""} ${d?.description ?? ""}`.toLowerCase();
    tr.hidden = q !== "" && !hay.includes(q);
  }
}

async function loadDefs() {
  try {
    const r = await (await fetch("/api/params")).json();
    for (const d of r.params) defs.set(d.name, d);
  } catch (e) {
    console.warn(`rovpilot: /api/params: ${e}`);
  }
  defsLoaded = true;
  for (const name of defs.keys()) ensureRow(name);
  for (const [name, v] of values) showValue(name, v);
  filter();
}

export function init() {
  loadDefs();
  mav.on("PARAM_VALUE", onValue);
  mav.onState((open, sysid) => {
    if (open && sysid !== null) requestList();
  });
  $("param-search").oninput = filter;
  $("param-refresh").onclick = () => {
    values.clear();
    showCount();
    requestList();
  };
}

export function show() {}
export function hide() {}
