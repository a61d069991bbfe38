"""Stage 2, *capture*: render the settled scene from the eye-to-hand camera, with ground truth.

The capture holds only what a real sensor gives (colour, aligned depth, intrinsics, pose).
Ground truth is computed from the same render's segmentation: an object's instance mask is
the set of pixels whose entity id is the object's, its GT box the tight box of that mask in
inclusive pixel corners, and the affordance part mask labels each pixel with the affordance of
the object part (render shape) seen there. No model ever sees the ground truth.
"""

from __future__ import annotations

import numpy as np

from mrg_pipeline.sim.camera import add_depth_noise
from mrg_pipeline.sim.world import World
from mrg_pipeline.types import AFFORDANCES, Box, Capture, GroundTruth


def mask_box(mask: np.ndarray) -> Box | None:
    """The tight inclusive-pixel box of a boolean mask, or None when the mask is empty."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return Box(float(cols[0]), float(rows[0]), float(cols[-1]), float(rows[-1]))


def _capture_of(world: World, frame, depth: np.ndarray) -> Capture:
    return Capture(rgb=frame.rgb, depth=depth, intrinsics=world.camera.intrinsics, camera_pose=world.camera.pose, stamp_ns=world.time_ns)


def sense(world: World) -> Capture:
    """Just the sensor frame (no ground truth, no noise): the replay frames during execution."""
    frame = world.camera.render(world.sim)
    return _capture_of(world, frame, frame.depth)


def capture(world: World, rng: np.random.Generator, depth_noise: bool = False) -> tuple[Capture, GroundTruth]:
    """Render the world's current state; return the sensor capture and its ground truth."""
    frame = world.camera.render(world.sim)
    cap = _capture_of(world, frame, add_depth_noise(frame.depth, rng) if depth_noise else frame.depth)
    instance = np.full(frame.entity_ids.shape, -1, dtype=np.int16)
    parts = np.zeros(frame.shape_ids.shape, dtype=np.uint8)
    boxes: dict[int, Box] = {}
    for index, built in enumerate(world.objects):
        mask = frame.entity_ids == built.entity.per_scene_id
        instance[mask] = index
        box = mask_box(mask)
        if box is not None:
            boxes[index] = box
        for shape_id, (_, affordance) in built.part_ids.items():
            parts[frame.shape_ids == shape_id] = AFFORDANCES.index(affordance)
    gt = GroundTruth(boxes=boxes, instance_mask=instance, part_mask=parts, triplets=world.scene.triplets)
    return cap, gt
