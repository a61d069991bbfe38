"""The relation rules that produce a scene's ground-truth MRG.

Each category has *attributes* (the relations it can be the subject of) and *roles* (the
relations it can be the object of), refined from DESIGN §5. The GT MRG of a scene is every
ordered pair (i, j), i ≠ j, such that

1. some relation r is in ``attributes(i) ∩ roles(j)``, and
2. the pair's geometry allows r (:func:`geometry_allows`):

   * **scoop** (i → j): i's scoop head fits j's opening, ``w_head ≤ 0.8 · 2 r_open(j)``, and j
     is at least 3 cm deep inside.
   * **pour** (i → j): j's interior holds what i holds, ``V(i) ≤ 1.5 · V(j)``, and j's opening
     is at least 2.5 cm in radius (it can be aimed at).
   * **cut** (i → j): i's blade is longer than 60 % of j's footprint diameter.
   * **contain** (i → j): j fits in i's opening, ``r_fit(j) ≤ 0.9 · r_open(i)``, where
     ``r_fit`` is half the narrower horizontal extent of j (a utensil stands in a cup); and a
     food fits under i's rim height plus half its own height.
   * **wipe** (i → j): j's surface is at least as wide as i's wiping part is narrow — always
     true for the library's sizes, stated for completeness: ``w_wipe(i) ≤ 2 r_foot(j)``.
   * **dump** (i → j): j's opening is at least 40 % of i's footprint radius, so what falls off
     i lands in j.

The table is versioned (:data:`RULES_VERSION`), recorded in every episode's ``/scene``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from mrg_pipeline.types import Relation, Triplet

if TYPE_CHECKING:
    from mrg_pipeline.scene.library.model import ObjectModel

RULES_VERSION = "mrg-rules/1"

S, P, C, K, W, D = (Relation.SCOOP, Relation.POUR, Relation.CUT, Relation.CONTAIN, Relation.WIPE, Relation.DUMP)


@dataclass(frozen=True)
class CategoryRelations:
    """What a category affords: relations as subject (attributes) and as object (roles)."""

    attributes: frozenset[Relation]
    roles: frozenset[Relation]


def _cr(attributes: Sequence[Relation], roles: Sequence[Relation]) -> CategoryRelations:
    return CategoryRelations(frozenset(attributes), frozenset(roles))


_FOOD = _cr((), (C, K))

#: attributes (as subject) and roles (as object) per category; novel ones are inter-only.
RELATION_TABLE: dict[str, CategoryRelations] = {
    "spoon": _cr((S,), (K,)),
    "spatula": _cr((S,), (K,)),
    "fork": _cr((S,), (K,)),
    "ladle": _cr((S,), (K,)),
    "knife": _cr((C,), ()),
    "cleaver": _cr((C,), ()),
    "cup": _cr((P, K), (P, W)),
    "mug": _cr((P, K), (P, W)),
    "can": _cr((P,), ()),
    "teapot": _cr((P,), ()),
    "bowl": _cr((P, K), (S, P, W, D)),
    "pot": _cr((P, K), (S, P, W, D)),
    "pan": _cr((K, D), (S, P, W, D)),
    "wok": _cr((K, D), (S, P, W, D)),
    "plate": _cr((K, D), (W, D)),
    "basket": _cr((K,), (D,)),
    "cloth": _cr((W,), ()),
    "brush": _cr((W,), ()),
    "sponge": _cr((W,), ()),
}


def category_relations(category: str, kind: str) -> CategoryRelations:
    """A category's attributes and roles; every food has the food roles (cut, contain)."""
    if kind == "food":
        return RELATION_TABLE.get(category, _FOOD)
    return RELATION_TABLE[category]


def relations_of(model: "ObjectModel") -> CategoryRelations:
    return category_relations(model.category, model.kind)


def _part_points(model: "ObjectModel", affordances: Sequence[str]) -> np.ndarray:
    pts = [p.vertices for p in model.parts if p.affordance in affordances]
    return np.concatenate(pts, axis=0) if pts else np.zeros((0, 3), dtype=np.float32)


def _all_points(model: "ObjectModel") -> np.ndarray:
    return np.concatenate([p.vertices for p in model.parts], axis=0)


def _horizontal_extents(points: np.ndarray) -> tuple[float, float]:
    """(narrow, wide) horizontal extents of a point set, along its principal axes."""
    if len(points) == 0:
        return 0.0, 0.0
    xy = points[:, :2] - points[:, :2].mean(axis=0)
    _, _, vt = np.linalg.svd(xy, full_matrices=False)
    proj = xy @ vt.T
    ext = np.sort(proj.max(axis=0) - proj.min(axis=0))
    return float(ext[0]), float(ext[-1])


def interior_volume(model: "ObjectModel") -> float:
    return float(model.interior.volume) if model.interior is not None else 0.0


def interior_depth(model: "ObjectModel") -> float:
    it = model.interior
    return float(it.z_top - it.z_bottom) if it is not None else 0.0


def fit_radius(model: "ObjectModel") -> float:
    """Half the narrower horizontal extent: what must pass through an opening."""
    return 0.5 * _horizontal_extents(_all_points(model))[0]


def geometry_allows(relation: Relation, subject: "ObjectModel", obj: "ObjectModel") -> bool:
    """The geometric test of the module docstring for ``subject —relation→ obj``."""
    if relation is Relation.SCOOP:
        head_w = _horizontal_extents(_part_points(subject, ("scoop",)))[0]
        return obj.opening_radius > 0 and head_w <= 0.8 * 2 * obj.opening_radius and interior_depth(obj) >= 0.03
    if relation is Relation.POUR:
        v_s, v_o = interior_volume(subject), interior_volume(obj)
        return v_s > 0 and v_o > 0 and v_s <= 1.5 * v_o and obj.opening_radius >= 0.025
    if relation is Relation.CUT:
        blade = _horizontal_extents(_part_points(subject, ("cut",)))[1]
        return blade >= 0.6 * 2 * obj.footprint_radius
    if relation is Relation.CONTAIN:
        if subject.opening_radius <= 0 or fit_radius(obj) > 0.9 * subject.opening_radius:
            return False
        if obj.kind == "food":
            return obj.height <= interior_depth(subject) + 0.5 * obj.height + 0.04
        return True
    if relation is Relation.WIPE:
        wipe_w = _horizontal_extents(_part_points(subject, ("wipe",)))[0]
        return wipe_w <= 2 * obj.footprint_radius
    if relation is Relation.DUMP:
        return obj.opening_radius >= 0.4 * subject.footprint_radius
    raise AssertionError(relation)


def gt_triplets(models: Sequence["ObjectModel"]) -> tuple[Triplet, ...]:
    """Every GT triplet (i, r, j) of a scene, sorted by (i, j, r)."""
    out = []
    for i, mi in enumerate(models):
        attrs = relations_of(mi).attributes
        for j, mj in enumerate(models):
            if i == j:
                continue
            for r in sorted(attrs & relations_of(mj).roles):
                if geometry_allows(r, mi, mj):
                    out.append(Triplet(i, r, j))
    return tuple(out)
