"""Bad input raises a typed exception with its location, never a crash: scenes (by file
and by text), URDFs, array shapes, non-finite numbers."""

from __future__ import annotations

import numpy as np
import pytest

import pivot
from conftest import PAPER, REPO, run_cli
from test_chain import BASE, TIP, URDF


def test_a_scene_error_carries_the_command_lines_message(cli, tmp_path):
    text = PAPER.read_text().replace("duration_s = 10.0", 'duration_s = "ten"')
    assert text != PAPER.read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(pivot.SceneError) as caught:
        pivot.Scene.load(bad)
    e = caught.value
    assert e.file == str(bad) and e.key == "duration_s"
    assert e.line == 1 + text.splitlines().index('duration_s = "ten"')
    done = run_cli(cli, "run", str(bad), "--out", str(tmp_path / "o"), "-q")
    assert done.returncode == 2
    assert str(e) in done.stderr
    assert isinstance(e, ValueError) and isinstance(e, pivot.PivotError)


def test_a_scene_from_text_is_located_by_its_name():
    text = PAPER.read_text().replace("tip_gain = 1.0", "tip_gain = -1.0")
    with pytest.raises(pivot.SceneError) as caught:
        pivot.Scene.from_toml(text, base_dir=PAPER.parent, name="typed.toml")
    e = caught.value
    assert e.file.endswith("typed.toml") and e.key == "controller.tip_gain"


def test_overrides_are_located():
    with pytest.raises(pivot.SceneError) as caught:
        pivot.Scene.load(PAPER, set={"controller.rcm_kp": float("nan")})
    assert "controller.rcm_kp" in caught.value.key
    with pytest.raises(pivot.InputError):
        pivot.Scene.load(PAPER, set={"controller.rcm_kp": object()})
    with pytest.raises(pivot.SceneError) as caught:
        pivot.Scene.load(REPO / "no-such-scene.toml")
    assert "cannot read" in str(caught.value)


def test_urdf_errors_name_file_and_line(tmp_path):
    broken = tmp_path / "broken.urdf"
    broken.write_text('<robot name="r">\n  <link name="a">\n</robot>\n')
    with pytest.raises(pivot.UrdfError) as caught:
        pivot.Chain.from_urdf(broken, "a", "b")
    assert caught.value.file == str(broken)
    with pytest.raises(pivot.UrdfError) as caught:
        pivot.Chain.from_urdf(URDF, BASE, "no_such_link")
    assert "no_such_link" in str(caught.value)


def test_shapes_and_non_finite_numbers_are_refused():
    scene = pivot.Scene.load(PAPER, set={"duration_s": 1.0, "input.ramp_s": 0.1, "plant": "ideal"})
    twin = pivot.Twin(scene)
    cases = [
        (lambda: twin.step([0.1, 0.2]), "v"),
        (lambda: twin.step([0.0, np.nan, 0.0]), "v"),
        (lambda: twin.step([0.0, 0.0, 0.0], w=[0.0, np.inf, 0.0]), "w"),
        (lambda: twin.step("fast"), "v"),
        (lambda: pivot.solve([(np.eye(3), [1.0, 2.0, 3.0])], lo=[-1, -1], hi=[1, 1]), "tasks[0].J"),
        (lambda: pivot.solve([(np.eye(2), [1.0, np.nan])], lo=[-1, -1], hi=[1, 1]), "tasks[0].dx"),
        (lambda: pivot.solve([(np.eye(2), [1.0])], lo=[-1, -1], hi=[1, 1]), "tasks[0].dx"),
        (lambda: pivot.solve([(np.eye(2), [1.0, 1.0])], lo=[1, -1], hi=[-1, 1]), "lo"),
        (lambda: pivot.solve([], lo=[-1, -1], hi=[1, 1]), "tasks"),
        (lambda: pivot.Chain.from_urdf(URDF, BASE, TIP).fk(np.zeros(3)), "q"),
        (lambda: pivot.Chain.from_urdf(URDF, BASE, TIP).jacobian(np.zeros(9), point=[0, 0]), "point"),
    ]
    for call, argument in cases:
        with pytest.raises(pivot.InputError) as caught:
            call()
        assert caught.value.argument == argument, (argument, str(caught.value))
    # Nothing was stepped by the refused calls.
    assert twin.periods == 0
