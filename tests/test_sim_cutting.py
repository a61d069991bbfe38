"""Real SAPIEN: the cutting model (mrg_pipeline.sim.cutting). A kinematic knife driven at a set
velocity passes its blade into an apple without pushing it,
while its handle pushes the apple away; the resistance opposes the edge's advance, acts on the
food with the opposite sign, and is zero outside the food or when the edge moves out of it;
the faces' hold (a PhysX damping drive) carries the food across the blade's plane with the
blade, within its bound, and exists only while the blade is in the food; a food moving onto an
edge that the knife does not feed draws no resistance."""

from __future__ import annotations

import numpy as np
import pytest

sapien = pytest.importorskip("sapien")

from mrg_pipeline.scene.library.categories import make_instance  # noqa: E402
from mrg_pipeline.sim import cutting  # noqa: E402
from mrg_pipeline.sim.objects import build_object  # noqa: E402
from mrg_pipeline.types import Pose  # noqa: E402

DT = 1 / 500
#: Knife orientation with its blade vertical, edge down (local y → world z, local z → −y):
#: a rotation of +90° about x, as a (w, x, y, z) quaternion.
EDGE_DOWN_Q = (float(np.cos(np.pi / 4)), float(np.sin(np.pi / 4)), 0.0, 0.0)


def _models():
    knife = make_instance("knife", "seen", np.random.default_rng(3))
    apple = make_instance("apple", "seen", np.random.default_rng(3))
    return knife, apple


def _world(knife_pose: Pose, apple_gravity: bool = True, ground: bool = True, friction: bool = True):
    knife_m, apple_m = _models()
    scene = sapien.Scene()
    scene.set_timestep(DT)
    slick = None if friction else sapien.physx.PhysxMaterial(0.0, 0.0, 0.0)
    if ground:
        scene.add_ground(0.0, material=slick)
    apple = build_object(scene, apple_m, Pose((0.0, 0.0, 0.0)), "apple")
    if slick is not None:  # only the faces' hold can move the apple across the blade
        for shape in apple.body.collision_shapes:
            shape.set_physical_material(slick)
    if not apple_gravity:
        apple.body.set_disable_gravity(True)
    knife = build_object(scene, knife_m, knife_pose, "knife")
    knife.body.set_kinematic(True)  # driven along a set path, as a stiff arm would
    knife.body.set_kinematic_target(knife.entity.pose)
    model = cutting.CuttingModel.for_objects([knife, apple], DT)
    assert model is not None and len(model.pairs) == 1
    return scene, knife, apple, model


def _local_box(obj, names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    v = np.concatenate([p.vertices for p in obj.model.parts if p.name in names])
    return v.min(axis=0), v.max(axis=0)


def _drive(scene, knife, model, velocity, steps: int, forces: list | None = None) -> None:
    """Move the (kinematic) knife at ``velocity`` (m/s) for ``steps`` steps, cutting model on."""
    for _ in range(steps):
        out = model.force(model.pairs[0])
        if forces is not None:
            forces.append(out)
        model.apply()
        pose = knife.entity.pose
        knife.body.set_kinematic_target(sapien.Pose(pose.p + np.asarray(velocity, dtype=np.float32) * DT, pose.q))
        scene.step()


def test_only_blade_and_food_shapes_never_pair() -> None:
    knife, apple = _models()
    assert cutting.blade_collisions(knife) == [True, False]  # blade, handle
    default = [1, 1, 0, 0]
    blade = cutting.collision_groups(knife, 0, default)
    handle = cutting.collision_groups(knife, 1, default)
    food = cutting.collision_groups(apple, 0, default)

    def pair(a, b) -> bool:  # SAPIEN's rule, g2/g3 being zero here
        return bool((a[0] & b[1]) or (b[0] & a[1]))

    assert not pair(blade, food)
    assert pair(handle, food) and pair(blade, default) and pair(food, default) and pair(food, food)
    assert pair(blade, blade) and handle == default


def test_blade_passes_into_the_apple_without_pushing_it() -> None:
    knife_m, apple_m = _models()
    # blade vertical, edge down, at the apple's mid height, its tip 3 cm short of the apple
    probe = sapien.Pose(q=np.asarray(EDGE_DOWN_Q, dtype=np.float32))
    v = knife_m.parts[0].vertices @ probe.to_transformation_matrix()[:3, :3].T
    r = apple_m.footprint_radius
    x0 = -float(v[:, 0].max()) - r - 0.03
    z0 = 0.5 * apple_m.height - float(v[:, 2].mean())
    scene, knife, apple, model = _world(Pose((x0, 0.0, z0), EDGE_DOWN_Q))
    for _ in range(300):  # let the apple settle
        scene.step()
    start = np.array(apple.entity.pose.p)
    # drive until the blade's middle is over the apple's centre (the handle stays outside)
    dist = -x0 - float(v[:, 0].mean())
    speed = 0.1
    _drive(scene, knife, model, (speed, 0.0, 0.0), int(dist / speed / DT))
    assert model.state.engaged_steps > 50  # the blade really was inside the apple
    # moving lengthwise, not edge-first: no cut resistance
    assert model.state.max_force_n < 0.05 * cutting.cut_resistance(apple.model)
    assert np.linalg.norm(np.array(apple.entity.pose.p) - start) < 0.002


def test_handle_pushes_the_apple() -> None:
    knife_m, apple_m = _models()
    probe = sapien.Pose(q=np.asarray(EDGE_DOWN_Q, dtype=np.float32))
    rot = probe.to_transformation_matrix()[:3, :3]
    h = knife_m.parts[1].vertices @ rot.T  # the handle, at the knife's −x end
    # the handle's far end 3 cm to the right of the apple, at mid height
    x0 = apple_m.footprint_radius + 0.03 - float(h[:, 0].min())
    z0 = 0.5 * apple_m.height - float(h[:, 2].mean())
    scene, knife, apple, model = _world(Pose((x0, 0.0, z0), EDGE_DOWN_Q))
    for _ in range(300):
        scene.step()
    start = np.array(apple.entity.pose.p)
    _drive(scene, knife, model, (-0.1, 0.0, 0.0), 500)  # 5 cm, handle first
    assert np.linalg.norm(np.array(apple.entity.pose.p)[:2] - start[:2]) > 0.01


def _edge_over_apple(knife_m, apple_m, gap: float) -> Pose:
    """Knife pose: blade vertical, edge down, centred over the apple, edge ``gap`` above its top."""
    probe = sapien.Pose(q=np.asarray(EDGE_DOWN_Q, dtype=np.float32))
    v = knife_m.parts[0].vertices @ probe.to_transformation_matrix()[:3, :3].T
    return Pose((-float(v[:, 0].mean()), 0.0, apple_m.height + gap - float(v[:, 2].min())), EDGE_DOWN_Q)


def test_resistance_opposes_the_edge_and_is_zero_outside() -> None:
    knife_m, apple_m = _models()
    scene, knife, apple, model = _world(_edge_over_apple(knife_m, apple_m, 0.02))
    for _ in range(300):
        scene.step()
    speed = 0.08
    forces: list = []
    _drive(scene, knife, model, (0.0, 0.0, -speed), int(0.05 / speed / DT), forces)  # 5 cm down
    assert all(f is None for f in forces[: int(0.015 / speed / DT)])  # edge above the apple: zero
    inside = [f for f in forces if f is not None]
    assert len(inside) > 100
    r = cutting.cut_resistance(apple.model)
    for f, _ in inside:
        assert np.hypot(f[0], f[1]) < 0.05 * r  # against the blade's (vertical) motion (the
        # faces' hold is the solver's drive, not part of this force)
        assert 0.0 < f[2] <= r * (1 + 1e-6)  # up, against the edge moving down
    assert inside[-1][0][2] == pytest.approx(r, rel=1e-5)  # 8 cm/s ≥ V_REF: the full resistance
    # the edge moving back up, out of the cut, meets none (from the step after it turned: a
    # kinematic body's velocity is its last step's)
    back: list = []
    _drive(scene, knife, model, (0.0, 0.0, speed), 100, back)
    assert all(f is None for f in back[1:])


def test_the_food_gets_the_opposite_force() -> None:
    knife_m, apple_m = _models()
    # the apple floats (no ground, no gravity): the blade can only move it through the
    # resistance, so the apple's momentum is the impulse of −F
    scene, knife, apple, model = _world(_edge_over_apple(knife_m, apple_m, 0.01), apple_gravity=False, ground=False)
    forces: list = []
    _drive(scene, knife, model, (0.0, 0.0, -0.05), 400, forces)
    impulse = sum(f[2] for f, _ in (x for x in forces if x is not None)) * DT
    assert impulse > 0.002
    momentum = apple.body.mass * float(apple.body.linear_velocity[2])
    assert momentum == pytest.approx(-impulse, rel=0.05)



#: The blade's normal in the world for EDGE_DOWN_Q (the knife's local z).
NORMAL = np.array([0.0, -1.0, 0.0])


def _embedded():
    """The apple on a frictionless ground, the knife's edge pressed about 3 cm into it and still
    advancing (the faces' hold on)."""
    knife_m, apple_m = _models()
    scene, knife, apple, model = _world(_edge_over_apple(knife_m, apple_m, 0.005), friction=False)
    for _ in range(300):
        scene.step()
    _drive(scene, knife, model, (0.0, 0.0, -0.05), 500)
    assert model.pairs[0].drive is not None and model.state.face_steps > 200
    return scene, knife, apple, model


def test_faces_take_the_velocity_across_the_blade_out_in_a_step() -> None:
    scene, knife, apple, model = _embedded()
    apple.body.set_linear_velocity((np.asarray(apple.body.linear_velocity) + 0.01 * NORMAL).astype(np.float32))
    apple.body.set_angular_velocity((np.asarray(apple.body.angular_velocity) + 1.0 * NORMAL).astype(np.float32))
    _drive(scene, knife, model, (0.0, 0.0, -0.05), 1)
    # within the bounds (1.5 g·m/s against 4 g·m/s a step; ~0.1 against ~0.14 g·m²/s): all out
    assert abs(float(np.asarray(apple.body.linear_velocity) @ NORMAL)) < 5e-4
    assert abs(float(np.asarray(apple.body.angular_velocity) @ NORMAL)) < 0.05


def test_faces_hold_is_bounded() -> None:
    scene, knife, apple, model = _embedded()
    v0 = 1.0  # far more than one step's bound can take out
    apple.body.set_linear_velocity((np.asarray(apple.body.linear_velocity) + v0 * NORMAL).astype(np.float32))
    _drive(scene, knife, model, (0.0, 0.0, -0.05), 1)
    taken = apple.body.mass * (v0 - float(np.asarray(apple.body.linear_velocity) @ NORMAL))
    bound = cutting.FACE_LIMIT * cutting.cut_resistance(apple.model) * DT
    assert 0.9 * bound < taken <= 1.01 * bound


def test_faces_drive_exists_only_while_the_blade_is_in_the_food() -> None:
    knife_m, apple_m = _models()
    scene, knife, _, model = _world(_edge_over_apple(knife_m, apple_m, 0.01))
    for _ in range(300):
        scene.step()
    _drive(scene, knife, model, (0.0, 0.0, -0.05), 10)
    assert model.pairs[0].drive is None  # edge still above the apple
    _drive(scene, knife, model, (0.0, 0.0, -0.05), 300)
    assert model.pairs[0].drive is not None
    _drive(scene, knife, model, (0.0, 0.0, 0.05), 400)  # back out, above the apple
    assert model.pairs[0].drive is None


def test_a_food_moving_onto_an_edge_the_knife_does_not_feed_draws_no_resistance() -> None:
    """A food settling back onto a still edge meets no resistance: sized by the edge's speed
    into the food alone, the full resistance would act along the blade's incidental drift
    (here 1 mm/s along its length) and throw the food along it."""
    scene, knife, apple, model = _embedded()
    drift = (0.001, 0.0, 0.0)  # along the blade's length: no feed
    _drive(scene, knife, model, drift, 1)
    apple.body.set_linear_velocity(np.array([0.0, 0.0, 0.1], dtype=np.float32))  # up, onto the edge
    c = model._contact(model.pairs[0])
    assert c is not None and c.edge_speed > cutting.V_REF and abs(c.feed) < 1e-4
    f = model.force(model.pairs[0])  # the old size, R · min(1, v_e / V_REF): the full R
    assert f is None or float(np.linalg.norm(f[0])) < 1e-6 * cutting.cut_resistance(apple.model)
    _drive(scene, knife, model, drift, 5)
    assert abs(float(apple.body.linear_velocity[0])) < 0.01  # R / m · 5 dt would be ~0.1 m/s
