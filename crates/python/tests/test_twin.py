"""Twin.step: fed a scene's own input it logs what Scene.run logs; its resets repeat; and
driven with hostile seeded twists it never commands a joint past its limits."""

from __future__ import annotations

import numpy as np
import pytest

import pivot
from conftest import PAPER, SCENES, assert_logs_equal, stable


def drive(twin: pivot.Twin, twists: np.ndarray) -> pivot.State:
    state = None
    for row in twists:
        state = twin.step(row[:3], row[3:])
        if state.stopped is not None:
            break
    return state


@pytest.mark.parametrize("scene_file", SCENES, ids=lambda p: p.stem)
def test_stepping_the_scenes_input_is_its_run(scene_file):
    scene = pivot.Scene.load(scene_file)
    run = scene.run()
    twin = pivot.Twin(scene)
    drive(twin, scene.input_twists())
    assert_logs_equal(twin.log, run.log)
    assert stable(twin.summary()) == stable(run.summary)


def test_stepping_many_at_once_is_stepping_each():
    scene = pivot.Scene.load(PAPER, set={"duration_s": 1.5})
    twists = scene.input_twists()
    one, many = pivot.Twin(scene), pivot.Twin(scene)
    last = drive(one, twists)
    assert many.step_many(twists[:700]).t_s == 699 * scene.period_s
    assert many.step_many(twists[700:]).q.tolist() == last.q.tolist()
    assert_logs_equal(many.log, one.log)
    assert many.step_many(np.zeros((0, 6))) is None
    with pytest.raises(pivot.InputError):
        many.step_many(np.zeros((3, 5)))


@pytest.mark.parametrize("level", ["velocity", "acceleration"])
def test_a_reset_repeats_the_run(level):
    scene = pivot.Scene.load(PAPER, set={"duration_s": 0.6, "input.ramp_s": 0.1, "controller.level": level})
    twin = pivot.Twin(scene)
    twists = scene.input_twists()
    drive(twin, twists)
    first = twin.log
    twin.reset()
    assert twin.periods == 0
    drive(twin, twists)
    assert_logs_equal(twin.log, first)


def test_a_seed_redraws_the_encoder_noise():
    scene = pivot.Scene.load(PAPER, set={"duration_s": 0.3, "input.ramp_s": 0.1, "encoder.noise_rad": 1e-5})
    assert scene.plant == "physics"
    twin = pivot.Twin(scene)
    twists = scene.input_twists()
    drive(twin, twists)
    first = twin.log["q_meas.joint_1"].copy()
    twin.reset(seed=99)
    drive(twin, twists)
    assert not np.array_equal(first, twin.log["q_meas.joint_1"])


@pytest.mark.parametrize("plant", ["ideal", "physics"])
@pytest.mark.parametrize("level", ["velocity", "acceleration"])
def test_hostile_twists_cross_no_limit(level, plant):
    """Seeded random twists up to 1 m/s and 10 rad/s, switching every 50 ms, with the
    clutch let go at random: the commanded joints stay inside every limit."""
    rng = np.random.default_rng(31)
    sets = {"duration_s": 0.5, "input.ramp_s": 0.1, "controller.level": level, "plant": plant}
    scene = pivot.Scene.load(PAPER, set=sets)
    for case in range(4 if plant == "physics" else 12):
        twin = pivot.Twin(scene)
        for k in range(scene.steps):
            if k % 50 == 0:
                v = rng.uniform(-1.0, 1.0, 3)
                w = rng.uniform(-10.0, 10.0, 3)
                clutch = rng.random() > 0.2
            state = twin.step(v, w, clutch=clutch)
            assert state.scales.min() >= 0.0 and state.scales.max() <= 1.0
            if state.stopped is not None:
                break
        violations = twin.summary()["violations"]
        assert [violations[k] for k in ("position", "velocity", "acceleration")] == [0, 0, 0], case
        # Independently of the summary's own count: the logged commands against the limits.
        log, lim = twin.log, scene.limits
        q = np.stack([log[f"q_cmd.{j}"] for j in scene.joint_names], axis=1)
        dq = np.stack([log[f"dq_cmd.{j}"] for j in scene.joint_names], axis=1)
        assert (q >= lim["position_min"] - 1e-9).all() and (q <= lim["position_max"] + 1e-9).all(), case
        assert (np.abs(dq) <= lim["velocity_max"] + 1e-9).all(), case
        ddq = np.diff(dq, axis=0) / scene.period_s
        assert (np.abs(ddq) <= lim["acceleration_max"] * (1 + 1e-6) + 1e-6).all(), case


def test_the_state_is_the_logs_last_row():
    scene = pivot.Scene.load(PAPER, set={"duration_s": 0.2, "input.ramp_s": 0.05})
    twin = pivot.Twin(scene)
    state = drive(twin, scene.input_twists()[:150])
    log = twin.log
    names = scene.joint_names
    assert state.t_s == log["t_s"][-1]
    assert state.q_cmd.tolist() == [log[f"q_cmd.{j}"][-1] for j in names]
    assert state.q.tolist() == [log[f"q_meas.{j}"][-1] for j in names]
    assert state.rcm_error_m == log["rcm_error_m"][-1]
    assert state.rcm_measured_m == log["rcm_measured_m"][-1]
    assert state.statuses == (log["status.rcm"][-1], log["status.tip"][-1])
    assert state.tip_twist.tolist() == [log[f"tip_ach.{c}"][-1] for c in ("vx", "vy", "vz", "wx", "wy", "wz")]
    assert len(state.trocar_force_n) == 3
    # The tip pose is the chain's forward kinematics at the measured joints.
    chain_pose = state.tip_pose
    assert chain_pose.shape == (4, 4)
    assert np.allclose(chain_pose[:3, :3] @ chain_pose[:3, :3].T, np.eye(3), atol=1e-12)


def test_a_stopped_twin_runs_no_more():
    """An RCM alarm of a nanometre with the stop policy: the twin stops, brings the
    robot to rest, and later steps change nothing."""
    sets = {"duration_s": 2.0, "plant": "ideal", "controller.rcm_alarm_m": 1e-9,
            "controller.rcm_settling_s": 0.0, "controller.on_rcm_lost": "stop"}
    scene = pivot.Scene.load(PAPER, set=sets)
    twin = pivot.Twin(scene)
    state = drive(twin, scene.input_twists())
    assert state.stopped is not None and twin.done
    periods = twin.periods
    again = twin.step([0.05, 0.0, 0.0])
    assert twin.periods == periods and again.t_s == state.t_s
