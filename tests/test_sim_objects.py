"""Real SAPIEN: every category's instance rests on the ground; part ids reach the segmentation."""

from __future__ import annotations

import numpy as np
import pytest

sapien = pytest.importorskip("sapien")

from mrg_pipeline.scene.library.categories import CATEGORIES, make_instance  # noqa: E402
from mrg_pipeline.scene.library.contact_sheet import look_at  # noqa: E402
from mrg_pipeline.sim.objects import build_object  # noqa: E402
from mrg_pipeline.types import AFFORDANCES, Pose  # noqa: E402


def _tilt_deg(a: "sapien.Pose", b: "sapien.Pose") -> float:
    za = a.to_transformation_matrix()[:3, 2]
    zb = b.to_transformation_matrix()[:3, 2]
    return float(np.degrees(np.arccos(np.clip(np.dot(za, zb), -1.0, 1.0))))


@pytest.fixture(scope="module")
def settled():
    """Every category (each of its splits, one seed) on a ground plane, simulated 1.5 s."""
    scene = sapien.Scene()
    scene.set_timestep(1 / 500)
    scene.add_ground(0.0)
    built = []
    i = 0
    for name, cat in CATEGORIES.items():
        for split in cat.splits:
            model = make_instance(name, split, np.random.default_rng(7))
            obj = build_object(scene, model, Pose(((i % 8) * 0.45, (i // 8) * 0.45, 0.0)), f"{name}-{split}")
            built.append((obj, obj.entity.pose))
            i += 1
    for _ in range(500):  # 1.0 s
        scene.step()
    mid = [o.entity.pose for o, _ in built]
    for _ in range(250):  # 0.5 s more
        scene.step()
    return [(o, start, m, o.entity.pose) for (o, start), m in zip(built, mid)]


def test_every_category_settles_without_tipping(settled):
    assert {o.model.category for o, *_ in settled} == set(CATEGORIES)
    bad = []
    for obj, start, mid, end in settled:
        moved = float(np.linalg.norm(end.p - mid.p))
        tilt = _tilt_deg(start, end)
        if moved >= 1e-3 or tilt > 10.0 or abs(end.p[2]) > 3e-3:
            bad.append((obj.name, round(moved * 1e3, 3), round(tilt, 2), round(float(end.p[2]) * 1e3, 2)))
    assert not bad, f"(name, moved mm in last 0.5 s, tilt deg, z mm): {bad}"


def test_mass_is_the_models(settled):
    for obj, *_ in settled:
        assert obj.body.mass == pytest.approx(obj.model.physical.mass, rel=1e-5)
        assert np.all(np.asarray(obj.body.inertia) > 0)


def test_part_ids_appear_in_segmentation():
    scene = sapien.Scene()
    scene.set_ambient_light([0.5, 0.5, 0.5])
    scene.add_ground(0.0)
    specs = [("cup", (0.0, 0.0)), ("knife", (0.5, 0.0)), ("mug", (1.0, 0.0))]
    objs = [build_object(scene, make_instance(n, "seen", np.random.default_rng(0)), Pose((x, y, 0.0)), n)
            for n, (x, y) in specs]
    cam = scene.add_camera("cam", 160, 160, np.radians(45), 0.01, 5.0)
    for obj, (_, (x, y)) in zip(objs, specs):
        target = np.array([x, y, 0.03])
        cam.entity.set_pose(sapien.Pose(look_at(target + [0.12, -0.2, 0.25], target)))
        scene.update_render()
        cam.take_picture()
        seg = cam.get_picture("Segmentation")
        assert seg.dtype == np.uint32 and seg.shape == (160, 160, 4)
        seen_ids = set(np.unique(seg[..., 0]).tolist())
        assert set(obj.part_ids) <= seen_ids, (obj.name, obj.part_ids, seen_ids)
        assert obj.entity_id in set(np.unique(seg[..., 1]).tolist())
        mask = obj.affordance_mask(seg)
        assert {AFFORDANCES[k] for k in np.unique(mask) if k} == {a for _, a in obj.part_ids.values()}


def _overlap_speed(bound: float | None) -> float:
    """Two bowls (no gravity) built 1 cm into each other: their top speed over 3 steps."""
    scene = sapien.Scene()
    scene.set_timestep(1 / 500)
    model = make_instance("bowl", "seen", np.random.default_rng(0))
    half = float(np.ptp(np.concatenate([np.asarray(c.points) for c in model.collisions])[:, 0])) / 2
    objs = [build_object(scene, model, Pose((x, 0.0, 0.5)), f"bowl{i}", max_depenetration_velocity=bound)
            for i, x in enumerate((0.0, 2 * half - 0.01))]
    for o in objs:
        o.body.disable_gravity = True
    speed = 0.0
    for _ in range(3):
        scene.step()
        speed = max([speed] + [float(np.linalg.norm(o.body.linear_velocity)) for o in objs])
    return speed


def test_max_depenetration_velocity_bounds_the_push_out_of_an_overlap():
    unbounded = _overlap_speed(None)
    assert unbounded > 1.0  # PhysX resolves a 1 cm overlap at once
    assert _overlap_speed(0.2) <= 0.2 + 1e-6 < unbounded
