// A `pivot teleop` session of paper-velocity and a hand controller for it.
import { spawn } from "node:child_process";
import dgram from "node:dgram";
import { join } from "node:path";

import { PIVOT, ROOT } from "./fixtures.js";

// Starts the session and resolves with the addresses it printed.
export function teleop(dir, seconds, extra = []) {
  const child = spawn(PIVOT, ["teleop", join(ROOT, "scenes/paper-velocity.toml"), "--listen", "127.0.0.1:0",
    "--duration", String(seconds), "--out", dir, ...extra], { stdio: ["ignore", "pipe", "pipe"] });
  const exited = new Promise((resolve) => child.on("exit", (code) => resolve(code)));
  let stderr = "";
  const started = new Promise((resolve, reject) => {
    child.stderr.on("data", (d) => {
      stderr += d;
      const listen = stderr.match(/listening on (\S+):(\d+)/);
      const view = stderr.match(/live view on (http:\/\/\S+\/)/);
      const wantView = extra.includes("--view");
      if (listen && (view || !wantView)) resolve({ udp: { host: listen[1], port: Number(listen[2]) }, url: view && view[1] });
    });
    child.on("exit", (code) => reject(new Error(`pivot teleop exited (${code}): ${stderr}`)));
  });
  return { child, started, exited, stderr: () => stderr };
}

// A hand controller: a slow circle in x–y, 200 datagrams a second.
export function sender(udp) {
  const socket = dgram.createSocket("udp4");
  let seq = 0;
  const t0 = Date.now();
  const timer = setInterval(() => {
    const t = (Date.now() - t0) / 1000;
    const v = [0.01 * Math.cos(t), 0.01 * Math.sin(t), 0];
    socket.send(JSON.stringify({ seq: ++seq, t, v, w: [0, 0, 0], clutch: true }), udp.port, udp.host);
  }, 5);
  return () => { clearInterval(timer); socket.close(); };
}
