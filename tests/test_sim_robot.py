"""The Gen3 Lite in SAPIEN: loading, holding at HOME_Q, the gripper, frames."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sapien

from mrg_pipeline.sim.robot import (
    FINGER_LINKS,
    FINGER_MATERIAL,
    GRIPPER_MAX_OPENING,
    HOME_Q,
    ROOT_LINK,
    Robot,
    load_robot,
)
from mrg_pipeline.sim.robot_description import ARM_JOINT_NAMES, FINGER_TRAVEL, LINK_NAMES, PAD_Z
from mrg_pipeline.types import Pose

DT = 1.0 / 500.0


def _scene() -> sapien.Scene:
    scene = sapien.Scene()
    scene.set_timestep(DT)
    return scene


def _step(scene: sapien.Scene, robot: Robot, n: int) -> None:
    for _ in range(n):
        robot.compensate_gravity()
        scene.step()


@pytest.fixture()
def sim() -> tuple[sapien.Scene, Robot]:
    scene = _scene()
    return scene, load_robot(scene, Pose())


def test_loads_with_the_named_joints_and_links(sim: tuple[sapien.Scene, Robot]) -> None:
    _, robot = sim
    assert robot.joint_names[:6] == ARM_JOINT_NAMES
    assert set(robot.link_poses()) == set(LINK_NAMES)
    assert robot.joint_limits.shape == (6, 2) and np.all(robot.joint_limits[:, 0] < robot.joint_limits[:, 1])
    assert np.all(robot.velocity_limits == 1.0)
    np.testing.assert_allclose(robot.qpos(), HOME_Q, atol=1e-6)
    assert robot.HOME_Q == HOME_Q and robot.OPEN == GRIPPER_MAX_OPENING and robot.CLOSED == 0.0
    assert robot.gripper_opening() == pytest.approx(GRIPPER_MAX_OPENING, abs=1e-6)


def test_home_is_above_the_table_in_front_pointing_down(sim: tuple[sapien.Scene, Robot]) -> None:
    _, robot = sim
    tool = robot.tool_pose().matrix()
    assert 0.25 <= tool[2, 3] <= 0.35
    assert tool[0, 3] > 0.15 and abs(tool[1, 3]) < 0.05
    assert tool[:3, 2] @ np.array([0.0, 0.0, -1.0]) > 0.9999


def test_drift_at_home_under_gravity_compensation(sim: tuple[sapien.Scene, Robot]) -> None:
    scene, robot = sim
    start = np.array(robot.tool_pose().p)
    _step(scene, robot, 500)  # 1 s
    drift = np.linalg.norm(np.array(robot.tool_pose().p) - start)
    assert drift < 1e-3, drift
    # No self-contact pushes at rest (PhysX may report speculative pairs with zero impulse).
    for contact in scene.get_contacts():
        for point in contact.points:
            assert np.linalg.norm(point.impulse) == 0.0, [b.entity.name for b in contact.bodies]
            assert point.separation > 1e-3


def test_gripper_reaches_targets_within_limits(sim: tuple[sapien.Scene, Robot]) -> None:
    scene, robot = sim
    for target, expected in ((0.05, 0.05), (0.0, 0.0), (0.2, GRIPPER_MAX_OPENING), (0.03, 0.03), (-1.0, 0.0)):
        robot.set_gripper_target(target)
        _step(scene, robot, 200)
        assert robot.gripper_opening() == pytest.approx(expected, abs=1e-3), target
        fingers = robot.finger_qpos()
        assert np.all(fingers >= -1e-4) and np.all(fingers <= FINGER_TRAVEL + 1e-4)


def test_tool_frame_is_between_the_closed_pads(sim: tuple[sapien.Scene, Robot]) -> None:
    scene, robot = sim
    robot.set_gripper_target(0.0)
    _step(scene, robot, 200)
    tool = np.append(robot.tool_pose().p, 1.0)
    for name, side in zip(FINGER_LINKS, (1.0, -1.0)):
        link = robot.articulation.find_link_by_name(name)
        pad = link.collision_shapes[0]  # the pad box, first shape of each finger
        half = np.asarray(pad.half_size)
        world_pad = link.get_entity_pose() * pad.get_local_pose()
        local = np.linalg.inv(world_pad.to_transformation_matrix()) @ tool
        assert abs(local[0]) < half[0] and abs(local[2]) < half[2], name
        # The pad's inner face (−side·half_y in pad coordinates) passes through the tool frame.
        assert local[1] == pytest.approx(-side * half[1], abs=1e-3), name
        assert physical_friction(link) == pytest.approx(FINGER_MATERIAL[:2])  # rubber pads
    assert PAD_Z[0] < 0.13 < PAD_Z[1]


def physical_friction(link: sapien.physx.PhysxArticulationLinkComponent) -> tuple[float, float]:
    mat = link.collision_shapes[0].get_physical_material()
    return (mat.static_friction, mat.dynamic_friction)


def test_frames_follow_the_base_pose() -> None:
    scene = _scene()
    c, s = math.cos(0.15), math.sin(0.15)
    base = Pose((-0.4, 0.1, 0.0), (c, 0.0, 0.0, s))  # yaw 0.3 rad
    robot = load_robot(scene, base)
    poses = robot.link_poses()
    np.testing.assert_allclose(poses["base_link"].p, base.p, atol=1e-6)
    ref = load_robot(_scene(), Pose())
    expected = base.matrix() @ ref.tool_pose().matrix()
    np.testing.assert_allclose(robot.tool_pose().matrix(), expected, atol=1e-5)
    parents = robot.link_parents()
    assert ROOT_LINK not in parents and set(parents) == set(LINK_NAMES) - {ROOT_LINK}
    assert parents["tool_frame"] == "end_effector_link"
    assert parents["left_finger_link"] == parents["right_finger_link"] == "gripper_base_link"
    for name in LINK_NAMES:  # every chain ends at the root
        seen = 0
        while name != ROOT_LINK:
            name, seen = parents[name], seen + 1
            assert seen < 20


def test_set_qpos_and_targets(sim: tuple[sapien.Scene, Robot]) -> None:
    scene, robot = sim
    q = np.array(HOME_Q) + 0.1
    robot.set_qpos(q, 0.02)
    np.testing.assert_allclose(robot.qpos(), q, atol=1e-6)
    assert robot.gripper_opening() == pytest.approx(0.02, abs=1e-6)
    _step(scene, robot, 100)
    np.testing.assert_allclose(robot.qpos(), q, atol=1e-3)
    robot.set_arm_target(HOME_Q)
    _step(scene, robot, 500)
    np.testing.assert_allclose(robot.qpos(), HOME_Q, atol=1e-3)
    assert np.all(np.abs(robot.qvel()) < 0.05)
    names, pos, vel = robot.joint_state()
    assert len(names) == len(pos) == len(vel) == 8
    with pytest.raises(ValueError):
        robot.set_arm_target(np.full(6, 3.0))
    with pytest.raises(ValueError):
        robot.set_qpos(np.zeros(5), 0.0)
