// The timeline: play, pause, speed, a scrubber over the run and the events as marks on it.

Pivot.EVENT_COLOURS = { "e-stop": "#d1242f", "RCM lost": "#8250df", "watchdog hold": "#9a6700", "insertion limited": "#0a7d8c", "limit crossed": "#000000" };

Pivot.Timeline = class {
  constructor(duration, period, events, onSeek) {
    this.duration = Math.max(duration, period);
    this.playing = false;
    this.speed = 1;
    this.scrub = document.getElementById("scrub");
    this.scrub.max = String(this.duration);
    this.scrub.step = String(period);
    this.clock = document.getElementById("clock");
    this.play = document.getElementById("play");
    this.scrub.addEventListener("input", () => onSeek(Number(this.scrub.value)));
    this.play.addEventListener("click", () => this.toggle());
    document.getElementById("speed").addEventListener("change", (e) => { this.speed = Number(e.target.value); });
    document.addEventListener("keydown", (e) => {
      if (e.code === "Space" && e.target.tagName !== "INPUT" && e.target.tagName !== "SELECT") { e.preventDefault(); this.toggle(); }
    });
    this.marks(events, onSeek);
  }

  marks(events, onSeek) {
    const box = document.getElementById("marks");
    box.textContent = "";
    events.forEach((e, i) => {
      const b = document.createElement("button");
      b.style.left = (100 * e.start_s / this.duration) + "%";
      b.style.background = Pivot.EVENT_COLOURS[e.kind] || "#475467";
      b.title = `${e.kind} at ${e.start_s.toFixed(3)} s` + (e.end_s > e.start_s ? ` until ${e.end_s.toFixed(3)} s` : "");
      b.dataset.event = String(i);
      b.dataset.kind = e.kind;
      b.dataset.t = String(e.start_s);
      b.addEventListener("click", () => { this.pause(); onSeek(e.start_s); });
      box.append(b);
    });
  }

  toggle() { if (this.playing) this.pause(); else this.start(); }
  start() { this.playing = true; this.play.textContent = "❚❚"; }
  pause() { this.playing = false; this.play.textContent = "▶"; }

  show(t) {
    this.scrub.value = String(t);
    this.clock.textContent = t.toFixed(3) + " s";
  }
};
