"""The project's own description of the Kinova Gen3 Lite (KR7108) with a parallel-jaw gripper.

Source of every number marked *published*: Kinova's published kinematic and inertial data for
the Gen3 Lite and its 2-finger gripper, as collected in ``GEN3_LITE_FACTS.md`` (the shared
folder) and copied into ``robot/README.md``. Everything else (geometry, colours, the gripper's
prismatic model, the simulation velocity limit, the inertia of parts whose inertia is not
published) is a choice of this module and is documented where it is made.

Maths
-----
* A joint origin ``(xyz, rpy)`` is the URDF transform parent ← joint frame,
  ``T = [R, xyz; 0, 1]`` with ``R = Rz(yaw) · Ry(pitch) · Rx(roll)``; every joint axis is the
  child frame's ``+z`` (arm) or ``±y`` of the gripper base (fingers).
* Inertia of a solid box of mass ``m`` and sides ``a, b, c`` about its centre:
  ``diag(m(b²+c²), m(a²+c²), m(a²+b²)) / 12``; of a solid cylinder of radius ``r`` and length
  ``h`` (axis z): ``diag(m(3r²+h²)/12, m(3r²+h²)/12, m r²/2)``. A composite of uniform-density
  parts sums the part inertias rotated into the link frame (``R I Rᵀ``) and moved to the
  composite centre of mass with the parallel-axis term ``m (|d|² E − d dᵀ)``.

Running ``python -m mrg_pipeline.sim.robot_description`` (re)writes ``robot/gen3_lite.urdf``.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: The committed URDF written by :func:`write_urdf`.
URDF_PATH: Path = Path(__file__).resolve().parents[2] / "robot" / "gen3_lite.urdf"

ROBOT_NAME = "gen3_lite"

# --------------------------------------------------------------------------------------------
# Published facts (Kinova Gen3 Lite, GEN3_LITE_FACTS.md)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class JointFact:
    """One arm joint as published: parent/child link, origin, limits (rad) and effort (N·m)."""

    name: str
    fact_name: str  # the published name (J0..J5)
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    lower: float
    upper: float
    effort: float


@dataclass(frozen=True)
class Inertial:
    """Mass (kg), centre of mass in the link frame (m), inertia about the CoM (kg·m²)."""

    mass: float
    com: tuple[float, float, float]
    ixx: float
    iyy: float
    izz: float
    ixy: float = 0.0
    ixz: float = 0.0
    iyz: float = 0.0

    def tensor(self) -> np.ndarray:
        """The symmetric 3×3 inertia tensor."""
        return np.array(
            [
                [self.ixx, self.ixy, self.ixz],
                [self.ixy, self.iyy, self.iyz],
                [self.ixz, self.iyz, self.izz],
            ]
        )


#: Published arm joints (facts J0..J5 → joint_1..joint_6); axis = child +z.
ARM_JOINT_FACTS: tuple[JointFact, ...] = (
    JointFact("joint_1", "J0", "base_link", "shoulder_link", (0.0, 0.0, 0.12825), (0.0, 0.0, 0.0), -2.76, 2.76, 10.0),
    JointFact("joint_2", "J1", "shoulder_link", "arm_link", (0.0, -0.03, 0.115), (1.5708, 0.0, 0.0), -2.76, 2.76, 14.0),
    JointFact("joint_3", "J2", "arm_link", "forearm_link", (0.0, 0.28, 0.0), (-3.1416, 0.0, 0.0), -2.76, 2.76, 10.0),
    JointFact("joint_4", "J3", "forearm_link", "lower_wrist_link", (0.0, -0.14, 0.02), (1.5708, 0.0, 0.0), -2.67, 2.67, 7.0),
    JointFact("joint_5", "J4", "lower_wrist_link", "upper_wrist_link", (0.0285, 0.0, 0.105), (0.0, 1.5708, 0.0), -2.67, 2.67, 7.0),
    JointFact("joint_6", "J5", "upper_wrist_link", "end_effector_link", (-0.105, 0.0, 0.0285), (0.0, -1.5708, 0.0), -2.67, 2.67, 7.0),
)

#: Vendor default joint speed limit (rad/s), published; conservative.
VENDOR_DEFAULT_VELOCITY = 0.35
#: Rated maximum joint speed commonly quoted for the hardware (rad/s).
RATED_MAX_VELOCITY = 1.6

#: Published inertials of the arm links (inertia about the CoM, link axes).
ARM_LINK_INERTIALS: dict[str, Inertial] = {
    "base_link": Inertial(1.14608471, (0.00244324, 0.00015573, 0.08616742), 0.00335854, 0.003311, 0.00077158, 3.9e-7, 0.00010989, 1.91e-6),
    "shoulder_link": Inertial(0.95974404, (2.477e-5, 0.02213531, 0.09937686), 0.00165947, 0.00140355, 0.00089493, 2e-8, 3.6e-7, 0.00034927),
    "arm_link": Inertial(1.17756164, (0.02998299, 0.21154808, 0.0453031), 0.01149277, 0.00102851, 0.01133492, 1e-6, 1.6e-7, 0.00140765),
    "forearm_link": Inertial(0.59767669, (0.0301559, 0.09502206, 0.0073555), 0.00163256, 0.00029798, 0.00169091, 7.11e-6, 1.54e-6, 9.587e-5),
    "lower_wrist_link": Inertial(0.52693412, (0.00575149, 0.01000443, 0.08719207), 0.00069098, 0.00078519, 0.00034115, 2.4e-7, 0.00016483, 7.4e-7),
    "upper_wrist_link": Inertial(0.58097325, (0.08056517, 0.00980409, 0.01872799), 0.00021268, 0.00106371, 0.00108465, 5.21e-6, 2.91e-6, 1.1e-7),
}

#: Tool frame (published): 0.130 m along end_effector_link +z, rotated +π/2 about z.
TOOL_OFFSET_Z = 0.130
TOOL_YAW = math.pi / 2

#: Published gripper masses (kg) and the gripper base CoM (m, gripper base frame).
GRIPPER_BASE_MASS = 0.1395
GRIPPER_BASE_COM: tuple[float, float, float] = (4.03e-6, 1.08e-5, 0.041397)
FINGER_PROXIMAL_MASS = 0.018385
FINGER_DISTAL_MASS = 0.010748
#: Published: the proximal finger joints sit 0.070003 m above the gripper base.
FINGER_JOINT_Z = 0.070003

# --------------------------------------------------------------------------------------------
# Choices of this description
# --------------------------------------------------------------------------------------------

#: Simulation joint speed limit (rad/s): between the vendor default (0.35) and the rated
#: maximum (~1.6), so that episodes are not needlessly slow and stay well inside the hardware.
ARM_VELOCITY_LIMIT = 1.0

#: Parallel-jaw model: each finger slides 0 … FINGER_TRAVEL along the gripper base's ±y axis;
#: at 0 the two pads touch (opening 0), fully open they are 2·FINGER_TRAVEL apart (the real
#: fingertips open to a little under 0.1 m).
FINGER_TRAVEL = 0.048
#: Finger joint force limit (N) and speed limit (m/s), chosen (DESIGN §4: 20 N held a spoon).
FINGER_EFFORT = 20.0
FINGER_VELOCITY = 0.1
#: Each finger's mass: proximal + distal phalanx (published).
FINGER_MASS = FINGER_PROXIMAL_MASS + FINGER_DISTAL_MASS

#: No inertial is published for end_effector_link (the J5 output flange); a nominal thin disc.
END_EFFECTOR_MASS = 0.01
#: tool_frame is a massless frame in the facts; PhysX and MuJoCo want a positive mass.
TOOL_FRAME_MASS = 1e-5

#: Geometry (m). Pads: inner face on the finger's plane y=0, spanning these heights above the
#: gripper base (the tool frame, 0.130, is inside; fingertips at 0.140).
PAD_Z = (0.105, 0.140)
PAD_THICKNESS = 0.006
FINGER_WIDTH = 0.020  # along the gripper base x
STALK_THICKNESS = 0.008

GREY = (0.62, 0.63, 0.65, 1.0)
DARK = (0.12, 0.12, 0.13, 1.0)
RUBBER = (0.05, 0.05, 0.05, 1.0)

HALF_PI = math.pi / 2


@dataclass(frozen=True)
class Shape:
    """A primitive used both as visual and collision geometry of a link.

    ``kind`` is ``box`` (``size`` = sides x, y, z), ``cylinder`` (``size`` = radius, length;
    axis = the shape frame's z) or ``sphere`` (``size`` = radius,). ``xyz``/``rpy`` place the
    shape frame in the link frame.
    """

    kind: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = GREY
    collision: bool = True

    def volume(self) -> float:
        """The shape's volume (m³)."""
        if self.kind == "box":
            return float(np.prod(self.size))
        if self.kind == "cylinder":
            r, h = self.size
            return math.pi * r * r * h
        if self.kind == "sphere":
            return 4.0 / 3.0 * math.pi * self.size[0] ** 3
        raise ValueError(f"unknown shape kind {self.kind!r}")

    def inertia_about_centre(self, mass: float) -> np.ndarray:
        """Inertia (kg·m², shape axes) of a uniform solid of this shape about its centre."""
        if self.kind == "box":
            a, b, c = self.size
            return mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
        if self.kind == "cylinder":
            r, h = self.size
            t = mass * (3 * r * r + h * h) / 12.0
            return np.diag([t, t, mass * r * r / 2.0])
        if self.kind == "sphere":
            return np.eye(3) * 0.4 * mass * self.size[0] ** 2
        raise ValueError(f"unknown shape kind {self.kind!r}")


@dataclass(frozen=True)
class LinkSpec:
    """A link: its name, inertial and shapes."""

    name: str
    inertial: Inertial
    shapes: tuple[Shape, ...]


@dataclass(frozen=True)
class JointSpec:
    """A URDF joint (``revolute``, ``prismatic`` or ``fixed``)."""

    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 0.0
    velocity: float = 0.0


def rpy_matrix(rpy: tuple[float, float, float]) -> np.ndarray:
    """``R = Rz(yaw) · Ry(pitch) · Rx(roll)`` (the URDF convention)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def composite_inertial(shapes: tuple[Shape, ...], mass: float, com: tuple[float, float, float] | None = None) -> Inertial:
    """The inertial of ``shapes`` filled with uniform density and total ``mass``.

    The centre of mass is the volume-weighted centroid unless ``com`` is given (published); the
    inertia is taken about that point (parallel-axis theorem, see the module docstring).
    """
    vols = np.array([s.volume() for s in shapes])
    masses = mass * vols / vols.sum()
    centres = np.array([s.xyz for s in shapes], dtype=float)
    c = np.asarray(com, dtype=float) if com is not None else (masses[:, None] * centres).sum(0) / mass
    inertia = np.zeros((3, 3))
    for s, m, p in zip(shapes, masses, centres):
        rot = rpy_matrix(s.rpy)
        d = p - c
        inertia += rot @ s.inertia_about_centre(m) @ rot.T + m * (d @ d * np.eye(3) - np.outer(d, d))
    r6 = lambda v: float(f"{v:.6e}")  # noqa: E731  (stable text in the URDF)
    return Inertial(
        mass,
        (r6(c[0]), r6(c[1]), r6(c[2])),
        r6(inertia[0, 0]),
        r6(inertia[1, 1]),
        r6(inertia[2, 2]),
        r6(inertia[0, 1]),
        r6(inertia[0, 2]),
        r6(inertia[1, 2]),
    )


# --- geometry per link (link frames as in the facts) ----------------------------------------
# Cylinders "along y" use rpy (π/2, 0, 0); "along x" use (0, π/2, 0).
_ALONG_Y = (HALF_PI, 0.0, 0.0)
_ALONG_X = (0.0, HALF_PI, 0.0)

ARM_SHAPES: dict[str, tuple[Shape, ...]] = {
    # Base: a column from the table to just below the J0 actuator (z 0 … 0.115).
    "base_link": (
        Shape("cylinder", (0.05, 0.115), (0.0, 0.0, 0.0575), rgba=GREY),
        Shape("cylinder", (0.055, 0.01), (0.0, 0.0, 0.005), rgba=DARK),
    ),
    # Shoulder: J0 actuator column (z −0.012 … 0.115) and the J1 housing (axis y).
    "shoulder_link": (
        Shape("cylinder", (0.045, 0.127), (0.0, 0.0, 0.0515), rgba=DARK),
        Shape("cylinder", (0.045, 0.05), (0.0, 0.02, 0.115), _ALONG_Y, rgba=GREY),
    ),
    # Arm: J1 housing (axis z), the 0.28 m tube along +y, the J2 housing (axis z).
    "arm_link": (
        Shape("cylinder", (0.045, 0.05), (0.0, 0.0, 0.0), rgba=GREY),
        Shape("cylinder", (0.04, 0.28), (0.0, 0.14, 0.0), _ALONG_Y, rgba=GREY),
        Shape("cylinder", (0.045, 0.05), (0.0, 0.28, 0.0), rgba=DARK),
    ),
    # Forearm: tube from J2 towards J3 (along −y, offset 0.02 in z like J3).
    "forearm_link": (
        Shape("cylinder", (0.04, 0.10), (0.0, -0.07, 0.02), _ALONG_Y, rgba=GREY),
    ),
    # Lower wrist: J3 column (axis z) up to the J4 housing (axis x) at z = 0.105.
    "lower_wrist_link": (
        Shape("cylinder", (0.04, 0.105), (0.0, 0.0, 0.0525), rgba=DARK),
        Shape("cylinder", (0.04, 0.055), (0.0005, 0.0, 0.105), _ALONG_X, rgba=DARK),
    ),
    # Upper wrist: J4 housing (axis z) and the column to J5 (along −x at z = 0.0285).
    "upper_wrist_link": (
        Shape("cylinder", (0.04, 0.05), (0.0, 0.0, 0.035), rgba=GREY),
        Shape("cylinder", (0.04, 0.07), (-0.055, 0.0, 0.0285), _ALONG_X, rgba=GREY),
    ),
    # End effector: the J5 output flange.
    "end_effector_link": (
        Shape("cylinder", (0.04, 0.01), (0.0, 0.0, -0.005), rgba=DARK),
    ),
}

GRIPPER_BASE_SHAPES: tuple[Shape, ...] = (
    Shape("cylinder", (0.04, 0.03), (0.0, 0.0, 0.015), rgba=DARK),  # coupling
    Shape("box", (0.05, 0.13, 0.04), (0.0, 0.0, 0.05), rgba=DARK),  # palm, z 0.03 … 0.07
)


def finger_shapes(side: int) -> tuple[Shape, ...]:
    """The shapes of a finger, ``side`` = +1 (left, +y) or −1 (right, −y), in its link frame.

    The finger frame sits on the palm top (``FINGER_JOINT_Z``); its pad's flat inner face is the
    plane y = 0 of the finger frame, spanning ``PAD_Z`` (heights above the gripper base).
    """
    z0 = FINGER_JOINT_Z
    pad_len = PAD_Z[1] - PAD_Z[0]
    stalk_len = PAD_Z[1] - z0
    return (
        Shape(
            "box",
            (FINGER_WIDTH, PAD_THICKNESS, pad_len),
            (0.0, side * PAD_THICKNESS / 2, (PAD_Z[0] + PAD_Z[1]) / 2 - z0),
            rgba=RUBBER,
        ),
        Shape(
            "box",
            (FINGER_WIDTH, STALK_THICKNESS, stalk_len),
            (0.0, side * (PAD_THICKNESS + STALK_THICKNESS / 2), stalk_len / 2),
            rgba=GREY,
        ),
    )


def links() -> tuple[LinkSpec, ...]:
    """Every link of the description, root first."""
    out = [LinkSpec(n, ARM_LINK_INERTIALS[n], ARM_SHAPES[n]) for n in ARM_LINK_INERTIALS]
    ee = ARM_SHAPES["end_effector_link"]
    out.append(LinkSpec("end_effector_link", composite_inertial(ee, END_EFFECTOR_MASS), ee))
    out.append(
        LinkSpec(
            "gripper_base_link",
            composite_inertial(GRIPPER_BASE_SHAPES, GRIPPER_BASE_MASS, GRIPPER_BASE_COM),
            GRIPPER_BASE_SHAPES,
        )
    )
    for name, side in (("left_finger_link", 1), ("right_finger_link", -1)):
        shapes = finger_shapes(side)
        out.append(LinkSpec(name, composite_inertial(shapes, FINGER_MASS), shapes))
    i = 1e-10
    out.append(LinkSpec("tool_frame", Inertial(TOOL_FRAME_MASS, (0.0, 0.0, 0.0), i, i, i), ()))
    return tuple(out)


def joints() -> tuple[JointSpec, ...]:
    """Every joint of the description, in chain order."""
    out = [
        JointSpec(j.name, "revolute", j.parent, j.child, j.xyz, j.rpy, (0.0, 0.0, 1.0), j.lower, j.upper, j.effort, ARM_VELOCITY_LIMIT)
        for j in ARM_JOINT_FACTS
    ]
    out.append(JointSpec("gripper_base_joint", "fixed", "end_effector_link", "gripper_base_link", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    for name, child, side in (("left_finger_joint", "left_finger_link", 1.0), ("right_finger_joint", "right_finger_link", -1.0)):
        out.append(
            JointSpec(
                name, "prismatic", "gripper_base_link", child, (0.0, 0.0, FINGER_JOINT_Z), (0.0, 0.0, 0.0),
                (0.0, side, 0.0), 0.0, FINGER_TRAVEL, FINGER_EFFORT, FINGER_VELOCITY,
            )
        )
    out.append(JointSpec("tool_frame_joint", "fixed", "end_effector_link", "tool_frame", (0.0, 0.0, TOOL_OFFSET_Z), (0.0, 0.0, TOOL_YAW)))
    return tuple(out)


ARM_JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in ARM_JOINT_FACTS)
FINGER_JOINT_NAMES: tuple[str, ...] = ("left_finger_joint", "right_finger_joint")
LINK_NAMES: tuple[str, ...] = tuple(link.name for link in links())

#: Options for MuJoCo's URDF importer (ignored by other URDF readers): keep fixed links as
#: bodies (so tool_frame exists) and do not fuse them into their parents.
MUJOCO_COMPILER = {"fusestatic": "false", "discardvisual": "true", "strippath": "false"}

# --------------------------------------------------------------------------------------------
# URDF text
# --------------------------------------------------------------------------------------------


def _f(v: float) -> str:
    """A float as its shortest round-tripping decimal (stable, exact)."""
    v = float(v)
    return "0" if v == 0.0 else repr(v)


def _v(vals: tuple[float, ...]) -> str:
    return " ".join(_f(x) for x in vals)


def _origin(xyz: tuple[float, float, float], rpy: tuple[float, float, float]) -> str:
    return f'<origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>'


def _geometry(s: Shape) -> str:
    if s.kind == "box":
        return f'<box size="{_v(s.size)}"/>'
    if s.kind == "cylinder":
        return f'<cylinder radius="{_f(s.size[0])}" length="{_f(s.size[1])}"/>'
    if s.kind == "sphere":
        return f'<sphere radius="{_f(s.size[0])}"/>'
    raise ValueError(f"unknown shape kind {s.kind!r}")


def _link_xml(link: LinkSpec) -> list[str]:
    i = link.inertial
    lines = [
        f'  <link name="{link.name}">',
        "    <inertial>",
        f"      {_origin(i.com, (0.0, 0.0, 0.0))}",
        f'      <mass value="{_f(i.mass)}"/>',
        f'      <inertia ixx="{_f(i.ixx)}" ixy="{_f(i.ixy)}" ixz="{_f(i.ixz)}" iyy="{_f(i.iyy)}" iyz="{_f(i.iyz)}" izz="{_f(i.izz)}"/>',
        "    </inertial>",
    ]
    for k, s in enumerate(link.shapes):
        lines += [
            f'    <visual name="{link.name}_visual_{k}">',
            f"      {_origin(s.xyz, s.rpy)}",
            f"      <geometry>{_geometry(s)}</geometry>",
            f'      <material name="{link.name}_mat_{k}"><color rgba="{_v(s.rgba)}"/></material>',
            "    </visual>",
        ]
    for k, s in enumerate(link.shapes):
        if s.collision:
            lines += [
                f'    <collision name="{link.name}_collision_{k}">',
                f"      {_origin(s.xyz, s.rpy)}",
                f"      <geometry>{_geometry(s)}</geometry>",
                "    </collision>",
            ]
    lines.append("  </link>")
    return lines


def _joint_xml(j: JointSpec) -> list[str]:
    lines = [
        f'  <joint name="{j.name}" type="{j.kind}">',
        f'    <parent link="{j.parent}"/>',
        f'    <child link="{j.child}"/>',
        f"    {_origin(j.xyz, j.rpy)}",
    ]
    if j.kind != "fixed":
        lines += [
            f'    <axis xyz="{_v(j.axis)}"/>',
            f'    <limit lower="{_f(j.lower)}" upper="{_f(j.upper)}" effort="{_f(j.effort)}" velocity="{_f(j.velocity)}"/>',
        ]
    lines.append("  </joint>")
    return lines


def build_urdf() -> str:
    """The URDF text of the robot (deterministic; equal to the committed file)."""
    compiler = " ".join(f'{k}="{v}"' for k, v in MUJOCO_COMPILER.items())
    lines = [
        '<?xml version="1.0"?>',
        "<!-- Kinova Gen3 Lite with a parallel-jaw gripper: the mrg-pipeline's own description.",
        "     Generated by `python -m mrg_pipeline.sim.robot_description`; do not edit by hand.",
        "     Kinematics and inertials: Kinova's published Gen3 Lite data (see robot/README.md). -->",
        f'<robot name="{ROBOT_NAME}">',
        "  <!-- Read by MuJoCo's URDF importer only. -->",
        f"  <mujoco><compiler {compiler}/></mujoco>",
    ]
    for link in links():
        lines += _link_xml(link)
    for j in joints():
        lines += _joint_xml(j)
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def write_urdf(path: Path = URDF_PATH) -> Path:
    """Write :func:`build_urdf` to ``path`` (default: the committed ``robot/gen3_lite.urdf``)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(build_urdf(), encoding="utf-8")
    return path


def main(argv: list[str] | None = None) -> int:
    """Entry point: (re)write the committed URDF and print its path."""
    del argv
    print(write_urdf())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
