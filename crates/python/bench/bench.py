"""The Python package's speed beside the Rust it wraps (BENCHMARKS.md, "pivot from
Python"): Twin.step against the same steps in Rust (Twin.step_many, the loop of
criterion's "stepped (Session)" in crates/twin/benches/closed_loop.rs),
Scene.run against `pivot run` on the same scene, and Chain.fk on a batch of 10⁴ poses.

    python crates/python/bench/bench.py --cli target/release/pivot [--rounds 10]

Each figure is the median of its rounds with the lowest and highest; the rounds of the
Python and command-line runs alternate, so that the machine's slow phases fall on both.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import pivot

REPO = Path(__file__).resolve().parents[3]
SCENE = REPO / "scenes" / "paper-velocity.toml"


def spread(samples):
    return f"{statistics.median(samples):.4g} [{min(samples):.4g}, {max(samples):.4g}]"


def stepped(plant: str, rounds: int):
    """µs per period over the 2,000 periods of 2 s of the scene: Twin.step called from
    Python once a period, and Twin.step_many stepping the same twists in Rust, alternated."""
    scene = pivot.Scene.load(SCENE, set={"duration_s": 2.0, "plant": plant})
    twists = scene.input_twists()
    rows = [(row[:3].copy(), row[3:].copy()) for row in twists]
    python, rust = [], []
    for _ in range(rounds):
        start = time.perf_counter()
        twin = pivot.Twin(scene)
        for v, w in rows:
            twin.step(v, w)
        python.append((time.perf_counter() - start) / len(rows) * 1e6)
        start = time.perf_counter()
        pivot.Twin(scene).step_many(twists)
        rust.append((time.perf_counter() - start) / len(rows) * 1e6)
    return python, rust


def runs(cli: Path, rounds: int):
    """Seconds for paper-velocity as Scene.load + Scene.run(out) and as `pivot run`."""
    py, native = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(rounds):
            start = time.perf_counter()
            pivot.Scene.load(SCENE).run(out=Path(tmp) / "py")
            py.append(time.perf_counter() - start)
            start = time.perf_counter()
            command = [str(cli), "run", str(SCENE), "--out", str(Path(tmp) / "cli"), "-q"]
            subprocess.run(command, check=False, stdout=subprocess.DEVNULL)
            native.append(time.perf_counter() - start)
    return py, native


def batch_fk(rounds: int):
    """µs per pose of Chain.fk over 10⁴ joint vectors."""
    chain = pivot.Chain.from_urdf(REPO / "assets/robots/gen3_7dof_instrument.urdf", "base_link", "tool_tip_link")
    q = np.random.default_rng(1).uniform(-2, 2, size=(10_000, chain.dof))
    out = []
    for _ in range(rounds):
        start = time.perf_counter()
        chain.fk(q)
        out.append((time.perf_counter() - start) / len(q) * 1e6)
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--cli", type=Path, default=REPO / "target" / "release" / "pivot")
    parser.add_argument("--rounds", type=int, default=10)
    args = parser.parse_args()
    for plant in ("ideal", "physics"):
        python, rust = stepped(plant, args.rounds)
        more = [p - r for p, r in zip(python, rust)]
        print(f"{plant} plant, µs per period: Twin.step {spread(python)}, in Rust {spread(rust)}, "
              f"Python's share {spread(more)}")
    py, native = runs(args.cli, args.rounds)
    ratios = [p / n for p, n in zip(py, native)]
    print(f"paper-velocity: Scene.run {spread(py)} s, pivot run {spread(native)} s, ratio {spread(ratios)}")
    print(f"Chain.fk, batch of 10^4 (µs per pose): {spread(batch_fk(args.rounds))}")


if __name__ == "__main__":
    main()
