// The replay page in headless Chromium: it loads from disk with no error and no request,
// its WebGL2 robot matches the wgpu renderer's, and its marks and readout tell the log's
// numbers.
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { readFileSync, statSync } from "node:fs";
import { join } from "node:path";
import { pathToFileURL } from "node:url";
import { PNG } from "pngjs";

import { launch, watchedPage } from "./chromium.js";
import { EXAMPLES, ROOT, column, readLog, run, scratch } from "./fixtures.js";

let browser, velocity, overshoot;

before(async () => {
  const dir = scratch();
  velocity = run("scenes/paper-velocity.toml", join(dir, "velocity"));
  overshoot = run("tests/regressions/insertion-overshoot.toml", join(dir, "overshoot"));
  browser = await launch();
});

after(async () => browser && browser.close());

async function open(runDir) {
  const { page, seen } = await watchedPage(browser.context);
  await page.goto(pathToFileURL(join(runDir, "replay.html")).href);
  await page.waitForFunction(() => window.pivot && window.pivot.firstFrameMs() !== null);
  return { page, seen };
}

// Pixels that are not the white background: the robot's silhouette.
function mask(png) {
  const m = new Uint8Array(png.width * png.height);
  for (let i = 0; i < m.length; i++) {
    const [r, g, b] = [png.data[4 * i], png.data[4 * i + 1], png.data[4 * i + 2]];
    m[i] = Math.min(r, g, b) < 200 ? 1 : 0;
  }
  return m;
}

test("the replay of paper-velocity loads with no console error and no network request", async () => {
  assert.ok(statSync(join(velocity, "replay.html")).size < 5e6);
  const { page, seen } = await open(velocity);
  await page.evaluate(() => { window.pivot.seek(5); window.pivot.play(); });
  await page.waitForTimeout(500);
  assert.deepEqual(seen.errors, []);
  const url = pathToFileURL(join(velocity, "replay.html")).href;
  assert.deepEqual(seen.requests, [url], "the page fetched something besides itself");
  await page.close();
});

// Two renderers, one truth: the WebGL2 page and the wgpu renderer draw the robot from the
// scene's camera at t = 5 s (a display frame: the wgpu renderer's own poses) and at
// t = 5.017 s (between frames: the page's own kinematics at that period); their
// silhouettes differ only along the edges.
async function silhouettes(page, t) {
  const reference = join(scratch(), "wgpu.png");
  execFileSync(join(EXAMPLES, "robot_silhouette"), [join(ROOT, "scenes/paper-velocity.toml"), velocity, String(t), reference], { stdio: "pipe" });
  const wgpu = PNG.sync.read(readFileSync(reference));
  const dataUrl = await page.evaluate(([t, w, h]) => {
    window.pivot.seek(t);
    window.pivot.silhouette(w, h);
    return document.getElementById("view").toDataURL("image/png");
  }, [t, wgpu.width, wgpu.height]);
  const webgl = PNG.sync.read(Buffer.from(dataUrl.split(",")[1], "base64"));
  assert.equal(webgl.width, wgpu.width);
  assert.equal(webgl.height, wgpu.height);
  return [mask(wgpu), mask(webgl)];
}

function iou(a, b) {
  let both = 0, either = 0;
  for (let i = 0; i < a.length; i++) { both += a[i] & b[i]; either += a[i] | b[i]; }
  return both / either;
}

test("the page's robot has the wgpu renderer's silhouette, on frames and between them", async () => {
  const { page } = await open(velocity);
  const masks = {};
  for (const t of [5, 5.017]) {
    const [a, b] = await silhouettes(page, t);
    masks[t] = a;
    const area = a.reduce((s, v) => s + v, 0);
    console.log(`silhouette at ${t} s: ${area} px in wgpu's, ${b.reduce((s, v) => s + v, 0)} in the page's, intersection over union ${iou(a, b).toFixed(4)}`);
    assert.ok(area > 20000, `the robot covers ${area} px: not drawn?`);
    // Stated tolerance: 99 % of the union shared (0.999 measured); the rest is edge
    // pixels, where the two rasterizers' sample patterns differ.
    assert.ok(iou(a, b) >= 0.99, `intersection over union ${iou(a, b)} at ${t} s`);
  }
  // The robot half a second later covers other pixels: the comparison can fail.
  const [later] = await silhouettes(page, 5.5);
  assert.ok(iou(masks[5], later) < 0.98, `0.5 s later: ${iou(masks[5], later)}`);
  // The page's kinematics give the frames' poses (the wgpu renderer's) at every frame.
  const check = await page.evaluate(() => window.pivot.poseCheck());
  assert.ok(check.checked >= 300, `${check.checked} frames checked`);
  assert.ok(check.worst < 1e-5, `largest difference ${check.worst}`);
  console.log(`page kinematics vs frames: ${check.checked} frames, largest difference ${check.worst.toExponential(2)}`);
  await page.close();
});

test("clicking an event's mark shows that period's numbers in the readout", async () => {
  const log = readLog(overshoot);
  const { page, seen } = await open(overshoot);
  const marks = await page.$$eval("#marks button", (bs) => bs.map((b) => ({ kind: b.dataset.kind, t: Number(b.dataset.t) })));
  assert.ok(marks.length >= 2, `${marks.length} marks`);
  const cols = ["rcm_error_m", "scale.rcm", "scale.tip", "insertion_depth_m", "deviation_rad"].map((c) => [c, column(log, c)]);
  const limited = column(log, "insertion_limited");
  for (const i of [0, marks.length - 1]) {
    await page.click(`#marks button[data-event="${i}"]`);
    const shown = await page.evaluate(() => window.pivot.readout());
    const row = log.rows.find((r) => Math.abs(Number(r[0]) - marks[i].t) < 1e-9);
    assert.ok(row, `no log row at ${marks[i].t}`);
    assert.equal(shown.t_s, Number(row[0]));
    for (const [name, c] of cols) {
      const want = Number(row[c]);
      assert.ok(Math.abs(shown[name] - want) <= 1e-6 * Math.abs(want) + 1e-12, `${name} at ${row[0]}: page ${shown[name]}, log ${want}`);
    }
    assert.equal(marks[i].kind, "insertion limited");
    assert.equal(row[limited], "1");
    assert.ok(shown.flags & 8, "the readout does not say the insertion was limited");
    const text = await page.textContent('#readout tr[data-key="flags"] td.num');
    assert.match(text, /insertion limited/);
  }
  // Clicking a plot moves the view's time to where it was clicked.
  const box = await page.locator('.plot[data-plot="rcm"] canvas.cursor').boundingBox();
  await page.mouse.click(box.x + box.width * 0.75, box.y + box.height / 2);
  const t = await page.evaluate(() => window.pivot.time());
  assert.ok(t > 0.6 * 5.878 && t < 0.9 * 5.878, `clicked at 3/4 of the plot, time ${t}`);
  assert.deepEqual(seen.errors, []);
  await page.close();
});
