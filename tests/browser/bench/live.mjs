// Does a live viewer cost the 1 kHz loop anything? Tele-op sessions of paper-velocity,
// alternated: without --view; with a WebSocket reader that draws nothing; with a page
// watching to the end; with a page killed halfway (its renderer crashed through the
// DevTools protocol). Prints each session's wall-clock period jitter (median, p99, max,
// µs) and overruns from its summary, then the median of each figure per kind.
//   PIVOT_BIN=target/release/pivot node tests/browser/bench/live.mjs [ROUNDS] [SECONDS]
import { spawn } from "node:child_process";
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { launch } from "../chromium.js";
import { scratch } from "../fixtures.js";
import { sender, teleop } from "../teleop.js";

const rounds = Number(process.argv[2] || 5);
const seconds = Number(process.argv[3] || 10);
const kinds = ["no viewer", "socket reader, no browser", "viewer to the end", "viewer killed halfway"];
const results = Object.fromEntries(kinds.map((k) => [k, []]));

async function session(kind) {
  const dir = scratch();
  const s = teleop(dir, seconds, kind === "no viewer" ? [] : ["--view", "127.0.0.1:0"]);
  const { udp, url } = await s.started;
  const stop = sender(udp);
  let browser = null, reader = null;
  if (kind === "socket reader, no browser") {
    // A viewer without a page: Node's WebSocket client counting the frames.
    const ws = url.replace("http://", "ws://") + "ws";
    reader = spawn(process.execPath, ["--experimental-websocket", "-e",
      `let n=0;const w=new WebSocket(${JSON.stringify(ws)});w.onmessage=()=>n++;w.onclose=()=>{console.log(n);process.exit(0)}`], { stdio: ["ignore", "pipe", "ignore"] });
  } else if (url) {
    browser = await launch();
    const page = await browser.context.newPage();
    await page.goto(url);
    if (kind === "viewer killed halfway") {
      await new Promise((r) => setTimeout(r, (seconds / 2) * 1000));
      // The renderer process dies: the socket goes without a closing handshake.
      const cdp = await browser.context.newCDPSession(page);
      // Its reply never comes: the page is gone.
      cdp.send("Page.crash").catch(() => {});
    }
  }
  await s.exited;
  stop();
  if (reader) reader.kill();
  if (browser) await browser.close().catch(() => {});
  const t = JSON.parse(readFileSync(join(dir, "summary.json"), "utf8")).teleop;
  return { ...t.period_jitter_us, overruns: t.overruns };
}

for (let r = 0; r < rounds; r++) {
  for (const kind of kinds) {
    const j = await session(kind);
    results[kind].push(j);
    console.log(`round ${r + 1} ${kind}: jitter median ${j.median.toFixed(1)} µs, p99 ${j.p99.toFixed(1)} µs, max ${j.max.toFixed(0)} µs, ${j.overruns} overruns`);
  }
}
const median = (xs) => xs.slice().sort((a, b) => a - b)[xs.length >> 1];
for (const kind of kinds) {
  const rs = results[kind];
  const f = (k) => median(rs.map((x) => x[k]));
  const range = (k) => `${Math.min(...rs.map((x) => x[k])).toFixed(1)}–${Math.max(...rs.map((x) => x[k])).toFixed(1)}`;
  console.log(`${kind}: median over ${rs.length} sessions of the jitter median ${f("median").toFixed(1)} µs (${range("median")}), p99 ${f("p99").toFixed(1)} µs (${range("p99")}), max ${f("max").toFixed(0)} µs, overruns ${f("overruns")} (${range("overruns")})`);
}
