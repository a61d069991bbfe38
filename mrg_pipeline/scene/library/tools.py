"""Tool categories: the paper's 13 kitchen tools (seen / intra) and 6 novel ones (inter).

Design rules (all sizes in metres): containers stand upright on their foot; tools lie flat
with the head towards +x and the handle along −x, the handle held up off the table by the
head's thickness (an arch for cutlery, a tilt for knives) so fingers closing across its
width (10–25 mm) from above clear the table. Containers are graspable across the wall at
the rim (walls 2–6 mm) or by a handle.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

import numpy as np

from mrg_pipeline.scene.library import mesh as M
from mrg_pipeline.scene.library.model import Collision, Interior, ObjectModel, Part, Solid, assemble
from mrg_pipeline.scene.library.params import C, F, Param
from mrg_pipeline.scene.library.parts import (
    MATERIALS, Material, bezier, convex, end_taper, part, profile, rgba, shell, sweep_pieces,
)

Builder = Callable[[Mapping[str, Any], str], ObjectModel]

FRICTION = F("friction", "", seen=(0.8, 1.0), intra=(0.6, 0.79))
SHADE = F("shade", "", seen=(0.85, 1.15), intra=(0.85, 1.15))
FRICTION_INTER = F("friction", "", inter=(0.65, 1.0))
SHADE_INTER = F("shade", "", inter=(0.85, 1.15))


def _common(novel: bool) -> tuple[Param, Param]:
    return (FRICTION_INTER, SHADE_INTER) if novel else (FRICTION, SHADE)


def _chaikin(points: np.ndarray, rounds: int = 2) -> np.ndarray:
    """Corner cutting (Chaikin): each edge keeps its 1/4 and 3/4 points; endpoints are kept."""
    p = np.asarray(points, dtype=np.float64)
    for _ in range(rounds):
        q = [p[0]]
        for a, b in zip(p[:-1], p[1:]):
            q += [0.75 * a + 0.25 * b, 0.25 * a + 0.75 * b]
        q.append(p[-1])
        p = np.array(q)
    return p


# --------------------------------------------------------------------------- vessels


def _vessel(category: str, p: Mapping[str, Any], split: str, outer: np.ndarray, wall: float, bottom: float,
            rim_band: float, mat: Material, labels: tuple[str, str, str] = ("wrap-grasp", "pour", "contain"),
            names: tuple[str, str, str] = ("body", "rim", "interior"), colors: tuple | None = None,
            extra_parts: tuple[Part, ...] = (), extra_cols: tuple[Collision, ...] = (),
            extra_solids: tuple[Solid, ...] = (), sectors: int = 16, bands: int = 3,
            segments: int = 48) -> ObjectModel:
    s = shell(outer, wall, bottom, rim_band, segments=segments, sectors=sectors, bands=bands)
    # Walls are modelled ≥ 2–3 mm thick; metal vessels are thinner sheet in reality, so the
    # density used for mass is capped at aluminium's (keeps vessels within a light arm's payload).
    rho = min(mat.density, 2700.0)
    col, sh = p["color"], p["shade"]
    cb, cr, ci = colors or (rgba(col, sh), rgba(col, sh, 0.12), rgba(col, sh * 0.9, 0.08))
    parts = (part(names[0], labels[0], s.body, cb, mat), part(names[1], labels[1], s.rim, cr, mat),
             part(names[2], labels[2], s.interior, ci, mat)) + extra_parts
    cols = tuple(convex(pts, rho) for pts in s.collision_points) + extra_cols
    interior = Interior("revolved", s.inner_z, s.inner_r)
    return assemble(category, "tool", p, parts, cols, (Solid(s.solid, rho),) + extra_solids,
                    p["friction"], interior, container=True, split=split)


def _loop_handle(r_hi: float, r_lo: float, z_hi: float, z_lo: float, reach: float, width: float,
                 thick: float, side: float = 1.0) -> tuple[M.Mesh, list[np.ndarray]]:
    """A D-shaped loop handle in the xz plane on the ``side`` (±1) of a vertical body, from
    the wall at (r_hi, z_hi) out by ``reach`` and back to (r_lo, z_lo). Section: ``thick``
    radially × ``width`` along y."""
    zc, hz = (z_hi + z_lo) / 2, (z_hi - z_lo) / 2
    rmax = max(r_hi, r_lo)
    ctrl = np.array([[r_hi - 0.004, z_hi], [rmax + 0.55 * reach, z_hi + 0.1 * hz], [rmax + reach, zc + 0.45 * hz],
                     [rmax + reach, zc - 0.45 * hz], [rmax + 0.55 * reach, z_lo - 0.1 * hz], [r_lo - 0.004, z_lo]])
    pts = _chaikin(ctrl, 3)
    path = np.stack([side * pts[:, 0], np.zeros(len(pts)), pts[:, 1]], axis=1)
    sec = M.superellipse(thick, width, 3.0, 16)
    mesh = M.sweep(path, sec, up=(0, 1, 0))
    return mesh, sweep_pieces(path, sec, 5, up=(0, 1, 0))


def _cup(p: Mapping[str, Any], split: str) -> ObjectModel:
    rt, h = p["diameter"] / 2, p["height"]
    rb = rt * p["taper"]
    mat = MATERIALS[p["material"]]
    outer = profile(lambda u: rb + (rt - rb) * u, h, 6)
    return _vessel("cup", p, split, outer, p["wall"], 0.006, min(0.012, 0.15 * h), mat)


def _mug(p: Mapping[str, Any], split: str) -> ObjectModel:
    rt, h = p["diameter"] / 2, p["height"]
    rb = rt * 0.97
    mat = MATERIALS[p["material"]]
    outer = profile(lambda u: rb + (rt - rb) * u, h, 6)
    z_hi, z_lo = 0.8 * h, 0.25 * h
    r_at = lambda z: rb + (rt - rb) * z / h  # noqa: E731
    hm, pieces = _loop_handle(r_at(z_hi), r_at(z_lo), z_hi, z_lo, p["handle_reach"], p["handle_width"], 0.01)
    hp = part("handle", "grasp", hm, rgba(p["color"], p["shade"] * 0.95), mat)
    return _vessel("mug", p, split, outer, p["wall"], 0.007, min(0.012, 0.15 * h), mat, extra_parts=(hp,),
                   extra_cols=tuple(convex(q, min(mat.density, 2700.0)) for q in pieces), extra_solids=(Solid(hm, min(mat.density, 2700.0)),))


def _bowl(p: Mapping[str, Any], split: str) -> ObjectModel:
    r, h = p["diameter"] / 2, p["diameter"] * p["depth_ratio"]
    rb = r * p["foot"]
    mat = MATERIALS[p["material"]]
    outer = profile(lambda u: rb + (r - rb) * np.sqrt(1 - (1 - u) ** 2), h, 14)
    return _vessel("bowl", p, split, outer, p["wall"], 0.006, 0.01, mat, sectors=18)


def _plate(p: Mapping[str, Any], split: str) -> ObjectModel:
    r, h = p["diameter"] / 2, p["height"]
    rf = r * p["foot"]
    mat = MATERIALS[p["material"]]
    u = np.linspace(0, 1, 12)
    outer = np.stack([rf + (r - rf) * u, h * (0.12 * u + 0.88 * u ** 3)], axis=1)
    return _vessel("plate", p, split, outer, 0.0045, 0.005, 0.4 * h, mat, labels=("support", "wrap-grasp", "contain"),
                   names=("body", "rim", "surface"), sectors=20, bands=3, segments=64)


def _pot(p: Mapping[str, Any], split: str) -> ObjectModel:
    r, h = p["diameter"] / 2, p["height"]
    mat = MATERIALS[p["material"]]
    outer = np.array([[r - 0.005, 0.0], [r - 0.0015, 0.0015], [r, 0.005], [r, h * 0.5], [r, h]])
    reach, span, bar = p["handle_reach"], 0.05, 0.01
    zc = h - 0.016
    ctrl = np.array([[r - 0.004, -span / 2], [r + reach, -span / 2], [r + reach, span / 2], [r - 0.004, span / 2]])
    pts = _chaikin(ctrl, 3)
    sec = M.superellipse(bar, 0.014, 3.0, 16)
    extra_parts, extra_cols, extra_solids = [], [], []
    for side, name, aff in ((1.0, "handle", "grasp"), (-1.0, "second_handle", "wrap-grasp")):
        path = np.stack([side * pts[:, 0], side * pts[:, 1], np.full(len(pts), zc)], axis=1)
        hm = M.sweep(path, sec, up=(0, 0, 1))
        extra_parts.append(part(name, aff, hm, rgba(p["handle_color"], p["shade"]), mat))
        extra_cols += [convex(q, min(mat.density, 2700.0)) for q in sweep_pieces(path, sec, 3)]
        extra_solids.append(Solid(hm, min(mat.density, 2700.0)))
    return _vessel("pot", p, split, outer, 0.003, 0.005, 0.012, mat, extra_parts=tuple(extra_parts),
                   extra_cols=tuple(extra_cols), extra_solids=tuple(extra_solids), sectors=18, bands=2)


def _side_handle(attach: tuple[float, float], length: float, width: float, thick: float,
                 angle_deg: float) -> tuple[M.Mesh, list[np.ndarray]]:
    """A straight handle from (x, z) = ``attach`` outwards along +x, rising by ``angle_deg``."""
    x0, z0 = attach
    a = np.radians(angle_deg)
    path = np.array([[x0 + t * np.cos(a), 0.0, z0 + t * np.sin(a)] for t in np.linspace(0, length, 8)])
    sec = M.superellipse(width, thick, 4.0, 16)
    sc = np.ones(len(path))
    sc[-1] = 0.8
    return M.sweep(path, sec, sc), sweep_pieces(path, sec, 2, scales=sc)


def _pan(p: Mapping[str, Any], split: str, category: str = "pan") -> ObjectModel:
    r, h = p["diameter"] / 2, p["height"]
    rb = r * p["foot"]
    mat, hmat = MATERIALS[p["material"]], MATERIALS[p["handle_material"]]
    outer = profile(lambda u: rb + (r - rb) * (0.55 * np.sqrt(1 - (1 - u) ** 2) + 0.45 * u), h, 10)
    hm, pieces = _side_handle((r - 0.006, h - 0.009), p["handle_length"], 0.024, 0.016, p.get("handle_angle", 12.0))
    hp = part("handle", "grasp", hm, rgba(p["handle_color"], p["shade"]), hmat)
    return _vessel(category, p, split, outer, p["wall"], 0.005, 0.008, mat, extra_parts=(hp,),
                   extra_cols=tuple(convex(q, hmat.density) for q in pieces),
                   extra_solids=(Solid(hm, hmat.density),), sectors=20, bands=3, segments=56)


def _wok(p: Mapping[str, Any], split: str) -> ObjectModel:
    return _pan(p, split, "wok")


def _can(p: Mapping[str, Any], split: str) -> ObjectModel:
    r, h = p["diameter"] / 2, p["height"]
    mat = MATERIALS[p["material"]]
    outer = np.array([[r - 0.003, 0.0], [r, 0.003], [r, 0.5 * h], [r, h]])
    metal = rgba("silver", p["shade"])
    label = rgba(p["color"], p["shade"])
    return _vessel("can", p, split, outer, 0.002, 0.004, 0.008, mat, colors=(label, metal, rgba("silver", 0.85 * p["shade"])),
                   sectors=16, bands=1)


def _teapot(p: Mapping[str, Any], split: str) -> ObjectModel:
    """A lidless teapot, 0.5–0.8 L. Wall 3 mm (thin porcelain and enamelled-steel teapots are
    2–3 mm; 4 mm made these 0.41–0.48 kg, heavier than a real teapot of this size, 0.25–0.40 kg,
    and near the Gen3 Lite's 0.5 kg payload): 0.35–0.41 kg with the solid handle and spout."""
    r, h = p["diameter"] / 2, p["height"]
    rb, ro = 0.72 * r, p["opening"] * r
    bulge = r - 0.5 * (rb + ro)
    mat = MATERIALS[p["material"]]
    outer = profile(lambda u: rb + (ro - rb) * u + bulge * np.sin(np.pi * u), h, 16)
    r_at = lambda z: float(np.interp(z, outer[:, 1], outer[:, 0]))  # noqa: E731
    sl, sd = p["spout_length"], 0.022
    spath = bezier((r_at(0.3 * h) - 0.01, 0, 0.3 * h), (r + 0.45 * sl, 0, 0.35 * h), (r + sl, 0, 0.95 * h), 12)
    ssec = M.superellipse(sd, sd, 2.0, 16)
    sscale = np.linspace(1.0, 0.55, len(spath))
    spout = M.sweep(spath, ssec, sscale, up=(0, 1, 0))
    hm, hpieces = _loop_handle(r_at(0.8 * h), r_at(0.3 * h), 0.8 * h, 0.3 * h, 0.03, 0.014, 0.011, side=-1.0)
    col, sh = p["color"], p["shade"]
    extra = (part("spout", "pour", spout, rgba(col, sh, 0.05), mat), part("handle", "grasp", hm, rgba(col, sh * 0.92), mat))
    cols = tuple(convex(q, min(mat.density, 2700.0)) for q in sweep_pieces(spath, ssec, 3, up=(0, 1, 0), scales=sscale))
    cols += tuple(convex(q, min(mat.density, 2700.0)) for q in hpieces)
    return _vessel("teapot", p, split, outer, 0.003, 0.006, 0.01, mat, extra_parts=extra, extra_cols=cols,
                   extra_solids=(Solid(spout, min(mat.density, 2700.0)), Solid(hm, min(mat.density, 2700.0))), sectors=16, bands=4)


def _basket(p: Mapping[str, Any], split: str) -> ObjectModel:
    ln, wd, h, t = p["length"], p["width"], p["height"], p["wall"]
    mat = MATERIALS[p["material"]]
    floor = M.box((ln - 2 * t, wd - 2 * t, t), (0, 0, t / 2))
    walls = [((t, wd, h), (ln / 2 - t / 2, 0, h / 2)), ((t, wd, h), (-ln / 2 + t / 2, 0, h / 2)),
             ((ln - 2 * t, t, h), (0, wd / 2 - t / 2, h / 2)), ((ln - 2 * t, t, h), (0, -wd / 2 + t / 2, h / 2))]
    rim_h = 0.008
    rims = [((t + 0.004, wd + 0.004, rim_h), (ln / 2 - t / 2, 0, h + rim_h / 2 - 0.002)),
            ((t + 0.004, wd + 0.004, rim_h), (-ln / 2 + t / 2, 0, h + rim_h / 2 - 0.002)),
            ((ln - 2 * t, t + 0.004, rim_h), (0, wd / 2 - t / 2, h + rim_h / 2 - 0.002)),
            ((ln - 2 * t, t + 0.004, rim_h), (0, -wd / 2 + t / 2, h + rim_h / 2 - 0.002))]
    wall_mesh = M.merge(*(M.box(s, c) for s, c in walls))
    rim_mesh = M.merge(*(M.box(s, c) for s, c in rims))
    col, sh = p["color"], p["shade"]
    parts = (part("body", "wrap-grasp", wall_mesh, rgba(col, sh), mat),
             part("rim", "grasp", rim_mesh, rgba(col, sh * 0.75), mat),
             part("interior", "contain", floor, rgba(col, sh * 0.85), mat))
    cols = [Collision.box((0, 0, t / 2), (ln / 2, wd / 2, t / 2), mat.density)]
    cols += [Collision.box(c, tuple(np.asarray(s) / 2), mat.density) for s, c in walls]
    solids = [Solid(floor, mat.density)] + [Solid(M.box(s, c), mat.density) for s, c in walls + rims]
    interior = Interior.box(ln / 2 - t, wd / 2 - t, t, h)
    return assemble("basket", "tool", p, parts, cols, solids, p["friction"], interior, container=True, split=split)


# --------------------------------------------------------------------------- utensils


def _arched_handle(start: tuple[float, float], length: float, lift: float, width: float, thick: float,
                   apex_at: float = 0.4) -> tuple[M.Mesh, list[np.ndarray], np.ndarray]:
    """A handle from (x, z) = ``start`` towards −x over ``length``, arching ``lift`` above the
    straight line and ending with its underside on the table (end centre at z = thick/2)."""
    x0, z0 = start
    xe, ze = x0 - length, thick / 2
    xm = x0 - apex_at * length
    zm = (1 - apex_at) * z0 + apex_at * ze + 2 * lift
    path = bezier((x0, 0, z0), (xm, 0, zm), (xe, 0, ze), 14)
    sec = M.superellipse(width, thick, 4.0, 16)
    sc = end_taper(len(path), 2, 0.75)
    sc[:2] = 1.0
    return M.sweep(path, sec, sc), sweep_pieces(path, sec, 4, scales=sc), path


def _spoon_like(category: str, p: Mapping[str, Any], split: str, head_r: float, sy: float, depth: float,
                foot: float, wall: float, handle_len: float, lift: float) -> ObjectModel:
    """A spoon or ladle: an elliptical bowl (``head_r`` half length, ``sy`` width ratio, ``depth``
    deep outside) and an arched handle.

    The bowl's outer profile is a paraboloid over a small flat foot, z = depth·((r − r_f)/(R − r_f))²
    (r_f = ``foot``·R), as a real spoon's bowl: its wall is flat near the foot and steepest at
    the rim, where it rises at atan(2·depth/(R − r_f)) (≈ 50° for a tablespoon's 13 mm-deep,
    55 mm-long bowl). So a spoon pitched tip-down by more than that touches with the thin rim at
    its tip first (it can slide under what lies on a floor), while pitched by less its bowl
    still holds what is in it. Collision: the shell's bottom frustum and 3 × 14 wall sectors
    (the chords of the profile, ≤ 3° below its slope)."""
    mat = MATERIALS[p["material"]]
    rf = head_r * foot
    s = np.linspace(0.0, 1.0, 12)
    outer = np.stack([rf + (head_r - rf) * s, depth * s ** 2], axis=1)
    s = shell(outer, wall, max(wall, 0.003), 0.003, segments=40, sectors=14, bands=3)
    scale = (1.0, sy, 1.0)
    head = M.transform(M.merge(s.body, s.rim, s.interior), scale=scale)
    th, wd = p["handle_thickness"], p["handle_width"]
    hm, pieces, _ = _arched_handle((-0.8 * head_r, depth - th / 2), handle_len, lift, wd, th, 0.35)
    col, sh = p["color"], p["shade"]
    parts = (part("head", "scoop", head, rgba(col, sh), mat), part("handle", "grasp", hm, rgba(p["handle_color"], sh), mat))
    cols = [convex(q * np.asarray(scale), mat.density) for q in s.collision_points]
    cols += [convex(q, mat.density) for q in pieces]
    solids = (Solid(M.transform(s.solid, scale=scale), mat.density), Solid(hm, mat.density))
    interior = Interior("revolved", s.inner_z, s.inner_r, axis_scale=(1.0, sy))
    return assemble(category, "tool", p, parts, cols, solids, p["friction"], interior, container=False, split=split)


def _spoon(p: Mapping[str, Any], split: str) -> ObjectModel:
    a = p["head_length"] / 2
    return _spoon_like("spoon", p, split, a, p["head_width_ratio"], p["head_depth"], 0.25, 0.0025,
                       p["handle_length"], 0.004)


def _ladle(p: Mapping[str, Any], split: str) -> ObjectModel:
    r = p["head_diameter"] / 2
    return _spoon_like("ladle", p, split, r, 1.0, r * p["depth_ratio"], 0.25, 0.0025, p["handle_length"], 0.006)


def _bevelled_plate(poly: np.ndarray, thick: float, edge: float, bevel: float) -> np.ndarray:
    """Points of a flat plate over the convex outline ``poly`` (K, 2), ``thick`` thick, whose top
    face slopes down over the last ``bevel`` of its length (toward +x) to ``edge`` at the front:
    a turner's or a fork's ground leading edge. The region is convex (its top is the minimum of
    two planes), so the points' hull is the plate."""
    x1 = float(poly[:, 0].max())
    top = np.minimum(thick, edge + (thick - edge) * (x1 - poly[:, 0]) / bevel)
    xc = x1 - bevel
    half = float(np.abs(poly[poly[:, 0] <= xc, 1]).max())  # the outline's half width behind the crease
    front = poly[poly[:, 0] > xc]
    crease = np.array([[xc, float(np.clip(y, -half, half)), thick] for y in front[:, 1]])
    return np.vstack([np.column_stack([poly, np.zeros(len(poly))]), np.column_stack([poly, top]), crease])


def _prism_mesh(poly: np.ndarray, top: np.ndarray) -> M.Mesh:
    """A closed prism over the convex outline ``poly`` (K, 2, counter-clockwise) from z = 0 to the
    per-vertex heights ``top`` (caps fanned from the centroid, lifted to the outline's highest
    top)."""
    k = len(poly)
    c = poly.mean(axis=0)
    verts = np.concatenate([np.column_stack([poly, np.zeros(k)]), np.column_stack([poly, top]),
                            [[c[0], c[1], 0.0], [c[0], c[1], float(top.max())]]])
    j = np.arange(k)
    jn = (j + 1) % k
    cb, ct = 2 * k, 2 * k + 1
    tris = np.concatenate([np.stack([j, jn, k + j], axis=1), np.stack([jn, k + jn, k + j], axis=1),
                           np.stack([np.full(k, cb), jn, j], axis=1), np.stack([np.full(k, ct), k + j, k + jn], axis=1)])
    return (verts.astype(np.float32), tris.astype(np.uint32))


def _ccw(poly: np.ndarray) -> np.ndarray:
    a = np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1])
    return poly if a > 0 else poly[::-1]


def _flat_head_tool(category: str, p: Mapping[str, Any], split: str, head: M.Mesh, head_cols: list[Collision],
                    head_aff: str, head_mat: Material, hmat: Material, handle_len: float,
                    lift: float) -> ObjectModel:
    th, wd = p["handle_thickness"], p["handle_width"]
    hm, pieces, _ = _arched_handle((0.012, th / 2), handle_len, lift, wd, th, 0.3)
    sh = p["shade"]
    parts = (part("head", head_aff, head, rgba(p["color"], sh), head_mat),
             part("handle", "grasp", hm, rgba(p["handle_color"], sh), hmat))
    cols = head_cols + [convex(q, hmat.density) for q in pieces]
    solids = (Solid(head, head_mat.density), Solid(hm, hmat.density))
    return assemble(category, "tool", p, parts, cols, solids, p["friction"], None, split=split)


def _fork(p: Mapping[str, Any], split: str) -> ObjectModel:
    """A table fork: a 3 mm plate (22 mm long) carrying four tines, which thin toward their tips
    to 1.2 mm as a real fork's are ground (so pushed along a floor, the tips slide under a
    6 mm bead instead of meeting it at its middle). The tines' gaps (about a seventh of the
    head width, ≤ 4.3 mm) are narrower than a bead, so for collision the head is one plate."""
    mat = MATERIALS[p["material"]]
    w, bl, tl, t = p["head_width"], 0.022, p["tine_length"], 0.003
    edge = 0.0012
    n = 4
    tw = w / (2 * n - 1)
    x1 = bl + tl - 0.001
    taper = lambda x: np.minimum(t, edge + (t - edge) * (x1 - x) / tl)  # noqa: E731
    pieces = [M.box((bl, w, t), (bl / 2, 0, t / 2))]
    for i in range(n):
        y = -w / 2 + tw / 2 + 2 * i * tw
        poly = _ccw(np.array([[bl - 0.001, y - tw / 2], [x1, y - tw / 2], [x1, y + tw / 2], [bl - 0.001, y + tw / 2]]))
        pieces.append(_prism_mesh(poly, taper(poly[:, 0])))
    head = M.merge(*pieces)
    outline = np.array([[0.0, -w / 2], [x1, -w / 2], [x1, w / 2], [0.0, w / 2]])
    cols = [convex(_bevelled_plate(outline, t, edge, tl), mat.density)]
    return _flat_head_tool("fork", p, split, head, cols, "scoop", mat, mat, p["handle_length"], 0.006)


def _spatula(p: Mapping[str, Any], split: str) -> ObjectModel:
    """A turner: a 4 mm blade whose top is ground down over its front 15 mm to a 1.2 mm edge
    (a real turner's bevel, so it slides under what lies on a pan)."""
    mat = MATERIALS[p["material"]]
    hl, hw, t = p["head_length"], p["head_width"], 0.004
    edge, bevel = 0.0012, 0.015
    poly = _ccw(M.superellipse(hl, hw, 6.0, 28) + np.array([hl / 2, 0.0]))
    x1 = float(poly[:, 0].max())
    head = _prism_mesh(poly, np.minimum(t, edge + (t - edge) * (x1 - poly[:, 0]) / bevel))
    cols = [convex(_bevelled_plate(poly, t, edge, bevel), mat.density)]
    return _flat_head_tool("spatula", p, split, head, cols, "scoop", mat, MATERIALS[p["handle_material"]],
                           p["handle_length"], 0.008)


def _polygon_centroid_y(poly: np.ndarray) -> float:
    """y of the area centroid of the closed polygon ``poly`` (K, 2) (shoelace formula)."""
    x, y = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    c = x * y1 - x1 * y
    return float(((y + y1) * c).sum() / (3.0 * c.sum()))


def _blade_tool(category: str, p: Mapping[str, Any], split: str, poly: np.ndarray, thick: float,
                edge_thick: float | None = None) -> ObjectModel:
    """A blade lying flat (its outline ``poly`` in the xy plane, edge toward −y, spine toward
    +y; the cutting model, ``sim.cutting.EDGE_LOCAL``, relies on that) and a handle from its
    heel toward −x. The handle's axis is 2 mm under the spine less half its width, but at
    least 3 mm on the spine side of the blade's area centroid: a knife's handle is set toward
    the spine (knuckle room under the edge), so a short blade with a wide handle (a paring
    knife) has the handle standing proud of its spine rather than below its edge. With
    ``edge_thick`` the blade is flat-ground: ``thick`` at the spine tapering linearly across
    its height to ``edge_thick`` at the edge (a planar top face, so still convex)."""
    bmat, hmat = MATERIALS[p["material"]], MATERIALS[p["handle_material"]]
    blade = M.extrude_convex(poly, 0.0, thick)
    if edge_thick is not None:
        y0, y1 = float(poly[:, 1].min()), float(poly[:, 1].max())

        def taper(v: np.ndarray) -> np.ndarray:
            out = v.copy()
            out[:, 2] = v[:, 2] / thick * (edge_thick + (thick - edge_thick) * (v[:, 1] - y0) / (y1 - y0))
            return out

        blade = M.map_vertices(blade, taper)
    ln, wd, th = p["handle_length"], p["handle_width"], p["handle_thickness"]
    y_h = max(float(poly[:, 1].max()) - wd / 2 - 0.002, _polygon_centroid_y(poly) + 0.003)
    a = np.radians(p["handle_angle"])
    start = np.array([0.012, y_h, th / 2])
    end = start + ln * np.array([-np.cos(a), 0.0, np.sin(a)])
    handle = M.bar_between(start, end, wd, th, 4.0)
    sh = p["shade"]
    parts = (part("blade", "cut", blade, rgba(p["color"], sh), bmat),
             part("handle", "grasp", handle, rgba(p["handle_color"], sh), hmat))
    cols = [convex(blade[0], bmat.density), convex(handle[0], hmat.density)]
    solids = (Solid(blade, bmat.density), Solid(handle, hmat.density))
    return assemble(category, "tool", p, parts, cols, solids, p["friction"], None, split=split)


def _knife(p: Mapping[str, Any], split: str) -> ObjectModel:
    ln, hb = p["blade_length"], p["blade_height"]
    x = np.linspace(0.4 * ln, ln, 10)
    u = (x - 0.4 * ln) / (0.6 * ln)
    edge = np.stack([x, -hb / 2 + 0.92 * hb * u ** 2], axis=1)
    poly = np.vstack([[[0.0, hb / 2], [0.0, -hb / 2]], edge[:-1], [[ln, hb / 2 - 0.08 * hb]], [[0.85 * ln, hb / 2]]])
    return _blade_tool("knife", p, split, poly, p["blade_thickness"])


def _cleaver(p: Mapping[str, Any], split: str) -> ObjectModel:
    """A vegetable cleaver: a tall rectangular blade with a rounded front corner, flat-ground
    from its 3–4 mm spine to a 0.5 mm edge (as a Chinese cleaver is): 0.22–0.27 kg with the
    handle, within what real vegetable cleavers of this size weigh, where a slab of spine
    thickness would make 0.35–0.45 kg."""
    ln, hb = p["blade_length"], p["blade_height"]
    rc = 0.25 * hb
    ang = np.linspace(-np.pi / 2, 0, 6)
    corner = np.stack([ln - rc + rc * np.cos(ang), -hb / 2 + rc + rc * np.sin(ang)], axis=1)
    poly = np.vstack([[[0.0, hb / 2], [0.0, -hb / 2]], corner, [[ln, hb / 2]]])
    return _blade_tool("cleaver", p, split, poly, p["blade_thickness"], edge_thick=0.0005)


def _brush(p: Mapping[str, Any], split: str) -> ObjectModel:
    hl, hw, hh, hb = p["head_length"], p["head_width"], 0.018, p["bristle_height"]
    mat, bmat = MATERIALS[p["material"]], MATERIALS["bristle"]
    bristles = M.superellipsoid((0.46 * hl, 0.44 * hw, hb / 2), 8.0, 12, 32, (0, 0, hb / 2))
    head = M.superellipsoid((hl / 2, hw / 2, hh / 2), 6.0, 12, 32, (0, 0, hb + hh / 2 - 0.001))
    th, wd = p["handle_thickness"], p["handle_width"]
    hm, pieces, _ = _arched_handle((-hl / 2 + 0.01, hb + 0.55 * hh), p["handle_length"], 0.003, wd, th, 0.3)
    sh = p["shade"]
    parts = (part("bristles", "wipe", bristles, rgba(p["bristle_color"], sh), bmat),
             part("head", "wipe", head, rgba(p["color"], sh), mat),
             part("handle", "grasp", hm, rgba(p["color"], sh * 0.9), mat))
    cols = [convex(bristles[0], bmat.density), convex(head[0], mat.density)] + [convex(q, mat.density) for q in pieces]
    solids = (Solid(bristles, bmat.density), Solid(head, mat.density), Solid(hm, mat.density))
    return assemble("brush", "tool", p, parts, cols, solids, p["friction"], None, split=split)


#: The pinched ridge of a folded cloth: width across it and height above the pad (m).
CLOTH_RIDGE_WIDTH = 0.024
CLOTH_RIDGE_HEIGHT = 0.018


def _cloth(p: Mapping[str, Any], split: str) -> ObjectModel:
    """A dish cloth folded into a pad, as a person folds one to wipe a plate: ``length`` ×
    ``width`` (6–7 × 5–6 cm seen: a 25–30 cm cloth folded four times) × ``thickness`` (the
    folded layers, 1.4–2.4 cm), wiping with its underside, with the cloth bunched up into a
    ridge along the middle of its top to be pinched (:data:`CLOTH_RIDGE_WIDTH` wide,
    :data:`CLOTH_RIDGE_HEIGHT` high, 0.8 × the length long): held over its centre, the pad
    does not turn in the hand. (A 13 × 10 cm pad, the cloth folded only twice, wiped a plate's
    13 cm floor badly: its straight leading edge spans a chord of the curved wall, so where its
    ends meet the wall its middle rides several mm above it and crumbs slip under; a 5–7 cm
    pad's chord error is a third of that.)"""
    ln, wd, t = p["length"], p["width"], p["thickness"]
    mat = MATERIALS[p["material"]]
    rw, rh, rl = CLOTH_RIDGE_WIDTH, CLOTH_RIDGE_HEIGHT, 0.8 * ln
    body = M.superellipsoid((ln / 2, wd / 2, t / 2), 10.0, 10, 40, (0, 0, t / 2))
    fold = M.superellipsoid((rl / 2, rw / 2, rh / 2 + 0.001), 6.0, 10, 40, (0, 0, t + rh / 2 - 0.001))
    sh = p["shade"]
    parts = (part("surface", "wipe", body, rgba(p["color"], sh), mat),
             part("fold", "grasp", fold, rgba(p["color"], sh * 0.88, 0.05), mat))
    cols = [Collision.box((0, 0, t / 2), (ln / 2, wd / 2, t / 2), mat.density),
            Collision.box((0, 0, t + rh / 2 - 0.001), (rl / 2, rw / 2, rh / 2), mat.density)]
    return assemble("cloth", "tool", p, parts, cols, (Solid(body, mat.density), Solid(fold, mat.density)),
                    p["friction"], None, split=split)


def _sponge(p: Mapping[str, Any], split: str) -> ObjectModel:
    ln, wd, h, tp = p["length"], p["width"], p["height"], 0.007
    foam, pad = MATERIALS["foam"], MATERIALS["scourer"]
    body = M.superellipsoid((ln / 2, wd / 2, h / 2), 8.0, 12, 40, (0, 0, h / 2))
    top = M.superellipsoid((0.49 * ln, 0.49 * wd, tp / 2), 10.0, 8, 40, (0, 0, h + tp / 2 - 0.001))
    sh = p["shade"]
    parts = (part("body", "grasp", body, rgba(p["color"], sh), foam),
             part("pad", "wipe", top, rgba(p["pad_color"], sh), pad))
    cols = [Collision.box((0, 0, h / 2), (ln / 2, wd / 2, h / 2), foam.density),
            Collision.box((0, 0, h + tp / 2 - 0.001), (0.49 * ln, 0.49 * wd, tp / 2), pad.density)]
    return assemble("sponge", "tool", p, parts, cols, (Solid(body, foam.density), Solid(top, pad.density)),
                    p["friction"], None, split=split)


# --------------------------------------------------------------------------- declarations

_VESSEL_COLORS_SEEN = ("white", "red", "blue", "cream")
_VESSEL_COLORS_INTRA = ("green", "yellow", "black", "purple", "teal")

#: (name, novel, parameters, builder) of every tool category.
TOOL_SPECS: tuple[tuple[str, bool, tuple[Param, ...], Builder], ...] = (
    ("pan", False, (
        F("diameter", seen=(0.165, 0.19), intra=[(0.15, 0.164), (0.191, 0.2)]),
        F("height", seen=(0.035, 0.045), intra=[(0.028, 0.034), (0.046, 0.052)]),
        F("foot", "", seen=(0.72, 0.8), intra=(0.6, 0.71)),
        F("wall", seen=(0.0028, 0.0035), intra=(0.0022, 0.0027)),
        F("handle_length", seen=(0.11, 0.13), intra=[(0.095, 0.109), (0.131, 0.14)]),
        C("material", seen=("aluminium", "steel"), intra=("cast_iron", "copper")),
        C("handle_material", seen=("bakelite",), intra=("wood", "silicone")),
        C("color", seen=("black", "grey"), intra=("red", "copper", "teal")),
        C("handle_color", seen=("black",), intra=("wood", "red")),
    ) + _common(False), _pan),
    ("spatula", False, (
        F("head_length", seen=(0.07, 0.085), intra=[(0.06, 0.069), (0.086, 0.095)]),
        F("head_width", seen=(0.06, 0.072), intra=[(0.05, 0.059), (0.073, 0.08)]),
        F("handle_length", seen=(0.13, 0.16), intra=[(0.11, 0.129), (0.161, 0.18)]),
        F("handle_width", seen=(0.016, 0.02), intra=(0.021, 0.025)),
        F("handle_thickness", seen=(0.008, 0.01), intra=(0.011, 0.013)),
        C("material", seen=("nylon", "steel"), intra=("silicone", "wood")),
        C("handle_material", seen=("nylon",), intra=("wood", "bamboo")),
        C("color", seen=("black", "silver"), intra=("red", "teal", "light_wood")),
        C("handle_color", seen=("black",), intra=("wood", "red", "white")),
    ) + _common(False), _spatula),
    ("plate", False, (
        F("diameter", seen=(0.18, 0.205), intra=[(0.16, 0.179), (0.206, 0.22)]),
        F("height", seen=(0.018, 0.024), intra=[(0.013, 0.017), (0.025, 0.03)]),
        F("foot", "", seen=(0.55, 0.62), intra=(0.45, 0.54)),
        C("material", seen=("ceramic", "porcelain"), intra=("melamine", "bamboo")),
        C("color", seen=("white", "cream", "blue"), intra=("green", "yellow", "black", "pink")),
    ) + _common(False), _plate),
    ("knife", False, (
        F("blade_length", seen=(0.12, 0.145), intra=[(0.1, 0.119), (0.146, 0.16)]),
        F("blade_height", seen=(0.028, 0.036), intra=[(0.02, 0.027), (0.037, 0.045)]),
        F("blade_thickness", seen=(0.0022, 0.0028), intra=(0.0018, 0.0021)),
        F("handle_length", seen=(0.095, 0.11), intra=[(0.085, 0.094), (0.111, 0.12)]),
        F("handle_width", seen=(0.017, 0.021), intra=(0.022, 0.025)),
        F("handle_thickness", seen=(0.014, 0.017), intra=(0.018, 0.02)),
        F("handle_angle", "deg", seen=(4.0, 6.0), intra=(2.5, 3.9)),
        C("material", seen=("steel",), intra=("steel", "ceramic")),
        C("handle_material", seen=("plastic", "wood"), intra=("bamboo", "bakelite")),
        C("color", seen=("silver",), intra=("black", "white")),
        C("handle_color", seen=("black", "dark_wood"), intra=("red", "light_wood", "teal")),
    ) + _common(False), _knife),
    ("bowl", False, (
        F("diameter", seen=(0.12, 0.145), intra=[(0.11, 0.119), (0.146, 0.16)]),
        F("depth_ratio", "", seen=(0.4, 0.48), intra=(0.3, 0.39)),
        F("foot", "", seen=(0.42, 0.5), intra=(0.33, 0.41)),
        F("wall", seen=(0.0035, 0.0045), intra=(0.0046, 0.0055)),
        C("material", seen=("ceramic", "plastic"), intra=("steel", "wood", "melamine")),
        C("color", seen=_VESSEL_COLORS_SEEN, intra=_VESSEL_COLORS_INTRA),
    ) + _common(False), _bowl),
    ("cloth", False, (
        F("length", seen=(0.06, 0.07), intra=[(0.055, 0.059), (0.071, 0.076)]),
        F("width", seen=(0.05, 0.06), intra=[(0.046, 0.049), (0.061, 0.065)]),
        F("thickness", seen=(0.014, 0.018), intra=(0.019, 0.024)),
        C("material", seen=("cotton",), intra=("microfiber", "linen")),
        C("color", seen=("white", "blue", "red"), intra=("yellow", "green", "purple", "orange")),
    ) + _common(False), _cloth),
    ("fork", False, (
        F("head_width", seen=(0.022, 0.026), intra=[(0.018, 0.0219), (0.0261, 0.03)]),
        F("tine_length", seen=(0.03, 0.036), intra=[(0.024, 0.029), (0.037, 0.042)]),
        F("handle_length", seen=(0.12, 0.14), intra=[(0.1, 0.119), (0.141, 0.15)]),
        F("handle_width", seen=(0.012, 0.015), intra=(0.016, 0.02)),
        F("handle_thickness", seen=(0.006, 0.0075), intra=(0.0076, 0.009)),
        C("material", seen=("steel",), intra=("plastic", "wood")),
        C("color", seen=("silver",), intra=("black", "white", "light_wood")),
        C("handle_color", seen=("silver", "black"), intra=("red", "teal", "light_wood")),
    ) + _common(False), _fork),
    ("mug", False, (
        F("diameter", seen=(0.072, 0.08), intra=[(0.064, 0.0719), (0.0801, 0.085)]),
        F("height", seen=(0.085, 0.1), intra=[(0.07, 0.084), (0.101, 0.11)]),
        F("wall", seen=(0.0035, 0.0045), intra=(0.003, 0.0034)),
        F("handle_reach", seen=(0.022, 0.027), intra=(0.028, 0.032)),
        F("handle_width", seen=(0.012, 0.015), intra=(0.016, 0.019)),
        C("material", seen=("ceramic",), intra=("steel", "enamel", "plastic")),
        C("color", seen=_VESSEL_COLORS_SEEN, intra=_VESSEL_COLORS_INTRA),
    ) + _common(False), _mug),
    ("spoon", False, (
        F("head_length", seen=(0.05, 0.06), intra=[(0.042, 0.049), (0.061, 0.068)]),
        F("head_width_ratio", "", seen=(0.62, 0.72), intra=(0.73, 0.85)),
        F("head_depth", seen=(0.012, 0.015), intra=(0.0151, 0.018)),
        F("handle_length", seen=(0.12, 0.14), intra=[(0.1, 0.119), (0.141, 0.155)]),
        F("handle_width", seen=(0.012, 0.015), intra=(0.016, 0.02)),
        F("handle_thickness", seen=(0.006, 0.0075), intra=(0.0076, 0.009)),
        C("material", seen=("steel",), intra=("plastic", "wood", "bamboo")),
        C("color", seen=("silver",), intra=("white", "light_wood", "black", "red")),
        C("handle_color", seen=("silver", "black"), intra=("light_wood", "red", "teal")),
    ) + _common(False), _spoon),
    ("brush", False, (
        F("head_length", seen=(0.07, 0.085), intra=[(0.06, 0.069), (0.086, 0.095)]),
        F("head_width", seen=(0.04, 0.048), intra=[(0.034, 0.039), (0.049, 0.055)]),
        F("bristle_height", seen=(0.012, 0.016), intra=(0.017, 0.02)),
        F("handle_length", seen=(0.1, 0.12), intra=[(0.08, 0.099), (0.121, 0.13)]),
        F("handle_width", seen=(0.016, 0.02), intra=(0.021, 0.024)),
        F("handle_thickness", seen=(0.01, 0.012), intra=(0.0121, 0.014)),
        C("material", seen=("wood",), intra=("plastic", "bamboo")),
        C("color", seen=("wood", "light_wood"), intra=("blue", "green", "red")),
        C("bristle_color", seen=("beige", "black"), intra=("white", "yellow", "orange")),
    ) + _common(False), _brush),
    ("cup", False, (
        F("diameter", seen=(0.065, 0.074), intra=[(0.058, 0.0649), (0.0741, 0.08)]),
        F("height", seen=(0.085, 0.1), intra=[(0.07, 0.084), (0.101, 0.115)]),
        F("taper", "", seen=(0.75, 0.85), intra=(0.86, 0.97)),
        F("wall", seen=(0.003, 0.004), intra=(0.0041, 0.005)),
        C("material", seen=("plastic", "ceramic"), intra=("steel", "bamboo", "paper")),
        C("color", seen=_VESSEL_COLORS_SEEN, intra=_VESSEL_COLORS_INTRA),
    ) + _common(False), _cup),
    ("pot", False, (
        F("diameter", seen=(0.105, 0.115), intra=[(0.095, 0.1049), (0.1151, 0.12)]),
        F("height", seen=(0.08, 0.095), intra=[(0.065, 0.079), (0.096, 0.105)]),
        F("handle_reach", seen=(0.02, 0.022), intra=(0.0221, 0.024)),
        C("material", seen=("steel", "aluminium"), intra=("enamel", "copper")),
        C("color", seen=("silver", "grey"), intra=("red", "copper", "navy")),
        C("handle_color", seen=("black", "silver"), intra=("black", "wood")),
    ) + _common(False), _pot),
    ("can", False, (
        F("diameter", seen=(0.066, 0.076), intra=[(0.055, 0.0659), (0.0761, 0.083)]),
        F("height", seen=(0.09, 0.11), intra=[(0.07, 0.089), (0.111, 0.12)]),
        C("material", seen=("tin",), intra=("aluminium",)),
        C("color", seen=("red", "green", "blue"), intra=("yellow", "orange", "purple", "white")),
    ) + _common(False), _can),
    # ---- novel categories (inter split only)
    ("ladle", True, (
        F("head_diameter", inter=(0.065, 0.085)),
        F("depth_ratio", "", inter=(0.42, 0.5)),
        F("handle_length", inter=(0.15, 0.19)),
        F("handle_width", inter=(0.013, 0.018)),
        F("handle_thickness", inter=(0.006, 0.008)),
        C("material", inter=("steel", "nylon")),
        C("color", inter=("silver", "black", "red")),
        C("handle_color", inter=("silver", "black", "wood")),
    ) + _common(True), _ladle),
    ("teapot", True, (
        F("diameter", inter=(0.11, 0.13)),
        F("height", inter=(0.09, 0.11)),
        F("opening", "", inter=(0.5, 0.6)),
        F("spout_length", inter=(0.04, 0.055)),
        C("material", inter=("ceramic", "porcelain", "enamel")),
        C("color", inter=("white", "blue", "green", "orange", "cream")),
    ) + _common(True), _teapot),
    ("cleaver", True, (
        F("blade_length", inter=(0.14, 0.17)),
        F("blade_height", inter=(0.075, 0.095)),
        F("blade_thickness", inter=(0.003, 0.004)),
        F("handle_length", inter=(0.1, 0.12)),
        F("handle_width", inter=(0.02, 0.025)),
        F("handle_thickness", inter=(0.016, 0.02)),
        F("handle_angle", "deg", inter=(3.0, 5.0)),
        C("material", inter=("steel",)),
        C("handle_material", inter=("wood", "plastic")),
        C("color", inter=("silver", "grey")),
        C("handle_color", inter=("dark_wood", "black", "wood")),
    ) + _common(True), _cleaver),
    ("basket", True, (
        F("length", inter=(0.15, 0.19)),
        F("width", inter=(0.1, 0.13)),
        F("height", inter=(0.055, 0.075)),
        F("wall", inter=(0.006, 0.008)),
        C("material", inter=("wicker", "rattan", "plastic")),
        C("color", inter=("wicker", "dark_wicker", "white", "grey")),
    ) + _common(True), _basket),
    ("sponge", True, (
        F("length", inter=(0.09, 0.11)),
        F("width", inter=(0.06, 0.072)),
        F("height", inter=(0.022, 0.03)),
        C("color", inter=("yellow", "orange", "pink", "blue")),
        C("pad_color", inter=("scour_green", "navy", "grey")),
    ) + _common(True), _sponge),
    ("wok", True, (
        F("diameter", inter=(0.18, 0.2)),
        F("height", inter=(0.055, 0.07)),
        F("foot", "", inter=(0.32, 0.4)),
        F("wall", inter=(0.0022, 0.0028)),
        F("handle_length", inter=(0.11, 0.13)),
        F("handle_angle", "deg", inter=(12.0, 18.0)),
        C("material", inter=("steel", "cast_iron")),
        C("handle_material", inter=("wood", "bamboo")),
        C("color", inter=("black", "grey")),
        C("handle_color", inter=("wood", "dark_wood")),
    ) + _common(True), _wok),
)
