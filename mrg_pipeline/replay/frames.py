"""A small transform tree fed by ``/tf``: the world pose of any frame, for the tool path.

Rerun resolves the named frames itself; replay only needs world positions of one frame (the
tool) to draw the path it followed. Transforms are ``parent ← child`` as in the file.
"""

from __future__ import annotations

import numpy as np

from mrg_pipeline.types import Pose


def pose_matrix(translation: tuple[float, float, float], quat_wxyz: tuple[float, float, float, float]) -> np.ndarray:
    """The 4×4 matrix of a translation and a (w, x, y, z) quaternion (normalised here)."""
    q = np.asarray(quat_wxyz, dtype=float)
    norm = float(np.linalg.norm(q))
    q = q / norm if norm > 0 else np.array([1.0, 0.0, 0.0, 0.0])
    return Pose(tuple(float(v) for v in translation), tuple(float(v) for v in q)).matrix()  # type: ignore[arg-type]


class FrameTree:
    """Latest ``parent ← child`` transform of every child frame; world poses by composition."""

    def __init__(self, root: str = "world") -> None:
        self.root = root
        self._parent: dict[str, str] = {}
        self._local: dict[str, np.ndarray] = {}

    def set(self, parent: str, child: str, matrix: np.ndarray) -> None:
        self._parent[child] = parent
        self._local[child] = matrix

    def frames(self) -> set[str]:
        """Every child frame seen so far."""
        return set(self._parent)

    def world(self, frame: str) -> np.ndarray | None:
        """``root ← frame``, or None when the chain does not reach the root (or loops)."""
        out = np.eye(4)
        seen: set[str] = set()
        while frame != self.root:
            if frame in seen or frame not in self._parent:
                return None
            seen.add(frame)
            out = self._local[frame] @ out
            frame = self._parent[frame]
        return out

    def depth(self, frame: str) -> int:
        """Number of transforms from ``frame`` up to the root (-1 when not connected)."""
        n, seen = 0, set()
        while frame != self.root:
            if frame in seen or frame not in self._parent:
                return -1
            seen.add(frame)
            frame = self._parent[frame]
            n += 1
        return n
