// Plots on two canvases each: the series drawn once (and on resize), and above them a
// layer with the time cursor, redrawn as time moves. A click anywhere sets the time.

Pivot.COLOURS = ["#1f6feb", "#d1242f", "#1a7f37", "#9a6700", "#8250df", "#bf3989", "#0a7d8c", "#57606a"];

Pivot.Plot = class {
  // spec: {title, unit, lines: [{name, values (array), colour, dashed}], hlines: [{y, label}],
  //        bands: [{values, colours}] (status strips), yMin, yMax}
  constructor(parent, spec, times, count, onPick) {
    this.spec = spec;
    this.times = times;
    this.count = count;
    const box = document.createElement("div");
    box.className = "plot";
    box.dataset.plot = spec.id;
    this.base = document.createElement("canvas");
    this.top = document.createElement("canvas");
    this.top.className = "cursor";
    box.append(this.base, this.top);
    parent.append(box);
    this.box = box;
    this.top.addEventListener("click", (e) => {
      const r = this.top.getBoundingClientRect();
      onPick(this.timeAt(e.clientX - r.left));
    });
    this.cursor = null;
  }

  range() {
    const s = this.spec;
    let lo = s.yMin !== undefined ? s.yMin : Infinity;
    let hi = s.yMax !== undefined ? s.yMax : -Infinity;
    if (s.yMin === undefined || s.yMax === undefined) {
      for (const l of s.lines) for (let k = 0; k < this.count; k++) {
        const v = l.values[k];
        if (Number.isFinite(v)) { if (s.yMin === undefined) lo = Math.min(lo, v); if (s.yMax === undefined) hi = Math.max(hi, v); }
      }
      for (const h of s.hlines || []) { lo = Math.min(lo, h.y); hi = Math.max(hi, h.y); }
    }
    if (!Number.isFinite(lo) || !Number.isFinite(hi)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-12) { hi = lo + 1; }
    const pad = (hi - lo) * 0.06;
    return [s.yMin !== undefined ? lo : lo - pad, s.yMax !== undefined ? hi : hi + pad];
  }

  layout() {
    const ratio = window.devicePixelRatio || 1;
    const w = this.box.clientWidth, h = this.box.clientHeight;
    for (const c of [this.base, this.top]) { c.width = Math.round(w * ratio); c.height = Math.round(h * ratio); }
    this.ratio = ratio;
    this.w = w; this.h = h;
    this.left = 58; this.right = 8; this.topPad = 18; this.bottom = 28;
    this.t0 = this.count ? this.times[0] : 0;
    this.t1 = this.count ? Math.max(this.times[this.count - 1], this.t0 + 1e-6) : 1;
    this.y = this.range();
  }

  xOf(t) { return this.left + (t - this.t0) / (this.t1 - this.t0) * (this.w - this.left - this.right); }
  yOf(v) { return this.topPad + (1 - (v - this.y[0]) / (this.y[1] - this.y[0])) * (this.h - this.topPad - this.bottom); }
  timeAt(x) {
    const share = (x - this.left) / (this.w - this.left - this.right);
    return this.t0 + Math.min(1, Math.max(0, share)) * (this.t1 - this.t0);
  }

  draw() {
    this.layout();
    const g = this.base.getContext("2d");
    g.setTransform(this.ratio, 0, 0, this.ratio, 0, 0);
    g.clearRect(0, 0, this.w, this.h);
    g.font = "11px system-ui, sans-serif";
    this.axes(g);
    for (const b of this.spec.bands || []) this.band(g, b);
    for (const h of this.spec.hlines || []) {
      g.strokeStyle = "#98a2b3"; g.setLineDash([4, 3]); g.lineWidth = 1;
      g.beginPath(); g.moveTo(this.left, this.yOf(h.y)); g.lineTo(this.w - this.right, this.yOf(h.y)); g.stroke();
      g.setLineDash([]); g.fillStyle = "#667085"; g.textAlign = "right";
      g.fillText(h.label, this.w - this.right - 2, this.yOf(h.y) - 3);
    }
    this.spec.lines.forEach((l) => this.line(g, l));
    this.legend(g);
    this.drawCursor(this.cursor);
  }

  axes(g) {
    g.strokeStyle = "#d0d5dd"; g.fillStyle = "#475467"; g.lineWidth = 1;
    g.strokeRect(this.left, this.topPad, this.w - this.left - this.right, this.h - this.topPad - this.bottom);
    g.textAlign = "right"; g.textBaseline = "middle";
    for (const v of ticks(this.y[0], this.y[1], 4)) {
      g.fillText(Pivot.fmt(v, 3), this.left - 4, this.yOf(v));
      g.beginPath(); g.moveTo(this.left, this.yOf(v)); g.lineTo(this.left + 4, this.yOf(v)); g.stroke();
    }
    g.textAlign = "center"; g.textBaseline = "top";
    for (const t of ticks(this.t0, this.t1, 8)) {
      g.fillText(Pivot.fmt(t, 3), this.xOf(t), this.h - this.bottom + 3);
    }
    g.fillText("time (s)", (this.left + this.w) / 2, this.h - 12);
    g.save(); g.translate(11, (this.topPad + this.h - this.bottom) / 2); g.rotate(-Math.PI / 2);
    g.textBaseline = "middle"; g.fillText(this.spec.unit, 0, 0); g.restore();
    g.textAlign = "left"; g.textBaseline = "top"; g.fillStyle = "#1d2330"; g.font = "600 12px system-ui, sans-serif";
    g.fillText(this.spec.title, this.left, 2);
    g.font = "11px system-ui, sans-serif";
  }

  line(g, l) {
    g.strokeStyle = l.colour; g.lineWidth = 1.2; g.setLineDash(l.dashed ? [5, 3] : []);
    g.beginPath();
    let pen = false;
    // One vertex per pixel column at most: the column's first, lowest and highest values.
    let column = -1, lo = 0, hi = 0;
    for (let k = 0; k < this.count; k++) {
      const v = l.values[k];
      if (!Number.isFinite(v)) { pen = false; continue; }
      const x = Math.round(this.xOf(this.times[k])), y = this.yOf(v);
      if (pen && x === column) { lo = Math.min(lo, y); hi = Math.max(hi, y); continue; }
      if (pen && column >= 0 && hi - lo > 0.5) { g.lineTo(column, lo); g.lineTo(column, hi); }
      if (pen) g.lineTo(x, y); else g.moveTo(x, y);
      pen = true; column = x; lo = y; hi = y;
    }
    g.stroke(); g.setLineDash([]);
  }

  band(g, b) {
    const y = this.h - this.bottom - 5;
    for (let k = 0; k < this.count; k++) {
      const colour = b.colours[b.values[k]];
      if (!colour) continue;
      const x0 = this.xOf(this.times[k]);
      const x1 = k + 1 < this.count ? this.xOf(this.times[k + 1]) : x0 + 1;
      g.fillStyle = colour;
      g.fillRect(x0, y - b.row * 6, Math.max(1, x1 - x0), 4);
    }
  }

  // After the title, then on lines of their own inside the plot's top when they do not fit.
  legend(g) {
    g.font = "600 12px system-ui, sans-serif";
    let x = this.left + g.measureText(this.spec.title).width + 16, y = 2;
    g.font = "11px system-ui, sans-serif";
    g.textBaseline = "top"; g.textAlign = "left";
    for (const l of this.spec.lines) {
      const w = g.measureText(l.name).width + 26;
      if (x + w > this.w - this.right) {
        x = this.left + 6; y += 13;
        g.fillStyle = "rgba(255,255,255,0.8)"; g.fillRect(this.left + 1, y - 1, this.w - this.left - this.right - 2, 13);
      }
      g.fillStyle = l.colour; g.fillRect(x, y + 4, 10, 3);
      g.fillStyle = "#475467"; g.fillText(l.name, x + 13, y);
      x += w;
    }
  }

  drawCursor(t) {
    this.cursor = t;
    const g = this.top.getContext("2d");
    g.setTransform(this.ratio || 1, 0, 0, this.ratio || 1, 0, 0);
    g.clearRect(0, 0, this.w || 0, this.h || 0);
    if (t === null || t === undefined) return;
    const x = this.xOf(t);
    g.strokeStyle = "#101828"; g.lineWidth = 1;
    g.beginPath(); g.moveTo(x, this.topPad); g.lineTo(x, this.h - this.bottom); g.stroke();
  }
};

// Round tick values over [lo, hi], about n of them.
function ticks(lo, hi, n) {
  const step0 = (hi - lo) / n;
  const p = Math.pow(10, Math.floor(Math.log10(step0)));
  const step = [1, 2, 5, 10].map((m) => m * p).find((s) => s >= step0) || step0;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-12; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}
