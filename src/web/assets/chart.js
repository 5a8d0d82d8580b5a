// Line charts on a canvas, drawn from arrays (the page's only plotting):
// axes with round ticks, any number of series, a legend. Text is drawn
// with the browser's own fonts, so no font is needed on the daemon's side.
//
// In: a canvas element and { x: {min, max, label}, y: {min, max, label,
// ticks, format}, series: [{ x, y, color, label, width, dash, wrap, gap }] }
// (`wrap`: a jump in y larger than it breaks the line, `gap`: one in x;
// `format`: a tick's label). Out: the drawing, at the screen's pixel density. Headings are
// drawn unwrapped (`unwrapDeg`, `alignDeg`) with ticks labelled 0-360, so
// a vehicle turning through north draws one line.

export const COLORS = {
  heading: "#1f6fb2",
  setpoint: "#e07b00",
  port: "#1f6fb2",
  starboard: "#c0392b",
  vertical: "#1d8a4e",
  reference: "#9aa7b3",
  effort: "#6c3fb0",
};

/// Round tick positions covering [lo, hi], about `n` of them.
export function ticks(lo, hi, n = 6) {
  if (!(hi > lo)) return [lo];
  const raw = (hi - lo) / n;
  const mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 2.5, 5, 10].map((k) => k * mag).find((s) => s >= raw) ?? 10 * mag;
  const out = [];
  for (let v = Math.ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) {
    out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  }
  return out;
}

/// The smallest and largest finite value of some arrays (with a margin).
export function extent(arrays, pad = 0.05) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const a of arrays) {
    for (const v of a) {
      if (Number.isFinite(v)) {
        lo = Math.min(lo, v);
        hi = Math.max(hi, v);
      }
    }
  }
  if (!Number.isFinite(lo)) return [0, 1];
  if (hi - lo < 1e-9) {
    lo -= 1;
    hi += 1;
  }
  const m = (hi - lo) * pad;
  return [lo - m, hi + m];
}

/// Degrees made continuous: each step of more than 180 is a wrap.
export function unwrapDeg(values) {
  const out = [];
  let off = 0;
  let prev = null;
  for (const v of values) {
    if (!Number.isFinite(v)) {
      out.push(NaN);
      continue;
    }
    if (prev !== null) {
      if (v - prev > 180) off -= 360;
      else if (v - prev < -180) off += 360;
    }
    prev = v;
    out.push(v + off);
  }
  return out;
}

/// `deg` plus the whole turns that bring it nearest `ref`.
export function nearDeg(deg, ref) {
  return ref + ((((deg - ref + 180) % 360) + 360) % 360) - 180;
}

/// A second angle series (times `tx`, degrees `ty`) on the branch of an
/// unwrapped one (times `hx`, degrees `hu`) at the nearest earlier time.
export function alignDeg(tx, ty, hx, hu) {
  let j = 0;
  return ty.map((v, i) => {
    while (j + 1 < hx.length && hx[j + 1] <= tx[i]) j++;
    return hu.length && Number.isFinite(v) ? nearDeg(v, hu[j]) : NaN;
  });
}

/// A heading axis over unwrapped degrees: at least `span` wide, ticks at
/// round angles, labelled 0-360.
export function headingAxis(arrays, span = 40) {
  let [lo, hi] = extent(arrays, 0.08);
  if (hi - lo < span) {
    const mid = (lo + hi) / 2;
    lo = mid - span / 2;
    hi = mid + span / 2;
  }
  const step = [5, 10, 15, 30, 45, 90, 180, 360, 720].find((s) => (hi - lo) / s <= 6) ?? 1440;
  const tk = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi; v += step) tk.push(v);
  return { min: lo, max: hi, label: "deg", ticks: tk, format: (v) => String(((Math.round(v) % 360) + 360) % 360) };
}

function fmt(v) {
  const a = Math.abs(v);
  if (a >= 1000 || a === 0) return String(Math.round(v));
  if (a >= 10) return v.toFixed(0);
  if (a >= 1) return v.toFixed(1).replace(/\.0$/, "");
  return v.toPrecision(2);
}

/// Draws a chart; returns the plotting area in CSS pixels.
export function draw(canvas, spec) {
  const dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth || 600;
  const h = canvas.clientHeight || 260;
  if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
    canvas.width = Math.round(w * dpr);
    canvas.height = Math.round(h * dpr);
  }
  const ctx = canvas.getContext("2d");
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, w, h);
  const font = getComputedStyle(document.documentElement).fontFamily || "sans-serif";
  ctx.font = `12px ${font}`;
  const area = { left: 56, right: w - 12, top: 22, bottom: h - 34 };
  const { x, y } = spec;
  const px = (v) => area.left + ((v - x.min) / (x.max - x.min || 1)) * (area.right - area.left);
  const py = (v) => area.bottom - ((v - y.min) / (y.max - y.min || 1)) * (area.bottom - area.top);

  // Grid and ticks.
  ctx.strokeStyle = "#e3e9ee";
  ctx.fillStyle = "#5d6d7c";
  ctx.lineWidth = 1;
  ctx.textAlign = "right";
  ctx.textBaseline = "middle";
  for (const t of y.ticks ?? ticks(y.min, y.max, 5)) {
    const yy = Math.round(py(t)) + 0.5;
    ctx.beginPath();
    ctx.moveTo(area.left, yy);
    ctx.lineTo(area.right, yy);
    ctx.stroke();
    ctx.fillText((y.format ?? fmt)(t), area.left - 6, yy);
  }
  ctx.textAlign = "center";
  ctx.textBaseline = "top";
  for (const t of ticks(x.min, x.max, Math.max(2, Math.floor((area.right - area.left) / 90)))) {
    const xx = Math.round(px(t)) + 0.5;
    ctx.beginPath();
    ctx.moveTo(xx, area.top);
    ctx.lineTo(xx, area.bottom);
    ctx.stroke();
    ctx.fillText(fmt(t), xx, area.bottom + 5);
  }
  ctx.strokeStyle = "#9aa7b3";
  ctx.strokeRect(area.left + 0.5, area.top + 0.5, area.right - area.left, area.bottom - area.top);
  if (x.label) {
    ctx.textAlign = "right";
    ctx.fillText(x.label, area.right, area.bottom + 19);
  }
  if (y.label) {
    ctx.textAlign = "left";
    ctx.textBaseline = "bottom";
    ctx.fillText(y.label, 4, area.top - 6);
  }

  // Series, clipped to the area.
  ctx.save();
  ctx.beginPath();
  ctx.rect(area.left, area.top, area.right - area.left, area.bottom - area.top);
  ctx.clip();
  for (const s of spec.series) {
    ctx.strokeStyle = s.color;
    ctx.lineWidth = s.width ?? 2;
    ctx.setLineDash(s.dash ?? []);
    ctx.beginPath();
    let pen = false;
    for (let i = 0; i < s.x.length; i++) {
      const xv = s.x[i];
      const yv = s.y[i];
      if (!Number.isFinite(xv) || !Number.isFinite(yv)) {
        pen = false;
        continue;
      }
      if (pen && s.wrap && Math.abs(yv - s.y[i - 1]) > s.wrap) pen = false;
      if (pen && s.gap && xv - s.x[i - 1] > s.gap) pen = false;
      if (pen) ctx.lineTo(px(xv), py(yv));
      else ctx.moveTo(px(xv), py(yv));
      pen = true;
    }
    ctx.stroke();
  }
  ctx.restore();
  ctx.setLineDash([]);

  // Legend, top right.
  const named = spec.series.filter((s) => s.label);
  ctx.textAlign = "left";
  ctx.textBaseline = "middle";
  let lx = area.right;
  for (const s of [...named].reverse()) {
    const tw = ctx.measureText(s.label).width;
    lx -= tw + 26;
    ctx.strokeStyle = s.color;
    ctx.lineWidth = 2;
    ctx.setLineDash(s.dash ?? []);
    ctx.beginPath();
    ctx.moveTo(lx, 11);
    ctx.lineTo(lx + 16, 11);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.fillStyle = "#1b2733";
    ctx.fillText(s.label, lx + 20, 11);
    lx -= 8;
  }
  return area;
}
