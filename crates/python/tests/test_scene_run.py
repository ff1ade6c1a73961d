"""Scene.run against the command line: every bundled scene's arrays equal `pivot run`'s
log.csv to the last digit, and the summaries are the same."""

from __future__ import annotations

import pytest

import pivot
from conftest import PAPER, SCENES, assert_log_equals_csv, read_log, read_summary, run_cli, stable


@pytest.mark.parametrize("scene_file", SCENES, ids=lambda p: p.stem)
def test_run_equals_the_command_line(scene_file, cli, tmp_path):
    done = run_cli(cli, "run", str(scene_file), "--out", str(tmp_path / "cli"), "-q")
    assert done.returncode in (0, 1), done.stderr
    passed = []
    for label, scene in pivot.Scene.sweep(scene_file):
        run = scene.run()
        out = tmp_path / "cli" / (label or "")
        assert_log_equals_csv(run.log, read_log(out / "log.csv"))
        assert stable(run.summary) == read_summary(out / "summary.json")
        passed.append(run.passed)
    assert all(passed) == (done.returncode == 0)


def test_run_writes_what_the_command_line_writes(cli, tmp_path):
    scene = pivot.Scene.load(PAPER, set={"duration_s": 1.5})
    run = scene.run(out=tmp_path / "py")
    assert run.out == tmp_path / "py"
    done = run_cli(cli, "run", str(PAPER), "--set", "duration_s=1.5", "--out", str(tmp_path / "cli"), "-q")
    assert done.returncode in (0, 1), done.stderr
    assert (tmp_path / "py" / "log.csv").read_bytes() == (tmp_path / "cli" / "log.csv").read_bytes()
    assert read_summary(tmp_path / "py" / "summary.json") == read_summary(tmp_path / "cli" / "summary.json")


def test_overrides_are_the_command_lines(cli, tmp_path):
    """`set=` with Python values gives the run `--set` gives with their TOML text."""
    sets = {"duration_s": 0.8, "input.ramp_s": 0.2, "controller.rcm_kp": 5, "plant": "ideal", "controller.exact_scale": True}
    run = pivot.Scene.load(PAPER, set=sets).run()
    args = ["--set", "duration_s=0.8", "--set", "input.ramp_s=0.2", "--set", "controller.rcm_kp=5", "--set", 'plant="ideal"',
            "--set", "controller.exact_scale=true"]
    done = run_cli(cli, "run", str(PAPER), *args, "--out", str(tmp_path), "-q")
    assert done.returncode in (0, 1), done.stderr
    assert_log_equals_csv(run.log, read_log(tmp_path / "log.csv"))


def test_failures_name_the_failed_assertions():
    """A scene asserting an RCM bound it cannot keep fails with that assertion's numbers."""
    sets = {"duration_s": 1.2, "assert": [{"metric": "rcm.model_max_m", "max": 1e-12}]}
    run = pivot.Scene.load(PAPER, set=sets).run()
    assert not run.passed
    (failure,) = run.failures
    assert failure["name"] == "rcm.model_max_m"
    assert failure["value"] > 1e-12 and not failure["passed"]
    assert failure["value"] == run.summary["rcm"]["model_max_m"]


def test_from_toml_reads_as_load_reads(tmp_path):
    path = PAPER
    by_text = pivot.Scene.from_toml(path.read_text(), base_dir=path.parent, set={"duration_s": 0.5, "input.ramp_s": 0.1})
    by_file = pivot.Scene.load(path, set={"duration_s": 0.5, "input.ramp_s": 0.1})
    assert by_text.steps == by_file.steps == 500
    a, b = by_text.run().log, by_file.run().log
    assert all(a[k].tobytes() == b[k].tobytes() for k in a)


def test_the_log_as_a_data_frame():
    pandas = pytest.importorskip("pandas", reason="Run.to_pandas needs pandas (pip install pandas)")
    run = pivot.Scene.load(PAPER, set={"duration_s": 1.0, "input.ramp_s": 0.1, "plant": "ideal"}).run()
    frame = run.to_pandas()
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame.columns) == list(run.log) and len(frame) == 1000
    assert frame["rcm_error_m"].tolist() == run.log["rcm_error_m"].tolist()


def test_progress_reaches_the_planned_periods(capsys):
    scene = pivot.Scene.load(PAPER, set={"duration_s": 1.0, "input.ramp_s": 0.1, "plant": "ideal"})
    seen = []
    scene.run(progress=lambda done, total: seen.append((done, total)))
    assert seen and seen[-1] == (1000, 1000)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    scene.run(progress=True)
    assert capsys.readouterr().err.strip().endswith("1000/1000 periods (100 %)")
