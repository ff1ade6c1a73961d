"""pivot.solve against `pivot solve` on seeded problems, and against numpy's
least-squares solution where the box does not bind."""

from __future__ import annotations

import json

import numpy as np

import pivot
from conftest import run_cli


def problems(seed: int, count: int):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        n = int(rng.integers(3, 10))
        tasks = []
        for _ in range(int(rng.integers(1, 4))):
            m = int(rng.integers(1, 5))
            tasks.append((rng.normal(size=(m, n)), rng.normal(scale=2.0, size=m)))
        width = rng.uniform(0.05, 3.0, n)
        centre = rng.uniform(-0.5, 0.5, n) * width
        out.append((i, tasks, centre - width, centre + width))
    return out


def test_solve_equals_the_command_line(cli, tmp_path):
    cases = problems(7, 200)
    spec = {"problems": [
        {"id": i, "n": len(lo), "lo": lo.tolist(), "hi": hi.tolist(),
         "tasks": [{"J": j.tolist(), "dx": dx.tolist()} for j, dx in tasks]}
        for i, tasks, lo, hi in cases]}
    path = tmp_path / "problems.json"
    path.write_text(json.dumps(spec))
    done = run_cli(cli, "solve", str(path))
    assert done.returncode == 0, done.stderr
    lines = [json.loads(line) for line in done.stdout.splitlines()]
    assert len(lines) == len(cases)
    statuses = set()
    for (i, tasks, lo, hi), expected in zip(cases, lines):
        s = pivot.solve(tasks, lo, hi)
        assert s.dq.tolist() == expected["dq"], i
        assert s.scales.tolist() == expected["scales"], i
        assert s.statuses == expected["status"], i
        assert s.residuals.tolist() == expected["residual"], i
        assert s.saturated == expected["saturated"], i
        assert (s.dq >= lo - 1e-12).all() and (s.dq <= hi + 1e-12).all(), i
        statuses.update(s.statuses)
    assert {"met", "scaled"} <= statuses, "the seeded set reaches both answers"


def test_an_unbound_task_gets_the_least_squares_answer():
    """One full-row-rank task and a box far away: dq = J⁺ dx (numpy's pinv)."""
    rng = np.random.default_rng(3)
    for _ in range(100):
        n = int(rng.integers(3, 9))
        m = int(rng.integers(1, n + 1))
        j, dx = rng.normal(size=(m, n)), rng.normal(size=m)
        s = pivot.solve([(j, dx)], lo=np.full(n, -1e6), hi=np.full(n, 1e6))
        assert s.statuses == ["met"]
        assert np.allclose(s.dq, np.linalg.pinv(j) @ dx, atol=1e-9, rtol=1e-9)
