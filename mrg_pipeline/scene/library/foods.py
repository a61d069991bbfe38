"""Food categories (seen / intra: apple, banana, carrot, tomato, bread; inter: lemon, cucumber).

Foods carry no affordance of their own: every part is labelled ``support`` (they are what
tools act on). Round foods get a flattened base, elongated ones a sheared flat underside,
so that each rests without rolling in its natural pose.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

import numpy as np

from mrg_pipeline.scene.library import mesh as M
from mrg_pipeline.scene.library.model import ObjectModel, Solid, assemble
from mrg_pipeline.scene.library.params import C, F, Param
from mrg_pipeline.scene.library.parts import Material, convex, part, rgba

Builder = Callable[[Mapping[str, Any], str], ObjectModel]

FRICTION = F("friction", "", seen=(0.8, 1.0), intra=(0.6, 0.79))
SHADE = F("shade", "", seen=(0.88, 1.12), intra=(0.88, 1.12))
FRICTION_INTER = F("friction", "", inter=(0.65, 1.0))
SHADE_INTER = F("shade", "", inter=(0.88, 1.12))

_FLESH: dict[str, Material] = {
    "apple": Material(820, 0.35, 0.0), "tomato": Material(980, 0.2, 0.0), "banana": Material(950, 0.55, 0.0),
    "carrot": Material(1030, 0.6, 0.0), "bread": Material(250, 0.9, 0.0), "lemon": Material(900, 0.45, 0.0),
    "cucumber": Material(960, 0.4, 0.0),
}
_STEM = Material(600, 0.8, 0.0)

#: Cut resistance R of each food (N): the force a blade's edge meets while it advances through
#: the flesh (the cutting model of :mod:`mrg_pipeline.sim.cutting`; PhysX cannot fracture a
#: body). Estimates, not measurements: a steady push-cut needs F ≈ G·w, the work of fracture
#: G of the flesh (of order 10² J/m² for fruit and vegetable tissue) times the engaged edge
#: length w (the food's 3–7 cm width), plus about 1 N to burst the skin under a sharp edge
#: (≈ 1 MPa bursting stress of apple skin on a 10 µm wide edge 10 cm long) — a few newtons, what
#: a person feels pressing a sharp kitchen knife through it, ordered by firmness.
CUT_RESISTANCE_N: dict[str, float] = {
    "carrot": 5.0, "apple": 4.0, "lemon": 3.0, "cucumber": 3.0, "tomato": 2.0, "banana": 2.0, "bread": 1.5,
}
#: Cut resistance of a food category missing from :data:`CUT_RESISTANCE_N` (N).
DEFAULT_CUT_RESISTANCE_N = 4.0


def _round_fruit(category: str, p: Mapping[str, Any], split: str, dimple: float, top: str) -> ObjectModel:
    """A fruit of revolution: r = R sin t, z = (H/2)(1 − cos t), t ∈ [0, π], with the base
    clipped flat at 4 % of H and a Gaussian dimple of depth ``dimple``·H at the top."""
    r, h = p["diameter"] / 2, p["diameter"] * p["height_ratio"]
    t = np.linspace(0, np.pi, 28)
    z = h / 2 * (1 - np.cos(t)) - dimple * h * np.exp(-(((np.pi - t) / 0.45) ** 2))
    zf = 0.04 * h
    prof = np.stack([r * np.sin(t), np.maximum(z, zf) - zf], axis=1)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(prof, axis=0), axis=1) > 1e-6])
    body = M.lathe(prof[keep], 40)
    top_z = float(prof[-1, 1])
    mat = _FLESH[category]
    parts = [part("body", "support", body, rgba(p["color"], p["shade"]), mat)]
    solids = [Solid(body, mat.density)]
    if top == "stem":
        stem = M.bar_between((0, 0, top_z - 0.003), (0.002, 0, top_z + 0.012), 0.004, 0.004, 2.5)
        parts.append(part("stem", "support", stem, rgba("stem_brown"), _STEM))
        solids.append(Solid(stem, _STEM.density))
    else:
        calyx = M.superellipsoid((0.3 * r, 0.3 * r, 0.002), 1.3, 8, 10, (0, 0, top_z + 0.0008))
        parts.append(part("calyx", "support", calyx, rgba("leaf_green"), _STEM))
        solids.append(Solid(calyx, _STEM.density))
    cols = [convex(body[0], mat.density)]
    return assemble(category, "food", p, tuple(parts), cols, solids, p["friction"], None, split=split)


def _apple(p: Mapping[str, Any], split: str) -> ObjectModel:
    return _round_fruit("apple", p, split, 0.08, "stem")


def _tomato(p: Mapping[str, Any], split: str) -> ObjectModel:
    return _round_fruit("tomato", p, split, 0.05, "calyx")


def _elongated(category: str, p: Mapping[str, Any], split: str, radius_fn: Callable[[np.ndarray], np.ndarray],
               length: float, z_scale: float, bend_radius: float | None = None,
               extra: tuple = ()) -> ObjectModel:
    """A body of revolution about x with radius r(u), u = x/L + ½ ∈ [0, 1], squashed by
    ``z_scale`` and sheared z' = z + z_scale·r(u) so its underside is the line z = 0, then
    clipped by 8 % of the section height into a flat strip (no rolling); optionally bent around a circle of ``bend_radius`` in the xy plane."""
    u = np.linspace(0, 1, 30)
    r = radius_fn(u)
    r[0] = r[-1] = 0.0
    prof = np.stack([r, u * length - length / 2], axis=1)
    m = M.transform(M.lathe(prof, 28), M.Z_TO_X)  # axis z → x (x = former z)

    def shear(v: np.ndarray) -> np.ndarray:
        uu = np.clip(v[:, 0] / length + 0.5, 0, 1)
        out = v.copy()
        lift = z_scale * np.interp(uu, u, r)
        out[:, 2] = v[:, 2] * z_scale + lift
        flat = 0.08 * lift  # cut a flat strip under the body so it cannot roll
        out[:, 2] = np.maximum(out[:, 2], flat) - flat
        return out

    m = M.map_vertices(m, shear)
    if bend_radius is not None:
        m = M.bend(m, bend_radius)
    mat = _FLESH[category]
    parts = [part("body", "support", m, rgba(p["color"], p["shade"]), mat)]
    solids = [Solid(m, mat.density)]
    for name, mesh, color in extra:
        parts.append(part(name, "support", mesh, rgba(color), _STEM))
        solids.append(Solid(mesh, _STEM.density))
    cols = [convex(m[0], mat.density)]
    return assemble(category, "food", p, tuple(parts), cols, solids, p["friction"], None, split=split)


def _banana(p: Mapping[str, Any], split: str) -> ObjectModel:
    ln, rr = p["length"], p["diameter"] / 2
    tip = M.bar_between((ln / 2 - 0.012, 0, rr * 0.55), (ln / 2 + 0.01, 0, rr * 0.6), 0.007, 0.007, 3.0)
    tip = M.bend(tip, ln / p["curvature"])
    return _elongated("banana", p, split, lambda u: rr * np.sin(np.pi * u) ** 0.55, ln, 0.9,
                      ln / p["curvature"], (("stem", tip, "stem_brown"),))


def _carrot(p: Mapping[str, Any], split: str) -> ObjectModel:
    ln, rr = p["length"], p["diameter"] / 2
    leaves = M.bar_between((-ln / 2 + 0.003, 0, rr * 0.9), (-ln / 2 - 0.018, 0, rr * 1.2), 0.012, 0.007, 2.5)
    fn = lambda u: rr * np.minimum(1.0, np.sqrt(u / 0.04)) * (1 - 0.88 * u ** 1.1)  # noqa: E731
    return _elongated("carrot", p, split, fn, ln, 0.9, None, (("leaves", leaves, "leaf_green"),))


def _lemon(p: Mapping[str, Any], split: str) -> ObjectModel:
    rr = p["diameter"] / 2
    ln = p["diameter"] * p["length_ratio"]
    return _elongated("lemon", p, split, lambda u: rr * np.sin(np.pi * u) ** 0.7, ln, 0.94)


def _cucumber(p: Mapping[str, Any], split: str) -> ObjectModel:
    ln, rr = p["length"], p["diameter"] / 2
    fn = lambda u: rr * np.minimum(1.0, np.minimum(u, 1 - u) / 0.1) ** 0.5  # noqa: E731
    return _elongated("cucumber", p, split, fn, ln, 0.92, ln / 0.35)


def _bread(p: Mapping[str, Any], split: str) -> ObjectModel:
    """A roll: the half superellipse r = R cos^{0.8} t, z = H sin^{0.8} t, t ∈ [0, π/2], on a
    flat base, stretched along x by ``elongation``."""
    rr, h = p["width"] / 2, p["height"]
    t = np.linspace(0, np.pi / 2, 14)
    prof = np.vstack([[0.0, 0.0], np.stack([rr * np.cos(t) ** 0.8, h * np.sin(t) ** 0.8], axis=1)])
    prof[-1, 0] = 0.0
    m = M.transform(M.lathe(prof, 40), scale=(p["elongation"], 1.0, 1.0))
    mat = _FLESH["bread"]
    parts = (part("body", "support", m, rgba(p["color"], p["shade"]), mat),)
    return assemble("bread", "food", p, parts, [convex(m[0], mat.density)], [Solid(m, mat.density)],
                    p["friction"], None, split=split)


#: (name, novel, parameters, builder) of every food category.
FOOD_SPECS: tuple[tuple[str, bool, tuple[Param, ...], Builder], ...] = (
    ("apple", False, (
        F("diameter", seen=(0.07, 0.082), intra=[(0.058, 0.069), (0.083, 0.09)]),
        F("height_ratio", "", seen=(0.85, 0.95), intra=(0.75, 0.84)),
        C("color", seen=("apple_red", "apple_dark"), intra=("apple_green", "apple_yellow")),
        FRICTION, SHADE), _apple),
    ("banana", False, (
        F("length", seen=(0.11, 0.13), intra=[(0.09, 0.109), (0.131, 0.145)]),
        F("diameter", seen=(0.03, 0.034), intra=[(0.026, 0.0299), (0.0341, 0.037)]),
        F("curvature", "rad", seen=(0.8, 1.0), intra=(0.55, 0.79)),
        C("color", seen=("banana_yellow",), intra=("banana_green", "banana_brown")),
        FRICTION, SHADE), _banana),
    ("carrot", False, (
        F("length", seen=(0.1, 0.12), intra=[(0.085, 0.099), (0.121, 0.135)]),
        F("diameter", seen=(0.026, 0.032), intra=[(0.022, 0.0259), (0.0321, 0.036)]),
        C("color", seen=("carrot_orange",), intra=("carrot_purple", "carrot_yellow")),
        FRICTION, SHADE), _carrot),
    ("tomato", False, (
        F("diameter", seen=(0.055, 0.068), intra=[(0.042, 0.054), (0.069, 0.08)]),
        F("height_ratio", "", seen=(0.75, 0.85), intra=(0.86, 0.95)),
        C("color", seen=("tomato_red",), intra=("tomato_orange", "tomato_yellow", "tomato_green")),
        FRICTION, SHADE), _tomato),
    ("bread", False, (
        F("width", seen=(0.06, 0.068), intra=[(0.052, 0.059), (0.069, 0.075)]),
        F("height", seen=(0.038, 0.045), intra=[(0.03, 0.037), (0.046, 0.052)]),
        F("elongation", "", seen=(1.2, 1.35), intra=[(1.0, 1.19), (1.36, 1.5)]),
        C("color", seen=("crust_golden", "crust_brown"), intra=("crust_dark", "crust_pale")),
        FRICTION, SHADE), _bread),
    ("lemon", True, (
        F("diameter", inter=(0.05, 0.06)),
        F("length_ratio", "", inter=(1.2, 1.4)),
        C("color", inter=("lemon_yellow", "lime_green")),
        FRICTION_INTER, SHADE_INTER), _lemon),
    ("cucumber", True, (
        F("length", inter=(0.11, 0.14)),
        F("diameter", inter=(0.03, 0.038)),
        C("color", inter=("cucumber_green", "cucumber_light")),
        FRICTION_INTER, SHADE_INTER), _cucumber),
)
