"""The DKG baseline's detector: AR-Net's own detection path with a category head (DESIGN §6).

The paper's DKG "consists of an object detector pretrained on SMRD in conjunction with a
knowledge graph constructed from GT manipulation relationships". To compare like with like,
the detector here *is* AR-Net's class-agnostic detection path — backbone, RPN, RoIAlign object
features ``o_i``, objectness and box refinement, copied frozen from an AR-Net checkpoint
(by default the shipped ``arnet-att+ct.safetensors``) — plus a trained **category head** over
the *seen* categories (those of the training set; a detector can only name those, so on novel
objects it must name a wrong, seen one: the point of the baseline):

* head input: ``o_i`` (256) concatenated with the proposal's 7×7 RoIAlign backbone feature
  average-pooled to ``pooled × pooled`` (``pooled`` = 2: 4 × 128 values, some spatial layout);
* head: FC(hidden) → ReLU → dropout → FC(C), softmax over the C seen categories.

**Training** (:func:`train_detector`, ``mrg-train detector``): only the head learns. Every
training image (and its mirror image when ``flip``) is run once through the frozen detection
path; each kept detection whose refined box has IoU ≥ 0.5 with a GT box is a sample labelled
with that object's category, and so is each GT box itself (its features read at the GT box).
The cached features train the head (Adam, cross-entropy, a few dozen epochs): minutes on one
CPU thread. The knowledge graph (:mod:`mrg_pipeline.models.kg`) is counted from the same
training GT, and the MRG threshold τ is chosen as AR-Net's (F_β of relationship detection on
training images, :func:`mrg_pipeline.models.threshold.choose_threshold`).

**The MRG** (:meth:`CategoryDetector.build_graph`): the detections are AR-Net's (same NMS, same
minimum score, at most ``max_objects``); each gets its top-1 category ``ĉ_i`` with probability
``p_i``; every ordered pair (i, j), i ≠ j, looks up the graph for ``(ĉ_i, r, ĉ_j)`` and every
relation found is a triplet scored by the paper's product of subject, object and relation
confidences::

    score(i, r, j) = (s_i · p_i) × (s_j · p_j) × KG(ĉ_i, r, ĉ_j)

with ``s`` the objectness and ``KG`` the triple's score; then triplet NMS as AR-Net's.

The checkpoint ``dkg-detector.safetensors`` (model ``dkg-detector``, float16) holds the whole
detection path and the head; its JSON sidecar the config, the category list, the knowledge
graph, the data hash, τ, the source AR-Net checkpoint's hash, metrics and evaluation.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from mrg_pipeline.errors import MrgError
from mrg_pipeline.models.arnet import (HEAD_WEIGHTS, ARNetConfig, add_detection_path, checked_fields, image_tensor,
                                       triplet_nms)
from mrg_pipeline.models.kg import KnowledgeGraph
from mrg_pipeline.models.ops import box_iou, clip_boxes, decode_boxes, nms, roi_align, to_continuous
from mrg_pipeline.models.threshold import THRESHOLD_BETA, choose_threshold
from mrg_pipeline.types import Box, Graph, GraphEdge, GraphNode, Relation

MODEL_NAME = "dkg-detector"
CHECKPOINT_DIR = Path(__file__).resolve().parent / "checkpoints"
#: The detection path's parameters copied from an AR-Net checkpoint (frozen).
DETECTION_PREFIXES = ("backbone.", "rpn.", "obj_fc.", "objectness.", "box_reg.")


def default_checkpoint() -> Path:
    return CHECKPOINT_DIR / "dkg-detector.safetensors"


@dataclass(frozen=True)
class DetectorConfig:
    """Everything that defines a detector (stored in its checkpoint)."""

    categories: tuple[str, ...] = ()
    arnet: ARNetConfig = field(default_factory=ARNetConfig)
    hidden: int = 256
    pooled: int = 2
    dropout: float = 0.2

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["categories"] = list(self.categories)
        return d

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> "DetectorConfig":
        d = checked_fields(DetectorConfig, d, "detector config")
        d["categories"] = tuple(d.get("categories", ()))
        if isinstance(d.get("arnet"), Mapping):
            d["arnet"] = ARNetConfig.from_dict(d["arnet"])
        return DetectorConfig(**d)


@dataclass
class CategoryDetections:
    boxes: torch.Tensor  # (N, 4) refined boxes, full-resolution inclusive corners
    scores: torch.Tensor  # (N,) objectness
    probs: torch.Tensor  # (N, C) category probabilities
    inputs: torch.Tensor  # (N, F) the head's inputs


class CategoryDetector(nn.Module):
    def __init__(self, config: DetectorConfig):
        super().__init__()
        if not config.categories:
            raise MrgError("a detector needs at least one category")
        self.cfg = config
        a = config.arnet
        c = add_detection_path(self, a)
        self.in_dim = a.obj_dim + c * config.pooled * config.pooled
        self.cls_head = nn.Sequential(nn.Linear(self.in_dim, config.hidden), nn.ReLU(inplace=True),
                                      nn.Dropout(config.dropout), nn.Linear(config.hidden, len(config.categories)))
        self.kg: KnowledgeGraph | None = None
        self.threshold = 0.5
        self.checkpoint = ""

    @property
    def categories(self) -> tuple[str, ...]:
        return self.cfg.categories

    def freeze_detection(self) -> None:
        for name, p in self.named_parameters():
            if not name.startswith("cls_head."):
                p.requires_grad_(False)

    def load_detection_path(self, arnet_state: Mapping[str, torch.Tensor]) -> None:
        """Copy the detection path's weights (and BatchNorm statistics) from an AR-Net state dict."""
        own = self.state_dict()
        take = {k: v for k, v in arnet_state.items() if k.startswith(DETECTION_PREFIXES)}
        missing = [k for k in own if k.startswith(DETECTION_PREFIXES) and k not in take]
        if missing:
            raise MrgError(f"the AR-Net checkpoint lacks the detection weight {missing[0]!r}")
        self.load_state_dict(take, strict=False)

    # ------------------------------------------------------------------ features

    def roi_inputs(self, feat: torch.Tensor, boxes: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(o_i, head inputs)`` of boxes (full-resolution inclusive corners) on one image's features."""
        a = self.cfg.arnet
        rois = torch.cat([torch.zeros(len(boxes), 1, device=boxes.device), to_continuous(boxes)], dim=1)
        x = roi_align(feat, rois, a.roi_size, a.input_scale / self.backbone.stride, a.sampling_ratio)
        o = self.obj_fc(x.flatten(1))
        pooled = F.adaptive_avg_pool2d(x, self.cfg.pooled).flatten(1)
        return o, torch.cat([o, pooled], dim=1)

    @torch.no_grad()
    def detect_image(self, image: torch.Tensor, width: int, height: int,
                     extra_boxes: torch.Tensor | None = None) -> tuple[CategoryDetections, torch.Tensor | None]:
        """AR-Net's detections of one ``(3, h, w)`` image with category probabilities; with
        ``extra_boxes``, also the head inputs read at those boxes (training: the GT boxes)."""
        a = self.cfg.arnet
        feat = self.backbone(image.unsqueeze(0))
        logits, deltas = self.rpn(feat)
        anchors = self.rpn.anchors(feat.shape[2], feat.shape[3], a.input_scale, feat.device)
        props, _ = self.rpn.proposals(anchors, logits[0], deltas[0], width, height, training=False)
        o, inputs = self.roi_inputs(feat, props)
        scores = torch.sigmoid(self.objectness(o)).squeeze(1)
        boxes = clip_boxes(decode_boxes(props, self.box_reg(o), HEAD_WEIGHTS), width, height)
        keep = nms(boxes, scores, a.det_nms_iou)
        keep = keep[scores[keep] >= a.det_min_score] if (scores[keep] >= a.det_min_score).sum() >= 2 else keep[:2]
        keep = keep[: a.max_objects]
        inputs = inputs[keep]
        probs = torch.softmax(self.cls_head(inputs), dim=1)
        det = CategoryDetections(boxes[keep], scores[keep], probs, inputs)
        extra = None if extra_boxes is None or not len(extra_boxes) else self.roi_inputs(feat, extra_boxes)[1]
        return det, extra

    def predict(self, rgb: np.ndarray) -> CategoryDetections:
        was = self.training
        self.eval()
        h, w = rgb.shape[:2]
        det, _ = self.detect_image(image_tensor(rgb, self.cfg.arnet.input_scale), w, h)
        self.train(was)
        return det

    # ------------------------------------------------------------------ the MRG

    def build_graph(self, rgb: np.ndarray, checkpoint: str | None = None, threshold: float | None = None) -> Graph:
        """The DKG MRG of a frame: one node per detection, the looked-up triplets after triplet NMS."""
        det = self.predict(rgb)
        return dkg_graph(det.boxes, det.scores, det.probs, self.categories, self._kg(),
                         self.cfg.arnet.triplet_nms_iou, self.checkpoint if checkpoint is None else checkpoint,
                         self.threshold if threshold is None else threshold)

    def _kg(self) -> KnowledgeGraph:
        if self.kg is None:
            raise MrgError("the detector has no knowledge graph (load it from its checkpoint)")
        return self.kg


def dkg_triplets(scores: torch.Tensor, probs: torch.Tensor, categories: Sequence[str], kg: KnowledgeGraph):
    """``(subjects, objects, relations, scores)`` of every KG lookup over the ordered pairs of
    detections: score = (s_i p_i) (s_j p_j) KG(ĉ_i, r, ĉ_j), ĉ the top-1 category."""
    p, c = probs.max(dim=1)
    conf = (scores * p).tolist()
    cats = [categories[int(k)] for k in c.tolist()]
    table = kg.table()
    subs, objs, rels, sc = [], [], [], []
    for i in range(len(cats)):
        for j in range(len(cats)):
            if i == j:
                continue
            for r, k in table.get((cats[i], cats[j]), ()):
                subs.append(i)
                objs.append(j)
                rels.append(int(r))
                sc.append(conf[i] * conf[j] * k)
    return subs, objs, rels, sc


def dkg_graph(boxes: torch.Tensor, scores: torch.Tensor, probs: torch.Tensor, categories: Sequence[str],
              kg: KnowledgeGraph, nms_iou: float = 0.4, checkpoint: str = "", threshold: float = 0.0) -> Graph:
    subs, objs, rels, sc = dkg_triplets(scores, probs, categories, kg)
    b = boxes.detach().cpu()
    if subs:
        si, oi = torch.tensor(subs), torch.tensor(objs)
        keep = triplet_nms(b[si], b[oi], torch.tensor(rels), torch.tensor(sc, dtype=torch.float64), nms_iou).tolist()
    else:
        keep = []
    nodes = tuple(GraphNode(Box(*map(float, bb)), float(s)) for bb, s in zip(b.tolist(), scores.detach().cpu().tolist()))
    edges = tuple(GraphEdge(int(subs[k]), int(objs[k]), Relation(rels[k]), float(sc[k]), rank=n) for n, k in enumerate(keep))
    return Graph(nodes=nodes, edges=edges, method="dkg", checkpoint=checkpoint, threshold=threshold)


# ----------------------------------------------------------------------------- checkpoint


def load_detector(path: str | Path | None = None, device: str | torch.device = "cpu") -> tuple[CategoryDetector, dict[str, Any]]:
    """``(detector in eval mode with its KG and τ, metadata)``; missing or foreign files are one-line errors."""
    from mrg_pipeline.models.checkpoint import CheckpointError, load_model

    path = Path(path) if path is not None else default_checkpoint()
    if not path.is_file():
        raise CheckpointError(f"DKG detector checkpoint {path} not found (train one with "
                              f"mrg-train detector --data DIR --out {path})")
    net, meta = load_model(path, MODEL_NAME, DetectorConfig, CategoryDetector, lambda cfg: "DKG detector")
    try:
        net.kg = KnowledgeGraph.from_dict(meta["kg"])
    except KeyError:
        raise CheckpointError(f"checkpoint metadata of {path} holds no knowledge graph ('kg')") from None
    net.threshold = float(meta.get("threshold", 0.5))
    net.checkpoint = str(meta["hash"])
    return net.to(device).eval(), meta


# ----------------------------------------------------------------------------- training


@dataclass(frozen=True)
class DetectorTrainConfig:
    epochs: int = 40
    lr: float = 1e-3
    weight_decay: float = 1e-4
    batch_size: int = 256
    seed: int = 0
    flip: bool = True
    match_iou: float = 0.5
    threshold_images: int = 200
    threshold_beta: float = THRESHOLD_BETA  # τ maximises F_β on the threshold images (threshold.choose_threshold)
    max_images: int = 0

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def categories_of(records) -> tuple[str, ...]:
    from mrg_pipeline.models.kg import record_categories

    return tuple(sorted({c for r in records for c in record_categories(r)}))


def _log(logf, entry: dict[str, Any]) -> None:
    if logf is not None:
        logf.write(json.dumps(entry) + "\n")
        logf.flush()


def extract(net: CategoryDetector, records, flip: bool, match_iou: float, progress: bool = False, logf=None):
    """Cached training samples ``(X, y)`` and, per image, the unflipped detections (for τ)."""
    from tqdm import tqdm

    from mrg_pipeline.models.data import read_rgb
    from mrg_pipeline.models.kg import record_categories

    index = {c: k for k, c in enumerate(net.categories)}
    xs, ys, dets = [], [], []
    net.eval()
    t0 = time.perf_counter()
    for n, r in enumerate(tqdm(records, desc="features", unit="img", disable=not progress)):
        rgb = read_rgb(r.image_path)
        labels = torch.tensor([index[c] for c in record_categories(r)], dtype=torch.long)
        gt = torch.from_numpy(r.boxes.copy())
        views = [(rgb, gt)]
        if flip:
            g = gt.clone()
            g[:, 0], g[:, 2] = r.width - 1 - gt[:, 2], r.width - 1 - gt[:, 0]
            views.append((np.ascontiguousarray(rgb[:, ::-1]), g))
        for v, (img, boxes) in enumerate(views):
            det, extra = net.detect_image(image_tensor(img, net.cfg.arnet.input_scale), r.width, r.height, boxes)
            if v == 0:
                dets.append((det.boxes, det.scores, det.inputs))
            if extra is not None:
                xs.append(extra)
                ys.append(labels)
            if len(det.boxes) and len(boxes):
                best, m = box_iou(det.boxes, boxes).max(dim=1)
                ok = best >= match_iou
                xs.append(det.inputs[ok])
                ys.append(labels[m[ok]])
        if (n + 1) % 100 == 0:
            _log(logf, {"phase": "features", "images": n + 1, "seconds": time.perf_counter() - t0})
    return torch.cat(xs), torch.cat(ys), dets


def train_head(net: CategoryDetector, x: torch.Tensor, y: torch.Tensor, cfg: DetectorTrainConfig, logf=None,
               progress: bool = False) -> list[float]:
    from tqdm import tqdm

    gen = torch.Generator().manual_seed(cfg.seed)
    torch.manual_seed(cfg.seed)
    head = net.cls_head
    for m in head:
        if isinstance(m, nn.Linear):
            nn.init.kaiming_uniform_(m.weight, a=5 ** 0.5, generator=gen)
            nn.init.zeros_(m.bias)
    opt = torch.optim.Adam(head.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=cfg.epochs)
    n = len(y)
    losses = []
    head.train()
    for epoch in tqdm(range(cfg.epochs), desc="category head", unit="epoch", disable=not progress):
        perm = torch.randperm(n, generator=gen)
        total, correct = 0.0, 0
        for s in range(0, n, cfg.batch_size):
            idx = perm[s:s + cfg.batch_size]
            logits = head(x[idx])
            loss = F.cross_entropy(logits, y[idx])
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
            correct += int((logits.argmax(1) == y[idx]).sum())
        sched.step()
        losses.append(total / n)
        _log(logf, {"phase": "head", "epoch": epoch, "loss": total / n, "train_acc": correct / n, "lr": sched.get_last_lr()[0]})
    head.eval()
    return losses


def category_accuracy(net: CategoryDetector, records, match_iou: float = 0.5, progress: bool = False,
                      desc: str = "categories") -> dict[str, Any]:
    """Top-1 category accuracy on GT boxes and on detections matched to a GT box (IoU ≥ 0.5);
    for categories outside the detector's list (novel ones), which seen category they are named."""
    from collections import Counter, defaultdict

    from tqdm import tqdm

    from mrg_pipeline.models.data import read_rgb
    from mrg_pipeline.models.kg import record_categories

    seen = set(net.categories)
    gt_ok = gt_n = det_ok = det_n = 0
    named: dict[str, Counter] = defaultdict(Counter)
    net.eval()
    for r in tqdm(records, desc=desc, unit="img", disable=not progress):
        rgb = read_rgb(r.image_path)
        cats = record_categories(r)
        gt = torch.from_numpy(r.boxes.copy())
        det, extra = net.detect_image(image_tensor(rgb, net.cfg.arnet.input_scale), r.width, r.height, gt)
        if extra is None:
            continue
        pred = [net.categories[k] for k in net.cls_head(extra).argmax(1).tolist()]
        for c, p in zip(cats, pred):
            if c in seen:
                gt_n += 1
                gt_ok += c == p
            else:
                named[c][p] += 1
        if len(det.boxes):
            best, m = box_iou(det.boxes, gt).max(dim=1)
            dp = det.probs.argmax(1).tolist()
            for k in range(len(det.boxes)):
                if best[k] >= match_iou and cats[int(m[k])] in seen:
                    det_n += 1
                    det_ok += cats[int(m[k])] == net.categories[dp[k]]
    return {"gt_box_accuracy": (100.0 * gt_ok / gt_n) if gt_n else None, "gt_boxes": gt_n,
            "detection_accuracy": (100.0 * det_ok / det_n) if det_n else None, "matched_detections": det_n,
            "novel_named_as": {c: dict(v.most_common(3)) for c, v in sorted(named.items())}}


def train_detector(data_dir: str | Path, out: str | Path, arnet_checkpoint: str | Path | None = None,
                   config: DetectorTrainConfig = DetectorTrainConfig(), progress: bool = True,
                   eval_dirs: Sequence[str | Path] = ()) -> dict[str, Any]:
    """Train the category head on ``data_dir`` and write the checkpoint; returns its metadata."""
    from mrg_pipeline.methods.arnet import default_checkpoint as arnet_default
    from mrg_pipeline.models import checkpoint as ckpt
    from mrg_pipeline.models.data import load_dataset
    from mrg_pipeline.models.eval import table_metrics
    from mrg_pipeline.models.kg import kg_from_records
    from mrg_pipeline.models.train import log_path
    from mrg_pipeline.scoring.matching import image_from_graphs

    out = Path(out)
    if out.suffix != ".safetensors":
        raise MrgError(f"--out must name a .safetensors file, got {out}")
    data = load_dataset(data_dir, limit=config.max_images or None)
    if not data.records:
        raise MrgError(f"{data_dir} holds no images")
    src = Path(arnet_checkpoint) if arnet_checkpoint else arnet_default()
    state, ameta = ckpt.load_checkpoint(src, "arnet")
    acfg = ARNetConfig.from_dict(ameta["config"])
    cats = categories_of(data.records)
    dcfg = DetectorConfig(categories=cats, arnet=acfg)
    net = CategoryDetector(dcfg)
    net.load_detection_path(state)
    net.freeze_detection()
    net.eval()
    logp = log_path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with logp.open("w") as logf:
        _log(logf, {"phase": "start", "data": str(data_dir), "images": len(data.records), "categories": list(cats),
                    "arnet": str(src), "arnet_hash": ameta.get("sha256"), "config": config.to_dict()})
        x, y, dets = extract(net, data.records, config.flip, config.match_iou, progress, logf)
        t_feat = time.perf_counter() - t0
        _log(logf, {"phase": "features done", "samples": len(y), "seconds": t_feat})
        losses = train_head(net, x, y, config, logf, progress)
        with torch.no_grad():
            train_acc = float((net.cls_head(x).argmax(1) == y).float().mean()) * 100.0
        kg = kg_from_records(data.records, categories=cats)
        net.kg = kg
        # τ on training images, from the cached detections
        images = []
        with torch.no_grad():
            for r, (boxes, scores, inputs) in list(zip(data.records, dets))[: config.threshold_images]:
                probs = torch.softmax(net.cls_head(inputs), dim=1)
                g = dkg_graph(boxes, scores, probs, cats, kg, acfg.triplet_nms_iou)
                images.append(image_from_graphs(r.gt_graph(), g))
        tau, prf = choose_threshold(images, beta=config.threshold_beta)
        net.threshold = tau
        train_s = time.perf_counter() - t0
        _log(logf, {"phase": "done", "seconds": train_s, "threshold": tau, **prf})
    metrics = {"train_seconds": train_s, "feature_seconds": t_feat, "samples": int(len(y)),
               "final_loss": losses[-1] if losses else None, "train_sample_accuracy": train_acc,
               "threshold_fit": prf, "train_subset": table_metrics(images), "kg_triples": len(kg.scores)}
    meta = {"config": dcfg.to_dict(), "categories": list(cats), "kg": kg.to_dict(), "training": config.to_dict(),
            "data": str(data_dir), "data_hash": data.data_hash, "images": len(data.records), "threshold": tau,
            "arnet_checkpoint": {"path": src.name, "sha256": ameta.get("sha256")}, "metrics": metrics,
            "threads": torch.get_num_threads()}
    meta["sha256"] = ckpt.save_checkpoint(out, net.state_dict(), meta, dtype=torch.float16, model=MODEL_NAME)
    if eval_dirs:
        meta = evaluate_and_record(out, eval_dirs, progress)
    return meta


def evaluate_and_record(path: str | Path, data_dirs: Sequence[str | Path], progress: bool = False,
                        max_images: int = 0) -> dict[str, Any]:
    """Category accuracy and Table II (PR/RR@1,5) of a saved detector on each dataset, written into its
    sidecar under ``evaluation`` (keyed by split; the weights and their hash are unchanged)."""
    from mrg_pipeline.models.checkpoint import _atomic_json, sidecar
    from mrg_pipeline.models.data import load_dataset
    from mrg_pipeline.models.eval import evaluate

    net, meta = load_detector(path)
    side = json.loads(sidecar(Path(path)).read_text())
    for d in data_dirs:
        ds = load_dataset(d, limit=max_images or None)
        split = str(ds.index.get("split"))
        acc = category_accuracy(net, ds.records, progress=progress, desc=f"categories {split}")
        table = evaluate(net, ds.records, progress=progress, desc=f"dkg {split}")
        side.setdefault("evaluation", {})[split] = {"data": str(d), "data_hash": ds.data_hash, **acc, **table}
        _atomic_json(sidecar(Path(path)), side)
    return side
