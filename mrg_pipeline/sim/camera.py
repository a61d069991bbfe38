"""The eye-to-hand RGB-D camera: a SAPIEN camera with D435i-like intrinsics.

SAPIEN's camera entity uses x forward, y left, z up; the recorded camera frame is OpenCV's
optical frame (x right, y down, z forward). With ``R_cv_sapien`` the rotation whose columns are
SAPIEN's axes written in the optical frame, ``world_T_sapien = world_T_cv · [R_cv_sapien | 0]``.

Depth comes from the ``Position`` picture (OpenGL camera space, −z forward): ``d = −z`` in
metres, 0 where nothing was hit or outside the sensor's range. The optional D435i-like noise is
zero-mean Gaussian with σ(d) = 0.005 · d² (about 2 % at 2 m, Intel's published RMS figure),
quantised to millimetres as the sensor reports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien

from mrg_pipeline.sim.layout import DEPTH_RANGE_M
from mrg_pipeline.types import CameraIntrinsics, Pose

#: Columns: SAPIEN camera axes (forward, left, up) expressed in the OpenCV optical frame.
R_CV_SAPIEN = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


@dataclass(frozen=True)
class RenderedFrame:
    """One rendered frame: colour, depth (m), and per-pixel render-shape and entity ids."""

    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32 m, 0 = invalid
    shape_ids: np.ndarray  # (H, W) uint32, render shape per_scene_id
    entity_ids: np.ndarray  # (H, W) uint32, entity per_scene_id


def sapien_pose_from_optical(pose_cv: Pose) -> sapien.Pose:
    """The SAPIEN camera-entity pose for an OpenCV optical-frame pose."""
    m = pose_cv.matrix()
    out = np.eye(4)
    out[:3, :3] = m[:3, :3] @ R_CV_SAPIEN
    out[:3, 3] = m[:3, 3]
    return sapien.Pose(out)


class RGBDCamera:
    """A SAPIEN camera configured from :class:`CameraIntrinsics` and an optical-frame pose."""

    def __init__(self, scene: sapien.Scene, intrinsics: CameraIntrinsics, pose_cv: Pose, name: str = "camera"):
        k = intrinsics
        fovy = 2.0 * np.arctan(k.height / (2.0 * k.fy))
        self.component = scene.add_camera(name, k.width, k.height, float(fovy), 0.05, 10.0)
        self.component.set_focal_lengths(k.fx, k.fy)
        self.component.set_principal_point(k.cx, k.cy)
        self.component.entity.set_pose(sapien_pose_from_optical(pose_cv))
        self.intrinsics = intrinsics
        self.pose = pose_cv

    def render(self, scene: sapien.Scene) -> RenderedFrame:
        """Render colour, depth and segmentation of the scene's current state."""
        scene.update_render()
        self.component.take_picture()
        color = self.component.get_picture("Color")  # float32 RGBA in [0, 1]
        rgb = np.clip(color[..., :3] * 255.0 + 0.5, 0, 255).astype(np.uint8)
        position = self.component.get_picture("Position")
        depth = (-position[..., 2]).astype(np.float32)
        lo, hi = DEPTH_RANGE_M
        depth[(position[..., 3] >= 1.0) | (depth < lo) | (depth > hi)] = 0.0
        seg = self.component.get_picture("Segmentation")
        return RenderedFrame(rgb=rgb, depth=depth, shape_ids=seg[..., 0].copy(), entity_ids=seg[..., 1].copy())


def add_depth_noise(depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """D435i-like depth noise: N(0, (0.005 d²)²) on valid pixels, rounded to millimetres."""
    noisy = depth + rng.standard_normal(depth.shape).astype(np.float32) * (0.005 * depth**2)
    noisy = np.round(noisy * 1000.0) / 1000.0
    return np.where(depth > 0, noisy, 0.0).astype(np.float32)
