"""The MuJoCo model of the Gen3 Lite, compiled from the same URDF that SAPIEN loads.

The URDF carries ``<mujoco><compiler fusestatic="false"/></mujoco>`` so MuJoCo's importer keeps
the fixed links (``gripper_base_link``, ``tool_frame``) as bodies welded to their parents. This
module then edits the spec (``mujoco.MjSpec``):

* adds a site ``tool_frame`` at the origin of body ``tool_frame`` (identity pose), the frame
  that planning tasks target (``mink.FrameTask("tool_frame", "site", ...)``);
* excludes contacts between the two fingers (their pads touch when the gripper is closed);
  every other pair is kept. MuJoCo already ignores contacts inside one welded group and
  between a body and its (weld) parent.

Forward kinematics is the URDF's: body ``i`` pose ``T_world,i = T_world,parent · T_origin ·
T_joint(q)``, with ``T_joint`` a rotation about (revolute) or translation along (prismatic)
the joint axis; the test ``tests/test_fk_agreement.py`` checks it against SAPIEN.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from mrg_pipeline.errors import SimulationError
from mrg_pipeline.sim.robot_description import ARM_JOINT_NAMES, FINGER_JOINT_NAMES, URDF_PATH

#: Arm joint names, in chain order (the same names in the URDF, SAPIEN and MuJoCo).
ARM_JOINTS: tuple[str, ...] = ARM_JOINT_NAMES
#: Finger joint names (prismatic, metres).
FINGER_JOINTS: tuple[str, ...] = FINGER_JOINT_NAMES
#: Name of the tool-frame site (and of the body carrying it).
TOOL_SITE = "tool_frame"


def robot_spec(urdf_path: Path | str = URDF_PATH) -> mujoco.MjSpec:
    """The URDF as an editable ``MjSpec`` with the ``tool_frame`` site added.

    Raises :class:`SimulationError` when the file is missing or MuJoCo cannot read it.
    """
    path = Path(urdf_path)
    if not path.is_file():
        raise SimulationError(f"robot description not found: {path} (run python -m mrg_pipeline.sim.robot_description)")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        spec.body(TOOL_SITE).add_site(name=TOOL_SITE)
    except (ValueError, AttributeError) as err:
        raise SimulationError(f"cannot read {path} in MuJoCo: {err}") from err
    return spec


def load_mujoco_model(urdf_path: Path | str = URDF_PATH) -> mujoco.MjModel:
    """Compile the robot URDF into an ``MjModel`` with the ``tool_frame`` site.

    The arm base is welded to the world at the origin (world = robot base frame); callers that
    need the world pose of the base compose it themselves.
    """
    spec = robot_spec(urdf_path)
    try:
        spec.add_exclude(bodyname1="left_finger_link", bodyname2="right_finger_link")
        return spec.compile()
    except (ValueError, AttributeError) as err:
        raise SimulationError(f"cannot compile {urdf_path} in MuJoCo: {err}") from err


def qpos_indices(model: mujoco.MjModel, names: tuple[str, ...] = ARM_JOINTS) -> np.ndarray:
    """Indices into ``MjData.qpos`` of the named (one-DOF) joints, in the given order."""
    return np.array([int(model.jnt_qposadr[model.joint(n).id]) for n in names], dtype=int)


def dof_indices(model: mujoco.MjModel, names: tuple[str, ...] = ARM_JOINTS) -> np.ndarray:
    """Indices into ``MjData.qvel`` (and the Jacobian columns) of the named joints."""
    return np.array([int(model.jnt_dofadr[model.joint(n).id]) for n in names], dtype=int)


def arm_joint_map(model: mujoco.MjModel) -> dict[str, int]:
    """Arm joint name → its ``qpos`` index."""
    return dict(zip(ARM_JOINTS, (int(i) for i in qpos_indices(model, ARM_JOINTS))))
