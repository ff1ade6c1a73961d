"""Typing stubs of pivot's native module (the classes ``pivot`` re-exports)."""

from os import PathLike
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike]
_Vector = Union[npt.ArrayLike, Sequence[float]]
_Progress = Union[bool, Callable[[int, int], Any], None]

class Scene:
    """A scene read and checked as ``pivot run`` reads it."""

    @staticmethod
    def load(path: _Path, set: Optional[Mapping[str, Any]] = None) -> "Scene":
        """Reads the scene file; ``set`` maps key paths to values like ``--set``.
        Raises ``pivot.SceneError`` located at its file, line and key."""
    @staticmethod
    def from_toml(
        text: str,
        base_dir: Optional[_Path] = None,
        set: Optional[Mapping[str, Any]] = None,
        name: str = "<string>.toml",
    ) -> "Scene":
        """Reads a scene from TOML text; relative paths resolve from ``base_dir``."""
    @staticmethod
    def sweep(path: _Path, set: Optional[Mapping[str, Any]] = None) -> List[Tuple[Optional[str], "Scene"]]:
        """The runs of a scene file: one per ``[sweep]`` value (``key=value``), or itself."""
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> PathLike: ...
    @property
    def period_s(self) -> float:
        """The control period T (s)."""
    @property
    def steps(self) -> int:
        """Control periods in a run."""
    @property
    def level(self) -> str:
        """``"velocity"`` or ``"acceleration"``."""
    @property
    def plant(self) -> str:
        """``"ideal"`` or ``"physics"``."""
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def initial_q(self) -> np.ndarray: ...
    @property
    def trocar(self) -> np.ndarray:
        """The registered RCM point (base frame, m)."""
    @property
    def limits(self) -> Dict[str, np.ndarray]:
        """``position_min``, ``position_max``, ``velocity_max``, ``acceleration_max``."""
    def input_twists(self) -> np.ndarray:
        """The scene's commanded tip twist ``[v; ω]`` of every period (steps × 6)."""
    def run(self, out: Optional[_Path] = None, progress: _Progress = None) -> "Run":
        """Runs the scene (GIL released; Ctrl-C stops it and raises KeyboardInterrupt)."""

class Run:
    """A finished run."""

    @property
    def log(self) -> Dict[str, np.ndarray]:
        """log.csv's columns, one array each, periods along the first axis."""
    @property
    def summary(self) -> Dict[str, Any]:
        """summary.json as a dict."""
    @property
    def passed(self) -> bool: ...
    @property
    def failures(self) -> List[Dict[str, Any]]:
        """The failed assertions: name, bound, value, at_s."""
    @property
    def out(self) -> Optional[PathLike]: ...
    def to_pandas(self) -> Any:
        """The log as a pandas DataFrame."""

class State:
    """One period of a ``Twin`` (base frame, SI units)."""

    t_s: float
    rcm_error_m: float
    rcm_measured_m: Optional[float]
    insertion_depth_m: float
    statuses: Tuple[str, str]
    estop: bool
    held: bool
    rcm_lost: bool
    insertion_limited: bool
    trocar_force_n: Optional[List[float]]
    trocar_torque_n_m: Optional[List[float]]
    stopped: Optional[str]
    @property
    def q(self) -> np.ndarray: ...
    @property
    def dq(self) -> np.ndarray: ...
    @property
    def q_cmd(self) -> np.ndarray: ...
    @property
    def dq_cmd(self) -> np.ndarray: ...
    @property
    def tip_pose(self) -> np.ndarray:
        """4×4 pose of the tip link at ``q``."""
    @property
    def tip_twist(self) -> np.ndarray: ...
    @property
    def tip_twist_cmd(self) -> np.ndarray: ...
    @property
    def scales(self) -> np.ndarray: ...
    @property
    def saturated(self) -> np.ndarray: ...

class Twin:
    """A scene's run stepped one control period at a time."""

    def __init__(self, scene: Scene) -> None: ...
    def reset(self, seed: Optional[int] = None) -> None: ...
    def step(self, v: _Vector, w: Optional[_Vector] = None, clutch: bool = True) -> State: ...
    def step_many(self, twists: npt.ArrayLike) -> Optional[State]:
        """One period per row of ``twists`` (k × 6), without returning to Python between."""
    @property
    def periods(self) -> int: ...
    @property
    def t_s(self) -> float: ...
    @property
    def done(self) -> bool: ...
    @property
    def log(self) -> Dict[str, np.ndarray]: ...
    def summary(self) -> Dict[str, Any]: ...

class Chain:
    """A URDF's serial chain from a base link to a tip link."""

    @staticmethod
    def from_urdf(path: _Path, base: str, tip: str) -> "Chain": ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> List[str]: ...
    def fk(self, q: npt.ArrayLike, point: Optional[_Vector] = None) -> np.ndarray:
        """(…, 4, 4) poses of the tip link (origin at ``point``)."""
    def jacobian(self, q: npt.ArrayLike, point: Optional[_Vector] = None) -> np.ndarray:
        """(…, 6, n) geometric Jacobians of ``point`` on the tip link."""

def solve(
    tasks: Sequence[Tuple[npt.ArrayLike, npt.ArrayLike]], lo: npt.ArrayLike, hi: npt.ArrayLike
) -> Tuple[np.ndarray, np.ndarray, List[str], np.ndarray, List[int]]: ...
def campaign(spec: _Path, workers: int = 2, progress: Optional[Callable[[int, int], Any]] = None) -> Tuple[Dict[str, Any], Dict[str, np.ndarray]]: ...
