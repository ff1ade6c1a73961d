"""A Gymnasium environment over a ``Twin`` (needs ``pip install gymnasium``).

The action is the commanded tip twist ``[v (m/s); ω (rad/s)]``, clipped to the action
box; the SNS controller under it keeps every joint limit and the RCM whatever the policy
asks, so a learning loop cannot drive the robot unsafe — it can only be scaled down.
The observation is ``[q, dq, tip position, RCM error]``; the reward is the tip speed
achieved along the commanded direction minus the tip speed lost to scaling and a penalty
on the RCM error. An episode ends when the scene's duration has run (truncated) or the
run stops (terminated: an RCM loss with ``on_rcm_lost = "stop"``, a controller error).
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Tuple

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - only without gymnasium
    raise ImportError("pivot.gym needs gymnasium: pip install gymnasium") from e

from ._pivot import Scene, State, Twin


class TipTwistEnv(gymnasium.Env):
    """A scene's twin stepped by a policy that commands the tip twist."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        scene: Scene,
        max_speed_m_s: float = 0.05,
        max_rate_rad_s: float = 0.5,
        rcm_penalty_per_m: float = 1e3,
    ) -> None:
        self.scene = scene
        self.twin = Twin(scene)
        self.rcm_penalty_per_m = rcm_penalty_per_m
        high = np.array([max_speed_m_s] * 3 + [max_rate_rad_s] * 3)
        self.action_space = spaces.Box(-high, high, dtype=np.float64)
        n = len(scene.joint_names)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(2 * n + 4,), dtype=np.float64)

    def _observe(self, s: State) -> np.ndarray:
        return np.concatenate([s.q, s.dq, s.tip_pose[:3, 3], [s.rcm_error_m]])

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None):
        super().reset(seed=seed)
        self.twin.reset(seed=seed)
        state = self.twin.step(np.zeros(3), np.zeros(3), clutch=False)
        return self._observe(state), {"t_s": state.t_s}

    def step(self, action) -> Tuple[np.ndarray, float, bool, bool, Dict[str, Any]]:
        a = np.clip(np.asarray(action, dtype=np.float64), self.action_space.low, self.action_space.high)
        s = self.twin.step(a[:3], a[3:])
        commanded = s.tip_twist_cmd[:3]
        achieved = s.tip_twist[:3]
        speed = float(np.linalg.norm(commanded))
        along = float(achieved @ commanded) / speed if speed > 0 else 0.0
        reward = along - (speed - along) - self.rcm_penalty_per_m * s.rcm_error_m
        terminated = s.stopped is not None
        truncated = not terminated and self.twin.periods >= self.scene.steps
        info = {"t_s": s.t_s, "scales": s.scales, "statuses": s.statuses, "stopped": s.stopped}
        return self._observe(s), reward, terminated, truncated, info
