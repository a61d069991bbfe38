"""SAPIEN and MuJoCo read the same URDF into the same forward kinematics (and mink can use it).

Precision: PhysX stores joint frames and link poses in float32, so the articulation's own tool
pose differs from a double-precision FK by up to ~1e-6 rad (measured 4e-7 m, 1.1e-6 rad over
these 100 samples): not enough for the 1e-6 bound. The 1e-6 check therefore uses SAPIEN's
bundled pinocchio model (``sapien.pysapien_pinocchio.PinocchioModel``) built from the same URDF
text, which computes in double precision (only its returned ``sapien.Pose`` is float32, ≈1e-7).
(``articulation.create_pinocchio_model()`` is no better: it is built from the float32 joint
frames of the articulation.) The PhysX poses of every link are checked too, at a float32 bound.
"""

from __future__ import annotations

import mink
import mujoco
import numpy as np
import pytest
import sapien
from sapien.pysapien_pinocchio import PinocchioModel

from mrg_pipeline.motion.model import (
    ARM_JOINTS,
    FINGER_JOINTS,
    TOOL_SITE,
    arm_joint_map,
    dof_indices,
    load_mujoco_model,
    qpos_indices,
)
from mrg_pipeline.sim.robot_description import URDF_PATH, build_urdf
from mrg_pipeline.sim.robot import HOME_Q

N_SAMPLES = 100
SEED = 20240611


def _angle(ra: np.ndarray, rb: np.ndarray) -> float:
    """Rotation angle of ``raᵀ rb`` (accurate for small angles)."""
    m = ra.T @ rb
    w = 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])
    return float(np.arctan2(np.linalg.norm(w), (np.trace(m) - 1.0) / 2.0))


def _matrix(pose: sapien.Pose) -> np.ndarray:
    return pose.to_transformation_matrix().astype(np.float64)


@pytest.fixture(scope="module")
def setup():
    scene = sapien.Scene()
    loader = scene.create_urdf_loader()
    loader.fix_root_link = True
    art = loader.load(str(URDF_PATH))
    names = tuple(j.name for j in art.get_active_joints())
    model = load_mujoco_model()
    rng = np.random.default_rng(SEED)
    limits = np.asarray(art.get_qlimits(), dtype=float)
    samples = rng.uniform(limits[:, 0], limits[:, 1], size=(N_SAMPLES, len(names)))
    return art, names, model, samples, scene  # the scene must outlive the articulation


def _mujoco_fk(model: mujoco.MjModel, data: mujoco.MjData, idx: np.ndarray, q: np.ndarray) -> None:
    data.qpos[:] = 0.0
    data.qpos[idx] = q
    mujoco.mj_kinematics(model, data)


def test_tool_frame_agrees_to_1e6(setup) -> None:
    art, names, model, samples, _ = setup
    pin = PinocchioModel(build_urdf(), np.array([0.0, 0.0, -9.81]))
    pin.set_joint_order(list(names))
    pin.set_link_order(["tool_frame"])
    data = mujoco.MjData(model)
    idx = qpos_indices(model, names)
    site = model.site(TOOL_SITE).id
    worst_p = worst_r = 0.0
    for q in samples:
        _mujoco_fk(model, data, idx, q)
        pin.compute_forward_kinematics(q)
        t = _matrix(pin.get_link_pose(0))
        worst_p = max(worst_p, float(np.linalg.norm(t[:3, 3] - data.site_xpos[site])))
        worst_r = max(worst_r, _angle(t[:3, :3], data.site_xmat[site].reshape(3, 3)))
    assert worst_p <= 1e-6, worst_p
    assert worst_r <= 1e-6, worst_r


def test_physx_link_poses_agree_at_float32_precision(setup) -> None:
    art, names, model, samples, _ = setup
    data = mujoco.MjData(model)
    idx = qpos_indices(model, names)
    links = art.get_links()
    worst_p = worst_r = 0.0
    for q in samples[:30]:
        _mujoco_fk(model, data, idx, q)
        art.set_qpos(q.astype(np.float32))
        for link in links:
            body = model.body(link.name).id
            t = _matrix(link.get_entity_pose())
            worst_p = max(worst_p, float(np.linalg.norm(t[:3, 3] - data.xpos[body])))
            worst_r = max(worst_r, _angle(t[:3, :3], data.xmat[body].reshape(3, 3)))
    assert worst_p <= 5e-6, worst_p
    assert worst_r <= 5e-6, worst_r


def test_model_has_the_joints_and_tool_site() -> None:
    model = load_mujoco_model()
    assert model.nq == model.nv == 8
    assert arm_joint_map(model) == {n: i for i, n in enumerate(ARM_JOINTS)}
    assert list(qpos_indices(model, FINGER_JOINTS)) == [6, 7]
    assert list(dof_indices(model)) == list(range(6))
    assert model.site(TOOL_SITE).bodyid == model.body("tool_frame").id
    np.testing.assert_allclose(model.jnt_range[:6, 1], [2.76, 2.76, 2.76, 2.67, 2.67, 2.67])
    data = mujoco.MjData(model)
    data.qpos[qpos_indices(model)] = HOME_Q
    mujoco.mj_forward(model, data)
    assert data.ncon == 0  # no self-contact at HOME_Q


def test_mink_frame_task_on_the_tool_site() -> None:
    model = load_mujoco_model()
    config = mink.Configuration(model)
    q_goal = np.zeros(model.nq)
    q_goal[qpos_indices(model)] = HOME_Q
    config.update(q_goal)
    target = config.get_transform_frame_to_world(TOOL_SITE, "site")
    start = q_goal.copy()
    start[qpos_indices(model)] += 0.15
    config.update(start)
    task = mink.FrameTask(TOOL_SITE, "site", position_cost=1.0, orientation_cost=1.0)
    task.set_target(target)
    first = np.linalg.norm(task.compute_error(config))
    for _ in range(60):
        vel = mink.solve_ik(config, [task], 0.05, "daqp", damping=1e-6, limits=[mink.ConfigurationLimit(model)])
        config.integrate_inplace(vel, 0.05)
    assert np.linalg.norm(task.compute_error(config)) < 1e-4 < first
