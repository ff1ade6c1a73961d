// Runs the tests look at, made once per test file with the pivot just built.
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

export const ROOT = resolve(fileURLToPath(new URL("../..", import.meta.url)));
export const PIVOT = process.env.PIVOT_BIN ? resolve(ROOT, process.env.PIVOT_BIN) : join(ROOT, "target/debug/pivot");
export const EXAMPLES = join(ROOT, process.env.PIVOT_EXAMPLES || "target/debug/examples");

export function scratch() {
  return mkdtempSync(join(tmpdir(), "pivot-browser-"));
}

// `pivot run SCENE --out DIR` (quiet); the directory. A failing assertion is not an error here.
export function run(scene, dir, extra = []) {
  try {
    execFileSync(PIVOT, ["run", join(ROOT, scene), "--out", dir, "-q", ...extra], { stdio: "pipe" });
  } catch (e) {
    if (e.status !== 1) throw new Error(`pivot run ${scene}: ${e.stderr}`);
  }
  return dir;
}

// log.csv as {header, rows: [[cells]]}, read here independently of pivot's readers.
export function readLog(dir) {
  const lines = readFileSync(join(dir, "log.csv"), "utf8").trimEnd().split("\n");
  const header = lines[0].split(",");
  return { header, rows: lines.slice(1).map((l) => l.split(",")) };
}

export function column(log, name) {
  const i = log.header.indexOf(name);
  if (i < 0) throw new Error(`log.csv has no column ${name}`);
  return i;
}
