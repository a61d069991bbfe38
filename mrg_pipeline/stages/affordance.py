"""Stage 5, *affordance*: grasp point and axis, effect point, from part masks and depth.

A method segments the crop of each of the two task boxes into affordance parts (an
``AFFORDANCES`` index per pixel, 0 = background); this stage turns the two part masks into
points, in the image and in the world, using only the recorded depth and camera pose:

* **Lifting.** Pixel (u, v) with depth d (m) is the camera point
  ``((u − cx)·d/fx, (v − cy)·d/fy, d)`` in the optical frame, mapped to the world by the
  camera pose. Pixels without depth are dropped.
* **Which object is grasped.** For scoop, pour, cut, wipe and dump the subject (the tool) is
  grasped and the object is the target; for *contain* the item (the relation's object) is
  grasped and carried into the container (the subject), DESIGN §7.
* **Grasp region**: the grasped object's ``grasp`` pixels, else its ``wrap-grasp`` pixels,
  else its whole mask (foods). The region is first cleaned (:func:`grasp_piece`): a learned
  mask's ``grasp`` label also falls on pixels past the handle's silhouette (the table seen
  through a mug's loop: paper-intra-10's grasp point lifted onto the table) and on other parts
  (a teapot's spout or lid knob, 10–20 cm from its handle: the principal axis of the union lay
  horizontal across the body, so the upright handle was taken for a pot's side loop and the
  pinch failed), so only the largest cluster of its 3-D points is kept, without the pieces cut
  off at depth edges. A GT mask's grasp region is one such cluster (on paper.yaml's 45 oracle
  episodes no point moves).
  A grasped object whose mask is mostly ``support`` (the foods' label, DESIGN §3) is a food
  whatever else a learned mask put on it (:func:`food_mask`): it is grasped as one (``body``);
  not the subject of a tool's relation, which is a tool (paper-intra-11: a knife's crop grown
  into a neighbour labelled ``support`` was grasped as a food, 52 mm off its handle).
  A body is the largest 8-connected blob of its mask (for its grasp, its points and a contain's
  functional part): a detector box wider than its food takes in a neighbour, whose pixels a
  learned mask labels too (paper-val-intra-28: a utensil's 708 px beside a banana's 1,210 turned
  its grasp axis 75° and widened it from 17 to 53 mm).
  The **grasp point** is the "middle" of the region (of its largest 8-connected blob, when it is
  split: the middle of paper-intra-10's mug loop, whose middle a learned mask labelled
  ``support``, lay in the gap, at the body, and the body grasp's approach from it planned no
  variant; of the oracle's GT masks on paper.yaml only paper-intra-09's spoon handle is seen in
  two pieces and its grasp point moves, 3 cm, onto the larger), by one of
  :data:`POINT_CHOICES`: ``centroid`` (the paper's midpoint: the region pixel nearest the
  region's mean pixel), ``medoid`` (the region pixel minimising the summed distance to all
  others) or ``peak`` (the maximum of the region's distance transform: the point deepest
  inside it; of a ridge of equal maxima, the one nearest the region's mean pixel). A food
  (no grasp part) is grasped at the middle of its ridge instead
  (:func:`_ridge_point`): the middle of its visible surface lies on the camera's side.
* **Functional part**: the grasped object's region of the relation's :data:`FUNCTIONAL_PART`;
  for a tool's relation (scoop, cut, wipe) whose other :data:`TOOL_ENDS` labels outnumber its
  own, all of them (:func:`functional_region`: a held-out knife's blade labelled ``scoop`` is
  its blade); where a learned mask shows none of them on a tool, its pixels that are neither
  ``grasp`` nor ``wrap-grasp`` (the working end under another label).
* **Grasp axis**: the principal axis of the grasp region's 3-D points (the right singular
  vector of the centred points with the largest singular value; for a held container's
  ``grasp`` handle, of those outside its body's footprint, ``held_center`` and
  ``held_body_radius``: paper-inter-02's learned handle region went on under the teapot's
  rim, across its body, and tilted the axis of an upright handle 59° from vertical, taken for
  a side loop; the GT handles' axes stay on the same side of 45°), signed to point from the
  grasp region toward the grasped object's functional part (or +x when there is none).
* **Effect point**: the middle of the target's region the relation acts on: its ``contain``
  region (with its ``pour`` rim) for containers (scoop, pour, contain, dump), its surface
  (``contain`` or ``support``) for wipe, the whole body for foods (cut). Unlike the grasp
  point it is taken in 3-D: x, y = the centre of the region's points' horizontal bounding box,
  z = the target's top. Seen at 40° from above, the visible part of a container's interior is
  mostly its far wall, so the 2-D middle of the region lifts to a point a few centimetres
  behind the opening's centre (6 cm on kitchen-demo's bowl); the rim's horizontal extent is
  seen almost whole and centres on the opening. ``effect_px`` is that point projected back.
  The region is first cut at depth edges (:func:`depth_connected`): a learned mask reaches a
  pixel or two past the object's silhouette, and those pixels' depth is the table or wall
  behind it (up to 9 cm behind kitchen-demo's bowl), which would stretch the bounding box; of
  each 8-connected blob of the region, the pieces split off from its largest by a depth step of
  :data:`EFFECT_DEPTH_STEP` or more and smaller than :data:`EFFECT_KEEP_FRACTION` of it are
  dropped. A GT mask's blobs are almost always one piece each (on the SMRD test sets the GT
  masks' effect points move by 1.1, 1.5 and 0 mm at most: seen, intra, inter).
* **Observed geometry** for the motion primitives: each object's top height above the table
  (99th percentile of its points' z); the target's floor (5th percentile of its effect
  region's z: a container's visible inner bottom); the target's radius (half the horizontal extent of its
  effect region; for scoop, where a learned label spilt past the rim onto the outer wall, the
  rim's circle, :func:`spilt_past_rim`, which also gives the effect point's x, y); the offset from the grasp point to the functional part's centroid and that
  part's half width across the grasp axis (for cut, of the blade's points at least
  :data:`BLADE_TABLE_BAND` above the table: a knife's blade lying flat is seen 2–3.5 mm up, and
  a learned mask's spill past its edge, on the table, widened it by 3–5 mm on paper.yaml's
  failing arnet cuts, putting the edge the press aims that much off; for scoop, of a flat
  head's points at least that high where more than :data:`HEAD_TABLE_FRACTION` of them lie
  lower, :func:`flat_head_spill`: a learned ``scoop`` label spills past the head's silhouette
  onto the table, which put paper-seen-09's fork's tip 4 mm beyond its tines and widened it
  2 mm. A flat head (fork, turner: its points at least that high centre at most
  :data:`FLAT_HEAD_MAX_Z` up) is ≥ 1.2 mm thick to its ground edge, so no point of it lies lower;
  a dish's outer wall comes down to the table, so a dish keeps all its points for its width and
  centroid: cut the same way, kitchen-demo's learned spoon head narrowed from 12.3 to 11.2 mm in
  half width, against its GT head's 15.7, and its scoop then hooked the bowl. A dish's length
  and tip are measured on its points above the band, :func:`dish_reach`: no GT dish head of the
  scoop scenes has a point lower, and on the shipped AR-Net's crops the spill past the tip put
  kitchen-demo's learned tip 38 mm ahead of the head's centroid, against the GT's 20, and its
  scoop carried no bead (with the reach: 9);
  the held object's footprint centre (its points'
  horizontal bounding-box centre, on the table; for a container its rim's, which a mug's
  handle does not shift) and body radius about it (handle excluded) and rim radius (half its ``pour`` region's
  horizontal extent, for held containers; a teapot's opening circle fitted apart from its spout,
  :func:`opening_without_spout`; a rim with points beyond that circle but too few for a spout,
  a learned mask's stray ``pour`` pixels, is that circle too: paper-inter-10's teapot rim, 4.8
  cm by its extent, 3.5 cm by the circle, was pinched 13 mm down its shoulder and poured 10 %;
  no GT rim on paper.yaml has such points); the functional part's half length along the grasp
  axis (horizontal). A held container's rim and body are cut at depth edges as the effect
  region is (with learned masks their radii were 5-7 cm too large; on GT masks nothing moves).
* **Contents** of a target container (:func:`contents_point`): the pixels of the target's crop
  that are not the target's (its mask's holes: what lies in it) whose depth lifts to a point
  over its opening, above its floor and below its rim; their centroid, where one 8-connected
  patch of them is a bed (:data:`CONTENTS_MIN_PIXELS`): a learned mask that labels the beads
  as the container leaves only stray pixels along its rim unlabelled, whose centroid put the
  bed's surface at the rim (paper-seen-13, -inter-01, -inter-13: the dip went 30 mm under that,
  18–35 mm over the beads); then none is seen, as in a deep pot. Beads settle to one side of a bowl (the scoop
  primitive takes the contents' height for the bed's surface).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from mrg_pipeline.errors import MrgError
from mrg_pipeline.motion.primitives.scoop import DISH_MIN_Z
from mrg_pipeline.types import AFFORDANCES, Box, Capture, Relation

POINT_CHOICES = ("centroid", "medoid", "peak")

#: The affordance that does the work, per relation, on the grasped object.
FUNCTIONAL_PART = {
    Relation.SCOOP: ("scoop",),
    Relation.POUR: ("pour", "contain"),
    Relation.CUT: ("cut",),
    Relation.CONTAIN: (),
    Relation.WIPE: ("wipe",),
    Relation.DUMP: ("contain", "support"),
}
#: The working ends of the tools held by a handle (the functional parts of scoop, cut and wipe).
#: No tool of the library carries two of them; AffNet confuses them on held-out shapes
#: (paper-val's intra knives: blades labelled ``scoop`` and ``wipe``, 0–12 % ``cut``, so the
#: blade measured 4–27 mm in half length against its GT's 73–79). :func:`functional_region`.
TOOL_ENDS = ("scoop", "cut", "wipe")
#: The labels of a tool's handle (the grasp region's, :func:`_region`).
HANDLE_PARTS = ("grasp", "wrap-grasp")


def tool_relation(relation: Relation) -> bool:
    """Whether the relation's grasped subject is a tool: a handle and a working end (scoop,
    cut, wipe), never a food nor a container."""
    return bool(set(FUNCTIONAL_PART[relation]) & set(TOOL_ENDS))


def working_part(relation: Relation) -> tuple[str, ...]:
    """The labels that can show the grasped object's working end for ``relation``: its
    :data:`FUNCTIONAL_PART`, widened to all of :data:`TOOL_ENDS` for a tool's relation."""
    return TOOL_ENDS if tool_relation(relation) else FUNCTIONAL_PART[relation]


def functional_region(mask: "PartMask", relation: Relation) -> np.ndarray:
    """The pixels of the relation's :data:`FUNCTIONAL_PART` on the grasped object's mask; for a
    tool's relation, of every :data:`TOOL_ENDS` label where the others outnumber the relation's
    own (AR-Net's relation says what the end does; AffNet took it for another kind). Where the
    own label is the larger, the others are strays: paper-intra-03's knife handle, 275 px of
    ``wipe`` against 1,161 of ``cut``, would have stretched its blade over the handle (half
    length 59 → 103 mm)."""
    labels = np.asarray(mask.labels)
    own = np.isin(labels, [AFFORDANCES.index(n) for n in FUNCTIONAL_PART[relation]])
    ends = np.isin(labels, [AFFORDANCES.index(n) for n in working_part(relation)])
    return ends if int(ends.sum()) > 2 * int(own.sum()) else own


def needed_parts(relation: Relation) -> tuple[tuple[str, ...], ...]:
    """The groups of labels the grasped subject's crop must each show for ``relation``: its
    :func:`working_part`, and for a tool's relation also its handle (:data:`HANDLE_PARTS`: a
    detector box can stop short of a tool's handle as well as of its end; paper-inter-11's
    cleaver box held its blade and 29 px of ``grasp``). None for contain (the subject is the
    container, not grasped)."""
    parts = working_part(relation)
    if tool_relation(relation):
        return (parts, HANDLE_PARTS)
    return (parts,) if parts else ()


#: The target's affordance regions the effect point is taken from, in order of preference.
EFFECT_PART = {
    Relation.SCOOP: ("contain", "pour"),
    Relation.POUR: ("contain", "pour"),
    Relation.CUT: ("support",),
    Relation.CONTAIN: ("contain", "pour"),
    Relation.WIPE: ("contain", "support"),
    Relation.DUMP: ("contain", "pour", "support"),
}


#: The parts whose presence on a subject's mask says it affords a relation (the seam of the
#: ``as`` baseline, affordance segmentation only): :func:`subject_affords`.
SUBJECT_PARTS = {
    Relation.SCOOP: ("scoop",),
    Relation.POUR: ("pour",),
    Relation.CUT: ("cut",),
    Relation.CONTAIN: ("contain",),
    Relation.WIPE: ("wipe",),
    Relation.DUMP: ("contain",),
}


def subject_affords(mask: "PartMask", min_pixels: int = 20) -> frozenset[Relation]:
    """The relations a subject affords by its (predicted) part mask: those whose
    :data:`SUBJECT_PARTS` cover at least ``min_pixels`` pixels of the mask."""
    counts = np.bincount(np.asarray(mask.labels, np.int64).ravel(), minlength=len(AFFORDANCES))
    return frozenset(r for r, names in SUBJECT_PARTS.items()
                     if sum(int(counts[AFFORDANCES.index(n)]) for n in names) >= min_pixels)


class AffordanceError(MrgError):
    """The masks hold no usable region (e.g. nothing segmented, or no depth under it)."""


@dataclass(frozen=True)
class PartMask:
    """A crop's affordance segmentation: ``labels[v, u]`` indexes AFFORDANCES for the pixel
    ``(box.x0 + u, box.y0 + v)``; 0 is background."""

    box: Box
    labels: np.ndarray  # (h, w) uint8


@dataclass(frozen=True)
class AffordancePoints:
    """Stage 5's result, in the image and in the world frame (metres)."""

    relation: Relation
    grasped: str  # "subject" or "object"
    grasp_px: tuple[float, float]
    grasp_point: tuple[float, float, float]
    grasp_axis: tuple[float, float, float]  # unit
    effect_px: tuple[float, float]
    effect_point: tuple[float, float, float]
    effect_part: str
    grasped_top_z: float
    target_top_z: float
    target_floor_z: float  # lowest seen point of the effect region (5th percentile of its z)
    target_radius: float
    functional_offset: tuple[float, float, float]  # grasp point → functional part centroid
    functional_half_width: float
    functional_half_length: float  # half the functional part's horizontal extent along the grasp axis
    functional_tip: float  # horizontal distance along the grasp axis from the part's centroid to its far end
    held_center: tuple[float, float, float]
    held_opening_radius: float
    point_choice: str
    subject_mask: PartMask
    object_mask: PartMask
    #: Which part the grasp region is: "grasp", "wrap-grasp", or "body" (no grasp part: foods).
    grasp_part: str = "grasp"
    #: A held container's body radius about ``held_center``, handle excluded (0: none).
    held_body_radius: float = 0.0
    #: Centroid of the target's seen contents (``None``: none seen), see :func:`contents_point`.
    contents_point: tuple[float, float, float] | None = None
    #: Scoop: the target's rim, its seen top over the opening only (a pan's or wok's handle,
    #: outside it, left out); ``None``: ``target_top_z`` (every other relation).
    target_rim_z: float | None = None


def observe(method, capture: Capture, relation: Relation, subject_box: Box, object_box: Box,
            choice: str = "centroid") -> AffordancePoints:
    """Stage 5 as an episode runs it: ``method``'s part masks of the recognised subject's and
    object's boxes (the subject's asked for the parts its relation needs,
    :func:`needed_parts`), then :func:`affordance_points`."""
    return affordance_points(relation, method.segment(capture, subject_box, needed_parts(relation)),
                             method.segment(capture, object_box), capture, choice)


def lift_pixels(us: np.ndarray, vs: np.ndarray, capture: Capture) -> tuple[np.ndarray, np.ndarray]:
    """World points of pixels (u, v) with valid depth, and the boolean of which were valid."""
    d = capture.depth[vs.astype(int), us.astype(int)].astype(float)
    ok = d > 0
    k = capture.intrinsics
    cam = np.column_stack([(us[ok] - k.cx) * d[ok] / k.fx, (vs[ok] - k.cy) * d[ok] / k.fy, d[ok], np.ones(int(ok.sum()))])
    return (cam @ capture.camera_pose.matrix().T)[:, :3], ok


def region_point(region: np.ndarray, choice: str) -> tuple[int, int]:
    """The (row, col) "middle" of a boolean region by ``choice`` (see the module docstring)."""
    rows, cols = np.nonzero(region)
    if rows.size == 0:
        raise AffordanceError("empty affordance region")
    if choice == "centroid":
        k = int(np.argmin((rows - rows.mean()) ** 2 + (cols - cols.mean()) ** 2))
    elif choice == "medoid":
        pts = np.column_stack([rows, cols]).astype(float)
        if len(pts) > 1500:  # subsample candidates and references for large regions (exact enough)
            idx = np.linspace(0, len(pts) - 1, 1500).astype(int)
            cand = pts[idx]
        else:
            idx, cand = np.arange(len(pts)), pts
        ref = pts[np.linspace(0, len(pts) - 1, min(len(pts), 1500)).astype(int)]
        cost = np.sqrt(((cand[:, None, :] - ref[None, :, :]) ** 2).sum(-1)).sum(1)
        k = int(idx[int(np.argmin(cost))])
    elif choice == "peak":
        dist = cv2.distanceTransform(np.pad(region, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
        # a ridge of equal maxima (a bar's midline): the one nearest the region's mean pixel
        pr, pc = np.nonzero(dist >= dist.max() - 1e-6)
        k = int(np.argmin((pr - rows.mean()) ** 2 + (pc - cols.mean()) ** 2))
        return int(pr[k]), int(pc[k])
    else:
        raise AffordanceError(f"unknown point choice {choice!r} (known: {', '.join(POINT_CHOICES)})")
    return int(rows[k]), int(cols[k])


def _region(mask: PartMask, names: tuple[str, ...]) -> tuple[np.ndarray, str]:
    """The first of ``names`` present in the mask, or the whole object ("body")."""
    for name in names:
        region = mask.labels == AFFORDANCES.index(name)
        if region.any():
            return region, name
    return mask.labels > 0, "body"


def _union(mask: PartMask, names: tuple[str, ...]) -> tuple[np.ndarray, str]:
    """The union of the regions of ``names`` present (labelled by the first present)."""
    present = [n for n in names if np.any(mask.labels == AFFORDANCES.index(n))]
    if not present:
        return mask.labels > 0, "body"
    return np.isin(mask.labels, [AFFORDANCES.index(n) for n in present]), present[0]


#: :func:`depth_connected`: neighbouring pixels whose depths differ by this much (m) or more are
#: not connected (a depth edge), and pieces smaller than this fraction of their blob's largest
#: piece are dropped.
EFFECT_DEPTH_STEP = 0.02
EFFECT_KEEP_FRACTION = 0.05


def _components(n: int, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """The connected component of each of ``n`` nodes of the undirected graph with edges
    ``rows[k]``–``cols[k]``."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    return connected_components(coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)), directed=False)[1]


def depth_connected(mask: "PartMask", region: np.ndarray, capture: Capture, step: float = EFFECT_DEPTH_STEP,
                    keep: float = EFFECT_KEEP_FRACTION) -> np.ndarray:
    """The pixels of ``region`` (with depth) without the pieces split off by depth edges: a
    *piece* is a connected part of the 8-connected graph whose edges join neighbouring pixels of
    the region with depths differing by less than ``step``; a piece smaller than ``keep`` × the
    largest piece of its *blob* (its 8-connected part of the region, depth ignored) is dropped.
    Pixels past a learned mask's silhouette, whose depth is the background's, are such pieces;
    a blob apart from the rest (a can lid's opening seen beside its rim) is kept (module docstring)."""
    b = mask.box
    d = capture.depth[int(b.y0):int(b.y0) + region.shape[0], int(b.x0):int(b.x0) + region.shape[1]].astype(float)
    ok = region & (d > 0)
    n = int(ok.sum())
    if n < 2:
        return ok
    h, w = ok.shape
    index = np.full((h, w), -1, np.int64)
    index[ok] = np.arange(n)
    rows, cols = [], []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = (slice(0, h - dy), slice(max(0, -dx), w - max(0, dx)))
        c = (slice(dy, h), slice(max(0, dx), w - max(0, -dx)))
        joined = ok[a] & ok[c] & (np.abs(d[a] - d[c]) < step)
        rows.append(index[a][joined])
        cols.append(index[c][joined])
    r, c = np.concatenate(rows), np.concatenate(cols)
    piece = _components(n, r, c)
    sizes = np.bincount(piece)
    _, blob = cv2.connectedComponents(ok.astype(np.uint8), connectivity=8)
    blob_of = np.zeros(sizes.size, np.int64)  # a piece lies inside one blob
    blob_of[piece] = blob[ok]
    largest = np.zeros(int(blob.max()) + 1)
    np.maximum.at(largest, blob_of, sizes)
    out = np.zeros_like(ok)
    out[ok] = (sizes >= keep * largest[blob_of])[piece]
    return out


def project(point: np.ndarray, capture: Capture) -> tuple[float, float]:
    """The pixel (u, v) of a world point."""
    cam = np.linalg.inv(capture.camera_pose.matrix()) @ np.append(point, 1.0)
    k = capture.intrinsics
    return float(k.fx * cam[0] / cam[2] + k.cx), float(k.fy * cam[1] / cam[2] + k.cy)


def _points(mask: PartMask, region: np.ndarray, capture: Capture) -> np.ndarray:
    v, u = np.nonzero(region)
    pts, _ = lift_pixels(u + mask.box.x0, v + mask.box.y0, capture)
    return pts


def _middle(mask: PartMask, region: np.ndarray, capture: Capture, choice: str) -> tuple[tuple[float, float], np.ndarray]:
    """Image and world coordinates of a region's middle; falls back to the nearest pixel with depth."""
    r, c = region_point(region, choice)
    v_all, u_all = np.nonzero(region & (capture.depth[int(mask.box.y0):int(mask.box.y1) + 1, int(mask.box.x0):int(mask.box.x1) + 1] > 0))
    if v_all.size == 0:
        raise AffordanceError("no depth reading under the affordance region")
    k = int(np.argmin((v_all - r) ** 2 + (u_all - c) ** 2))
    u, v = float(u_all[k] + mask.box.x0), float(v_all[k] + mask.box.y0)
    pts, _ = lift_pixels(np.array([u]), np.array([v]), capture)
    return (u, v), pts[0]


#: Points within this of a body's top (m) form its ridge (see :func:`_ridge_point`).
RIDGE_BAND = 0.004


def _ridge_point(pts: np.ndarray) -> np.ndarray:
    """The middle of a body's ridge: of the points within :data:`RIDGE_BAND` of its top (99th
    percentile of z), the one nearest their horizontal mean. A food has no grasp part, and the
    middle of its *visible* surface lies on the side facing the camera (a 4 cm apple's is 2–3 cm
    off its axis, so the fingers would close over its top); the top of a round or lying
    elongated body is above its axis, seen from any side."""
    top = float(np.percentile(pts[:, 2], 99))
    ridge = pts[pts[:, 2] >= top - RIDGE_BAND]
    if len(ridge) == 0:
        ridge = pts
    m = ridge[:, :2].mean(axis=0)
    return ridge[int(np.argmin(((ridge[:, :2] - m) ** 2).sum(axis=1)))]


#: Top band of a held container's ``pour`` points fitted by its opening's circle (m), the
#: fit's inlier tolerance (m), and the fraction of ``pour`` points beyond the circle (by more
#: than :data:`SPOUT_MARGIN`) that marks a spout.
OPENING_BAND = 0.012
OPENING_TOL = 0.003
SPOUT_MARGIN = 0.008
SPOUT_FRACTION = 0.15


def opening_circle(rim: np.ndarray, top: float) -> tuple[np.ndarray, float] | None:
    """The circle of a held container's opening: its ``pour`` points within :data:`OPENING_BAND`
    of the top fitted by a circle (RANSAC over 3-point circles, fixed seed, then least squares
    on its inliers); ``None`` with fewer than 10 such points or no fit."""
    band = rim[rim[:, 2] >= top - OPENING_BAND][:, :2]
    if len(band) < 10:
        return None
    rng = np.random.default_rng(0)
    best_n, best = 0, None
    for _ in range(300):
        q = band[rng.choice(len(band), 3, replace=False)]
        a = np.c_[2 * q, np.ones(3)]
        if abs(np.linalg.det(a)) < 1e-12:
            continue
        s = np.linalg.solve(a, (q ** 2).sum(axis=1))
        r2 = s[2] + s[:2] @ s[:2]
        if not 0 < r2 < 0.15 ** 2:
            continue
        n = int((np.abs(np.linalg.norm(band - s[:2], axis=1) - np.sqrt(r2)) < OPENING_TOL).sum())
        if n > best_n:
            best_n, best = n, (s[:2], float(np.sqrt(r2)))
    if best is None:
        return None
    inl = band[np.abs(np.linalg.norm(band - best[0], axis=1) - best[1]) < OPENING_TOL]
    s = np.linalg.lstsq(np.c_[2 * inl, np.ones(len(inl))], (inl ** 2).sum(axis=1), rcond=None)[0]
    return s[:2], float(np.sqrt(s[2] + s[:2] @ s[:2]))


def beyond_opening(rim: np.ndarray, circle: tuple[np.ndarray, float]) -> float:
    """Fraction of the rim's points farther than :data:`SPOUT_MARGIN` outside the circle."""
    return float((np.linalg.norm(rim[:, :2] - circle[0], axis=1) > circle[1] + SPOUT_MARGIN).mean())


def opening_without_spout(rim: np.ndarray, top: float) -> tuple[np.ndarray, float] | None:
    """A teapot's ``pour`` region is its opening's rim *and* its spout: the centre and radius of
    the opening alone (:func:`opening_circle`), or ``None`` when no spout is seen: the region
    has a spout if at least :data:`SPOUT_FRACTION` of all its points lie beyond that circle."""
    circle = opening_circle(rim, top)
    if circle is None or beyond_opening(rim, circle) < SPOUT_FRACTION:
        return None
    return circle


#: Fewest pixels of one patch of holes over a target's opening that count as seen contents. A
#: bed of beads is one patch of thousands (GT masks on paper.yaml's and paper-val's scoops:
#: 3274–4787 px in a wok; AffNet's own bed on paper-seen-05: 1143); the stray holes AffNet
#: leaves when it labels a wok's beads ``contain`` are patches of 5–37 px at the rim's height
#: (paper-inter-13: 21 px at z 57 mm under a 58 mm rim; paper-val-inter-01: 37 px at its 63 mm
#: rim), which at 20 px were seen, and the dip stopped 30 mm under the rim, 18–24 mm over the
#: oracle's.
CONTENTS_MIN_PIXELS = 200


def contents_point(target: PartMask, centre: np.ndarray, radius: float, floor: float, rim: float,
                   capture: Capture) -> tuple[float, float, float] | None:
    """Centroid of the target's contents: pixels of its crop outside its mask whose depth lifts
    to within ``radius`` of ``centre`` (horizontally), above ``floor`` + 1 mm and below ``rim``;
    seen only where one 8-connected patch of them has :data:`CONTENTS_MIN_PIXELS` pixels or
    more (the centroid is then of all of them). Contents are a body (a bed of beads, seen as one
    patch); a learned mask that labels the beads as the container (``contain``, ``pour``) leaves
    out of it only stray pixels along its rim, in patches of a few pixels (5 of paper.yaml's 7
    recognised arnet scoops: 10–54 such pixels, in patches of at most 12, mostly at 0.8–1.0 of
    the opening's radius, near the rim's height), whose centroid put the bed's surface at the
    rim: paper-seen-13's at 75.6 mm in an 82 mm pot and paper-inter-01's at 60.8 mm under a
    62 mm rim, and the scoop dipped 30 mm under that, 35 mm over the beads. Each GT mask's
    contents on paper.yaml's scoops are one patch of 1149–4387 pixels (with patches of ≤ 22
    beside it), so no GT contents point moves."""
    holes = target.labels == 0
    if not holes.any() or radius <= 0:
        return None
    v, u = np.nonzero(holes)
    pts, ok = lift_pixels(u + target.box.x0, v + target.box.y0, capture)
    if len(pts) == 0:
        return None
    r = np.linalg.norm(pts[:, :2] - centre[:2], axis=1)
    sel = (r < radius) & (pts[:, 2] > floor + 0.001) & (pts[:, 2] < rim)
    if int(sel.sum()) < CONTENTS_MIN_PIXELS:
        return None
    seen = np.zeros(target.labels.shape, np.uint8)
    seen[v[ok][sel], u[ok][sel]] = 1
    _, blob = cv2.connectedComponents(seen, connectivity=8)
    if int(np.bincount(blob[seen > 0]).max()) < CONTENTS_MIN_PIXELS:
        return None
    return tuple(float(x) for x in pts[sel].mean(axis=0))


#: :func:`grasp_piece`: the single-linkage distance (m) of a grasp region's 3-D points'
#: clusters: the two ends of a mug's loop, split by a mislabelled middle, lie 3.5 cm apart; a
#: teapot's spout and lid knob lie farther than 4.5 cm from its handle (at 6 cm
#: paper-inter-14's knob joined its handle's cluster).
GRASP_LINK = 0.045


def grasp_piece(mask: PartMask, region: np.ndarray, capture: Capture) -> np.ndarray:
    """The grasp region cleaned (module docstring): its pixels with depth, without the pieces
    :func:`depth_connected` drops, reduced to the cluster of its 3-D points (single linkage at
    :data:`GRASP_LINK`) with the most pixels. The region unchanged when nothing of it has depth."""
    from scipy.spatial import cKDTree

    kept = depth_connected(mask, region, capture)
    v, u = np.nonzero(kept)
    if v.size == 0:
        return region
    pts, _ = lift_pixels(u + mask.box.x0, v + mask.box.y0, capture)
    pairs = cKDTree(pts).query_pairs(GRASP_LINK, output_type="ndarray")
    cluster = _components(len(pts), pairs[:, 0], pairs[:, 1])
    best = int(np.argmax(np.bincount(cluster)))
    out = np.zeros_like(region)
    out[v[cluster == best], u[cluster == best]] = True
    return out


#: A blade lying on the table is seen 2–3.5 mm up (its thickness): its ``cut`` points lower than
#: this (m) are the table's, where a learned mask spills past the blade's edge.
BLADE_TABLE_BAND = 0.001
#: Scoop: a flat head's points lower than :data:`BLADE_TABLE_BAND` are the table's when more than
#: this fraction of them lie that low (:func:`flat_head_spill`).
HEAD_TABLE_FRACTION = 0.05
#: Scoop: a head whose points at least :data:`BLADE_TABLE_BAND` up centre at most this high (m) is
#: flat (a fork's, a turner's); higher, a dish: the scoop primitive's own threshold.
FLAT_HEAD_MAX_Z = DISH_MIN_Z
#: Scoop: the target's points up to this far (m) beyond its opening's radius (its wall) give its
#: rim (``AffordancePoints.target_rim_z``).
RIM_BAND = 0.01


def flat_head_spill(head: np.ndarray) -> np.ndarray:
    """A scoop head's 3-D points without the table's where a learned label spilt onto it: those
    under :data:`BLADE_TABLE_BAND`, left out of a flat head (its points at least that high centre
    at most :data:`FLAT_HEAD_MAX_Z` up) when more than :data:`HEAD_TABLE_FRACTION` of its points lie
    that low and at least 3 do not; else ``head`` itself (module docstring)."""
    up, dish = _above_table(head)
    if dish is None or dish or (~up).mean() <= HEAD_TABLE_FRACTION:
        return head
    return head[up]


def dish_reach(head: np.ndarray) -> np.ndarray:
    """The points of a dish head (its points at least :data:`BLADE_TABLE_BAND` up centre above
    :data:`FLAT_HEAD_MAX_Z`) that its length and tip are measured on: those at least that high,
    when 3 are (a learned label's spill onto the table past the tip, 35–249 points on the shipped
    AR-Net's crops, none on a GT dish; module docstring). Any other head: ``head`` itself."""
    up, dish = _above_table(head)
    return head[up] if dish else head


def _above_table(head: np.ndarray) -> tuple[np.ndarray, bool | None]:
    """``(which of a head's points lie at least BLADE_TABLE_BAND up, whether it is a dish)``: a
    dish when those points centre above :data:`FLAT_HEAD_MAX_Z`, else flat; ``None`` when fewer
    than 3 of them are up (nothing to tell the table from the head by)."""
    up = head[:, 2] >= BLADE_TABLE_BAND
    return up, (bool(head[up, 2].mean() > FLAT_HEAD_MAX_Z) if up.sum() >= 3 else None)


def _rim_points(mask: PartMask, capture: Capture) -> np.ndarray:
    """The 3-D points of a mask's ``pour`` (rim) region, cut at depth edges (:func:`depth_connected`)."""
    return _points(mask, depth_connected(mask, mask.labels == AFFORDANCES.index("pour"), capture), capture)


def spilt_past_rim(target: PartMask, e_pts: np.ndarray, top: float, capture: Capture) -> tuple[np.ndarray, float] | None:
    """A scoop target's opening where a learned mask's ``contain``/``pour`` label has spilt past
    its rim onto the outer wall: the circle fitted to its ``pour`` points near its top
    (:func:`opening_circle`) when any of its effect region's points ``e_pts`` lie more than
    :data:`SPOUT_MARGIN` beyond that circle, else ``None`` (the region's extent stands).
    The visible interior lies inside the rim's circle, so such points are the outer wall's:
    paper-seen-13's learned mask labelled 138 points of the pot's near outer wall (66–73 mm up,
    under its 82 mm rim, up to 20 mm beyond the circle), which stretched the opening's radius
    from 52 to 60 mm and moved its centre 8 mm toward the camera. No GT effect region of
    paper.yaml's scoops reaches more than 3.2 mm beyond its rim's circle, so none moves (a pan's
    or wok's rim, whose top band holds its handle, fits no circle and keeps its extent)."""
    rim = _rim_points(target, capture)
    circle = opening_circle(rim, top) if len(rim) else None
    if circle is None or not np.any(np.linalg.norm(e_pts[:, :2] - circle[0], axis=1) > circle[1] + SPOUT_MARGIN):
        return None
    return circle


def _largest_blob(region: np.ndarray) -> np.ndarray:
    """The largest 8-connected blob of a region: a grasp region split in two (a mug's loop whose
    middle a learned mask labelled otherwise) has its middle in the gap, on the body."""
    n, blob = cv2.connectedComponents(region.astype(np.uint8), connectivity=8)
    if n <= 2:
        return region
    return blob == 1 + int(np.argmax(np.bincount(blob[region])[1:]))


def food_mask(mask: PartMask) -> bool:
    """Whether a mask is a food's: more than half its labelled pixels are ``support``, the label
    of every part of a food (paper-inter-12: a learned mask labelled a cucumber's end ``grasp``,
    which was grasped there, off its middle, and dropped; no GT mask of a held tool or
    container on paper.yaml is half ``support``)."""
    labelled = int((mask.labels > 0).sum())
    return labelled > 0 and int((mask.labels == AFFORDANCES.index("support")).sum()) > 0.5 * labelled


def affordance_points(
    relation: Relation, subject: PartMask, obj: PartMask, capture: Capture, choice: str = "centroid"
) -> AffordancePoints:
    """Grasp point/axis and effect point for ``subject —relation→ obj`` (module docstring)."""
    grasped_name = "object" if relation is Relation.CONTAIN else "subject"
    grasped, target = (obj, subject) if grasped_name == "object" else (subject, obj)
    g_region, g_name = _region(grasped, HANDLE_PARTS)
    item = grasped.labels > 0
    if g_name != "body" and not tool_relation(relation) and food_mask(grasped):  # a tool is no food
        g_name = "body"
    elif g_name != "body":
        g_region = grasp_piece(grasped, g_region, capture)
    if g_name == "body":  # a food: its largest blob, without a neighbour the box took in (docstring)
        g_region = item = _largest_blob(item)
    grasp_px, grasp_pt = _middle(grasped, _largest_blob(g_region) if g_name != "body" else g_region, capture, choice)
    g_pts = _points(grasped, g_region, capture)
    all_pts = _points(grasped, item, capture)
    if g_name == "body" and len(all_pts):
        grasp_pt = _ridge_point(all_pts)
        grasp_px = project(grasp_pt, capture)
    f_names = FUNCTIONAL_PART[relation]
    f_region = functional_region(grasped, relation)
    if relation is Relation.CONTAIN:  # the carried item's "functional part" is all of it
        f_region = item
    elif f_names and not f_region.any() and g_name != "body":
        # no working-end label seen: the tool's working end is what is not its handle
        f_region = item & ~np.isin(grasped.labels, [AFFORDANCES.index(n) for n in HANDLE_PARTS])
    f_pts = _points(grasped, f_region, capture) if f_region.any() else np.zeros((0, 3))
    if relation is Relation.CUT and (f_pts[:, 2] >= BLADE_TABLE_BAND).sum() >= 3:
        f_pts = f_pts[f_pts[:, 2] >= BLADE_TABLE_BAND]  # the table beside a flat blade (docstring)
    if relation is Relation.SCOOP:
        f_pts = flat_head_spill(f_pts)  # the table beside a flat head (docstring)
    held_center = np.array([*(all_pts[:, :2].min(axis=0) + all_pts[:, :2].max(axis=0)) / 2, 0.0])
    rim = _rim_points(grasped, capture)
    held_opening = float(np.max(np.ptp(rim[:, :2], axis=0)) / 2) if len(rim) else 0.0
    body_radius = 0.0
    if len(rim):  # a container: its footprint centre is its rim's (a mug's handle is off it)
        held_center = np.array([*(rim[:, :2].min(axis=0) + rim[:, :2].max(axis=0)) / 2, 0.0])
        spouted = opening_without_spout(rim, float(np.percentile(all_pts[:, 2], 99)))
        if spouted is not None:  # a teapot: the opening's circle, its spout left out
            held_center, held_opening = np.array([*spouted[0], 0.0]), spouted[1]
        else:  # a learned rim with stray pixels off its opening's circle: the circle
            circle = opening_circle(rim, float(np.percentile(all_pts[:, 2], 99)))
            if circle is not None and beyond_opening(rim, circle) > 0.0:
                held_center, held_opening = np.array([*circle[0], 0.0]), circle[1]
        body_region = (grasped.labels > 0) & (grasped.labels != AFFORDANCES.index("grasp"))
        if spouted is not None:  # nor its spout
            body_region = np.isin(grasped.labels, [AFFORDANCES.index("wrap-grasp"), AFFORDANCES.index("contain")])
        body = _points(grasped, depth_connected(grasped, body_region, capture), capture)
        if len(body):
            body_radius = float(np.percentile(np.linalg.norm(body[:, :2] - held_center[:2], axis=1), 99))
    axis_pts = g_pts
    if g_name == "grasp" and body_radius > 0 and len(g_pts):
        # a container's handle: the axis of its points outside the body's footprint (docstring)
        out = g_pts[np.linalg.norm(g_pts[:, :2] - held_center[:2], axis=1) > body_radius]
        axis_pts = out if len(out) >= 3 else g_pts
    if len(axis_pts) >= 3:
        centred = axis_pts - axis_pts.mean(axis=0)
        axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    else:
        axis = np.array([1.0, 0.0, 0.0])
    toward = (f_pts.mean(axis=0) if len(f_pts) else all_pts.mean(axis=0)) - grasp_pt
    if np.dot(axis, toward) < 0 or (not len(f_pts) and axis[0] < 0):
        axis = -axis
    offset = (f_pts.mean(axis=0) - grasp_pt) if len(f_pts) else np.zeros(3)
    across = np.cross([0.0, 0.0, 1.0], axis)
    across = across / (np.linalg.norm(across) or 1.0)
    half_width = float(np.ptp(f_pts @ across) / 2) if len(f_pts) else 0.0
    along = np.array([axis[0], axis[1], 0.0])
    along = along / (np.linalg.norm(along) or 1.0)
    reach = dish_reach(f_pts) if relation is Relation.SCOOP else f_pts
    half_length = float(np.ptp(reach @ along) / 2) if len(reach) else 0.0
    tip = float((reach @ along).max() - f_pts.mean(axis=0) @ along) if len(reach) else 0.0
    e_region, e_name = _union(target, EFFECT_PART[relation])
    e_pts = _points(target, depth_connected(target, e_region, capture), capture)
    t_pts = _points(target, target.labels > 0, capture)
    if len(e_pts) == 0:
        raise AffordanceError("no depth reading under the target's effect region")
    top = float(np.percentile(t_pts[:, 2], 99))
    effect_pt = np.array([*(e_pts[:, :2].min(axis=0) + e_pts[:, :2].max(axis=0)) / 2, top])
    radius = float(np.max(np.ptp(e_pts[:, :2], axis=0)) / 2)
    if relation is Relation.SCOOP:  # a learned contain/pour label spilt past the rim: the rim's circle
        opening = spilt_past_rim(target, e_pts, top, capture)
        if opening is not None:
            effect_pt, radius = np.array([*opening[0], top]), opening[1]
    effect_px = project(effect_pt, capture)
    floor_z = float(np.percentile(e_pts[:, 2], 5))
    contents = contents_point(target, effect_pt, radius, floor_z, top, capture)
    rim_z = None
    if relation is Relation.SCOOP:  # the seen top over the opening (+ its wall), handle left out
        over = t_pts[np.linalg.norm(t_pts[:, :2] - effect_pt[:2], axis=1) <= radius + RIM_BAND]
        rim_z = min(top, float(np.percentile(over[:, 2], 99))) if len(over) else None
    return AffordancePoints(
        relation=relation,
        grasped=grasped_name,
        grasp_px=grasp_px,
        grasp_point=tuple(float(x) for x in grasp_pt),
        grasp_axis=tuple(float(x) for x in axis / np.linalg.norm(axis)),
        effect_px=effect_px,
        effect_point=tuple(float(x) for x in effect_pt),
        effect_part=e_name,
        grasped_top_z=float(np.percentile(all_pts[:, 2], 99)) if len(all_pts) else float(grasp_pt[2]),
        target_top_z=top,
        target_floor_z=floor_z,
        target_radius=radius,
        functional_offset=tuple(float(x) for x in offset),
        functional_half_width=half_width,
        functional_half_length=half_length,
        functional_tip=tip,
        held_center=tuple(float(x) for x in held_center),
        held_opening_radius=held_opening,
        point_choice=choice,
        subject_mask=subject,
        object_mask=obj,
        grasp_part=g_name,
        held_body_radius=body_radius,
        contents_point=contents,
        target_rim_z=rim_z,
    )  # type: ignore[arg-type]
