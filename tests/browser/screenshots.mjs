// The pictures of the browser views in docs/: a replay of paper-velocity at the time its
// model RCM error peaks, and the live view of a tele-op session of the same scene.
// `PIVOT_BIN=target/release/pivot node tests/browser/screenshots.mjs`
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { pathToFileURL } from "node:url";
import { launch } from "./chromium.js";
import { ROOT, run, scratch } from "./fixtures.js";
import { sender, teleop } from "./teleop.js";

const browser = await launch({ width: 1400, height: 1000 });
const dir = run("scenes/paper-velocity.toml", join(scratch(), "velocity"));
const summary = JSON.parse(readFileSync(join(dir, "summary.json"), "utf8"));
const peak = summary.rcm.model_max_at_s ?? 7.529;
const page = await browser.context.newPage();
await page.goto(pathToFileURL(join(dir, "replay.html")).href);
await page.waitForFunction(() => window.pivot && window.pivot.firstFrameMs() !== null);
await page.evaluate((t) => window.pivot.seek(t), peak);
await page.click("#show-ghost");
await page.waitForTimeout(300);
await page.screenshot({ path: join(ROOT, "docs/replay.png") });
console.log(`docs/replay.png: paper-velocity at t = ${peak} s`);

const live = scratch();
const session = teleop(live, 8, ["--view", "127.0.0.1:0"]);
const { udp, url } = await session.started;
const stop = sender(udp);
const view = await browser.context.newPage();
await view.goto(url);
await view.waitForTimeout(6000);
await view.screenshot({ path: join(ROOT, "docs/live-view.png") });
console.log("docs/live-view.png: a tele-op session at about 6 s");
await session.exited;
stop();
await browser.close();
