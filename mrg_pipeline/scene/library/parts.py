"""Building blocks shared by the category builders: colours, materials, shells and handles.

* :func:`shell` turns an outer wall profile into a thick-walled, open-topped container of
  revolution split into body / rim / interior surfaces, its closed solid (for mass), its inner
  profile (for :class:`~mrg_pipeline.scene.library.model.Interior`) and a compound of convex
  collision pieces (a bottom frustum and a ring of wall sectors), so small spheres can rest
  inside.
* :func:`sweep_pieces` cuts a swept handle into convex hulls for collision.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from mrg_pipeline.scene.library import mesh as M
from mrg_pipeline.scene.library.model import Collision, Part

#: Named base colours (linear RGB in [0, 1]).
COLORS: dict[str, tuple[float, float, float]] = {
    "white": (0.92, 0.92, 0.9), "cream": (0.93, 0.88, 0.74), "red": (0.78, 0.12, 0.1),
    "blue": (0.15, 0.3, 0.75), "green": (0.2, 0.6, 0.25), "yellow": (0.93, 0.8, 0.15),
    "black": (0.1, 0.1, 0.11), "grey": (0.5, 0.5, 0.52), "silver": (0.78, 0.78, 0.8),
    "orange": (0.95, 0.45, 0.1), "purple": (0.5, 0.25, 0.6), "teal": (0.1, 0.55, 0.55),
    "pink": (0.92, 0.5, 0.6), "brown": (0.45, 0.28, 0.14), "copper": (0.8, 0.45, 0.28),
    "navy": (0.1, 0.14, 0.35), "olive": (0.45, 0.48, 0.18), "beige": (0.8, 0.72, 0.58),
    "wood": (0.62, 0.42, 0.24), "dark_wood": (0.36, 0.22, 0.12), "light_wood": (0.82, 0.68, 0.46),
    "wicker": (0.72, 0.55, 0.3), "dark_wicker": (0.45, 0.32, 0.18),
    # foods
    "apple_red": (0.72, 0.08, 0.08), "apple_dark": (0.45, 0.05, 0.07), "apple_green": (0.5, 0.78, 0.22),
    "apple_yellow": (0.92, 0.82, 0.3), "banana_yellow": (0.95, 0.82, 0.22), "banana_green": (0.55, 0.7, 0.2),
    "banana_brown": (0.62, 0.45, 0.18), "carrot_orange": (0.93, 0.45, 0.08), "carrot_purple": (0.45, 0.12, 0.35),
    "carrot_yellow": (0.95, 0.75, 0.2), "tomato_red": (0.85, 0.12, 0.06), "tomato_orange": (0.95, 0.4, 0.08),
    "tomato_yellow": (0.96, 0.78, 0.15), "tomato_green": (0.45, 0.62, 0.18), "crust_golden": (0.8, 0.55, 0.25),
    "crust_brown": (0.58, 0.35, 0.15), "crust_dark": (0.32, 0.2, 0.1), "crust_pale": (0.9, 0.8, 0.6),
    "lemon_yellow": (0.97, 0.88, 0.2), "lime_green": (0.45, 0.75, 0.15),
    "cucumber_green": (0.12, 0.38, 0.12), "cucumber_light": (0.4, 0.6, 0.25),
    "stem_brown": (0.35, 0.24, 0.12), "leaf_green": (0.2, 0.55, 0.15), "scour_green": (0.1, 0.45, 0.2),
}


@dataclass(frozen=True)
class Material:
    """Bulk density (kg/m³) and the look of a material (PBR roughness, metallic)."""

    density: float
    roughness: float
    metallic: float


MATERIALS: dict[str, Material] = {
    "ceramic": Material(2300, 0.3, 0.0), "porcelain": Material(2400, 0.15, 0.0),
    "plastic": Material(1100, 0.5, 0.0), "melamine": Material(1500, 0.35, 0.0),
    "steel": Material(7800, 0.3, 0.9), "aluminium": Material(2700, 0.4, 0.8),
    "enamel": Material(7000, 0.25, 0.1), "copper": Material(8900, 0.3, 0.9),
    "cast_iron": Material(7200, 0.8, 0.5), "tin": Material(7300, 0.35, 0.85),
    "wood": Material(700, 0.75, 0.0), "bamboo": Material(650, 0.6, 0.0),
    "bakelite": Material(1300, 0.45, 0.0), "silicone": Material(1200, 0.85, 0.0),
    "nylon": Material(1150, 0.6, 0.0), "cotton": Material(300, 0.95, 0.0),
    "microfiber": Material(220, 0.95, 0.0), "linen": Material(350, 0.9, 0.0),
    "foam": Material(40, 0.95, 0.0), "scourer": Material(150, 0.95, 0.0),
    "bristle": Material(500, 0.9, 0.0), "wicker": Material(450, 0.85, 0.0),
    "rattan": Material(500, 0.8, 0.0), "paper": Material(700, 0.9, 0.0),
}


def rgba(color: str, shade: float = 1.0, mix_white: float = 0.0) -> tuple[float, float, float, float]:
    """The named colour scaled by ``shade`` and mixed with white by ``mix_white``, alpha 1."""
    c = np.clip(np.asarray(COLORS[color]) * shade, 0.0, 1.0)
    c = (1 - mix_white) * c + mix_white * np.ones(3)
    return (float(c[0]), float(c[1]), float(c[2]), 1.0)


def part(name: str, affordance: str, mesh: M.Mesh, color: tuple[float, float, float, float],
         material: Material) -> Part:
    return Part(name, affordance, mesh[0], mesh[1], color, material.roughness, material.metallic)


# --------------------------------------------------------------------------- shells


@dataclass(frozen=True)
class Shell:
    """A thick-walled open container of revolution (see :func:`shell`)."""

    body: M.Mesh  # outer bottom and outer wall below the rim band
    rim: M.Mesh  # rim band of the outer wall and the top face
    interior: M.Mesh  # inner wall and floor
    solid: M.Mesh  # the closed solid (body ∪ rim ∪ interior), for mass
    inner_z: tuple[float, ...]  # heights of the inner profile, floor to rim
    inner_r: tuple[float, ...]  # inner radius at those heights
    collision_points: tuple[np.ndarray, ...]  # one (K, 3) point set per convex piece


def _ring(r: float, z: float, angles: np.ndarray) -> np.ndarray:
    return np.stack([r * np.cos(angles), r * np.sin(angles), np.full(len(angles), z)], axis=1)


def shell(outer: Sequence[Sequence[float]], wall: float, bottom: float, rim_band: float,
          segments: int = 48, sectors: int = 16, bands: int = 3, min_collision_wall: float = 0.003) -> Shell:
    """Thick-walled container from its outer profile ``outer`` = [(r_b, 0), …, (r_top, H)].

    The inner wall is the outer polyline offset inwards by ``wall`` along the profile's
    inward normal n_i (the mean of the adjacent segments' left normals; the offset is
    wall / (n_i · n_seg) so the thickness holds at bends). The inner floor is at z = ``bottom``
    (or the lowest inner point if that is higher). The closed profile, walked counter-clockwise
    (axis → outer bottom → rim → inner wall → floor → axis), is revolved by :func:`mesh.lathe`.

    Collision: one frustum between the outer bottom ring and the inner floor ring, plus
    ``bands`` × ``sectors`` convex pieces, each the hull of the 8 corners of a wall sector
    between two profile heights (wall at least ``min_collision_wall`` thick).
    """
    p = np.asarray(outer, dtype=np.float64)
    if p[0, 1] != 0.0 or p[0, 0] <= 0:
        raise ValueError("the outer profile must start at (r_bottom > 0, 0)")
    d = np.diff(p, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    seg_in = np.stack([-d[:, 1], d[:, 0]], axis=1)
    n = np.concatenate([seg_in[:1], seg_in[:-1] + seg_in[1:], seg_in[-1:]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    segn = np.concatenate([seg_in[:1], seg_in])
    cosang = np.maximum(np.einsum("ij,ij->i", n, segn), 0.6)

    def offset(w: float) -> np.ndarray:
        return p + (w / cosang)[:, None] * n

    q = offset(wall)
    q[-1, 1] = p[-1, 1]  # the inner rim edge lies on the top face
    if q[0, 1] >= bottom:
        floor_z, inner = float(q[0, 1]), q
    else:
        i = int(np.argmax(q[:, 1] >= bottom)) - 1
        if i < 0:
            raise ValueError("shell bottom is above the rim")
        t = (bottom - q[i, 1]) / (q[i + 1, 1] - q[i, 1])
        f = q[i] + t * (q[i + 1] - q[i])
        floor_z, inner = float(bottom), np.vstack([f, q[i + 1:]])
    height = float(p[-1, 1])
    z_split = height - rim_band
    k = int(np.searchsorted(p[:, 1], z_split))
    k = min(max(k, 1), len(p) - 1)
    t = (z_split - p[k - 1, 1]) / max(p[k, 1] - p[k - 1, 1], 1e-12)
    split_pt = p[k - 1] + np.clip(t, 0, 1) * (p[k] - p[k - 1])
    lower = np.vstack([[0.0, 0.0], p[:k], split_pt])
    upper = np.vstack([split_pt, p[k:], inner[-1:]])
    down = np.vstack([inner[::-1], [0.0, floor_z]])
    body = M.lathe(lower, segments)
    rim = M.lathe(upper, segments)
    interior = M.lathe(down, segments)
    solid = M.lathe(np.vstack([[0.0, 0.0], p, inner[::-1], [0.0, floor_z]]), segments)
    # interior profile with strictly increasing heights
    iz, ir = [float(inner[0, 1])], [float(inner[0, 0])]
    for r, z in inner[1:]:
        if z > iz[-1] + 1e-6:
            iz.append(float(z))
            ir.append(float(r))
    # collision pieces
    ang = 2 * np.pi * np.arange(sectors + 1) / sectors
    qc = offset(max(wall, min_collision_wall))
    qc[-1, 1] = p[-1, 1]
    pieces = [np.vstack([_ring(p[0, 0], 0.0, ang[:-1]), _ring(max(inner[0, 0], 1e-3), floor_z, ang[:-1])])]
    idx = np.unique(np.round(np.linspace(0, len(p) - 1, bands + 1)).astype(int))
    for a, b in zip(idx[:-1], idx[1:]):
        for j in range(sectors):
            aa = ang[j:j + 2]
            pieces.append(np.vstack([_ring(p[a, 0], p[a, 1], aa), _ring(p[b, 0], p[b, 1], aa),
                                     _ring(qc[a, 0], qc[a, 1], aa), _ring(qc[b, 0], qc[b, 1], aa)]))
    return Shell(body, rim, interior, solid, tuple(iz), tuple(ir), tuple(pieces))


def profile(fn_r, height: float, n: int = 12) -> np.ndarray:
    """Outer profile points (r(u), H·u) for u = 0…1 (``fn_r`` maps u ∈ [0, 1] to a radius)."""
    u = np.linspace(0.0, 1.0, n)
    return np.stack([fn_r(u), height * u], axis=1)


# --------------------------------------------------------------------------- handles


def bezier(p0: Sequence[float], p1: Sequence[float], p2: Sequence[float], n: int = 12) -> np.ndarray:
    """Quadratic Bézier B(t) = (1−t)² p0 + 2t(1−t) p1 + t² p2 sampled at n points."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    a, b, c = (np.asarray(v, dtype=np.float64) for v in (p0, p1, p2))
    return (1 - t) ** 2 * a + 2 * t * (1 - t) * b + t ** 2 * c


def end_taper(n: int, taper: int = 3, floor: float = 0.55) -> np.ndarray:
    """Section scales along a swept handle: 1 in the middle, easing to ``floor`` at both ends."""
    s = np.ones(n)
    ramp = floor + (1 - floor) * np.sin(np.linspace(0, np.pi / 2, taper + 1)[:-1])
    s[:taper] = ramp
    s[n - taper:] = ramp[::-1]
    return s


def sweep_pieces(path: np.ndarray, section: np.ndarray, pieces: int, up: Sequence[float] = (0, 0, 1),
                 scales: np.ndarray | None = None) -> list[np.ndarray]:
    """Point sets of ``pieces`` convex hulls covering a swept tube (one per run of the path)."""
    path = np.asarray(path, dtype=np.float64)
    idx = np.unique(np.round(np.linspace(0, len(path) - 1, pieces + 1)).astype(int))
    out = []
    for a, b in zip(idx[:-1], idx[1:]):
        sub = path[a:b + 1]
        sc = None if scales is None else scales[a:b + 1]
        out.append(M.sweep(sub, section, sc, up=up, caps=False)[0].astype(np.float64))
    return out


def convex(points: np.ndarray, density: float) -> Collision:
    return Collision.convex(np.asarray(points, dtype=np.float32), density)
