"""The Gymnasium environment: Gymnasium's own checker passes it, and a random policy
crosses no joint limit."""

from __future__ import annotations

import numpy as np
import pytest

import pivot
from conftest import PAPER

gymnasium = pytest.importorskip("gymnasium", reason="pivot.gym needs gymnasium (pip install gymnasium)")


def test_the_environment_passes_gymnasiums_checker():
    from gymnasium.utils.env_checker import check_env

    from pivot.gym import TipTwistEnv

    scene = pivot.Scene.load(PAPER, set={"duration_s": 1.0, "input.ramp_s": 0.1, "plant": "ideal"})
    check_env(TipTwistEnv(scene), skip_render_check=True)


def test_a_random_policy_crosses_no_limit():
    from pivot.gym import TipTwistEnv

    scene = pivot.Scene.load(PAPER, set={"duration_s": 0.5, "input.ramp_s": 0.1})
    env = TipTwistEnv(scene)
    env.action_space.seed(4)
    _, _ = env.reset(seed=4)
    done = False
    while not done:
        _, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        assert np.isfinite(reward)
        done = terminated or truncated
    violations = env.twin.summary()["violations"]
    assert [violations[k] for k in ("position", "velocity", "acceleration")] == [0, 0, 0]
