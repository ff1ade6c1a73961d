// The page: the 3D view, the timeline, the plots and the readout, all at one time `t`.
// A replay reads its frames and series from the page; a live view gets them over a
// WebSocket and keeps the last minute.

const GHOST = [0.25, 0.45, 0.95, 0.22];
const LIVE_ROWS = 1800;

Pivot.App = class {
  constructor(data) {
    const sc = data.scene;
    this.data = data;
    this.scene = sc;
    this.live = data.live || null;
    this.parts = sc.parts.length;
    this.canvas = document.getElementById("view");
    this.renderer = new Pivot.Renderer(this.canvas, sc);
    this.fixed = sc.fixed.map((f) => ({ mesh: f.mesh, model: Pivot.Mat.fromModel(f.model, 0), colour: f.colour }));
    this.kinematics = new Pivot.Kinematics(sc.chain, sc.parts);
    this.cameraPreset("scene");
    this.orbit();
    this.t = 0;
    this.dirty = true;
    this.silhouette = null;
    this.intervals = [];
    this.firstFrameMs = null;
    // Off at first: the whole arm again, blended, halves the frame rate of a software GL.
    this.showGhost = false;
    document.getElementById("show-ghost").checked = this.showGhost;
    document.getElementById("show-ghost").addEventListener("change", (e) => { this.showGhost = e.target.checked; this.dirty = true; });
    this.showPath = true;
    document.getElementById("show-path").addEventListener("change", (e) => { this.showPath = e.target.checked; this.dirty = true; });
    document.querySelectorAll("[data-camera]").forEach((b) => b.addEventListener("click", () => this.cameraPreset(b.dataset.camera)));
    document.getElementById("subtitle").textContent = `${sc.level} level · ${sc.plant} plant · ${Pivot.fmt(sc.duration_s, 4)} s at ${Pivot.fmt(1 / sc.period_s, 4)} Hz`;
    if (this.live) this.startLive(); else this.startReplay();
    this.buildPlots();
    window.addEventListener("resize", () => { this.plots.forEach((p) => p.draw()); this.dirty = true; });
    requestAnimationFrame((now) => this.tick(now, now));
  }

  startReplay() {
    const d = this.data;
    this.frames = { count: d.frames.count, width: d.frames.width, t: Pivot.decode(d.frames.t_s), poses: Pivot.decode(d.frames.poses) };
    const s = d.series;
    this.series = { count: s.count };
    for (const k of Object.keys(s)) if (s[k] && s[k].b64 !== undefined) this.series[k] = Pivot.decode(s[k]);
    this.tips = new Float32Array(this.frames.count * 3);
    for (let f = 0; f < this.frames.count; f++) {
      const o = f * this.frames.width + (2 * this.parts + 1) * 12;
      this.tips.set(this.frames.poses.subarray(o, o + 3), f * 3);
    }
    this.duration = s.count ? this.series.t_s[s.count - 1] : this.scene.duration_s;
    this.timeline = new Pivot.Timeline(this.duration, this.scene.period_s, d.events, (t) => this.seek(t));
    this.verdict(d.summary);
  }

  // Live: frames as they come over the WebSocket, the last LIVE_ROWS kept for the plots.
  startLive() {
    const sc = this.scene;
    this.series = { count: 0, t_s: [], rcm_error_m: [], rcm_measured_m: sc.plant === "physics" ? [] : null, scale_rcm: [], scale_tip: [],
      status_rcm: [], status_tip: [], q: [], deviation_rad: [], insertion_depth_m: [], saturated: [], flags: [] };
    this.duration = 0;
    this.tipList = [];
    this.liveTips = null;
    this.liveStats = { messages: 0, last: null, latencies: [] };
    this.timeline = null;
    for (const id of ["play", "speed", "track"]) document.getElementById(id).style.display = "none";
    document.getElementById("verdict").innerHTML = '<span class="good">live</span>';
    this.lastPlot = 0;
    this.connect();
  }

  connect() {
    const status = document.getElementById("live-status");
    const ws = new WebSocket(`ws://${location.host}${this.live.ws}`);
    ws.onopen = () => { status.textContent = "connected"; };
    ws.onmessage = (e) => this.onLive(JSON.parse(e.data), performance.timeOrigin + performance.now());
    ws.onclose = () => { status.textContent = "disconnected, retrying…"; setTimeout(() => this.connect(), 1000); };
  }

  onLive(m, received) {
    const s = this.series, n = this.scene.joints.length, num = (v) => (v === null ? NaN : v);
    s.t_s.push(m.t_s); s.rcm_error_m.push(num(m.rcm_error_m));
    if (s.rcm_measured_m) s.rcm_measured_m.push(num(m.rcm_measured_m));
    s.scale_rcm.push(num(m.scale[0])); s.scale_tip.push(num(m.scale[1]));
    s.status_rcm.push(m.status[0]); s.status_tip.push(m.status[1]);
    for (const v of m.q) s.q.push(num(v));
    s.deviation_rad.push(num(m.deviation_rad)); s.insertion_depth_m.push(num(m.insertion_depth_m));
    s.saturated.push(m.saturated); s.flags.push(m.flags);
    s.count++;
    if (s.count > LIVE_ROWS) {
      const drop = LIVE_ROWS / 4;
      for (const k of Object.keys(s)) if (Array.isArray(s[k])) s[k].splice(0, k === "q" ? drop * n : drop);
      s.count -= drop;
    }
    this.livePose = new Float32Array(m.pose);
    const o = (2 * this.parts + 1) * 12;
    this.tipList.push(m.pose[o], m.pose[o + 1], m.pose[o + 2]);
    if (this.tipList.length > 3 * LIVE_ROWS) this.tipList.splice(0, 3 * (LIVE_ROWS / 4));
    this.liveTips = new Float32Array(this.tipList);
    this.liveStats.messages++;
    this.liveStats.last = { t_s: m.t_s, wall_ms: m.wall_ms, received_ms: received, drawn_ms: null, q: m.q };
    this.t = m.t_s; this.duration = m.t_s;
    document.getElementById("clock").textContent = m.t_s.toFixed(3) + " s";
    this.readout();
    this.dirty = true;
    if (received - this.lastPlot > 500) { this.lastPlot = received; this.refreshPlots(); }
  }

  verdict(summary) {
    const v = document.getElementById("verdict");
    if (!summary) { v.innerHTML = '<span class="bad">no summary: the run failed</span>'; return; }
    const failed = (summary.assertions || []).filter((a) => !a.passed);
    const cut = summary.completed === false ? `stopped early${summary.stopped ? ": " + summary.stopped : ""} · ` : "";
    v.innerHTML = failed.length ? `<span class="bad">${cut}${failed.length} assertion(s) failed</span>`
      : `<span class="${cut ? "bad" : "good"}">${cut}${(summary.assertions || []).length} assertions passed</span>`;
  }

  buildPlots() {
    const parent = document.getElementById("plots");
    parent.textContent = "";
    const s = this.series;
    this.plots = this.plotSpecs().map((spec) => new Pivot.Plot(parent, spec, s.t_s, s.count, (t) => { if (this.timeline) this.timeline.pause(); this.seek(t); }));
    this.plots.forEach((p) => p.draw());
    this.seek(this.t);
  }

  // Live: the plots redrawn over the rows kept so far.
  refreshPlots() {
    const s = this.series;
    this.plotSpecs().forEach((spec, i) => {
      const p = this.plots[i];
      p.spec = spec; p.times = s.t_s; p.count = s.count; p.cursor = this.t;
      p.draw();
    });
  }

  // The series as plots; joint positions as a share of their range (0 and 1 the limits).
  plotSpecs() {
    const s = this.series, sc = this.scene, n = sc.joints.length;
    const scaled = (a, f) => { const o = new Float32Array(a.length); for (let k = 0; k < a.length; k++) o[k] = a[k] * f; return o; };
    const joint = (j) => {
      const lo = sc.position_min[j], hi = sc.position_max[j];
      const o = new Float32Array(s.count);
      for (let k = 0; k < s.count; k++) o[k] = lo === null || hi === null ? NaN : (s.q[k * n + j] - lo) / (hi - lo);
      return o;
    };
    const c = Pivot.COLOURS;
    const specs = [
      { id: "rcm", title: "RCM error", unit: "µm", yMin: 0, lines: [{ name: "model", values: scaled(s.rcm_error_m, 1e6), colour: c[0] }]
        .concat(s.rcm_measured_m ? [{ name: "measured", values: scaled(s.rcm_measured_m, 1e6), colour: c[1] }] : []) },
      { id: "scales", title: "Task scales and statuses", unit: "%", yMin: 0, yMax: 105,
        lines: [{ name: "RCM", values: scaled(s.scale_rcm, 100), colour: c[0] }, { name: "tip", values: scaled(s.scale_tip, 100), colour: c[2], dashed: true }],
        bands: [{ values: s.status_rcm, row: 1, colours: [null, "#f79009", "#d92d20", "#7a271a"] }, { values: s.status_tip, row: 0, colours: [null, "#f79009", "#d92d20", "#7a271a"] }] },
      { id: "joints", title: "Joints within their limits", unit: "share of range", yMin: -0.05, yMax: 1.05,
        lines: sc.joints.map((name, j) => ({ name, values: joint(j), colour: c[j % c.length] })),
        hlines: [{ y: 0, label: "lower limit" }, { y: 1, label: "upper limit" }] },
      { id: "direction", title: "Tip direction error", unit: "°", yMin: 0, lines: [{ name: "achieved vs commanded", values: scaled(s.deviation_rad, 180 / Math.PI), colour: c[3] }] },
      { id: "insertion", title: "Insertion depth", unit: "mm", lines: [{ name: "depth", values: scaled(s.insertion_depth_m, 1e3), colour: c[4] }],
        hlines: sc.insertion_range_m ? [{ y: sc.insertion_range_m[0] * 1e3, label: "range min" }, { y: sc.insertion_range_m[1] * 1e3, label: "range max" }] : [] },
    ];
    return specs;
  }

  cameraPreset(name) {
    const c = this.scene.camera;
    this.camera = new Pivot.Camera(c.eye, c.target, c.up, c.fov_y_rad);
    if (name === "port") {
      const V = Pivot.Vec, rcm = this.scene.rcm_point;
      const back = V.unit(V.sub(c.eye, c.target));
      this.camera.target = rcm.slice();
      this.camera.eye = V.add(rcm, V.scale(back, 0.35));
    }
    this.dirty = true;
  }

  // Drag: orbit about the target (z up); shift- or right-drag: pan; wheel: zoom.
  orbit() {
    const cv = this.canvas, V = Pivot.Vec;
    let last = null, pan = false;
    cv.addEventListener("contextmenu", (e) => e.preventDefault());
    cv.addEventListener("pointerdown", (e) => { last = [e.clientX, e.clientY]; pan = e.shiftKey || e.button === 2; cv.setPointerCapture(e.pointerId); });
    cv.addEventListener("pointerup", () => { last = null; });
    cv.addEventListener("pointermove", (e) => {
      if (!last) return;
      const [dx, dy] = [e.clientX - last[0], e.clientY - last[1]];
      last = [e.clientX, e.clientY];
      const cam = this.camera;
      const off = V.sub(cam.eye, cam.target);
      if (pan) {
        const f = V.unit(V.scale(off, -1)), s = V.unit(V.cross(f, cam.up)), u = V.cross(s, f);
        const k = V.norm(off) * 0.0015;
        const move = V.add(V.scale(s, -dx * k), V.scale(u, dy * k));
        cam.eye = V.add(cam.eye, move); cam.target = V.add(cam.target, move);
      } else {
        const r = V.norm(off);
        let az = Math.atan2(off[1], off[0]) - dx * 0.008;
        let el = Math.asin(Math.max(-1, Math.min(1, off[2] / r))) + dy * 0.008;
        el = Math.max(-1.45, Math.min(1.45, el));
        cam.eye = V.add(cam.target, [r * Math.cos(el) * Math.cos(az), r * Math.cos(el) * Math.sin(az), r * Math.sin(el)]);
      }
      this.dirty = true;
    });
    cv.addEventListener("wheel", (e) => {
      e.preventDefault();
      const cam = this.camera, off = V.sub(cam.eye, cam.target);
      cam.eye = V.add(cam.target, V.scale(off, Math.exp(e.deltaY * 0.001)));
      this.dirty = true;
    }, { passive: false });
  }

  seek(t) {
    this.t = Math.max(0, Math.min(this.duration || 0, t));
    if (this.timeline) this.timeline.show(this.t);
    for (const p of this.plots || []) p.drawCursor(this.t);
    this.readout();
    this.dirty = true;
  }

  tick(now, last) {
    if (this.timeline && this.timeline.playing) {
      const t = this.t + (now - last) / 1000 * this.timeline.speed;
      this.intervals.push(now - last);
      if (this.intervals.length > 600) this.intervals.shift();
      if (t >= this.duration) { this.timeline.pause(); }
      this.seek(Math.min(t, this.duration));
    }
    if (this.dirty) this.render();
    requestAnimationFrame((next) => this.tick(next, now));
  }

  // The solids at time t: the display frame at or before t (the wgpu renderer's poses);
  // between frames the robot at the period's own joint positions, walked in the page.
  items() {
    const fr = this.frames, P = this.parts, sc = this.scene;
    const f = this.live ? (this.livePose ? 0 : -1) : Pivot.indexAt(fr.t, fr.count, this.t);
    if (f < 0) return { items: this.silhouette ? [] : this.fixed.slice(), tips: null };
    const poses = this.live ? this.livePose : fr.poses, o = this.live ? 0 : f * fr.width;
    const between = this.live ? null : this.periodPose(fr.t[f]);
    const items = [];
    const flat = this.silhouette;
    for (let i = 0; i < P; i++) {
      const model = between ? between.models[i] : Pivot.Mat.fromModel(poses, o + i * 12);
      items.push({ mesh: sc.parts[i].mesh, model, colour: flat ? [0, 0, 0, 1] : sc.parts[i].colour });
    }
    if (flat) return { items, tips: null };
    if (this.showGhost) {
      for (let i = 0; i < P; i++) items.push({ mesh: sc.parts[i].mesh, model: Pivot.Mat.fromModel(poses, o + (P + i) * 12), colour: GHOST });
    }
    items.push({ mesh: sc.cannula.mesh, model: Pivot.Mat.fromModel(poses, o + 2 * P * 12), colour: sc.cannula.colour });
    let tips = this.live ? this.liveTips : this.tips.subarray(0, (f + 1) * 3);
    if (between && tips) { const more = new Float32Array(tips.length + 3); more.set(tips); more.set(between.tip, tips.length); tips = more; }
    return { items: this.fixed.concat(items), tips: this.showPath ? tips : null };
  }

  // The robot at the period shown when it is not the frame's own period (else null).
  periodPose(frameT) {
    const s = this.series, n = this.scene.joints.length;
    const k = Pivot.indexAt(s.t_s, s.count, this.t);
    if (k < 0 || Math.abs(s.t_s[k] - frameT) < 1e-9 || s.t_s[k] < frameT) return null;
    return this.kinematics.pose(s.q, k * n);
  }

  // Largest difference between the page's kinematics and the frames' poses, over every
  // frame whose period the series hold (a check the browser tests run).
  poseCheck() {
    const fr = this.frames, s = this.series, n = this.scene.joints.length;
    let worst = 0, checked = 0;
    for (let f = 0; f < fr.count; f++) {
      const k = Pivot.indexAt(s.t_s, s.count, fr.t[f]);
      if (k < 0 || Math.abs(s.t_s[k] - fr.t[f]) > 1e-9) continue;
      const { models } = this.kinematics.pose(s.q, k * n);
      models.forEach((m, i) => {
        const want = Pivot.Mat.fromModel(fr.poses, f * fr.width + i * 12);
        for (let e = 0; e < 16; e++) worst = Math.max(worst, Math.abs(m[e] - want[e]));
      });
      checked++;
    }
    return { worst, checked };
  }

  render() {
    this.dirty = false;
    const s = this.silhouette;
    this.renderer.resize(s ? s.width : 0, s ? s.height : 0);
    const { items, tips } = this.items();
    const bg = this.renderer.background;
    if (s) this.renderer.background = [1, 1, 1];
    this.renderer.draw(this.camera, items, tips, this.scene.tip_path_colour, !!s);
    this.renderer.background = bg;
    if (this.firstFrameMs === null) { this.renderer.gl.finish(); this.firstFrameMs = performance.now(); }
    const last = this.live && this.liveStats.last;
    if (last && last.drawn_ms === null) {
      last.drawn_ms = performance.timeOrigin + performance.now();
      this.liveStats.latencies.push(last.drawn_ms - last.wall_ms);
      if (this.liveStats.latencies.length > 2000) this.liveStats.latencies.shift();
    }
  }

  // The numbers of the period shown, each row with its raw value for tests and copying.
  readout() {
    const s = this.series, sc = this.scene;
    if (!s || !s.count) return;
    const k = this.live ? s.count - 1 : Pivot.indexAt(s.t_s, s.count, this.t);
    if (k < 0) return;
    const n = sc.joints.length;
    const rows = [
      ["t_s", "time", s.t_s[k], `${s.t_s[k].toFixed(3)} s`],
      ["period", "period", Math.round(s.t_s[k] / sc.period_s), String(Math.round(s.t_s[k] / sc.period_s))],
      ["rcm_error_m", "RCM error (model)", s.rcm_error_m[k], `${Pivot.fmt(s.rcm_error_m[k] * 1e6)} µm`],
    ];
    if (s.rcm_measured_m) rows.push(["rcm_measured_m", "RCM error (measured)", s.rcm_measured_m[k], `${Pivot.fmt(s.rcm_measured_m[k] * 1e6)} µm`]);
    rows.push(
      ["scale.rcm", "RCM task", s.scale_rcm[k], `${Pivot.fmt(s.scale_rcm[k] * 100)} % · ${Pivot.STATUS[s.status_rcm[k]]}`, s.status_rcm[k] > 1],
      ["scale.tip", "tip task", s.scale_tip[k], `${Pivot.fmt(s.scale_tip[k] * 100)} % · ${Pivot.STATUS[s.status_tip[k]]}`, s.status_tip[k] > 1],
      ["deviation_rad", "tip direction error", s.deviation_rad[k], `${Pivot.fmt(s.deviation_rad[k] * 180 / Math.PI)}°`],
      ["insertion_depth_m", "insertion depth", s.insertion_depth_m[k], `${Pivot.fmt(s.insertion_depth_m[k] * 1e3)} mm`],
      ["saturated", "joints at a bound", s.saturated[k], String(s.saturated[k])],
    );
    const flags = Pivot.FLAGS.filter(([bit]) => s.flags[k] & bit).map(([, name]) => name);
    rows.push(["flags", "events", s.flags[k], flags.join(", ") || "–", flags.length > 0]);
    for (let j = 0; j < n; j++) {
      const q = s.q[k * n + j], lo = sc.position_min[j], hi = sc.position_max[j];
      const near = lo !== null && hi !== null && Math.min(q - lo, hi - q) < 0.01 * (hi - lo);
      rows.push([`q.${sc.joints[j]}`, sc.joints[j], q, `${Pivot.fmt(q)}${near ? " (at limit)" : ""}`, near]);
    }
    const body = document.querySelector("#readout tbody");
    body.textContent = "";
    for (const [key, label, value, text, alert] of rows) {
      const tr = document.createElement("tr");
      tr.dataset.key = key;
      if (alert) tr.className = "alert";
      const a = document.createElement("td"), b = document.createElement("td");
      a.textContent = label; b.textContent = text; b.className = "num"; b.dataset.value = String(value);
      tr.append(a, b);
      body.append(tr);
    }
  }
};

window.addEventListener("DOMContentLoaded", () => {
  const data = JSON.parse(document.getElementById("pivot-data").textContent);
  const app = new Pivot.App(data);
  window.pivot = {
    app,
    seek: (t) => app.seek(t),
    time: () => app.t,
    play: () => app.timeline && app.timeline.start(),
    pause: () => app.timeline && app.timeline.pause(),
    camera: (name) => app.cameraPreset(name),
    // Draws the robot alone, flat black on white, at a fixed size (the silhouette test).
    silhouette: (width, height) => { app.silhouette = width ? { width, height } : null; app.canvas.style.width = width ? width + "px" : ""; app.canvas.style.height = height ? height + "px" : ""; app.render(); },
    render: () => app.render(),
    readout: () => Object.fromEntries([...document.querySelectorAll("#readout tr")].map((r) => [r.dataset.key, Number(r.querySelector("td.num").dataset.value)])),
    firstFrameMs: () => app.firstFrameMs,
    frameIntervals: () => app.intervals.slice(),
    poseCheck: () => app.poseCheck(),
    live: () => app.liveStats && JSON.parse(JSON.stringify(app.liveStats)),
  };
});
