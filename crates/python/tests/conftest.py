"""Shared set-up of the Python package's tests: the repository, the command line they
compare against (built with cargo if it is not there), and log.csv read independently
with the standard library's csv module."""

from __future__ import annotations

import csv
import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
SCENES = sorted((REPO / "scenes").glob("*.toml"))
PAPER = REPO / "scenes" / "paper-velocity.toml"
# Summary fields that differ between any two runs (wall clock) or echo how it was called.
UNSTABLE = {"wall_s", "realtime_factor", "solver_us", "scene_file"}


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `pivot` program: $PIVOT_BIN, or the workspace's debug build."""
    given = os.environ.get("PIVOT_BIN")
    if given:
        return Path(given)
    subprocess.run(["cargo", "build", "-q", "--bin", "pivot"], cwd=REPO, check=True)
    return REPO / "target" / "debug" / "pivot"


def run_cli(cli: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(cli), *args], cwd=REPO, capture_output=True, text=True)


def read_log(path: Path) -> dict:
    """log.csv as {column: [cell text, ...]}."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: [r[i] for r in body] for i, name in enumerate(header)}


def read_summary(path: Path) -> dict:
    return stable(json.loads(path.read_text()))


def stable(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in UNSTABLE}


def cell(column: str, value) -> str:
    """A column's value printed as log.csv prints it (floats: Python's repr and Rust's
    shortest round-trip form name the same number, so the comparison is of numbers)."""
    if column == "saturated":
        return ";".join(str(j) for j in range(64) if (int(value) >> j) & 1)
    if column in {"estop", "held", "rcm_lost", "insertion_limited"}:
        return str(int(value))
    return str(value)


def assert_log_equals_csv(log: dict, csv_log: dict) -> None:
    """Every column of the arrays equals log.csv's, row by row, to the last digit."""
    assert list(log) == list(csv_log), "the same columns in the same order"
    for name, cells in csv_log.items():
        values = log[name]
        assert len(values) == len(cells), name
        if values.dtype.kind == "f":
            parsed = [float(c) for c in cells]
            bad = [k for k, (a, b) in enumerate(zip(values.tolist(), parsed)) if a != b]
            assert not bad, f"{name}: row {bad[0]}: {values[bad[0]]!r} != {cells[bad[0]]}"
        else:
            printed = [cell(name, v) for v in values.tolist()]
            assert printed == cells, name


def assert_logs_equal(a: dict, b: dict) -> None:
    """Two logs as arrays: the same columns, bit for bit."""
    assert list(a) == list(b)
    for name in a:
        assert a[name].dtype == b[name].dtype, name
        assert a[name].tobytes() == b[name].tobytes(), name
