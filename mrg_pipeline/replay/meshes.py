"""Object meshes for the 3-D view, regenerated from ``/scene`` with the object library.

``/scene`` records every object's category, split and full parameter set; the library
(``make_instance(category, split, rng, overrides=params)``) rebuilds the exact mesh from them,
part by part in the object's frame. When that fails (a category this version does not know,
parameters it rejects, the library missing), :func:`object_meshes` says why and the logger
draws a box of the object's footprint and height instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from mrg_pipeline.record.proto import mrg_pb2


@dataclass(frozen=True)
class PartMesh:
    """One part of an object: triangles in the object frame, vertex normals, colour, label."""

    name: str
    affordance: str
    vertices: np.ndarray  # float32 (N, 3)
    triangles: np.ndarray  # uint32 (M, 3)
    normals: np.ndarray  # float32 (N, 3)
    color: tuple[int, int, int, int]


def vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (unit; zero-area vertices get +z)."""
    v = np.asarray(vertices, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64)
    normals = np.zeros_like(v)
    if len(t):
        face = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
        for k in range(3):
            np.add.at(normals, t[:, k], face)
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    out = np.where(norm > 1e-12, normals / np.maximum(norm, 1e-12), np.array([0.0, 0.0, 1.0]))
    return out.astype(np.float32)


def _rgba8(color: Any) -> tuple[int, int, int, int]:
    c = [float(x) for x in color] + [1.0] * (4 - len(color))
    if max(c) <= 1.0:
        c = [x * 255.0 for x in c]
    return tuple(int(round(min(max(x, 0.0), 255.0))) for x in c[:4])  # type: ignore[return-value]


def object_meshes(obj: mrg_pb2.SceneObject) -> tuple[list[PartMesh], str]:
    """The parts of ``obj`` rebuilt by the library, or ``([], why)`` when that fails."""
    from mrg_pipeline.scene.library import make_instance

    overrides: dict[str, Any] = dict(obj.params)
    overrides.update(obj.text_params)
    try:
        model = make_instance(obj.category, obj.split or "seen", np.random.default_rng(0), overrides=overrides)
    except Exception as err:
        return [], f"{type(err).__name__}: {err}"
    parts: list[PartMesh] = []
    for part in model.parts:
        vertices = np.asarray(part.vertices, dtype=np.float32)
        triangles = np.asarray(part.triangles, dtype=np.uint32)
        parts.append(PartMesh(part.name, part.affordance, vertices, triangles,
                              vertex_normals(vertices, triangles), _rgba8(part.color_rgba)))
    if not parts:
        return [], "the library built no parts"
    return parts, ""


def fallback_box(obj: mrg_pb2.SceneObject) -> tuple[np.ndarray, np.ndarray]:
    """``(centre, half size)`` of the stand-in box: the footprint circle's square, the height."""
    r = obj.footprint_radius if obj.footprint_radius > 0 else 0.03
    h = obj.height if obj.height > 0 else 0.05
    return np.array([0.0, 0.0, h / 2.0]), np.array([r, r, h / 2.0])
