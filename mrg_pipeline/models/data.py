"""Reading a dataset written by ``mrg-dataset`` (:mod:`mrg_pipeline.models.dataset_gen`).

:func:`load_dataset` reads ``index.json`` and every annotation into :class:`ImageRecord` s
(only the *visible* objects become GT objects, renumbered 0…G−1 in scene order; ``relations``
refer to that numbering). :class:`ARNetDataset` is the torch ``Dataset`` of the training loop:
an item is ``(image (3, h, w) float in [0, 1] at the model's input scale, target, record)``
with ``target`` = ``boxes`` (G, 4) in full-resolution inclusive pixel corners, ``attributes``
(G, R) multi-hot, ``attribute_valid`` (G,) (False for objects without attributes: foods),
``relations`` (G, G, R) multi-hot, with ``parts=True`` ``parts`` (h, w) uint8, the part
mask (:data:`~mrg_pipeline.types.AFFORDANCES` indices) at the input scale, and with
``instances=True`` ``instance`` (h, w) uint8, the instance mask (0 background, k + 1 the
scene's object k) at the input scale. :func:`collate` batches items of equal size;
:func:`flip_horizontal` is the training augmentation (relations do not depend on left/right).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch

from mrg_pipeline.errors import MrgError
from mrg_pipeline.models.dataset_gen import INDEX_SCHEMA, SCHEMA
from mrg_pipeline.types import Box, Graph, GraphEdge, GraphNode, Relation

NUM_RELATIONS = len(Relation)


@dataclass(frozen=True)
class ImageRecord:
    """One annotated image (its visible objects only)."""

    id: str
    image_path: Path
    width: int
    height: int
    boxes: np.ndarray  # (G, 4) float32, inclusive pixel corners
    object_indices: tuple[int, ...]  # scene index of each GT object
    attributes: np.ndarray  # (G, R) float32 multi-hot, relation r at column r − 1
    attribute_valid: np.ndarray  # (G,) bool
    relations: tuple[tuple[int, int, int], ...]  # (subject, relation id 1..R, object), local indices
    annotation: dict[str, Any]

    def gt_graph(self) -> Graph:
        nodes = tuple(GraphNode(Box(*map(float, b)), 1.0, obj) for b, obj in zip(self.boxes.tolist(), self.object_indices))
        edges = tuple(GraphEdge(s, o, Relation(r), 1.0, k) for k, (s, r, o) in enumerate(self.relations))
        return Graph(nodes, edges, method="gt")

    def relation_matrix(self) -> np.ndarray:
        g = len(self.object_indices)
        m = np.zeros((g, g, NUM_RELATIONS), np.float32)
        for s, r, o in self.relations:
            m[s, o, r - 1] = 1.0
        return m


@dataclass(frozen=True)
class LoadedDataset:
    root: Path
    index: dict[str, Any]
    records: tuple[ImageRecord, ...]

    @property
    def data_hash(self) -> str:
        return str(self.index.get("data_hash", ""))


def record_from_annotation(root: Path, ann: dict[str, Any]) -> ImageRecord:
    if ann.get("schema") != SCHEMA:
        raise MrgError(f"{root}: annotation {ann.get('id')!r} has schema {ann.get('schema')!r}, expected {SCHEMA!r}")
    visible = [o for o in ann["objects"] if o.get("visible") and o.get("box") is not None]
    local = {o["index"]: k for k, o in enumerate(visible)}
    boxes = np.array([o["box"] for o in visible], np.float32).reshape(-1, 4)
    attrs = np.zeros((len(visible), NUM_RELATIONS), np.float32)
    for k, o in enumerate(visible):
        for name in o["attributes"]:
            attrs[k, int(Relation.parse(name)) - 1] = 1.0
    rels = tuple((local[t["subject"]], int(t["relation_id"]), local[t["object"]]) for t in ann["relations"]
                 if t["subject"] in local and t["object"] in local)
    return ImageRecord(
        id=ann["id"], image_path=root / ann["files"]["image"], width=int(ann["width"]), height=int(ann["height"]),
        boxes=boxes, object_indices=tuple(o["index"] for o in visible), attributes=attrs,
        attribute_valid=attrs.sum(axis=1) > 0, relations=rels, annotation=ann,
    )


def load_dataset(root: str | Path, limit: int | None = None) -> LoadedDataset:
    """Read ``root/index.json`` and its annotations; one-line :class:`MrgError` when absent or foreign."""
    root = Path(root)
    idx_path = root / "index.json"
    if not idx_path.is_file():
        raise MrgError(f"no dataset at {root} (index.json missing; render one with mrg-dataset --out {root} ...)")
    try:
        index = json.loads(idx_path.read_text())
    except json.JSONDecodeError as err:
        raise MrgError(f"{idx_path} is not valid JSON ({err.msg} at line {err.lineno})") from None
    if index.get("schema") != INDEX_SCHEMA:
        raise MrgError(f"{idx_path} has schema {index.get('schema')!r}, expected {INDEX_SCHEMA!r}")
    ids = index["ids"][:limit] if limit else index["ids"]
    records = []
    for iid in ids:
        path = root / "annotations" / f"{iid}.json"
        try:
            ann = json.loads(path.read_text())
        except FileNotFoundError:
            raise MrgError(f"{root}: annotation {path.name} listed in index.json is missing") from None
        records.append(record_from_annotation(root, ann))
    return LoadedDataset(root, index, tuple(records))


def read_rgb(path: Path) -> np.ndarray:
    import cv2

    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise MrgError(f"cannot read image {path}")
    return np.ascontiguousarray(img[:, :, ::-1])


class ARNetDataset(torch.utils.data.Dataset):
    """Images at ``scale`` (cached in memory as uint8) with their targets (and part or instance masks)."""

    def __init__(self, records: Sequence[ImageRecord], scale: float, cache: bool = True, parts: bool = False,
                 instances: bool = False, evidence: dict[str, np.ndarray] | None = None):
        self.records = list(records)
        self.evidence = evidence  # {image id: (G, C)} part evidence of the GT boxes
        self.scale = scale
        self.cache = cache
        self.parts = parts
        self.instances = instances
        self._images: dict[int, torch.Tensor] = {}
        self._masks: dict[tuple[str, int], torch.Tensor] = {}

    def __len__(self) -> int:
        return len(self.records)

    def image(self, i: int) -> torch.Tensor:
        from mrg_pipeline.models.arnet import image_tensor

        if i in self._images:
            return self._images[i].float() / 255.0
        t = image_tensor(read_rgb(self.records[i].image_path), self.scale)
        if self.cache:
            self._images[i] = (t * 255.0).round().to(torch.uint8)
        return t

    def part_mask(self, i: int) -> torch.Tensor:
        """``(h, w)`` uint8 part mask of image ``i`` at the input scale (nearest-neighbour)."""
        return self._mask("part_mask", i)

    def instance_mask(self, i: int) -> torch.Tensor:
        """``(h, w)`` uint8 instance mask of image ``i`` at the input scale (nearest-neighbour)."""
        return self._mask("instance_mask", i)

    def _mask(self, kind: str, i: int) -> torch.Tensor:
        if (kind, i) in self._masks:
            return self._masks[kind, i]
        import cv2

        r = self.records[i]
        path = r.image_path.parents[1] / r.annotation["files"][kind]
        m = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if m is None:
            raise MrgError(f"cannot read {kind.replace('_', ' ')} {path}")
        if self.scale != 1.0:
            m = cv2.resize(m, (int(round(r.width * self.scale)), int(round(r.height * self.scale))),
                           interpolation=cv2.INTER_NEAREST)
        t = torch.from_numpy(np.ascontiguousarray(m))
        if self.cache:
            self._masks[kind, i] = t
        return t

    def __getitem__(self, i: int):
        r = self.records[i]
        target = {
            "boxes": torch.from_numpy(r.boxes.copy()),
            "attributes": torch.from_numpy(r.attributes.copy()),
            "attribute_valid": torch.from_numpy(r.attribute_valid.copy()),
            "relations": torch.from_numpy(r.relation_matrix()),
        }
        if self.parts:
            target["parts"] = self.part_mask(i)
        if self.instances:
            target["instance"] = self.instance_mask(i)
        if self.evidence is not None:
            target["evidence"] = torch.from_numpy(self.evidence[r.id])
        return self.image(i), target, r


def flip_horizontal(image: torch.Tensor, target: dict[str, torch.Tensor], width: int):
    """Mirror an item left–right (boxes in full-resolution inclusive corners of ``width``)."""
    b = target["boxes"].clone()
    b[:, 0], b[:, 2] = width - 1 - target["boxes"][:, 2], width - 1 - target["boxes"][:, 0]
    flipped = {**target, "boxes": b}
    for key in ("parts", "instance"):
        if key in target:
            flipped[key] = target[key].flip(-1)
    return image.flip(-1), flipped


def collate(batch):
    images = torch.stack([b[0] for b in batch])
    return images, [b[1] for b in batch], [b[2] for b in batch]
