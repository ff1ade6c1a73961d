// The live view of a running `pivot teleop`: pages connect, show the loop's latest pose
// within 100 ms, and may leave at any time while the session goes on.
import { test } from "node:test";
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { join } from "node:path";

import { launch, watchedPage } from "./chromium.js";
import { column, readLog, scratch } from "./fixtures.js";
import { sender, teleop } from "./teleop.js";

test("a page connected to pivot teleop shows the loop's pose within 100 ms, and may leave", async () => {
  const dir = scratch();
  const session = teleop(dir, 9, ["--view", "127.0.0.1:0"]);
  const { udp, url } = await session.started;
  assert.match(url, /^http:\/\/127\.0\.0\.1:\d+\/$/, "the view is bound to loopback");
  const stop = sender(udp);
  const browser = await launch();
  try {
    const { page, seen } = await watchedPage(browser.context);
    const second = await watchedPage(browser.context);
    await page.goto(url);
    await second.page.goto(url);
    // Browsers hold back drawing in a page that is not in front: the first is measured.
    await page.bringToFront();
    await page.waitForFunction(() => window.pivot && window.pivot.live() && window.pivot.live().messages >= 60, null, { timeout: 10000 });
    // Samples of what the page drew, with when the loop recorded it.
    const samples = [];
    for (let i = 0; i < 10; i++) {
      await page.waitForTimeout(100);
      samples.push((await page.evaluate(() => window.pivot.live())).last);
    }
    const stats = await page.evaluate(() => window.pivot.live());
    const latencies = stats.latencies.slice(10).sort((a, b) => a - b);
    const p95 = latencies[Math.floor(0.95 * (latencies.length - 1))];
    console.log(`live view: ${stats.messages} frames, latency median ${latencies[latencies.length >> 1].toFixed(1)} ms, p95 ${p95.toFixed(1)} ms, max ${latencies[latencies.length - 1].toFixed(1)} ms`);
    assert.ok(latencies.length > 30, `${latencies.length} frames drawn`);
    assert.ok(p95 <= 100, `95 % of frames drawn within ${p95} ms of their period`);
    const other = await second.page.evaluate(() => window.pivot.live().messages);
    assert.ok(other >= 30, `the second viewer got ${other} frames`);
    // One viewer dies abruptly (its renderer crashes: no closing handshake), the other
    // stays to the end.
    const cdp = await browser.context.newCDPSession(second.page);
    // Its reply never comes: the page is gone.
    cdp.send("Page.crash").catch(() => {});
    await page.waitForTimeout(500);
    assert.deepEqual(seen.errors, []);
    const code = await session.exited;
    assert.ok(code === 0 || code === 1, `pivot teleop exited with ${code}: ${session.stderr()}`);
    // What the page drew is the log's pose of that period, to the last digit.
    const log = readLog(dir);
    const joints = JSON.parse(readFileSync(join(dir, "summary.json"), "utf8"));
    assert.equal(joints.completed, true, "the session was cut short");
    const names = log.header.filter((h) => h.startsWith("q_meas.")).map((h) => column(log, h));
    for (const s of samples) {
      const row = log.rows.find((r) => Math.abs(Number(r[0]) - s.t_s) < 1e-9);
      assert.ok(row, `no log row at ${s.t_s}`);
      names.forEach((c, j) => assert.equal(s.q[j], Number(row[c]), `q[${j}] at ${s.t_s}`));
    }
    const teleopSummary = joints.teleop;
    console.log(`loop jitter with viewers: median ${teleopSummary.period_jitter_us.median} µs, p99 ${teleopSummary.period_jitter_us.p99} µs, ${teleopSummary.overruns} overruns`);
  } finally {
    stop();
    session.child.kill("SIGINT");
    await browser.close();
  }
});
