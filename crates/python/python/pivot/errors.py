"""The exceptions pivot raises. Each derives from ``PivotError`` and from the built-in
exception it refines, so ``except ValueError`` catches bad input too."""

from __future__ import annotations

from typing import Optional


class PivotError(Exception):
    """Base of every error pivot raises."""


class SceneError(PivotError, ValueError):
    """A scene (or campaign spec) that cannot load. ``str(e)`` is the command line's
    message; ``file``, ``line``, ``column`` and ``key`` locate the fault (``None`` where
    unknown) and ``detail`` is the message without its location."""

    def __init__(
        self,
        message: str,
        file: Optional[str] = None,
        line: Optional[int] = None,
        column: Optional[int] = None,
        key: Optional[str] = None,
        detail: Optional[str] = None,
    ) -> None:
        super().__init__(message)
        self.file = file
        self.line = line
        self.column = column
        self.key = key
        self.detail = detail


class InputError(PivotError, ValueError):
    """A bad argument: a wrong shape or length, a non-finite number. ``argument`` names it
    (``"v"``, ``"tasks[1].J"``); the message names the entry."""

    def __init__(self, message: str, argument: Optional[str] = None) -> None:
        super().__init__(message)
        self.argument = argument


class UrdfError(PivotError, ValueError):
    """A URDF that gives no chain; ``file`` and ``line`` (where known) locate it."""

    def __init__(self, message: str, file: Optional[str] = None, line: Optional[int] = None) -> None:
        super().__init__(message)
        self.file = file
        self.line = line


class SolveError(PivotError, ValueError):
    """A task stack the SNS solver refused."""


class RunError(PivotError, RuntimeError):
    """A run that could not go on: a file it could not write, a plant that failed."""
