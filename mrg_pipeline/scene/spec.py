"""Scene specifications: the YAML schema, its validation, and name resolution.

A scene spec describes one episode's table: which objects (category, optional instance
parameters, optional pose), what the containers hold, which task to execute, and how the camera
may be jittered. It is plain data; :func:`mrg_pipeline.scene.instantiate.instantiate` turns it
into a concrete :class:`~mrg_pipeline.types.Scene`.

Example (``episodes/scenes/kitchen-demo.yaml``)::

    name: kitchen-demo
    split: seen
    seed: 7
    objects:
      - category: spoon
      - category: bowl
        contents: {beads: 30}      # or crumbs: N, on its surface (for wipe)
        pose: {x: 0.42, y: 0.10, yaw_deg: 0}
      - category: apple
    task: {relation: scoop, subject: 0, object: 1}   # or: auto
    camera: {jitter_m: 0.01, jitter_deg: 2.0, depth_noise: false}
    placement_jitter: {seed: 1, radius_um: 1.0}   # optional, not in kitchen-demo: PlacementJitterSpec

Every unknown key, wrong type or out-of-range value is a :class:`SpecError` naming the field
(``objects[1].pose.yaw_deg``), so a user sees at once what to fix.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from mrg_pipeline.errors import SpecError, UnknownNameError
from mrg_pipeline.types import SPLITS, Relation

#: The relations a task may be drawn from when the spec says ``task: auto`` (the paper's
#: physical protocol uses the four shared affordances).
DEFAULT_TASK_RELATIONS: tuple[Relation, ...] = (
    Relation.SCOOP,
    Relation.POUR,
    Relation.CUT,
    Relation.CONTAIN,
)

MAX_OBJECTS = 7
#: At most this many beads (or crumbs) per object: a 3-layer bed in a wok or pan (the scoop
#: targets of episodes/suites/paper.yaml, ``scene.paper_suite``) holds up to ~1200.
MAX_BEADS = 1500


@dataclass(frozen=True)
class PlacementSpec:
    """A requested table pose: position on the table (m, world frame) and yaw (degrees)."""

    x: float
    y: float
    yaw_deg: float = 0.0


@dataclass(frozen=True)
class ObjectSpec:
    """One object of a scene: its category and optional instance parameters and pose."""

    category: str
    params: Mapping[str, float] = field(default_factory=dict)
    pose: PlacementSpec | None = None
    beads: int = 0
    crumbs: int = 0


@dataclass(frozen=True)
class TaskSpec:
    """The task: an explicit triplet, or ``auto`` (drawn by seed among allowed GT triplets)."""

    relation: Relation | None = None
    subject: int | None = None
    object: int | None = None
    allowed: tuple[Relation, ...] = DEFAULT_TASK_RELATIONS

    @property
    def auto(self) -> bool:
        return self.relation is None


@dataclass(frozen=True)
class CameraSpec:
    """Camera jitter about the nominal eye-to-hand pose and the depth noise switch."""

    jitter_m: float = 0.0
    jitter_deg: float = 0.0
    depth_noise: bool = False


#: The largest placement jitter a spec may ask for (1 mm): the jitter measures how sensitive an
#: outcome is to a change nothing downstream can perceive, not how robust it is to a new layout.
MAX_PLACEMENT_JITTER_UM = 1000.0


@dataclass(frozen=True)
class PlacementJitterSpec:
    """A seeded shift of every object's table position, to measure how sensitive outcomes are.

    With ``seed`` > 0, object *i* is moved on the table by r·√u·(cos φ, sin φ), r = ``radius_um``
    µm and (u, φ) ~ U[0, 1) × U[0, 2π) drawn from ``default_rng([scene seed, 4, seed, i])``:
    uniform over the disc of radius r, the same on every run. ``seed`` 0 is no jitter (the scene
    as written). Its use: run an episode under a few jitter seeds of ~1 µm, far below what the
    camera or any stage resolves, and the spread of the outcomes is the noise floor a change to
    the pipeline must be judged against.
    """

    seed: int = 0
    radius_um: float = 1.0

    @property
    def active(self) -> bool:
        return self.seed > 0


@dataclass(frozen=True)
class SceneSpec:
    """A validated scene specification."""

    name: str
    split: str
    seed: int
    objects: tuple[ObjectSpec, ...]
    task: TaskSpec = TaskSpec()
    camera: CameraSpec = CameraSpec()
    placement_jitter: PlacementJitterSpec = PlacementJitterSpec()
    source: str = "<inline>"

    def to_dict(self) -> dict[str, Any]:
        """The spec as plain YAML-able data (round-trips through :func:`parse_scene`)."""
        objs = []
        for o in self.objects:
            d: dict[str, Any] = {"category": o.category}
            if o.params:
                d["params"] = dict(o.params)
            if o.pose is not None:
                d["pose"] = dataclasses.asdict(o.pose)
            contents = {k: v for k, v in (("beads", o.beads), ("crumbs", o.crumbs)) if v}
            if contents:
                d["contents"] = contents
            objs.append(d)
        if self.task.auto:
            task: Any = "auto"
            if self.task.allowed != DEFAULT_TASK_RELATIONS:
                task = {"relation": "auto", "allowed": [r.label for r in self.task.allowed]}
        else:
            task = {
                "relation": self.task.relation.label,  # type: ignore[union-attr]
                "subject": self.task.subject,
                "object": self.task.object,
            }
        out = {
            "name": self.name,
            "split": self.split,
            "seed": self.seed,
            "objects": objs,
            "task": task,
            "camera": dataclasses.asdict(self.camera),
        }
        if self.placement_jitter.active:  # absent when off: a spec without it reads as before
            out["placement_jitter"] = dataclasses.asdict(self.placement_jitter)
        return out

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    def with_overrides(self, *, seed: int | None = None, task: TaskSpec | None = None,
                       placement_jitter: PlacementJitterSpec | None = None) -> "SceneSpec":
        """A copy with another seed, task and/or placement jitter (``mrg-run --seed/--task/--jitter``)."""
        return dataclasses.replace(
            self,
            seed=self.seed if seed is None else seed,
            task=self.task if task is None else task,
            placement_jitter=self.placement_jitter if placement_jitter is None else placement_jitter,
        )


# --------------------------------------------------------------------------- validation helpers


class _Fields:
    """Reads a mapping's keys while tracking the field path, for error messages."""

    def __init__(self, source: str, path: str, data: Any, allowed: set[str], required: set[str] = set()):
        if not isinstance(data, Mapping):
            raise SpecError(source, path or "<top level>", f"expected a mapping, got {type(data).__name__}")
        unknown = sorted(set(map(str, data)) - allowed)
        if unknown:
            raise SpecError(
                source, _join(path, unknown[0]), f"unknown key (allowed: {', '.join(sorted(allowed))})"
            )
        missing = sorted(required - set(data))
        if missing:
            raise SpecError(source, _join(path, missing[0]), "required key is missing")
        self.source, self.path, self.data = source, path, data

    def field(self, key: str) -> str:
        return _join(self.path, key)

    def get(self, key: str, default: Any = None) -> Any:
        return self.data.get(key, default)

    def number(self, key: str, default: float | None = None, lo: float = -math.inf, hi: float = math.inf) -> float:
        value = self.data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SpecError(self.source, self.field(key), f"expected a number, got {value!r}")
        if not (lo <= float(value) <= hi) or not math.isfinite(float(value)):
            raise SpecError(self.source, self.field(key), f"{value!r} is outside [{lo}, {hi}]")
        return float(value)

    def integer(self, key: str, default: int | None = None, lo: int = -(2**62), hi: int = 2**62) -> int:
        value = self.data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise SpecError(self.source, self.field(key), f"expected an integer, got {value!r}")
        if not lo <= value <= hi:
            raise SpecError(self.source, self.field(key), f"{value} is outside [{lo}, {hi}]")
        return int(value)

    def text(self, key: str, default: str | None = None) -> str:
        value = self.data.get(key, default)
        if not isinstance(value, str) or not value.strip():
            raise SpecError(self.source, self.field(key), f"expected a non-empty string, got {value!r}")
        return value.strip()


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _relation(source: str, fld: str, value: Any) -> Relation:
    if not isinstance(value, str):
        raise SpecError(source, fld, f"expected a relation name, got {value!r}")
    try:
        return Relation.parse(value)
    except UnknownNameError as err:
        raise SpecError(source, fld, str(err)) from None


def parse_task(source: str, fld: str, raw: Any, n_objects: int) -> TaskSpec:
    """Parse a ``task`` entry: ``auto``, a relation name (auto pair), or a mapping."""
    if raw is None or raw == "auto":
        return TaskSpec()
    if isinstance(raw, str):  # "scoop": any GT triplet of that relation
        return TaskSpec(allowed=(_relation(source, fld, raw),))
    f = _Fields(source, fld, raw, {"relation", "subject", "object", "allowed"}, {"relation"})
    if f.get("relation") == "auto":
        if "subject" in raw or "object" in raw:
            raise SpecError(source, f.field("subject"), "an auto task takes no subject or object")
        allowed_raw = f.get("allowed", [r.label for r in DEFAULT_TASK_RELATIONS])
        if not isinstance(allowed_raw, list) or not allowed_raw:
            raise SpecError(source, f.field("allowed"), "expected a non-empty list of relation names")
        allowed = tuple(_relation(source, f"{f.field('allowed')}[{i}]", r) for i, r in enumerate(allowed_raw))
        return TaskSpec(allowed=allowed)
    if "allowed" in raw:
        raise SpecError(source, f.field("allowed"), "only an auto task takes 'allowed'")
    relation = _relation(source, f.field("relation"), f.get("relation"))
    if "subject" not in raw or "object" not in raw:
        return TaskSpec(allowed=(relation,))
    subject = f.integer("subject", lo=0, hi=n_objects - 1)
    obj = f.integer("object", lo=0, hi=n_objects - 1)
    if subject == obj:
        raise SpecError(source, f.field("object"), "subject and object must be different objects")
    return TaskSpec(relation=relation, subject=subject, object=obj)


def parse_task_option(text: str, n_objects: int) -> TaskSpec:
    """Parse ``mrg-run --task``: ``auto``, ``REL`` or ``REL:SUBJECT:OBJECT`` (object indices)."""
    text = text.strip()
    if text == "auto":
        return TaskSpec()
    parts = text.split(":")
    if len(parts) == 1:
        return parse_task("--task", "relation", parts[0], n_objects)
    if len(parts) != 3 or not all(p.strip().isdigit() for p in parts[1:]):
        raise SpecError("--task", "value", f"expected auto, REL or REL:SUBJECT:OBJECT, got {text!r}")
    return parse_task(
        "--task", "value", {"relation": parts[0], "subject": int(parts[1]), "object": int(parts[2])}, n_objects
    )


def parse_scene(data: Any, source: str = "<inline>", path: str = "") -> SceneSpec:
    """Validate raw YAML data into a :class:`SceneSpec`; errors name the offending field."""
    from mrg_pipeline.scene.library import CATEGORIES  # the registry of object categories

    top = _Fields(
        source, path, data, {"name", "split", "seed", "objects", "task", "camera", "placement_jitter", "description"},
        {"name", "objects"},
    )
    name = top.text("name")
    split = top.text("split", "seen")
    if split not in SPLITS:
        raise SpecError(source, top.field("split"), f"unknown split {split!r} (known: {', '.join(SPLITS)})")
    seed = top.integer("seed", 0, lo=0, hi=2**32 - 1)
    raw_objects = top.get("objects")
    if not isinstance(raw_objects, list) or not raw_objects:
        raise SpecError(source, top.field("objects"), "expected a non-empty list of objects")
    if len(raw_objects) > MAX_OBJECTS:
        raise SpecError(source, top.field("objects"), f"{len(raw_objects)} objects; at most {MAX_OBJECTS} fit the table")
    objects = []
    for i, raw in enumerate(raw_objects):
        opath = f"{top.field('objects')}[{i}]"
        f = _Fields(source, opath, raw, {"category", "params", "pose", "contents"}, {"category"})
        category = f.text("category")
        if category not in CATEGORIES:
            raise SpecError(
                source, f.field("category"), f"unknown category {category!r} (known: {', '.join(sorted(CATEGORIES))})"
            )
        cat = CATEGORIES[category]
        if split == "inter" and not cat.novel and cat.kind == "tool":
            raise SpecError(source, f.field("category"), f"{category!r} is a seen category; the inter split uses novel tools")
        if split != "inter" and cat.novel:
            raise SpecError(source, f.field("category"), f"{category!r} is a novel category, only for the inter split")
        params_raw = f.get("params", {}) or {}
        pf = _Fields(source, f.field("params"), params_raw, set(map(str, params_raw)))
        params = {str(k): pf.number(str(k)) for k in params_raw}
        pose = None
        if f.get("pose") is not None:
            pp = _Fields(source, f.field("pose"), f.get("pose"), {"x", "y", "yaw_deg"}, {"x", "y"})
            pose = PlacementSpec(pp.number("x", lo=-1.0, hi=1.0), pp.number("y", lo=-1.0, hi=1.0), pp.number("yaw_deg", 0.0, -360.0, 360.0))
        beads = crumbs = 0
        if f.get("contents") is not None:
            cf = _Fields(source, f.field("contents"), f.get("contents"), {"beads", "crumbs"})
            beads = int(cf.integer("beads", 0, lo=0, hi=MAX_BEADS))
            crumbs = int(cf.integer("crumbs", 0, lo=0, hi=MAX_BEADS))
        objects.append(ObjectSpec(category=category, params=params, pose=pose, beads=beads, crumbs=crumbs))
    task = parse_task(source, top.field("task"), top.get("task"), len(objects))
    cam = CameraSpec()
    if top.get("camera") is not None:
        cf = _Fields(source, top.field("camera"), top.get("camera"), {"jitter_m", "jitter_deg", "depth_noise"})
        noise = cf.get("depth_noise", False)
        if not isinstance(noise, bool):
            raise SpecError(source, cf.field("depth_noise"), f"expected true or false, got {noise!r}")
        cam = CameraSpec(cf.number("jitter_m", 0.0, 0.0, 0.05), cf.number("jitter_deg", 0.0, 0.0, 10.0), noise)
    jitter = PlacementJitterSpec()
    if top.get("placement_jitter") is not None:
        jf = _Fields(source, top.field("placement_jitter"), top.get("placement_jitter"), {"seed", "radius_um"}, {"seed"})
        jitter = PlacementJitterSpec(jf.integer("seed", lo=0, hi=2**32 - 1),
                                     jf.number("radius_um", 1.0, 0.0, MAX_PLACEMENT_JITTER_UM))
    return SceneSpec(name=name, split=split, seed=seed, objects=tuple(objects), task=task, camera=cam,
                     placement_jitter=jitter, source=source)


# --------------------------------------------------------------------------- files and names


def scenes_dir() -> Path:
    """``episodes/scenes`` of the source tree this package runs from."""
    return Path(__file__).resolve().parents[2] / "episodes" / "scenes"


def load_yaml(path: Path) -> Any:
    """Read a YAML file; a missing or malformed file is a one-line :class:`SpecError`."""
    if not path.is_file():
        raise SpecError(str(path), "<file>", "no such file")
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "<file>"
        raise SpecError(str(path), where, f"not valid YAML ({getattr(err, 'problem', err)})") from None


def known_scene_names() -> list[str]:
    return sorted(p.stem for p in scenes_dir().glob("*.yaml"))


def load_scene(name_or_file: str) -> SceneSpec:
    """Resolve ``--scene``: a path to a YAML file, or the name of a scene in ``episodes/scenes``."""
    path = Path(name_or_file)
    if path.suffix in (".yaml", ".yml") or path.exists():
        return parse_scene(load_yaml(path), source=str(path))
    named = scenes_dir() / f"{name_or_file}.yaml"
    if named.is_file():
        return parse_scene(load_yaml(named), source=str(named))
    from mrg_pipeline.scene.suite import find_suite_scene

    spec = find_suite_scene(name_or_file)
    if spec is not None:
        return spec
    known = ", ".join(known_scene_names())
    raise UnknownNameError(f"unknown scene {name_or_file!r}: not a file, not in episodes/scenes ({known}), not a suite scene")
