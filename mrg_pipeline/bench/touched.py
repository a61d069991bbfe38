"""Which episodes of a suite a perception change touches, without running them.

A change to the affordance stage (or to a method's masks) changes an episode's outcome only
through the points it hands the motion stage. :func:`observe_scene` runs, per scene and
method, what an episode runs up to those points (scene → settle → capture → MRG → task
recognition → :func:`mrg_pipeline.stages.affordance.observe`), and :func:`point_record` keeps
every field of the :class:`~mrg_pipeline.stages.affordance.AffordancePoints` exactly: floats
at full precision (JSON round-trips them) and each mask as its box and a SHA-256 of its
labels (the obstacles are built from the masks' pixels). Recorded under two versions of the
code (``benchmarks/touched.py`` in each checkout), :func:`touched` lists the episodes whose
records differ and how: only those need to be recorded again to measure the change, the
others' outcomes stand.

Exactly, because the pipeline is deterministic to the bit (the same scene and method give the
same plan and the same final state in any process) and its outcomes are not continuous:
records rounded to a micrometre hid paper-intra-14's 0.03 µm change of the held mug's points
under 5768f63, which took its pour from 0.0 to 0.45 of the beads in the target.
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import numpy as np


def _value(v: Any) -> Any:
    if isinstance(v, (float, np.floating)):
        return float(v)  # full precision: JSON writes repr(), which reads back to the same float
    if isinstance(v, (tuple, list, np.ndarray)):
        return [_value(float(x)) for x in v]
    if v is None or isinstance(v, (bool, int, str)):
        return getattr(v, "name", v)
    return str(v)


def mask_digest(labels: np.ndarray) -> str:
    """SHA-256 of a mask's labels, their shape and dtype included."""
    a = np.ascontiguousarray(labels)
    return hashlib.sha256(f"{a.shape}{a.dtype}".encode() + a.tobytes()).hexdigest()


def point_record(points: Any) -> dict[str, Any]:
    """A JSON-able record of an ``AffordancePoints``: every field exactly, each mask as its box
    and its labels' digest (``subject_mask_box``, ``subject_mask_sha256``, and the same for
    ``object_mask``)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(points):
        v = getattr(points, f.name)
        if f.name.endswith("_mask"):
            out[f.name + "_box"] = _value(dataclasses.astuple(v.box))
            out[f.name + "_sha256"] = mask_digest(v.labels)
        else:
            out[f.name] = _value(v)
    return out


def observe_scene(spec: Any, methods: Mapping[str, Callable[[Any], Any]]) -> dict[str, Any]:
    """``{method: record}`` of one scene: the points' :func:`point_record`, or the string
    ``"not recognised"`` or ``"no points: <why>"``. ``methods`` maps a name to a factory
    taking the capture's ground truth (the oracle needs it; learned methods ignore it)."""
    from mrg_pipeline.episode import capture_stream
    from mrg_pipeline.scene.instantiate import instantiate
    from mrg_pipeline.sim.world import PhysicsConfig, World
    from mrg_pipeline.stages.affordance import AffordanceError, observe
    from mrg_pipeline.stages.capture import capture
    from mrg_pipeline.stages.recognition import recognise
    from mrg_pipeline.types import Box, TaskRequest

    scene = instantiate(spec)
    rng, camera = capture_stream(spec)
    world = World(scene, camera, PhysicsConfig())
    world.settle()
    cap, gt = capture(world, rng, depth_noise=spec.camera.depth_noise)
    task = scene.task
    none = Box(0, 0, -1, -1)
    request = TaskRequest(task, gt.boxes.get(task.subject, none), gt.boxes.get(task.object, none))
    out: dict[str, Any] = {}
    for name, make in methods.items():
        method = make(gt)
        recog = recognise(method.build_mrg(cap), request)
        if not recog.recognised:
            out[name] = "not recognised"
            continue
        try:
            out[name] = point_record(observe(method, cap, task.relation, recog.subject_box, recog.object_box))
        except AffordanceError as err:
            out[name] = f"no points: {err}"
    return out


def _difference(a: Any, b: Any) -> str:
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return _length(max(abs(x - y) for x, y in zip(a, b)))
    if isinstance(a, float) and isinstance(b, float):
        return _length(abs(a - b))
    return f"{a} -> {b}"


def _length(d: float) -> str:
    """A difference in metres, in mm, or in µm below a tenth of a millimetre."""
    return f"{d * 1000:.1f} mm" if d >= 1e-4 else f"{d * 1e6:.3g} µm"


def touched(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[tuple[str, dict[str, str]]]:
    """The keys (``scene:method``) whose records differ, each with its changed fields (a list
    or float field by its largest change, in mm or µm; a mask's digest as ``labels changed``;
    any other as ``old -> new``; a key missing on one side as ``record``). Sorted by key."""
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if a == b:
            continue
        if not isinstance(a, dict) or not isinstance(b, dict):
            out.append((key, {"record": _difference("points" if isinstance(a, dict) else a,
                                                    "points" if isinstance(b, dict) else b)}))
            continue
        out.append((key, {f: "labels changed" if f.endswith("_sha256") else _difference(a.get(f), b.get(f))
                          for f in sorted(set(a) | set(b)) if a.get(f) != b.get(f)}))
    return out


def flatten(per_scene: Iterable[tuple[str, Mapping[str, Any]]]) -> dict[str, Any]:
    """``{"scene:method": record}`` from ``(scene, {method: record})`` pairs."""
    return {f"{scene}:{m}": r for scene, recs in per_scene for m, r in recs.items()}
