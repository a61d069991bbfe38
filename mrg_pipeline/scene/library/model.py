"""The data model of one generated object instance: parts, collisions, interior, physics.

Object frame: origin at the centre of the footprint (the centre of the xy bounding box of all
visual vertices) on the support plane, z up; the object rests on z = 0 in its natural pose
(tools lying flat with their handles near-horizontal along x, containers upright).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

import numpy as np

from mrg_pipeline.scene.library import mesh as meshlib
from mrg_pipeline.types import AFFORDANCES, Pose

#: Affordance labels a part may carry (every label but background).
PART_AFFORDANCES: tuple[str, ...] = tuple(a for a in AFFORDANCES if a != "background")

KINDS: tuple[str, ...] = ("tool", "food")


def _frozen_array(a: Any, dtype: type, cols: int) -> np.ndarray:
    arr = np.array(a, dtype=dtype).reshape(-1, cols)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class Part:
    """One visual, labelled part of an object (a separate render shape in SAPIEN).

    ``vertices`` float32 (N, 3) in the object frame, ``triangles`` uint32 (M, 3) wound
    outwards; ``affordance`` is one of :data:`PART_AFFORDANCES`.
    """

    name: str
    affordance: str
    vertices: np.ndarray
    triangles: np.ndarray
    color_rgba: tuple[float, float, float, float]
    roughness: float = 0.6
    metallic: float = 0.0

    def __post_init__(self) -> None:
        if self.affordance not in PART_AFFORDANCES:
            raise ValueError(f"part {self.name!r}: affordance {self.affordance!r} not in {PART_AFFORDANCES}")
        object.__setattr__(self, "vertices", _frozen_array(self.vertices, np.float32, 3))
        object.__setattr__(self, "triangles", _frozen_array(self.triangles, np.uint32, 3))
        if len(self.triangles) and int(self.triangles.max()) >= len(self.vertices):
            raise ValueError(f"part {self.name!r}: triangle index out of range")
        object.__setattr__(self, "color_rgba", tuple(float(c) for c in self.color_rgba))

    @property
    def mesh(self) -> meshlib.Mesh:
        return (self.vertices, self.triangles)


COLLISION_KINDS: tuple[str, ...] = ("box", "sphere", "capsule", "convex")


@dataclass(frozen=True, eq=False)
class Collision:
    """One convex collision shape of the object's compound, in the object frame.

    * ``box``: ``half_size`` (hx, hy, hz) about ``pose``;
    * ``sphere``: ``radius``;
    * ``capsule``: ``radius`` and ``half_length`` along the local x axis (SAPIEN/PhysX);
    * ``convex``: the convex hull of ``points`` (K, 3), given in the object frame
      (``pose`` is then normally the identity).

    ``density`` (kg/m³) weights the shape when the simulator computes centre of mass and
    inertia; the total mass is then set to :attr:`PhysicalParams.mass`.
    """

    kind: str
    pose: Pose = Pose()
    half_size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    half_length: float = 0.0
    points: np.ndarray | None = None
    density: float = 1000.0

    def __post_init__(self) -> None:
        if self.kind not in COLLISION_KINDS:
            raise ValueError(f"collision kind {self.kind!r} not in {COLLISION_KINDS}")
        if self.kind == "convex":
            if self.points is None or len(self.points) < 4:
                raise ValueError("a convex collision needs at least 4 points")
            object.__setattr__(self, "points", _frozen_array(self.points, np.float32, 3))

    @staticmethod
    def box(center: Sequence[float], half_size: Sequence[float], density: float,
            q: Sequence[float] = (1.0, 0.0, 0.0, 0.0)) -> "Collision":
        return Collision("box", Pose(tuple(map(float, center)), tuple(map(float, q))),  # type: ignore[arg-type]
                         half_size=tuple(float(h) for h in half_size), density=density)  # type: ignore[arg-type]

    @staticmethod
    def convex(points: np.ndarray, density: float) -> "Collision":
        return Collision("convex", points=np.asarray(points, dtype=np.float32), density=density)

    def translated(self, d: Sequence[float]) -> "Collision":
        """The same shape moved by ``d`` in the object frame."""
        p = tuple(float(a + b) for a, b in zip(self.pose.p, d))
        pts = None if self.points is None else self.points + np.asarray(d, dtype=np.float32)
        if self.kind == "convex":
            return replace(self, points=pts)
        return replace(self, pose=Pose(p, self.pose.q))  # type: ignore[arg-type]

    def world_points(self) -> np.ndarray:
        """Sample points of the shape's extremes in the object frame (for bounds checks)."""
        if self.kind == "convex":
            assert self.points is not None
            return np.asarray(self.points, dtype=np.float64)
        m = self.pose.matrix()
        if self.kind == "box":
            c = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * np.asarray(self.half_size)
        elif self.kind == "sphere":
            c = np.vstack([np.eye(3), -np.eye(3)]) * self.radius
        else:
            r, h = self.radius, self.half_length
            c = np.array([[h + r, 0, 0], [-h - r, 0, 0], [h, r, 0], [h, -r, 0], [h, 0, r], [h, 0, -r],
                          [-h, r, 0], [-h, -r, 0], [-h, 0, r], [-h, 0, -r]])
        return c @ m[:3, :3].T + m[:3, 3]


@dataclass(frozen=True)
class Interior:
    """The inner volume of a container (or of a scooping head) in the object frame.

    * ``revolved``: a solid of revolution about the vertical axis through ``center`` (x, y):
      at height z ∈ [z[0], z[-1]] its section is the ellipse
      ((x − cx)/sx)² + ((y − cy)/sy)² ≤ r(z)², r piecewise linear through (z_k, radius_k),
      (sx, sy) = ``axis_scale``. Volume = sx·sy·Σ_k π h_k (r_k² + r_k r_{k+1} + r_{k+1}²) / 3.
    * ``box``: |x − cx| ≤ half_x, |y − cy| ≤ half_y, z ∈ [z[0], z[-1]]; volume 4·hx·hy·h.
    """

    kind: str
    z: tuple[float, ...]
    radius: tuple[float, ...] = ()
    half_x: float = 0.0
    half_y: float = 0.0
    center: tuple[float, float] = (0.0, 0.0)
    axis_scale: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        if self.kind not in ("revolved", "box"):
            raise ValueError(f"interior kind {self.kind!r} must be 'revolved' or 'box'")
        if len(self.z) < 2 or any(b <= a for a, b in zip(self.z[:-1], self.z[1:])):
            raise ValueError("interior heights must be increasing (at least two)")
        if self.kind == "revolved" and len(self.radius) != len(self.z):
            raise ValueError("a revolved interior needs one radius per height")

    @staticmethod
    def cylinder(radius: float, z_bottom: float, z_top: float, center: Sequence[float] = (0, 0)) -> "Interior":
        return Interior("revolved", (float(z_bottom), float(z_top)), (float(radius), float(radius)),
                        center=(float(center[0]), float(center[1])))

    @staticmethod
    def frustum(r_bottom: float, r_top: float, z_bottom: float, z_top: float,
                center: Sequence[float] = (0, 0)) -> "Interior":
        return Interior("revolved", (float(z_bottom), float(z_top)), (float(r_bottom), float(r_top)),
                        center=(float(center[0]), float(center[1])))

    @staticmethod
    def box(half_x: float, half_y: float, z_bottom: float, z_top: float,
            center: Sequence[float] = (0, 0)) -> "Interior":
        return Interior("box", (float(z_bottom), float(z_top)), half_x=float(half_x), half_y=float(half_y),
                        center=(float(center[0]), float(center[1])))

    @property
    def z_bottom(self) -> float:
        return self.z[0]

    @property
    def z_top(self) -> float:
        return self.z[-1]

    @property
    def opening_radius(self) -> float:
        """Radius of the opening (the rim's inner radius; a box's inscribed half-width)."""
        if self.kind == "box":
            return min(self.half_x, self.half_y)
        return self.radius[-1] * min(self.axis_scale)

    @property
    def volume(self) -> float:
        if self.kind == "box":
            return 4.0 * self.half_x * self.half_y * (self.z_top - self.z_bottom)
        z, r = np.asarray(self.z), np.asarray(self.radius)
        h = np.diff(z)
        v = np.pi * h * (r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2) / 3.0
        return float(v.sum() * self.axis_scale[0] * self.axis_scale[1])

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Boolean (N,) mask of the object-frame points (N, 3) inside the interior."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        dx, dy, z = p[:, 0] - self.center[0], p[:, 1] - self.center[1], p[:, 2]
        inz = (z >= self.z_bottom) & (z <= self.z_top)
        if self.kind == "box":
            return inz & (np.abs(dx) <= self.half_x) & (np.abs(dy) <= self.half_y)
        r = np.interp(z, self.z, self.radius)
        rho2 = (dx / self.axis_scale[0]) ** 2 + (dy / self.axis_scale[1]) ** 2
        return inz & (rho2 <= r ** 2)

    def translated(self, d: Sequence[float]) -> "Interior":
        return replace(self, z=tuple(v + float(d[2]) for v in self.z),
                       center=(self.center[0] + float(d[0]), self.center[1] + float(d[1])))


@dataclass(frozen=True)
class PhysicalParams:
    """Rigid-body parameters: mass (kg), Coulomb friction coefficients, restitution."""

    mass: float
    static_friction: float
    dynamic_friction: float
    restitution: float = 0.05

    def __post_init__(self) -> None:
        if not (self.mass > 0):
            raise ValueError("mass must be positive")
        if self.dynamic_friction > self.static_friction:
            raise ValueError("dynamic friction must not exceed static friction")


@dataclass(frozen=True, eq=False)
class ObjectModel:
    """A complete object instance, ready to be built in the simulator.

    ``height`` is the top of the visual mesh above the support plane; ``footprint_radius`` the
    radius about the origin of the circle that circumscribes the xy projection of the object;
    ``opening_radius`` the container's opening (0 for non-containers).
    """

    category: str
    params: Mapping[str, Any]
    parts: tuple[Part, ...]
    collisions: tuple[Collision, ...]
    physical: PhysicalParams
    interior: Interior | None
    height: float
    footprint_radius: float
    opening_radius: float
    kind: str
    split: str = "seen"

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind {self.kind!r} not in {KINDS}")
        names = [p.name for p in self.parts]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.category}: duplicate part names {names}")

    def part(self, name: str) -> Part:
        for p in self.parts:
            if p.name == name:
                return p
        raise KeyError(name)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min xyz, max xyz) of all visual vertices."""
        v = np.concatenate([p.vertices for p in self.parts]).astype(np.float64)
        return v.min(axis=0), v.max(axis=0)

    @property
    def affordances(self) -> frozenset[str]:
        return frozenset(p.affordance for p in self.parts)


@dataclass(frozen=True)
class Solid:
    """A closed mesh piece and its density, for mass: m = ρ · V (divergence theorem)."""

    mesh: meshlib.Mesh
    density: float

    @property
    def mass(self) -> float:
        return self.density * abs(meshlib.signed_volume(self.mesh))


def assemble(category: str, kind: str, params: Mapping[str, Any], parts: Sequence[Part],
             collisions: Sequence[Collision], solids: Sequence[Solid], friction: float,
             interior: Interior | None = None, container: bool = False, split: str = "seen",
             restitution: float = 0.05) -> ObjectModel:
    """Put parts designed in any frame into the object frame and derive the summary numbers.

    The shift d = (−c_x, −c_y, −z_min) moves the xy bounding-box centre c of the visual
    vertices to the origin and the lowest vertex to z = 0; it is applied to parts, collisions
    and interior. Mass = Σ ρ_i V_i over ``solids``; dynamic friction = 0.9 × static.
    """
    allv = np.concatenate([np.asarray(p.vertices, dtype=np.float64) for p in parts])
    lo, hi = allv.min(axis=0), allv.max(axis=0)
    d = np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])
    new_parts = tuple(replace(p, vertices=np.asarray(p.vertices, dtype=np.float64) + d) for p in parts)
    new_cols = tuple(c.translated(d) for c in collisions)
    new_int = interior.translated(d) if interior is not None else None
    shifted = allv + d
    footprint = float(np.sqrt((shifted[:, 0] ** 2 + shifted[:, 1] ** 2).max()))
    mass = float(sum(s.mass for s in solids))
    phys = PhysicalParams(mass, float(friction), 0.9 * float(friction), restitution)
    opening = new_int.opening_radius if (container and new_int is not None) else 0.0
    return ObjectModel(category, dict(params), new_parts, new_cols, phys, new_int,
                       float(shifted[:, 2].max()), footprint, float(opening), kind, split)


__all__ = ["PART_AFFORDANCES", "KINDS", "COLLISION_KINDS", "Part", "Collision", "Interior",
           "PhysicalParams", "ObjectModel", "Solid", "assemble"]
