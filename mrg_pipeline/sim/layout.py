"""The fixed layout of the kitchen cell: table, arm base, workspace and the eye-to-hand camera.

World frame: z up, metres, origin on the table top at the arm's base (the table's near edge);
+x points across the table away from the arm, +y to the arm's left.

The camera is a D435i-like RGB-D sensor (colour 640×480, fx = fy = 615 px, cx = 320, cy = 240,
Intel's published nominal intrinsics, as in ``robot/README.md``) on a mast across the table,
looking back at the workspace from about 0.8 m at about 40° below the horizontal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mrg_pipeline.types import CameraIntrinsics, Pose


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle on the table, world x/y bounds in metres."""

    x0: float
    x1: float
    y0: float
    y1: float

    def contains(self, x: float, y: float) -> bool:
        return self.x0 <= x <= self.x1 and self.y0 <= y <= self.y1


#: The table top (z = 0), its thickness and the height of its top above the floor.
TABLE = Rect(x0=-0.25, x1=0.95, y0=-0.6, y1=0.6)
TABLE_THICKNESS = 0.04
TABLE_HEIGHT = 0.75

#: Where objects may be placed: in reach of the arm, clear of its base and of the table edge.
WORKSPACE = Rect(x0=0.24, x1=0.60, y0=-0.30, y1=0.30)
#: Keep-out disc around the arm's base (radius, m).
BASE_KEEPOUT = 0.16

ROBOT_BASE = Pose(p=(0.0, 0.0, 0.0))

D435I_COLOR = CameraIntrinsics(width=640, height=480, fx=615.0, fy=615.0, cx=320.0, cy=240.0)
DEPTH_RANGE_M = (0.2, 3.0)

CAMERA_EYE = np.array([1.02, 0.0, 0.56])
CAMERA_TARGET = np.array([0.36, 0.0, 0.0])


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = np.array([0.0, 0.0, 1.0])) -> Pose:
    """The world ← camera pose of an OpenCV optical frame at ``eye`` looking at ``target``.

    Optical frame axes: z = (target − eye)/‖·‖ forward, x = z × up (right), y = z × x (down).
    """
    z = np.asarray(target, float) - np.asarray(eye, float)
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, eye
    return Pose.from_matrix(m)


def camera_pose(rng: np.random.Generator | None = None, jitter_m: float = 0.0, jitter_deg: float = 0.0) -> Pose:
    """The nominal camera pose, optionally jittered: the eye moves by a uniform offset of up to
    ``jitter_m`` per axis and the view direction turns by up to ``jitter_deg`` (via the target)."""
    eye, target = CAMERA_EYE.copy(), CAMERA_TARGET.copy()
    if rng is not None and (jitter_m > 0 or jitter_deg > 0):
        eye = eye + rng.uniform(-jitter_m, jitter_m, size=3)
        dist = float(np.linalg.norm(target - eye))
        target = target + rng.uniform(-1, 1, size=3) * dist * np.tan(np.radians(jitter_deg))
    return look_at(eye, target)
