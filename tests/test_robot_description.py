"""The robot description: the committed URDF is the generated one and carries the published facts."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from mrg_pipeline.sim import robot_description as rd

# The published Gen3 Lite numbers, copied here independently of the module (GEN3_LITE_FACTS.md).
FACT_JOINTS = {
    "joint_1": ("base_link", "shoulder_link", (0, 0, 0.12825), (0, 0, 0), 2.76, 10),
    "joint_2": ("shoulder_link", "arm_link", (0, -0.03, 0.115), (1.5708, 0, 0), 2.76, 14),
    "joint_3": ("arm_link", "forearm_link", (0, 0.28, 0), (-3.1416, 0, 0), 2.76, 10),
    "joint_4": ("forearm_link", "lower_wrist_link", (0, -0.14, 0.02), (1.5708, 0, 0), 2.67, 7),
    "joint_5": ("lower_wrist_link", "upper_wrist_link", (0.0285, 0, 0.105), (0, 1.5708, 0), 2.67, 7),
    "joint_6": ("upper_wrist_link", "end_effector_link", (-0.105, 0, 0.0285), (0, -1.5708, 0), 2.67, 7),
}
FACT_MASSES = {
    "base_link": 1.14608471,
    "shoulder_link": 0.95974404,
    "arm_link": 1.17756164,
    "forearm_link": 0.59767669,
    "lower_wrist_link": 0.52693412,
    "upper_wrist_link": 0.58097325,
    "gripper_base_link": 0.1395,
    "left_finger_link": 0.018385 + 0.010748,
    "right_finger_link": 0.018385 + 0.010748,
}
FACT_COMS = {
    "upper_wrist_link": (0.08056517, 0.00980409, 0.01872799),
    "gripper_base_link": (4.03e-6, 1.08e-5, 0.041397),
}
LINKS = {
    "base_link", "shoulder_link", "arm_link", "forearm_link", "lower_wrist_link", "upper_wrist_link",
    "end_effector_link", "gripper_base_link", "left_finger_link", "right_finger_link", "tool_frame",
}


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split())


@pytest.fixture(scope="module")
def root() -> ET.Element:
    return ET.fromstring(rd.build_urdf())


@pytest.fixture(scope="module")
def joints(root: ET.Element) -> dict[str, ET.Element]:
    return {j.get("name"): j for j in root.findall("joint")}


def test_committed_urdf_is_the_generated_one() -> None:
    assert rd.URDF_PATH.read_text(encoding="utf-8") == rd.build_urdf(), (
        "robot/gen3_lite.urdf is stale: run python -m mrg_pipeline.sim.robot_description"
    )


def test_build_is_deterministic_and_write_urdf_writes_it(tmp_path) -> None:
    out = rd.write_urdf(tmp_path / "r.urdf")
    assert out.read_text(encoding="utf-8") == rd.build_urdf() == rd.build_urdf()


def test_links_are_the_named_ones(root: ET.Element) -> None:
    assert {link.get("name") for link in root.findall("link")} == LINKS
    assert set(rd.LINK_NAMES) == LINKS


def test_arm_joints_match_the_facts(joints: dict[str, ET.Element]) -> None:
    for name, (parent, child, xyz, rpy, lim, effort) in FACT_JOINTS.items():
        j = joints[name]
        assert j.get("type") == "revolute"
        assert j.find("parent").get("link") == parent and j.find("child").get("link") == child
        assert _floats(j.find("origin").get("xyz")) == pytest.approx(xyz, abs=0)
        assert _floats(j.find("origin").get("rpy")) == pytest.approx(rpy, abs=0)
        assert _floats(j.find("axis").get("xyz")) == (0.0, 0.0, 1.0)
        limit = j.find("limit")
        assert float(limit.get("lower")) == -lim and float(limit.get("upper")) == lim
        assert float(limit.get("effort")) == effort
        assert float(limit.get("velocity")) == rd.ARM_VELOCITY_LIMIT
    assert rd.VENDOR_DEFAULT_VELOCITY < rd.ARM_VELOCITY_LIMIT < rd.RATED_MAX_VELOCITY


def test_gripper_and_tool_frame(joints: dict[str, ET.Element]) -> None:
    for name, side in (("left_finger_joint", 1.0), ("right_finger_joint", -1.0)):
        j = joints[name]
        assert j.get("type") == "prismatic"
        assert j.find("parent").get("link") == "gripper_base_link"
        assert _floats(j.find("axis").get("xyz")) == (0.0, side, 0.0)
        limit = j.find("limit")
        assert float(limit.get("lower")) == 0.0 and float(limit.get("upper")) == pytest.approx(0.048)
        assert float(limit.get("effort")) == pytest.approx(20.0)
    g = joints["gripper_base_joint"]
    assert g.get("type") == "fixed" and g.find("parent").get("link") == "end_effector_link"
    assert _floats(g.find("origin").get("xyz")) == (0.0, 0.0, 0.0)
    t = joints["tool_frame_joint"]
    assert t.get("type") == "fixed" and t.find("parent").get("link") == "end_effector_link"
    assert _floats(t.find("origin").get("xyz")) == (0.0, 0.0, 0.13)
    assert _floats(t.find("origin").get("rpy")) == pytest.approx((0.0, 0.0, math.pi / 2), abs=1e-15)
    # Pads span the tool frame's height; fingertips about 0.13–0.14 m from the end effector.
    assert rd.PAD_Z[0] < rd.TOOL_OFFSET_Z < rd.PAD_Z[1] <= 0.145


def test_inertials_match_the_facts_and_are_physical(root: ET.Element) -> None:
    for link in root.findall("link"):
        name = link.get("name")
        inertial = link.find("inertial")
        mass = float(inertial.find("mass").get("value"))
        if name in FACT_MASSES:
            assert mass == pytest.approx(FACT_MASSES[name], rel=1e-12)
        if name in FACT_COMS:
            assert _floats(inertial.find("origin").get("xyz")) == pytest.approx(FACT_COMS[name], abs=0)
        a = inertial.find("inertia")
        tensor = np.array(
            [
                [float(a.get("ixx")), float(a.get("ixy")), float(a.get("ixz"))],
                [float(a.get("ixy")), float(a.get("iyy")), float(a.get("iyz"))],
                [float(a.get("ixz")), float(a.get("iyz")), float(a.get("izz"))],
            ]
        )
        eig = np.linalg.eigvalsh(tensor)
        assert mass > 0 and eig.min() > 0, name
        assert eig[0] + eig[1] >= eig[2] * (1 - 1e-9), name  # triangle inequality
    shoulder = rd.ARM_LINK_INERTIALS["shoulder_link"]
    assert (shoulder.ixx, shoulder.iyy, shoulder.izz, shoulder.iyz) == (0.00165947, 0.00140355, 0.00089493, 0.00034927)


def test_geometry_is_primitive_with_visuals_and_collisions(root: ET.Element) -> None:
    assert root.find(".//mesh") is None
    for link in root.findall("link"):
        if link.get("name") == "tool_frame":
            assert link.find("visual") is None and link.find("collision") is None
            continue
        for tag in ("visual", "collision"):
            elems = link.findall(tag)
            assert elems, (link.get("name"), tag)
            for e in elems:
                kinds = [g.tag for g in e.find("geometry")]
                assert kinds and set(kinds) <= {"box", "cylinder", "sphere"}
        for v in link.findall("visual"):
            assert v.find("material/color") is not None


def test_mujoco_extension_keeps_fixed_links(root: ET.Element) -> None:
    compiler = root.find("mujoco/compiler")
    assert compiler is not None and compiler.get("fusestatic") == "false"
