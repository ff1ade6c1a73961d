"""pivot.campaign against `pivot campaign` on a small seeded spec."""

from __future__ import annotations

import json

import numpy as np

import pivot
from conftest import PAPER, run_cli

SPEC = f"""
name = "python-small"
scene = "{PAPER}"
cases = 8
seed = 21
set = ["duration_s=0.6", "input.ramp_s=0.1", "plant=\\"ideal\\"", "assert=[]"]

[[vary]]
key = "controller.rcm_kp"
uniform = [1.0, 20.0]

[[vary]]
key = "controller.level"
choice = ["velocity", "acceleration"]
"""


def test_campaign_equals_the_command_line(cli, tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    done = run_cli(cli, "campaign", str(spec), "--out", str(tmp_path / "cli"), "--workers", "2", "-q")
    assert done.returncode in (0, 1), done.stderr
    expected = json.loads((tmp_path / "cli" / "campaign.json").read_text())
    aggregate, cases = pivot.campaign(spec, workers=2)
    for key in ("shard", "wall_s", "passed_assertions"):
        expected.pop(key)
    assert aggregate == expected
    records = [json.loads(line) for line in (tmp_path / "cli" / "cases.jsonl").read_text().splitlines()]
    assert cases["case"].tolist() == [r["case"] for r in records]
    assert cases["passed"].tolist() == [r["passed"] for r in records]
    assert cases["periods"].tolist() == [r["periods"] for r in records]
    for metric in records[0]["metrics"]:
        got = cases[metric]
        want = np.array([np.nan if r["metrics"][metric] is None else r["metrics"][metric] for r in records])
        assert np.array_equal(got, want, equal_nan=True), metric


def test_a_bad_spec_is_a_scene_error(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC.replace("cases = 8", "cases = 0"))
    try:
        pivot.campaign(spec)
    except pivot.SceneError as e:
        assert e.key == "cases" and e.line == 4
    else:
        raise AssertionError("a spec of no cases ran")
