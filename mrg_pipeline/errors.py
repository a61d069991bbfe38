"""The exception family of mrg-pipeline.

Every error that a user can cause (a bad scene file, an unknown name, an unreadable episode)
is an :class:`MrgError`; the command-line mains turn it into one line on stderr and a non-zero
exit. Anything else escaping a command is a bug and keeps its traceback.
"""

from __future__ import annotations


class MrgError(Exception):
    """Base class of every user-facing error. ``str(err)`` is one actionable line."""

    exit_code: int = 2


class SpecError(MrgError):
    """A scene or suite specification is invalid; the message names the field."""

    def __init__(self, source: str, field: str, problem: str) -> None:
        self.source, self.field, self.problem = source, field, problem
        super().__init__(f"{source}: {field}: {problem}")


class UnknownNameError(MrgError):
    """A scene, category, method or relation name that does not exist."""


class PlacementError(SpecError):
    """The objects of a scene cannot be placed on the table as asked."""


class TaskError(SpecError):
    """The requested task is not a ground-truth triplet of the scene."""


class SimulationError(MrgError):
    """The simulator could not be started (e.g. no Vulkan device) or became unstable."""

    exit_code = 3


class RecordingError(MrgError):
    """An episode file cannot be written or read."""

    exit_code = 3
