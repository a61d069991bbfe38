"""AS (affordance segmentation only) as an MRG method: relations from part masks alone.

The paper's AS baseline (§V-B) stands for the segmentation-based affordance methods
(AffordanceNet): object parts are segmented by function, and nothing relates two objects
except their parts. Here:

1. **Boxes**: AR-Net's class-agnostic detections (backbone, RPN, objectness, box refinement;
   the shipped ``arnet-att+ct.safetensors`` unless ``--checkpoint`` names another AR-Net
   checkpoint). AR-Net's relation head is *not* used.
2. **Parts**: the AffNet segmenter (:mod:`mrg_pipeline.models.affnet`) on every detected box.
3. **Rule**: for every ordered pair (i, j), i ≠ j, a relation r is an edge when the subject i
   affords it (:func:`mrg_pipeline.stages.affordance.subject_affords`: i's mask holds at least
   ``min_pixels`` of the parts :data:`~mrg_pipeline.stages.affordance.SUBJECT_PARTS` [r]) and
   the object j has a **compatible part** (:data:`OBJECT_PARTS` [r], at least ``min_pixels``)
   and none of :data:`OBJECT_EXCLUDED` [r]:

   ========  =====================  ==============================================  ==================
   relation  subject part           object needs                                    e.g.
   ========  =====================  ==============================================  ==================
   scoop     scoop                  contain (something to scoop from)               spoon → bowl
   pour      pour                   contain (something to pour into)                cup → bowl
   dump      contain                contain (a container to empty into)             pan → bowl
   wipe      wipe                   contain (a container's surface)                 cloth → plate
   contain   contain                grasp, and no contain (a handled item to hold)  cup → spoon
   cut       cut                    — (no part in the label set marks a cuttable)   never
   ========  =====================  ==============================================  ==================

   Foods are segmented as ``support`` only (their body), which no relation accepts: an object
   without an affordance gets no relation, as subject or object. That is the baseline's failure
   the paper reports — "AS fails to recognize and execute the task (knife, cut, apple) since
   apple has no affordance. Therefore, it fails in all cut and contain tasks" — and it follows
   here from the rule, not from a special case (contain of a food, ``bowl → apple``, fails the
   same way; contain of a handled tool can fire).
4. **Score**: ``s_i · s_j · sqrt(f_s · f_o)``, with ``s`` the detections' objectness, ``f_s`` the
   fraction of the subject's segmented (non-background) pixels in its relation part, ``f_o`` the
   fraction of the object's in its compatible part. Triplet NMS as AR-Net's.
5. **Threshold**: as for AR-Net and DKG, the MRG (the edges task recognition uses) is the edges
   scoring at least τ, chosen on training images (F_β of relationship detection, β = 2,
   :func:`mrg_pipeline.models.threshold.choose_threshold`) by ``mrg-train as --data DIR`` and stored in
   ``models/checkpoints/as.json`` with the hashes of the AR-Net and AffNet checkpoints it was
   fitted with. When that file is absent, or was fitted with other checkpoints, τ = 0 (every
   edge the rule gives is in the MRG) and :attr:`ASMethod.threshold_source` says so.

The affordance stage's part masks are the same AffNet masks (``affordance_method`` =
``affnet@<hash>``). No ground truth is used; a missing AR-Net or segmenter checkpoint makes the
method unavailable with a one-line error.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch

from mrg_pipeline.methods.arnet import LearnedMethod
from mrg_pipeline.models.threshold import THRESHOLD_BETA, choose_threshold
from mrg_pipeline.stages.affordance import SUBJECT_PARTS, PartMask, subject_affords
from mrg_pipeline.types import AFFORDANCES, Box, Capture, GroundTruth, Graph, GraphEdge, GraphNode, Relation

MIN_PIXELS = 20
SCHEMA = "mrg-as/1"
SIDECAR = Path(__file__).resolve().parents[1] / "models" / "checkpoints" / "as.json"

#: The parts an object needs to be the object of a relation (any of them, ``MIN_PIXELS`` at least).
OBJECT_PARTS: dict[Relation, tuple[str, ...]] = {
    Relation.SCOOP: ("contain",),
    Relation.POUR: ("contain",),
    Relation.DUMP: ("contain",),
    Relation.WIPE: ("contain",),
    Relation.CONTAIN: ("grasp",),
    Relation.CUT: (),
}
#: Parts that rule an object out (a container is not an item to be held in another).
OBJECT_EXCLUDED: dict[Relation, tuple[str, ...]] = {Relation.CONTAIN: ("contain",)}


def _counts(mask: PartMask) -> np.ndarray:
    return np.bincount(np.asarray(mask.labels, np.int64).ravel(), minlength=len(AFFORDANCES))


def _pixels(counts: np.ndarray, names: Sequence[str]) -> int:
    return int(sum(int(counts[AFFORDANCES.index(n)]) for n in names))


def object_accepts(mask: PartMask, relation: Relation, min_pixels: int = MIN_PIXELS) -> bool:
    """Whether ``mask`` has a part compatible with being the object of ``relation``."""
    c = _counts(mask)
    names = OBJECT_PARTS[relation]
    if not names or _pixels(c, names) < min_pixels:
        return False
    return _pixels(c, OBJECT_EXCLUDED.get(relation, ())) < min_pixels


def as_triplets(masks: Sequence[PartMask], scores: Sequence[float],
                min_pixels: int = MIN_PIXELS) -> list[tuple[int, int, Relation, float]]:
    """``(subject, object, relation, score)`` of every pair the rule relates (unsorted, before NMS)."""
    counts = [_counts(m) for m in masks]
    fg = [max(1, int(c[1:].sum())) for c in counts]
    affords = [subject_affords(m, min_pixels) for m in masks]
    out = []
    for i in range(len(masks)):
        for r in sorted(affords[i]):
            f_s = _pixels(counts[i], SUBJECT_PARTS[r]) / fg[i]
            for j in range(len(masks)):
                if i == j or not object_accepts(masks[j], r, min_pixels):
                    continue
                f_o = _pixels(counts[j], OBJECT_PARTS[r]) / fg[j]
                out.append((i, j, r, float(scores[i]) * float(scores[j]) * float(np.sqrt(f_s * f_o))))
    return out


def as_graph(boxes: Sequence[Box], scores: Sequence[float], masks: Sequence[PartMask], checkpoint: str = "",
             nms_iou: float = 0.4, min_pixels: int = MIN_PIXELS) -> Graph:
    from mrg_pipeline.models.arnet import triplet_nms

    trip = as_triplets(masks, scores, min_pixels)
    nodes = tuple(GraphNode(b, float(s)) for b, s in zip(boxes, scores))
    if trip:
        bt = torch.tensor([b.as_tuple() for b in boxes], dtype=torch.float32)
        si = torch.tensor([t[0] for t in trip])
        oi = torch.tensor([t[1] for t in trip])
        keep = triplet_nms(bt[si], bt[oi], torch.tensor([int(t[2]) for t in trip]),
                           torch.tensor([t[3] for t in trip], dtype=torch.float64), nms_iou).tolist()
    else:
        keep = []
    edges = tuple(GraphEdge(trip[k][0], trip[k][1], trip[k][2], trip[k][3], rank=n) for n, k in enumerate(keep))
    return Graph(nodes=nodes, edges=edges, method="as", checkpoint=checkpoint, threshold=0.0)


class ASMethod(LearnedMethod):
    name = "as"
    variant = ""

    def __init__(self, checkpoint: str | Path | None = None, ground_truth: GroundTruth | None = None,
                 affordance_checkpoint: str | Path | None = None) -> None:
        """``checkpoint``: the AR-Net checkpoint whose detections give the boxes (default: the
        shipped att+ct); ``ground_truth`` is accepted for the common factory signature and not used."""
        from mrg_pipeline.methods.arnet import default_checkpoint
        from mrg_pipeline.models.checkpoint import load_arnet

        self._load_segmenter(affordance_checkpoint)
        self.net, self.meta = load_arnet(checkpoint or default_checkpoint())
        self.checkpoint = str(self.meta["hash"])  # the boxes' AR-Net; the segmenter's is in affordance_method
        self.threshold, self.threshold_source = fitted_threshold(self.checkpoint, self.affordance_checkpoint)

    def detect(self, capture: Capture) -> tuple[list[Box], list[float]]:
        h, w = capture.rgb.shape[:2]
        with torch.no_grad():
            _, _, dets = self.net.detect(self.net.preprocess(capture.rgb), w, h)
        d = dets[0]
        return [Box(*map(float, b)) for b in d.boxes.tolist()], [float(s) for s in d.scores.tolist()]

    def build_mrg(self, capture: Capture) -> Graph:
        boxes, scores = self.detect(capture)
        masks = self.segmenter.segment_many(capture, boxes) if boxes else []
        g = as_graph(boxes, scores, masks, self.checkpoint, self.net.cfg.triplet_nms_iou)
        return dataclasses.replace(g, threshold=self.threshold)


def fitted_threshold(arnet_hash: str, affnet_hash: str, path: Path = SIDECAR) -> tuple[float, str]:
    """``(τ, where it came from)``: the fitted τ of ``path`` when it was fitted with these
    checkpoints, else ``0.0``."""
    if not path.is_file():
        return 0.0, f"{path.name} absent: τ = 0"
    try:
        meta = json.loads(path.read_text())
    except json.JSONDecodeError:
        return 0.0, f"{path.name} is not valid JSON: τ = 0"
    if meta.get("schema") != SCHEMA or meta.get("arnet_sha256") != arnet_hash or meta.get("affnet_sha256") != affnet_hash:
        return 0.0, f"{path.name} was fitted with other checkpoints: τ = 0"
    return float(meta["threshold"]), f"{path.name} (fitted on {meta.get('images')} training images)"


def _records_graphs(method: "ASMethod", records, progress: bool, desc: str):
    from tqdm import tqdm

    from mrg_pipeline.models.affnet_eval import capture_from_record
    from mrg_pipeline.models.affnet_train import read_depth_m
    from mrg_pipeline.models.data import read_rgb
    from mrg_pipeline.scoring.matching import image_from_graphs

    out = []
    for r in tqdm(records, desc=desc, unit="img", disable=not progress):
        ann = r.annotation
        cap = capture_from_record(r, read_rgb(r.image_path), read_depth_m(r.image_path.parent.parent / ann["files"]["depth"]))
        out.append(image_from_graphs(r.gt_graph(), method.build_mrg(cap)))
    return out


def fit(data_dir: str | Path, out: str | Path = SIDECAR, images: int = 200, eval_dirs: Sequence[str | Path] = (),
        arnet_checkpoint: str | Path | None = None, progress: bool = True,
        beta: float = THRESHOLD_BETA) -> dict[str, Any]:
    """Choose τ (maximising F_β, :func:`~mrg_pipeline.models.threshold.choose_threshold`) on the
    first ``images`` training images and write ``out`` (JSON); with ``eval_dirs``, also Table II
    (PR/RR@1,5) on each dataset."""
    import time

    from mrg_pipeline.models.checkpoint import _atomic_json
    from mrg_pipeline.models.data import load_dataset
    from mrg_pipeline.models.eval import table_metrics

    data = load_dataset(data_dir, limit=images or None)
    method = ASMethod(arnet_checkpoint)
    t0 = time.perf_counter()
    fitted = _records_graphs(method, data.records, progress, "as threshold")
    tau, prf = choose_threshold(fitted, beta=beta)
    meta: dict[str, Any] = {"schema": SCHEMA, "threshold": tau, "threshold_fit": prf, "images": len(data.records),
                            "data": str(data_dir), "data_hash": data.data_hash, "arnet_sha256": method.checkpoint,
                            "affnet_sha256": method.affordance_checkpoint, "train_subset": table_metrics(fitted),
                            "seconds": time.perf_counter() - t0, "min_pixels": MIN_PIXELS,
                            "rule": {r.label: {"subject": list(SUBJECT_PARTS[r]), "object": list(OBJECT_PARTS[r]),
                                               "object_excluded": list(OBJECT_EXCLUDED.get(r, ()))} for r in Relation}}
    out = Path(out)
    _atomic_json(out, meta)
    for d in eval_dirs:
        ds = load_dataset(d)
        split = str(ds.index.get("split"))
        meta.setdefault("evaluation", {})[split] = {"data": str(d), "data_hash": ds.data_hash,
                                                    **table_metrics(_records_graphs(method, ds.records, progress, f"as {split}"))}
        _atomic_json(out, meta)
    return meta
