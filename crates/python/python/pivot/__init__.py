"""pivot from Python: the digital twin of a tele-operated surgical robot pivoting about
its incision, with its SNS controller.

- ``Scene.load(path, set={...})`` reads a scene as ``pivot run`` does; ``scene.run()``
  returns a ``Run`` (``.log`` as numpy arrays, ``.summary`` as a dict).
- ``Twin(scene)`` steps the same run one control period at a time with your tip twist.
- ``campaign(spec)`` runs a campaign's cases in parallel.
- ``solve(tasks, lo, hi)`` is the SNS solver; ``Chain.from_urdf`` the kinematics.

Errors are exceptions of ``pivot.errors``, located at their file, line and key.
"""

from __future__ import annotations

from typing import Any, Dict, List, NamedTuple, Sequence, Tuple

import numpy as np

from . import errors
from ._pivot import Chain, Run, Scene, State, Twin, __version__
from ._pivot import campaign as _campaign
from ._pivot import solve as _solve
from .errors import InputError, PivotError, RunError, SceneError, SolveError, UrdfError

__all__ = [
    "Chain",
    "CampaignResult",
    "InputError",
    "PivotError",
    "Run",
    "RunError",
    "Scene",
    "SceneError",
    "Solution",
    "SolveError",
    "State",
    "Twin",
    "UrdfError",
    "__version__",
    "campaign",
    "errors",
    "solve",
]


class Solution(NamedTuple):
    """The SNS solver's answer to one stack."""

    dq: np.ndarray
    """The joint velocity (n), within the box."""
    scales: np.ndarray
    """Per task, the share of its target achieved (1 = met)."""
    statuses: List[str]
    """Per task: ``met``, ``scaled``, ``conflict`` or ``infeasible``"""
    residuals: np.ndarray
    """Per task, the norm of J dq − scale · dx."""
    saturated: List[int]
    """The joints at a bound of the box."""


def solve(tasks: Sequence[Tuple[Any, Any]], lo: Any, hi: Any) -> Solution:
    """Solves a stack of tasks ``[(J, dx), ...]`` (highest priority first) within the
    joint-velocity box ``lo ≤ dq ≤ hi`` with the SNS solver, as ``pivot solve`` does.

    >>> import numpy as np, pivot
    >>> s = pivot.solve([(np.eye(2), [1.0, 3.0])], lo=[-2, -2], hi=[2, 2])
    >>> s.statuses, s.scales.round(3).tolist()
    (['scaled'], [0.667])
    """
    return Solution(*_solve(tasks, lo, hi))


class CampaignResult(NamedTuple):
    """A campaign's answer."""

    aggregate: Dict[str, Any]
    """The aggregate ``pivot campaign`` writes (statistics, assertions, worst cases)."""
    cases: Dict[str, np.ndarray]
    """Per case: ``case``, ``passed``, ``completed``, ``periods``, ``stop_kind`` and one
    array per metric (NaN where not measured)."""


def campaign(spec: str, workers: int = 2, progress: Any = None) -> CampaignResult:
    """Runs every case of the campaign spec file ``spec`` on ``workers`` threads, as
    ``pivot campaign`` does; ``progress`` may be a callable taking (cases done, total).
    Ctrl-C stops the cases under way and raises ``KeyboardInterrupt``."""
    return CampaignResult(*_campaign(spec, workers, progress))
