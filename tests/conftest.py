"""Fixtures shared by several test modules."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope="module")
def demo():
    """kitchen-demo's settled world and its capture (seed 0): ``(world, capture, ground truth)``."""
    from mrg_pipeline.scene.instantiate import instantiate
    from mrg_pipeline.scene.spec import load_scene
    from mrg_pipeline.sim import layout
    from mrg_pipeline.sim.world import World
    from mrg_pipeline.stages.capture import capture

    scene = instantiate(load_scene("kitchen-demo"))
    world = World(scene, layout.camera_pose())
    world.settle()
    cap, gt = capture(world, np.random.default_rng(0))
    return world, cap, gt


@pytest.fixture(scope="session")
def dataset(tmp_path_factory):
    """Three rendered training images (``mrg-dataset --split train --images 3 --seed 5``): ``(folder, index)``."""
    from mrg_pipeline.models.dataset_gen import generate

    out = tmp_path_factory.mktemp("ds")
    index = generate(out, "train", 3, seed=5, progress=False)
    return out, index
