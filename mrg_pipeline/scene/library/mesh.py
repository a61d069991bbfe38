"""Triangle-mesh primitives in numpy for the procedural object library.

Every primitive returns ``(vertices, triangles)``: ``float32 (N, 3)`` positions in metres and
``uint32 (M, 3)`` vertex indices, wound counter-clockwise seen from outside, so that the face
normal ``(b - a) × (c - a)`` points out of the solid. Primitives that describe a solid are
*closed*: every undirected edge is shared by exactly two triangles, used once in each
direction (see :func:`is_closed`), so :func:`signed_volume` gives the enclosed volume.

Conventions of the surfaces of revolution (:func:`lathe`): a profile is a polyline of
``(r, z)`` points in the half-plane ``r ≥ 0``; it is revolved about the z axis. A profile
walked "counter-clockwise" in the (r, z) plane (bottom centre → outwards → up → inwards
back to the axis) gives outward normals. Points with ``r = 0`` become single pole vertices,
so a profile that starts and ends on the axis gives a closed surface.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

Mesh = tuple[np.ndarray, np.ndarray]

_POLE_EPS = 1e-9


def _pack(vertices: np.ndarray, triangles: np.ndarray) -> Mesh:
    return (
        np.ascontiguousarray(vertices, dtype=np.float32).reshape(-1, 3),
        np.ascontiguousarray(triangles, dtype=np.uint32).reshape(-1, 3),
    )


# --------------------------------------------------------------------------- measures


def signed_volume(mesh: Mesh) -> float:
    """Enclosed volume by the divergence theorem: V = Σ_faces a·(b×c) / 6 (positive outward)."""
    v = mesh[0].astype(np.float64)
    t = mesh[1].astype(np.int64)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def surface_area(mesh: Mesh) -> float:
    """Σ_faces |(b−a)×(c−a)| / 2."""
    return float(face_areas(mesh).sum())


def face_areas(mesh: Mesh) -> np.ndarray:
    v = mesh[0].astype(np.float64)
    t = mesh[1].astype(np.int64)
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    return np.linalg.norm(n, axis=1) / 2.0


def edge_points(vertices: np.ndarray, triangles: np.ndarray, spacing: float) -> np.ndarray:
    """Points strictly between the ends of every undirected edge of ``triangles``, evenly
    spaced so that no two consecutive points of an edge (its ends included) are more than
    ``spacing`` apart: an edge of length L gets ``ceil(L / spacing) − 1`` points. With the
    vertices themselves this samples a mesh's edges (a straight blade is one edge between two
    vertices, so a food under its middle must still meet a sample)."""
    v = np.asarray(vertices, dtype=float)
    t = np.asarray(triangles, dtype=int)
    out = [np.zeros((0, 3))]
    for a, b in np.unique(np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1), axis=0):
        n = int(np.ceil(np.linalg.norm(v[b] - v[a]) / spacing))
        if n > 1:
            out.append(v[a] + np.linspace(0.0, 1.0, n + 1)[1:-1, None] * (v[b] - v[a]))
    return np.concatenate(out)


def is_closed(mesh: Mesh) -> bool:
    """True when every directed edge (a→b) has exactly one partner (b→a) and none repeats.

    That is the condition for a consistently oriented, watertight (2-manifold-edged) surface.
    """
    t = mesh[1].astype(np.int64)
    if len(t) == 0:
        return False
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    if np.any(e[:, 0] == e[:, 1]):
        return False
    n = int(t.max()) + 1
    fwd = e[:, 0] * n + e[:, 1]
    rev = e[:, 1] * n + e[:, 0]
    if len(np.unique(fwd)) != len(fwd):
        return False
    return bool(np.array_equal(np.sort(fwd), np.sort(rev)))


def orient_outward(mesh: Mesh) -> Mesh:
    """Flip every triangle of a closed mesh whose signed volume is negative."""
    if signed_volume(mesh) < 0:
        return _pack(mesh[0], mesh[1][:, ::-1])
    return mesh


# --------------------------------------------------------------------------- composition


def merge(*meshes: Mesh) -> Mesh:
    """Concatenate meshes into one (indices offset; surfaces are not welded)."""
    vs, ts, off = [], [], 0
    for v, t in meshes:
        vs.append(np.asarray(v, dtype=np.float32).reshape(-1, 3))
        ts.append(np.asarray(t, dtype=np.int64).reshape(-1, 3) + off)
        off += len(vs[-1])
    if not vs:
        return _pack(np.zeros((0, 3)), np.zeros((0, 3)))
    return _pack(np.concatenate(vs), np.concatenate(ts))


def transform(mesh: Mesh, matrix: np.ndarray | None = None, translate: Sequence[float] = (0, 0, 0),
              scale: Sequence[float] | float = 1.0) -> Mesh:
    """x' = M · (s ⊙ x) + t. A reflection (det < 0) reverses the winding to keep normals outward."""
    s = np.broadcast_to(np.asarray(scale, dtype=np.float64), (3,))
    m = np.eye(3) if matrix is None else np.asarray(matrix, dtype=np.float64)[:3, :3]
    v = (mesh[0].astype(np.float64) * s) @ m.T + np.asarray(translate, dtype=np.float64)
    t = mesh[1]
    if np.linalg.det(m) * np.prod(s) < 0:
        t = t[:, ::-1]
    return _pack(v, t)


def rot_x(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


#: Rotation taking the z axis onto the x axis (a proper rotation about y by +90°).
Z_TO_X = rot_y(np.pi / 2)


# --------------------------------------------------------------------------- primitives


def lathe(profile: Sequence[Sequence[float]], segments: int = 48) -> Mesh:
    """Revolve a profile polyline of (r, z) points about the z axis.

    Ring ``i`` holds the points (r_i cos θ_j, r_i sin θ_j, z_i), θ_j = 2πj / segments;
    a point with r_i = 0 is one pole vertex. Consecutive rings are joined by quads (two
    triangles), a ring and a pole by a fan. Open profiles give open surfaces (used for
    the parts of a shell); profiles from axis to axis give closed solids.
    """
    prof = np.asarray(profile, dtype=np.float64).reshape(-1, 2)
    if len(prof) < 2:
        raise ValueError("a lathe profile needs at least two points")
    if np.any(prof[:, 0] < -_POLE_EPS):
        raise ValueError("lathe profile radii must be >= 0")
    theta = 2.0 * np.pi * np.arange(segments) / segments
    cos, sin = np.cos(theta), np.sin(theta)
    verts: list[np.ndarray] = []
    rings: list[np.ndarray] = []  # vertex indices per profile point (len 1 for a pole)
    n = 0
    for r, z in prof:
        if r <= _POLE_EPS:
            verts.append(np.array([[0.0, 0.0, z]]))
            rings.append(np.array([n]))
            n += 1
        else:
            verts.append(np.stack([r * cos, r * sin, np.full(segments, z)], axis=1))
            rings.append(n + np.arange(segments))
            n += segments
    tris: list[np.ndarray] = []
    j = np.arange(segments)
    jn = (j + 1) % segments
    for a, b in zip(rings[:-1], rings[1:]):
        if len(a) == 1 and len(b) == 1:
            continue
        if len(a) == 1:
            tris.append(np.stack([np.full(segments, a[0]), b[jn], b[j]], axis=1))
        elif len(b) == 1:
            tris.append(np.stack([a[j], a[jn], np.full(segments, b[0])], axis=1))
        else:
            tris.append(np.stack([a[j], a[jn], b[j]], axis=1))
            tris.append(np.stack([a[jn], b[jn], b[j]], axis=1))
    return _pack(np.concatenate(verts), np.concatenate(tris) if tris else np.zeros((0, 3)))


def cylinder(radius: float, height: float, segments: int = 32, z0: float = 0.0) -> Mesh:
    """A closed cylinder on z ∈ [z0, z0 + height] (volume πr²h up to the polygon's area)."""
    return lathe([(0, z0), (radius, z0), (radius, z0 + height), (0, z0 + height)], segments)


def box(size: Sequence[float], center: Sequence[float] = (0, 0, 0)) -> Mesh:
    """An axis-aligned closed box of edge lengths ``size`` centred at ``center``."""
    h = np.asarray(size, dtype=np.float64) / 2.0
    c = np.asarray(center, dtype=np.float64)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
    v = corners * h + c
    # index = 4*ix + 2*iy + iz
    t = np.array([
        [0, 1, 3], [0, 3, 2],  # x = -1
        [4, 6, 7], [4, 7, 5],  # x = +1
        [0, 4, 5], [0, 5, 1],  # y = -1
        [2, 3, 7], [2, 7, 6],  # y = +1
        [0, 2, 6], [0, 6, 4],  # z = -1
        [1, 5, 7], [1, 7, 3],  # z = +1
    ])
    return _pack(v, t)


def superellipsoid(radii: Sequence[float], exponent: float = 2.0, rings: int = 16,
                   segments: int = 32, center: Sequence[float] = (0, 0, 0)) -> Mesh:
    """The surface ‖x / radii‖_p = 1 (p = ``exponent``): p = 2 an ellipsoid, large p a box.

    Built by projecting the vertices of a UV sphere radially onto the unit p-sphere,
    q = s / ‖s‖_p, then scaling by ``radii``; the topology (and closedness) is the sphere's.
    """
    phi = np.linspace(0.0, np.pi, rings + 1)
    sphere = lathe(np.stack([np.sin(phi), -np.cos(phi)], axis=1), segments)
    s = sphere[0].astype(np.float64)
    norm = np.sum(np.abs(s) ** exponent, axis=1) ** (1.0 / exponent)
    q = s / norm[:, None] * np.asarray(radii, dtype=np.float64) + np.asarray(center, dtype=np.float64)
    return _pack(q, sphere[1])


def ellipsoid(radii: Sequence[float], rings: int = 16, segments: int = 32,
              center: Sequence[float] = (0, 0, 0)) -> Mesh:
    """(x/a)² + (y/b)² + (z/c)² = 1; volume 4/3 π a b c (less the polygon's deficit)."""
    return superellipsoid(radii, 2.0, rings, segments, center)


def superellipse(width: float, height: float, exponent: float = 4.0, n: int = 16) -> np.ndarray:
    """2-D points (n, 2) of |x/(w/2)|^p + |y/(h/2)|^p = 1, counter-clockwise (a rounded rectangle)."""
    t = 2.0 * np.pi * np.arange(n) / n
    c, s = np.cos(t), np.sin(t)
    e = 2.0 / exponent
    return np.stack([width / 2 * np.sign(c) * np.abs(c) ** e, height / 2 * np.sign(s) * np.abs(s) ** e], axis=1)


def _frames(path: np.ndarray, up: Sequence[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tangent, normal and binormal along a polyline (tangent = mean of adjacent segment directions)."""
    d = np.diff(path, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    tan = np.concatenate([d[:1], d[:-1] + d[1:], d[-1:]])
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    upv = np.asarray(up, dtype=np.float64)
    nor = np.empty_like(tan)
    ref = upv
    for i, t in enumerate(tan):
        v = ref - np.dot(ref, t) * t
        if np.linalg.norm(v) < 1e-8:  # tangent parallel to up: carry the previous normal
            v = nor[i - 1] if i else np.cross(t, [1.0, 0.0, 0.0])
        nor[i] = v / np.linalg.norm(v)
        ref = nor[i]
    bi = np.cross(tan, nor)
    return tan, nor, bi


def sweep(path: Sequence[Sequence[float]], section: np.ndarray, scales: Sequence[float] | None = None,
          up: Sequence[float] = (0, 0, 1), caps: bool = True) -> Mesh:
    """Sweep a closed 2-D section (S, 2) along a 3-D path (K, 3); closed with fan caps.

    At path point k the section point (u, v) goes to p_k + s_k (u·b_k + v·n_k), where n_k is
    the component of ``up`` (carried along the path) normal to the tangent and b_k = t_k × n_k:
    the section's v axis follows ``up``. ``scales`` (K,) tapers the section (e.g. domed ends).
    """
    p = np.asarray(path, dtype=np.float64).reshape(-1, 3)
    sec = np.asarray(section, dtype=np.float64).reshape(-1, 2)
    k, s = len(p), len(sec)
    sc = np.ones(k) if scales is None else np.asarray(scales, dtype=np.float64)
    tan, nor, bi = _frames(p, up)
    ring = (p[:, None, :] + sc[:, None, None] * (sec[None, :, 0, None] * bi[:, None, :]
                                                    + sec[None, :, 1, None] * nor[:, None, :]))
    verts = ring.reshape(-1, 3)
    j = np.arange(s)
    jn = (j + 1) % s
    tris = []
    for i in range(k - 1):
        a, b = i * s, (i + 1) * s
        tris.append(np.stack([a + j, a + jn, b + j], axis=1))
        tris.append(np.stack([a + jn, b + jn, b + j], axis=1))
    if caps:
        c0, c1 = len(verts), len(verts) + 1
        verts = np.concatenate([verts, p[:1], p[-1:]])
        tris.append(np.stack([np.full(s, c0), jn, j], axis=1))
        last = (k - 1) * s
        tris.append(np.stack([np.full(s, c1), last + j, last + jn], axis=1))
    mesh = _pack(verts, np.concatenate(tris))
    return orient_outward(mesh) if caps else mesh


def rounded_bar(length: float, width: float, thickness: float, exponent: float = 4.0,
                section_points: int = 16, end_rounding: float | None = None) -> Mesh:
    """A handle: a bar along x, centred at the origin, with a rounded-rectangle section
    (width along y, thickness along z) and domed ends (a quarter-ellipse taper of length
    ``end_rounding``, default half the smaller section size). Closed."""
    er = min(width, thickness) / 2 if end_rounding is None else end_rounding
    er = min(er, length / 2 * 0.9)
    ang = np.linspace(0.0, np.pi / 2, 5)
    ends = er * (1 - np.cos(ang))  # distance inwards from each end
    sc_end = np.maximum(np.sin(ang), 0.25)
    xs = np.concatenate([-length / 2 + ends, length / 2 - ends[::-1]])
    scales = np.concatenate([sc_end, sc_end[::-1]])
    path = np.stack([xs, np.zeros_like(xs), np.zeros_like(xs)], axis=1)
    return sweep(path, superellipse(width, thickness, exponent, section_points), scales)


def bar_between(a: Sequence[float], b: Sequence[float], width: float, thickness: float,
                exponent: float = 4.0, up: Sequence[float] = (0, 0, 1)) -> Mesh:
    """A :func:`rounded_bar` whose axis runs from point ``a`` to point ``b``; the section's
    thickness axis is the component of ``up`` normal to the bar."""
    pa, pb = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    length = float(np.linalg.norm(pb - pa))
    x = (pb - pa) / length
    u = np.asarray(up, dtype=np.float64)
    z = u - np.dot(u, x) * x
    z /= np.linalg.norm(z)
    y = np.cross(z, x)
    rot = np.stack([x, y, z], axis=1)
    return transform(rounded_bar(length, width, thickness, exponent), rot, (pa + pb) / 2)


def extrude_convex(polygon: Sequence[Sequence[float]], z0: float, z1: float) -> Mesh:
    """A prism: a convex polygon (K, 2) in the xy plane extruded over z ∈ [z0, z1]; closed.

    Caps are fans from the polygon's centroid, so the polygon must be convex (checked).
    """
    poly = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
    k = len(poly)
    e = np.roll(poly, -1, axis=0) - poly
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    if not (np.all(cross >= -1e-12) or np.all(cross <= 1e-12)):
        raise ValueError("extrude_convex needs a convex polygon")
    if cross.sum() < 0:
        poly = poly[::-1]
    c = poly.mean(axis=0)
    bottom = np.column_stack([poly, np.full(k, z0)])
    top = np.column_stack([poly, np.full(k, z1)])
    verts = np.concatenate([bottom, top, [[c[0], c[1], z0], [c[0], c[1], z1]]])
    j = np.arange(k)
    jn = (j + 1) % k
    cb, ct = 2 * k, 2 * k + 1
    tris = np.concatenate([
        np.stack([j, jn, k + j], axis=1),
        np.stack([jn, k + jn, k + j], axis=1),
        np.stack([np.full(k, cb), jn, j], axis=1),
        np.stack([np.full(k, ct), k + j, k + jn], axis=1),
    ])
    return _pack(verts, tris)


def bend(mesh: Mesh, radius: float, axis_plane: str = "xy") -> Mesh:
    """Bend a mesh lying along x around a circle of ``radius`` in the xy plane:
    (x, y) → ((R − y) sin(x/R), R − (R − y) cos(x/R)), z unchanged (arc length preserved on y = 0)."""
    v = mesh[0].astype(np.float64).copy()
    x, y = v[:, 0], v[:, 1]
    ang = x / radius
    rr = radius - y
    v[:, 0] = rr * np.sin(ang)
    v[:, 1] = radius - rr * np.cos(ang)
    return _pack(v, mesh[1])


def map_vertices(mesh: Mesh, fn: Callable[[np.ndarray], np.ndarray]) -> Mesh:
    """Apply a smooth deformation to the vertex positions (topology unchanged)."""
    return _pack(fn(mesh[0].astype(np.float64)), mesh[1])


# --------------------------------------------------------------------------- normals


def face_normals(mesh: Mesh) -> np.ndarray:
    """Unit normals n = (b − a) × (c − a) / |…| (zero for degenerate faces)."""
    v = mesh[0].astype(np.float64)
    t = mesh[1].astype(np.int64)
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    return np.where(ln > 0, n / np.where(ln > 0, ln, 1), 0.0)


def vertex_normals(mesh: Mesh) -> np.ndarray:
    """Area-weighted vertex normals: n_v ∝ Σ_{faces f ∋ v} (b−a)×(c−a), normalised; float32."""
    v = mesh[0].astype(np.float64)
    t = mesh[1].astype(np.int64)
    fn = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    acc = np.zeros_like(v)
    for k in range(3):
        np.add.at(acc, t[:, k], fn)
    ln = np.linalg.norm(acc, axis=1, keepdims=True)
    return (acc / np.where(ln > 0, ln, 1)).astype(np.float32)


def crease_shading(mesh: Mesh, crease_deg: float = 35.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-corner normals for rendering: each triangle corner gets the area-weighted mean of the
    normals of the faces around its vertex that are within ``crease_deg`` of its own face, so
    curved surfaces look smooth and sharp edges (rims, box edges) stay sharp.

    Returns unwelded (vertices (3M, 3), triangles (M, 3), normals (3M, 3)), all float32/uint32.
    """
    v = mesh[0].astype(np.float64)
    t = mesh[1].astype(np.int64)
    m = len(t)
    raw = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])  # |raw| = 2·area
    unit = face_normals(mesh)
    corner_v = t.reshape(-1)  # corner c = 3f + k
    corner_f = np.repeat(np.arange(m), 3)
    order = np.argsort(corner_v, kind="stable")
    sv = corner_v[order]
    starts = np.searchsorted(sv, np.arange(len(v)))
    counts = np.bincount(corner_v, minlength=len(v))
    maxdeg = int(counts.max()) if len(counts) else 0
    # incident faces of every vertex, padded with -1
    inc = np.full((len(v), maxdeg), -1, dtype=np.int64)
    rank = np.arange(len(sv)) - starts[sv]
    inc[sv, rank] = corner_f[order]
    nb = inc[corner_v]  # (3M, maxdeg)
    valid = nb >= 0
    nbc = np.where(valid, nb, 0)
    dots = np.einsum("ckj,cj->ck", unit[nbc], unit[corner_f])
    w = valid & (dots >= np.cos(np.radians(crease_deg)))
    n = np.einsum("ck,ckj->cj", w.astype(np.float64), raw[nbc])
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(ln > 0, n / np.where(ln > 0, ln, 1), unit[corner_f])
    verts = v[corner_v]
    tris = np.arange(3 * m).reshape(m, 3)
    return verts.astype(np.float32), tris.astype(np.uint32), n.astype(np.float32)
