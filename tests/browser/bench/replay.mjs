// The replay page's speed in headless Chromium (software GL here): time to the first
// frame drawn after navigation starts, and the interval between frames while playing.
// `node tests/browser/bench/replay.mjs RUN_DIR [ROUNDS] [ghost]`; prints one line per
// round and the median and spread over rounds; `ghost` also draws the commanded pose.
import { statSync } from "node:fs";
import { join } from "node:path";
import { pathToFileURL } from "node:url";
import { launch, watchedPage } from "../chromium.js";

const [dir, roundsText, ghost] = process.argv.slice(2);
const rounds = Number(roundsText || 10);
const page = join(dir, "replay.html");
const stat = (xs) => {
  const s = xs.slice().sort((a, b) => a - b);
  return { median: s[s.length >> 1], min: s[0], max: s[s.length - 1] };
};
console.log(`${page}: ${statSync(page).size} bytes`);
const first = [], fps = [], canvas = [];
for (let r = 0; r < rounds; r++) {
  const browser = await launch({ width: 1400, height: 1000 });
  const { page: p } = await watchedPage(browser.context);
  await p.goto(pathToFileURL(page).href);
  await p.waitForFunction(() => window.pivot && window.pivot.firstFrameMs() !== null);
  first.push(await p.evaluate(() => window.pivot.firstFrameMs()));
  if (ghost === "ghost") await p.click("#show-ghost");
  await p.evaluate(() => window.pivot.play());
  await p.waitForTimeout(4000);
  const intervals = await p.evaluate(() => window.pivot.frameIntervals());
  const steady = intervals.slice(5);
  const median = stat(steady).median;
  const p95 = steady.slice().sort((a, b) => a - b)[Math.floor(0.95 * (steady.length - 1))];
  // Frames drawn over the time they took (vsync makes single intervals 16.7 or 33.3 ms).
  const rate = (1000 * steady.length) / steady.reduce((a, b) => a + b, 0);
  fps.push(rate);
  canvas.push(await p.evaluate(() => `${document.getElementById("view").width}x${document.getElementById("view").height}`));
  console.log(`round ${r + 1}: first frame ${first[r].toFixed(0)} ms, ${rate.toFixed(1)} frames/s (${steady.length} intervals: median ${median.toFixed(1)} ms, p95 ${p95.toFixed(1)} ms) at ${canvas[r]}`);
  await browser.close();
}
const f = stat(first), g = stat(fps);
console.log(`first frame: median ${f.median.toFixed(0)} ms (min ${f.min.toFixed(0)}, max ${f.max.toFixed(0)}) over ${rounds} rounds`);
console.log(`playing: median ${g.median.toFixed(1)} frames/s (min ${g.min.toFixed(1)}, max ${g.max.toFixed(1)})`);
