"""Render a synthetic SMRD-like dataset: images with boxes, masks, attributes and the GT MRG.

``mrg-dataset --out DIR --split train|test|intra|inter --images N [--seed S]``

Each image is an independent random scene, drawn from ``numpy.random.default_rng([S, split_id,
i])`` (``split_id`` = 0 train, 1 test, 2 intra, 3 inter), so image *i* is the same whatever
else is generated, generation resumes where it stopped (existing images are kept when their
annotation names the same generator), and train and test never share a scene:

* **objects**: 3–7 distinct categories of the split's library split (``train``/``test`` →
  ``seen``, ``intra`` → held-out ranges of the same categories, ``inter`` → the novel tools and
  novel foods), with random instance parameters (when they do not all fit on the table, the
  last one is dropped, down to 3); containers get a few beads (24 %) and plates crumbs (15 %)
  sometimes; with ``--bed-fraction F`` (default 0), that fraction of the containers a task can
  scoop from (bowl, pot, pan, wok) that got no beads hold a bed of 1 to ``SCOOP_LAYERS`` layers
  of beads, as the scoop targets of ``episodes/suites/paper.yaml`` and kitchen-demo do (drawn
  from their own stream, ``default_rng([S, split_id, i, 1])``, so every other draw of the image
  is the same as with F = 0, and F is recorded in the annotation's ``generator``); with
  ``--look-fraction L`` (default 0), that fraction of the objects get one random surface look
  (:class:`Variations`) from a third stream, ``default_rng([S, split_id, i, 2])``; random table
  placement and yaw (``scene.instantiate``). A draw is kept when it places and its GT MRG among
  the *visible* objects has at least one relationship (otherwise the next draw is tried);
* **camera**: the nominal eye-to-hand pose jittered by up to ±4 cm per axis and ±4°;
* **lighting**: ambient level 0.25–0.5 with a slight tint, the two lights' intensities ×0.6–1.3.

The world is settled (physics) before rendering, as in an episode.

Format of ``DIR`` (schema ``mrg-dataset/1``)::

    DIR/index.json                  {"schema": "mrg-dataset-index/1", "split", "library_split",
                                     "seed", "count", "ids": [...], "relationships",
                                     "relations_per_class": {name: n}, "objects", "data_hash"}
    DIR/annotations/<id>.json       one per image (below)
    DIR/images/<id>.png             RGB 640×480 (PNG, lossless)
    DIR/depth/<id>.png              depth, uint16 millimetres (0 = no reading)
    DIR/instance/<id>.png           uint8: 0 background, k + 1 = object index k
    DIR/parts/<id>.png              uint8: index into ``mrg_pipeline.types.AFFORDANCES`` (0 = background)

An annotation::

    {"schema": "mrg-dataset/1", "id": "000012", "split": "train", "library_split": "seen",
     "generator": {"seed": S, "split_id": 0, "index": 12, "version": GENERATOR_VERSION},  # + Variations when set
     "width": 640, "height": 480, "intrinsics": {"fx", "fy", "cx", "cy"},
     "camera_pose": {"p": [x, y, z], "q": [w, x, y, z]},       # world ← camera (OpenCV frame)
     "lighting": {"ambient": [r, g, b], "light_scale": [a, b]},
     "scene": {...scene spec dict...}, "rules_version": "mrg-rules/1",
     "files": {"image", "depth", "instance_mask", "part_mask"}, "sha256": {"image": hex},
     "objects": [{"index", "name", "category", "kind", "box": [x0, y0, x1, y1] | null,
                  "pixels", "visible", "attributes": [relation names as subject],
                  "roles": [relation names as object], "pose": {"p", "q"}}],
     "relations": [{"subject": i, "relation": "scoop", "relation_id": 1, "object": j}]}

Boxes are inclusive pixel corners (the tight box of the instance mask); ``relations`` is the
GT MRG restricted to visible objects (≥ ``MIN_PIXELS`` pixels), the ground truth that training
and ``mrg-eval-visual`` use. ``attributes`` come from
:data:`mrg_pipeline.scene.relations.RELATION_TABLE` via ``category_relations``.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from mrg_pipeline.errors import MrgError

SCHEMA = "mrg-dataset/1"
INDEX_SCHEMA = "mrg-dataset-index/1"
GENERATOR_VERSION = 2
SPLIT_IDS = {"train": 0, "test": 1, "intra": 2, "inter": 3}
LIBRARY_SPLIT = {"train": "seen", "test": "seen", "intra": "intra", "inter": "inter"}
MIN_PIXELS = 40
MAX_DRAWS = 200
JITTER_M = 0.04
JITTER_DEG = 4.0
_KEEP_ALIVE: list = []  # the last World: freeing every SAPIEN scene makes the next render recompile (~5 s)
ALL_RELATIONS = ["scoop", "pour", "cut", "contain", "wipe", "dump"]


#: Roughness of :class:`Variations`' looks, and the metallic range of the half of them that are metallic.
LOOK_ROUGHNESS = (0.1, 0.95)
LOOK_METALLIC = (0.5, 1.0)


@dataclass(frozen=True)
class Variations:
    """Departures from the default draw of an image, each from its own random stream, so every
    other draw of the image is the same as without them. Each is recorded, when set, in the
    annotation's ``generator`` and in ``index.json`` (a folder holds one setting).

    * ``bed_fraction``: the fraction of the empty containers a task can scoop from that hold a
      bed of 1 to ``SCOOP_LAYERS`` layers of beads, as the suite's scoop targets do;
    * ``look_fraction``: the fraction of the objects whose parts all get one random surface look
      in place of their material's: PBR roughness U(:data:`LOOK_ROUGHNESS`), metallic 0 for
      half of them and U(:data:`LOOK_METALLIC`) for the others. Colour, geometry and every
      annotation are unchanged. The held-out (intra) instances are other materials (a wooden or
      plastic spoon where the seen one is steel), and a look learnt with a category is one the
      held-out instance lacks; this varies it. Not in the paper.
    """

    bed_fraction: float = 0.0
    look_fraction: float = 0.0

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not 0.0 <= value <= 1.0:
                raise MrgError(f"{self.option(name)} must be in [0, 1], got {value}")

    @staticmethod
    def option(name: str) -> str:
        """The ``mrg-dataset`` option that sets field ``name`` (``bed_fraction`` → ``--bed-fraction``)."""
        return "--" + name.replace("_", "-")

    def record(self) -> dict[str, float]:
        """The settings that differ from the default (0), as recorded."""
        return {name: float(value) for name, value in asdict(self).items() if value}


def generator_record(seed: int, split: str, index: int, variations: Variations = Variations()) -> dict[str, Any]:
    """What an image was drawn from (its annotation's ``generator``); the variations only when set."""
    rec: dict[str, Any] = {"seed": seed, "split_id": SPLIT_IDS[split], "index": index, "version": GENERATOR_VERSION}
    rec.update(variations.record())
    return rec


def image_id(index: int) -> str:
    return f"{index:06d}"


def split_pool(split: str) -> list[str]:
    """The categories a dataset split draws from: those that exist in its library split."""
    from mrg_pipeline.scene.library import categories_for_split

    return sorted(categories_for_split(LIBRARY_SPLIT[split]))


def _draw_spec(rng: np.random.Generator, split: str, name: str) -> dict[str, Any]:
    pool = split_pool(split)
    n = int(rng.integers(3, 8))
    cats = [str(c) for c in rng.choice(pool, size=min(n, len(pool)), replace=False)]
    return {"name": name, "split": LIBRARY_SPLIT[split], "seed": int(rng.integers(0, 2**31 - 1)),
            "objects": [{"category": c} for c in cats],
            "task": {"relation": "auto", "allowed": ALL_RELATIONS}}


def _instantiate_fitting(data: dict[str, Any]):
    """Instantiate a drawn spec; when the objects do not all fit on the table, drop the last
    one and retry (down to 3 objects). Returns ``(data, scene)`` or None."""
    from mrg_pipeline.errors import PlacementError
    from mrg_pipeline.scene.instantiate import instantiate
    from mrg_pipeline.scene.spec import parse_scene

    while True:
        try:
            return data, instantiate(parse_scene(data, source="dataset"))
        except PlacementError:
            if len(data["objects"]) <= 3:
                return None
            data = {**data, "objects": data["objects"][:-1]}
        except MrgError:
            return None


def _add_contents(rng: np.random.Generator, bed_rng: np.random.Generator, data: dict[str, Any], scene,
                  bed_fraction: float = 0.0) -> dict[str, Any]:
    """Beads in some containers, crumbs on some plates, and beds in ``bed_fraction`` of the
    scoopable containers left empty (a copy of ``data``). ``bed_rng`` draws only the beds, so
    ``rng`` is drawn the same whatever ``bed_fraction`` is."""
    from mrg_pipeline.scene.paper_suite import SCOOP_LAYERS
    from mrg_pipeline.scene.relations import category_relations
    from mrg_pipeline.sim.contents import BEAD, CRUMB, layers_count, particle_layout
    from mrg_pipeline.types import Relation

    out = json.loads(json.dumps(data))
    for o, spec_o in zip(scene.objects, out["objects"]):
        if o.model.interior is None:
            continue
        u = rng.random()
        particle, key, count, p = (CRUMB, "crumbs", int(rng.integers(6, 16)), 0.15) if o.category == "plate" else (
            BEAD, "beads", int(rng.integers(8, 30)), 0.24)
        if u >= p:
            if Relation.SCOOP not in category_relations(o.category, o.kind).roles or bed_rng.random() >= bed_fraction:
                continue
            particle, key, count = BEAD, "beads", layers_count(o.model, int(bed_rng.integers(1, SCOOP_LAYERS + 1)))
        try:
            particle_layout(o.model, count, particle)
        except MrgError:
            continue
        spec_o["contents"] = {key: count}
    return out


def _jitter_looks(scene, rng: np.random.Generator, fraction: float):
    """The scene with ``fraction`` of its objects given one random look each (:class:`Variations`);
    four draws per object in order, whether it is changed or not."""
    objects = []
    for o in scene.objects:
        u, rough, metal_u, metal = rng.random(4)
        if u < fraction:
            roughness = LOOK_ROUGHNESS[0] + (LOOK_ROUGHNESS[1] - LOOK_ROUGHNESS[0]) * rough
            metallic = 0.0 if metal_u < 0.5 else LOOK_METALLIC[0] + (LOOK_METALLIC[1] - LOOK_METALLIC[0]) * metal
            parts = tuple(replace(p, roughness=float(roughness), metallic=float(metallic))
                          for p in o.model.parts)
            o = replace(o, model=replace(o.model, parts=parts))
        objects.append(o)
    return replace(scene, objects=tuple(objects))


def _jitter_lights(world, rng: np.random.Generator) -> dict[str, Any]:
    import sapien

    amb = float(rng.uniform(0.25, 0.5))
    tint = rng.uniform(-0.04, 0.04, size=3)
    ambient = [float(np.clip(amb + t, 0.0, 1.0)) for t in tint]
    world.sim.set_ambient_light(ambient)
    scales = []
    for e in world.sim.entities:
        for c in e.components:
            if isinstance(c, (sapien.render.RenderDirectionalLightComponent, sapien.render.RenderPointLightComponent)):
                s = float(rng.uniform(0.6, 1.3))
                c.set_color([float(v) * s for v in c.get_color()])
                scales.append(s)
    return {"ambient": ambient, "light_scale": scales}


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _write_png(path: Path, array: np.ndarray) -> None:
    import cv2

    tmp = path.with_name(path.stem + ".tmp.png")
    if not cv2.imwrite(str(tmp), array):
        raise MrgError(f"cannot write {path}")
    os.replace(tmp, path)


@dataclass(frozen=True)
class Rendered:
    annotation: dict[str, Any]
    rgb: np.ndarray
    depth_mm: np.ndarray
    instance: np.ndarray
    parts: np.ndarray


def render_image(split: str, index: int, seed: int = 0, variations: Variations = Variations()) -> Rendered:
    """Render image ``index`` of ``split`` (deterministic in ``(seed, split, index, variations)``)."""
    from mrg_pipeline.scene.instantiate import instantiate
    from mrg_pipeline.scene.relations import RULES_VERSION, category_relations
    from mrg_pipeline.scene.spec import parse_scene
    from mrg_pipeline.sim import layout
    from mrg_pipeline.sim.world import World
    from mrg_pipeline.stages.capture import capture

    if split not in SPLIT_IDS:
        raise MrgError(f"unknown dataset split {split!r} (known: {', '.join(SPLIT_IDS)})")
    rng = np.random.default_rng([seed, SPLIT_IDS[split], index])
    bed_rng = np.random.default_rng([seed, SPLIT_IDS[split], index, 1])
    look_rng = np.random.default_rng([seed, SPLIT_IDS[split], index, 2])
    iid = image_id(index)
    for _ in range(MAX_DRAWS):
        fitted = _instantiate_fitting(_draw_spec(rng, split, f"{split}-{iid}"))
        if fitted is None:
            continue
        data, scene = fitted
        data = _add_contents(rng, bed_rng, data, scene, variations.bed_fraction)
        try:
            scene = instantiate(parse_scene(data, source="dataset"))
        except MrgError:
            continue
        if variations.look_fraction:
            scene = _jitter_looks(scene, look_rng, variations.look_fraction)
        cam_pose = layout.camera_pose(rng, JITTER_M, JITTER_DEG)
        world = World(scene, cam_pose)
        _KEEP_ALIVE[:] = [world]  # the renderer recompiles its pipelines when no scene is alive
        lighting = _jitter_lights(world, rng)
        world.settle()
        cap, gt = capture(world, rng)
        pixels = {o.index: int((gt.instance_mask == o.index).sum()) for o in scene.objects}
        visible = {i for i, n in pixels.items() if n >= MIN_PIXELS and i in gt.boxes}
        rels = [t for t in scene.triplets if t.subject in visible and t.object in visible]
        if not rels:
            continue
        poses = world.object_poses()
        objects = []
        for o in scene.objects:
            cr = category_relations(o.category, o.kind)
            b = gt.boxes.get(o.index)
            pose = poses[o.name]
            objects.append({
                "index": o.index, "name": o.name, "category": o.category, "kind": o.kind,
                "box": [b.x0, b.y0, b.x1, b.y1] if b is not None else None,
                "pixels": pixels[o.index], "visible": o.index in visible,
                "attributes": [r.label for r in sorted(cr.attributes)],
                "roles": [r.label for r in sorted(cr.roles)],
                "pose": {"p": list(pose.p), "q": list(pose.q)},
            })
        k = cap.intrinsics
        ann = {
            "schema": SCHEMA, "id": iid, "split": split, "library_split": LIBRARY_SPLIT[split],
            "generator": generator_record(seed, split, index, variations),
            "width": k.width, "height": k.height,
            "intrinsics": {"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy},
            "camera_pose": {"p": list(cap.camera_pose.p), "q": list(cap.camera_pose.q)},
            "lighting": lighting, "scene": scene.spec.to_dict(), "rules_version": RULES_VERSION,
            "files": {"image": f"images/{iid}.png", "depth": f"depth/{iid}.png",
                      "instance_mask": f"instance/{iid}.png", "part_mask": f"parts/{iid}.png"},
            "objects": objects,
            "relations": [{"subject": t.subject, "relation": t.relation.label, "relation_id": int(t.relation),
                           "object": t.object} for t in rels],
        }
        depth_mm = np.clip(np.round(cap.depth * 1000.0), 0, 65535).astype(np.uint16)
        instance = (gt.instance_mask.astype(np.int32) + 1).clip(0, 255).astype(np.uint8)
        return Rendered(ann, cap.rgb, depth_mm, instance, gt.part_mask.astype(np.uint8))
    raise MrgError(f"could not draw a scene with a visible relationship for {split} image {index} in {MAX_DRAWS} draws")


def write_image(out: Path, r: Rendered) -> dict[str, Any]:
    """Write one rendered image's files; the annotation goes last (it marks the image done)."""
    ann = dict(r.annotation)
    files = ann["files"]
    for sub in ("images", "depth", "instance", "parts", "annotations"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    _write_png(out / files["image"], r.rgb[:, :, ::-1])  # OpenCV writes BGR
    _write_png(out / files["depth"], r.depth_mm)
    _write_png(out / files["instance_mask"], r.instance)
    _write_png(out / files["part_mask"], r.parts)
    ann["sha256"] = {"image": _sha256(out / files["image"])}
    path = out / "annotations" / f"{ann['id']}.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(ann, indent=1))
    os.replace(tmp, path)
    return ann


def _existing(out: Path, split: str, index: int, seed: int, variations: Variations = Variations()) -> dict[str, Any] | None:
    path = out / "annotations" / f"{image_id(index)}.json"
    if not path.exists():
        return None
    try:
        ann = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    want = generator_record(seed, split, index, variations)
    if ann.get("schema") != SCHEMA or ann.get("generator") != want:
        return None
    if not all((out / f).exists() for f in ann["files"].values()):
        return None
    return ann


def data_hash(annotations: list[dict[str, Any]]) -> str:
    """sha256 over the annotations (which carry each image's own sha256), in id order."""
    h = hashlib.sha256()
    for ann in sorted(annotations, key=lambda a: a["id"]):
        h.update(json.dumps(ann, sort_keys=True).encode())
    return h.hexdigest()


def write_index(out: Path, split: str, seed: int, annotations: list[dict[str, Any]],
                variations: Variations = Variations()) -> dict[str, Any]:
    per_class = {r: 0 for r in ALL_RELATIONS}
    for a in annotations:
        for t in a["relations"]:
            per_class[t["relation"]] += 1
    index = {
        "schema": INDEX_SCHEMA, "split": split, "library_split": LIBRARY_SPLIT[split], "seed": seed,
        "count": len(annotations), "ids": [a["id"] for a in annotations],
        "relationships": sum(per_class.values()), "relations_per_class": per_class,
        "objects": sum(sum(o["visible"] for o in a["objects"]) for a in annotations),
        "data_hash": data_hash(annotations),
    }
    index.update(variations.record())
    (out / "index.json").write_text(json.dumps(index, indent=1))
    return index


def generate(out: Path, split: str, images: int, seed: int = 0, progress: bool = True,
             variations: Variations = Variations()) -> dict[str, Any]:
    """Render (or resume rendering) images ``0 … images−1`` of ``split`` into ``out``; returns the index."""
    from tqdm import tqdm

    if split not in SPLIT_IDS:
        raise MrgError(f"unknown dataset split {split!r} (known: {', '.join(SPLIT_IDS)})")
    if images < 1:
        raise MrgError(f"--images must be at least 1, got {images}")
    out = Path(out)
    idx_path = out / "index.json"
    if idx_path.exists():
        try:
            old = json.loads(idx_path.read_text())
        except json.JSONDecodeError:
            old = {}
        if old.get("split") not in (None, split) or old.get("seed") not in (None, seed):
            raise MrgError(f"{out} holds the {old.get('split')} split with seed {old.get('seed')}; "
                           f"use another --out for {split} with seed {seed}")
        for name, value in asdict(variations).items():
            if old and float(old.get(name, 0.0)) != float(value):
                option = Variations.option(name)
                raise MrgError(f"{out} was rendered with {option} {old.get(name, 0.0)}; use another --out for {option} {value}")
    out.mkdir(parents=True, exist_ok=True)
    anns: list[dict[str, Any]] = []
    rendered_s: list[float] = []
    bar = tqdm(range(images), desc=f"mrg-dataset {split}", unit="img", disable=not progress)
    for i in bar:
        ann = _existing(out, split, i, seed, variations)
        if ann is None:
            t0 = time.perf_counter()
            ann = write_image(out, render_image(split, i, seed, variations))
            rendered_s.append(time.perf_counter() - t0)
            bar.set_postfix(s_per_img=f"{np.mean(rendered_s):.2f}", rels=len(ann["relations"]))
        anns.append(ann)
    index = write_index(out, split, seed, anns, variations)
    index["rendered_now"] = len(rendered_s)
    index["seconds_per_rendered_image"] = float(np.mean(rendered_s)) if rendered_s else 0.0
    return index
