"""Ctrl-C during Scene.run: KeyboardInterrupt is raised, and what was written reads."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time

from conftest import PAPER

CHILD = """
import sys, pivot
scene = pivot.Scene.load(sys.argv[1], set={"duration_s": 120.0})
print("loaded", flush=True)
try:
    scene.run(out=sys.argv[2])
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(130)
print("ran to its end", flush=True)
"""


def test_ctrl_c_stops_the_run_and_keeps_its_outputs(tmp_path):
    out = tmp_path / "run"
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(PAPER), str(out)],
                             stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "loaded"
    deadline = time.monotonic() + 60
    while not (out / "log.csv").exists() or (out / "log.csv").stat().st_size < 200_000:
        assert time.monotonic() < deadline, "the run wrote nothing"
        time.sleep(0.05)
    child.send_signal(signal.SIGINT)
    rest, _ = child.communicate(timeout=60)
    assert child.returncode == 130 and rest.strip() == "interrupted"
    with open(out / "log.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert len(rows) > 100 and all(len(r) == len(rows[0]) for r in rows)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] is False and summary["stop_kind"] == "interrupted"
    assert summary["steps"] == len(rows) - 1
