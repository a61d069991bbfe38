"""AR-Net (the paper's §IV): a category-agnostic MRG from one RGB image.

Pipeline of one image (every box in full-resolution inclusive pixel corners, :mod:`ops`):

1. **Backbone + RPN** (:mod:`backbone`, :mod:`rpn`): class-agnostic proposals.
2. **Detection branch** on each proposal's RoIAlign features (7×7): two FC layers give the
   object feature vector ``o_i``; from it an objectness logit (object / not object), class-
   agnostic box deltas and — variants ``att`` and ``att+ct``, training only — the **Attribute
   module**: a multi-label prediction over the R = 6 relations an object can be the subject of
   (foods, which have no attributes, are left out of that loss, as the paper says).
3. **FC directed graph**: every ordered pair (i, j), i ≠ j, of the kept objects is a candidate
   triplet; its **subgraph** is the union box of the two proposals.
4. **Subgraph clustering** (:func:`cluster_subgraphs`): union boxes are visited by score
   ``s_i · s_j`` (descending); a union box joins the cluster of the *first* higher-scored
   centre it overlaps with IoU ≥ 0.5, otherwise it becomes a new centre. Each cluster keeps its
   centre's box, from which a 5×5 RoIAlign map and a 3×3 convolution give the 2-D subgraph
   feature map ``S`` (channels × 5 × 5).
5. **Context module** (eqs. 1–3, :class:`ContextModule`, variants ``ct`` and ``att+ct``): at
   every location (x, y) of S, attention over the K objects *within* the subgraph (the objects
   whose box lies at least 70 % inside the subgraph box; the centre's own pair always does)::

       W(o_i, S, x, y) = softmax_i( K(o_i) · Q(S(x, y)) / √d )          (eq. 2, over the K objects)
       Ô(x, y)        = Σ_i W(o_i, S, x, y) · V(o_i)                      (eq. 1)
       Ŝ              = mean_{x,y} ( S(x, y) + α · Ô(x, y) )              (eq. 3, α learnable)

   The paper writes Σ_{x,y}; the mean is that sum divided by the constant 25, kept for scale.
   The ``1/√d`` is the scaled dot product of Vaswani et al. whom the paper cites. The base and
   ``att`` variants use ``Ŝ = mean_{x,y} S(x, y)``.
6. **Relation head** (eq. 4): ``p_ij = softmax(FC(ReLU(o_i^s + Ŝ + o_j^o)))`` over R + background.
   ``o_i^s = W_s o_i`` and ``o_j^o = W_o o_j`` are linear maps into the head's space (and Ŝ
   one too): without separate subject and object maps the sum would be symmetric in i and j
   and could not tell ``knife → apple`` from ``apple → knife``.
7. **Triplets**: each pair's top-1 relation r (over the R classes); its score is
   ``s_i × s_j × p_ij(r)``; **triplet NMS** (:func:`triplet_nms`) visits triplets by score and
   drops one when an earlier kept triplet has the same relation and both its subject and its
   object boxes overlap the kept one's with IoU > 0.4.

Variants (``--variant``): ``base`` (raw object and subgraph features), ``att`` (+ Attribute
module), ``ct`` (+ Context module), ``att+ct`` (both: the paper's AR-Net).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from mrg_pipeline.errors import MrgError
from mrg_pipeline.models.backbone import Backbone
from mrg_pipeline.models.ops import (box_iou, clip_boxes, decode_boxes, encode_boxes, intersection_over_first, nms,
                                     roi_align, to_continuous, union_boxes)
from mrg_pipeline.models.part_evidence import EVIDENCE_STATS, evidence_width
from mrg_pipeline.models.rpn import RPN, RPNConfig
from mrg_pipeline.types import AFFORDANCES, Box, Graph, GraphEdge, GraphNode, Relation

VARIANTS: tuple[str, ...] = ("base", "att", "ct", "att+ct")
NUM_RELATIONS = len(Relation)  # R = 6; class 0 of the relation head is "no relation"
HEAD_WEIGHTS = (10.0, 10.0, 5.0, 5.0)
BN_STATS = ("image", "running")
#: :meth:`ARNet.part_loss`: the cross-entropy weight of background pixels (most of a frame)
PART_BACKGROUND_WEIGHT = 0.25


def check_variant(variant: str) -> str:
    if variant not in VARIANTS:
        raise MrgError(f"unknown AR-Net variant {variant!r} (known: {', '.join(VARIANTS)})")
    return variant


def checked_fields(cls: type, d: Mapping[str, Any], what: str) -> dict[str, Any]:
    """A copy of ``d`` (a serialised dataclass ``cls``); :class:`MrgError` naming the first
    key that is not one of ``cls``'s fields (a config of another schema)."""
    unknown = sorted(set(d) - {f.name for f in dataclasses.fields(cls)})
    if unknown:
        raise MrgError(f"{what} has unknown field {unknown[0]!r}")
    return dict(d)


@dataclass(frozen=True)
class ARNetConfig:
    """Everything that defines an AR-Net model (stored in its checkpoint)."""

    variant: str = "att+ct"
    input_scale: float = 0.5  # the 640×480 frame is resized by this before the backbone
    widths: tuple[int, int, int, int] = (16, 32, 64, 128)
    # the backbone's BatchNorm at inference: "image" normalises each frame by its own statistics,
    # as training (one image per step) always does; "running" by the running averages of training
    # (every checkpoint written before this field existed; from_dict gives it to configs without it)
    bn_stats: str = "image"
    fc_dim: int = 256  # hidden FC layer of the detection branch
    obj_dim: int = 256  # o_i
    sub_channels: int = 64  # channels of the 2-D subgraph map S
    sub_reduce: int = 32  # channels the subgraph RoIAlign reads (a 1×1 conv of the features)
    key_dim: int = 64  # K/Q projections of the Context module
    head_dim: int = 128  # the space of eq. 4's sum
    roi_size: int = 7
    sub_size: int = 5
    sampling_ratio: int = 2
    alpha_init: float = 0.5
    cluster_iou: float = 0.5
    inside_ioa: float = 0.7
    det_nms_iou: float = 0.5
    det_min_score: float = 0.05
    max_objects: int = 16
    triplet_nms_iou: float = 0.4
    # training samplers
    fg_iou: float = 0.5
    roi_batch: int = 64
    roi_fg_fraction: float = 0.25
    rel_objects: int = 20
    rel_pairs: int = 128
    rel_pos_fraction: float = 0.5
    attribute_weight: float = 1.0
    relation_weight: float = 1.0
    # weight of the auxiliary affordance-part loss on the backbone (training only; 0: no part head,
    # the paper's AR-Net). Not in the paper: see ARNet.part_loss
    part_weight: float = 0.0
    # the relation head also reads each object's part evidence, statistics of an RGB-only AffNet's
    # part probabilities over its box: "" (none, the paper's AR-Net), "mean" or "mean+max" (not in
    # the paper: see mrg_pipeline.models.part_evidence)
    part_evidence: str = ""
    # training only, with part evidence: the probability per sampled pair that the relation head's
    # look terms (both objects' RoI features and the subgraph map) are left out of eq. 4's sum, so
    # that the part evidence alone must carry the relation (modality dropout; not in the paper)
    look_dropout: float = 0.0
    rpn: RPNConfig = field(default_factory=RPNConfig)

    @property
    def use_attribute(self) -> bool:
        return "att" in self.variant.split("+")

    @property
    def use_context(self) -> bool:
        return "ct" in self.variant.split("+")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> "ARNetConfig":
        d = checked_fields(ARNetConfig, d, "AR-Net config")
        if "rpn" in d and isinstance(d["rpn"], Mapping):
            r = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d["rpn"].items()}
            d["rpn"] = RPNConfig(**r)
        if "widths" in d:
            d["widths"] = tuple(d["widths"])
        d.setdefault("bn_stats", "running")
        if isinstance(d.get("part_evidence"), bool):  # written before the statistics were a choice
            d["part_evidence"] = "mean" if d["part_evidence"] else ""
        if d["bn_stats"] not in BN_STATS:
            raise MrgError(f"AR-Net config has bn_stats {d['bn_stats']!r} (known: {', '.join(BN_STATS)})")
        cfg = ARNetConfig(**d)
        check_variant(cfg.variant)
        if cfg.part_evidence and cfg.part_evidence not in EVIDENCE_STATS:
            raise MrgError(f"AR-Net config has part_evidence {cfg.part_evidence!r} (known: {', '.join(EVIDENCE_STATS)})")
        if cfg.look_dropout and not (cfg.part_evidence and 0.0 < cfg.look_dropout < 1.0):
            raise MrgError(f"AR-Net config has look_dropout {cfg.look_dropout} (needs part evidence and a value in (0, 1))")
        return cfg


# ----------------------------------------------------------------------------- graph algorithms


def cluster_subgraphs(boxes: torch.Tensor, scores: torch.Tensor, iou_threshold: float = 0.5) -> tuple[torch.Tensor, torch.Tensor]:
    """Cluster union boxes: ``(assignment (P,) into centres, centres (M,) indices into boxes)``.

    Boxes are visited by score (descending, ties in input order); a box joins the cluster of the
    first (highest-scored) existing centre it overlaps with IoU ≥ ``iou_threshold``; otherwise
    it becomes a new centre. Centres are listed in score order.
    """
    p = boxes.shape[0]
    if p == 0:
        z = torch.zeros(0, dtype=torch.long, device=boxes.device)
        return z, z
    order = np.argsort(-scores.detach().cpu().numpy(), kind="stable")
    iou = box_iou(boxes, boxes).detach().cpu().numpy()
    centres: list[int] = []
    assign = np.zeros(p, dtype=np.int64)
    for i in order:
        for c_idx, c in enumerate(centres):
            if iou[i, c] >= iou_threshold:
                assign[i] = c_idx
                break
        else:
            assign[i] = len(centres)
            centres.append(int(i))
    dev = boxes.device
    return torch.from_numpy(assign).to(dev), torch.as_tensor(centres, dtype=torch.long, device=dev)


def triplet_nms(subject_boxes: torch.Tensor, object_boxes: torch.Tensor, relations: torch.Tensor,
                scores: torch.Tensor, iou_threshold: float = 0.4) -> torch.Tensor:
    """Indices of the triplets kept, best first: a triplet is dropped when an earlier kept one
    has the same relation and both subject and object IoUs (``+1``) exceed ``iou_threshold``."""
    n = scores.shape[0]
    if n == 0:
        return torch.zeros(0, dtype=torch.long, device=scores.device)
    order = np.argsort(-scores.detach().cpu().numpy(), kind="stable")
    s_iou = box_iou(subject_boxes, subject_boxes).detach().cpu().numpy()
    o_iou = box_iou(object_boxes, object_boxes).detach().cpu().numpy()
    rel = relations.detach().cpu().numpy()
    kept: list[int] = []
    for i in order:
        if any(rel[k] == rel[i] and s_iou[i, k] > iou_threshold and o_iou[i, k] > iou_threshold for k in kept):
            continue
        kept.append(int(i))
    return torch.as_tensor(kept, dtype=torch.long, device=scores.device)


def all_pairs(n: int, device: torch.device | None = None) -> torch.Tensor:
    """``(n(n−1), 2)`` ordered pairs (i, j), i ≠ j, of the FC directed graph (row-major)."""
    i, j = torch.meshgrid(torch.arange(n, device=device), torch.arange(n, device=device), indexing="ij")
    keep = i != j
    return torch.stack([i[keep], j[keep]], dim=1)


# ----------------------------------------------------------------------------- modules


class ContextModule(nn.Module):
    """Eqs. 1–3: subgraph locations attend to the objects within the subgraph."""

    def __init__(self, obj_dim: int, sub_channels: int, key_dim: int = 64, alpha_init: float = 0.5):
        super().__init__()
        self.key = nn.Linear(obj_dim, key_dim)
        self.query = nn.Conv2d(sub_channels, key_dim, 1)
        self.value = nn.Linear(obj_dim, sub_channels)
        self.alpha = nn.Parameter(torch.tensor(float(alpha_init)))
        self.scale = 1.0 / math.sqrt(key_dim)

    def forward(self, subgraphs: torch.Tensor, objects: torch.Tensor, inside: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``subgraphs`` S (M, C, h, w), ``objects`` o (N, D), ``inside`` (M, N) bool.

        Returns Ŝ (M, C) and the attention W (M, h·w, N), zero outside each subgraph's objects
        and summing to one over them at every location.
        """
        m, c, h, w = subgraphs.shape
        q = self.query(subgraphs).flatten(2).transpose(1, 2)  # (M, hw, d)
        k = self.key(objects)  # (N, d)
        v = self.value(objects)  # (N, C)
        logits = torch.einsum("mpd,nd->mpn", q, k) * self.scale
        mask = inside[:, None, :]
        logits = logits.masked_fill(~mask, float("-inf"))
        attn = torch.softmax(logits, dim=-1)
        attn = torch.nan_to_num(attn, nan=0.0)  # a subgraph with no object inside (never in practice)
        o_hat = torch.einsum("mpn,nc->mpc", attn, v)  # (M, hw, C)
        s = subgraphs.flatten(2).transpose(1, 2)  # (M, hw, C)
        return (s + self.alpha * o_hat).mean(dim=1), attn


@dataclass
class Detections:
    """The kept objects of one image at inference."""

    boxes: torch.Tensor  # (N, 4) refined boxes, full-resolution inclusive corners
    rois: torch.Tensor  # (N, 4) the proposals they came from (their features' region)
    scores: torch.Tensor  # (N,) objectness probabilities
    features: torch.Tensor  # (N, D) o_i


@dataclass
class Triplets:
    """Scored triplets of one image after triplet NMS, best first (indices into detections)."""

    subjects: torch.Tensor
    objects: torch.Tensor
    relations: torch.Tensor  # 1..R
    scores: torch.Tensor
    relation_probs: torch.Tensor  # (T,) p_ij(r)


def add_detection_path(module: nn.Module, config: ARNetConfig) -> int:
    """Give ``module`` AR-Net's class-agnostic detection path — ``backbone``, ``rpn``,
    ``obj_fc`` (RoI features → object features), ``objectness`` and ``box_reg`` — under those
    names, so that any model built on it loads AR-Net's weights for them; returns the
    backbone's channel count."""
    module.backbone = Backbone(config.widths, image_stats=config.bn_stats == "image")
    c = module.backbone.out_channels
    module.rpn = RPN(c, module.backbone.stride, config.rpn)
    r = config.roi_size
    module.obj_fc = nn.Sequential(nn.Linear(c * r * r, config.fc_dim), nn.ReLU(inplace=True),
                                  nn.Linear(config.fc_dim, config.obj_dim), nn.ReLU(inplace=True))
    module.objectness = nn.Linear(config.obj_dim, 1)
    module.box_reg = nn.Linear(config.obj_dim, 4)
    nn.init.normal_(module.box_reg.weight, std=0.001)
    nn.init.zeros_(module.box_reg.bias)
    return c


class ARNet(nn.Module):
    def __init__(self, config: ARNetConfig = ARNetConfig()):
        super().__init__()
        check_variant(config.variant)
        self.cfg = config
        c = add_detection_path(self, config)
        self.attribute = nn.Linear(config.obj_dim, NUM_RELATIONS) if config.use_attribute else None
        self.sub_reduce = nn.Sequential(nn.Conv2d(c, config.sub_reduce, 1), nn.ReLU(inplace=True))
        self.sub_conv = nn.Sequential(nn.Conv2d(config.sub_reduce, config.sub_channels, 3, padding=1), nn.ReLU(inplace=True))
        self.context = (ContextModule(config.obj_dim, config.sub_channels, config.key_dim, config.alpha_init)
                        if config.use_context else None)
        self.rel_subject = nn.Linear(config.obj_dim, config.head_dim)
        self.rel_object = nn.Linear(config.obj_dim, config.head_dim)
        self.rel_subgraph = nn.Linear(config.sub_channels, config.head_dim)
        self.rel_cls = nn.Linear(config.head_dim, NUM_RELATIONS + 1)
        if config.part_evidence:
            self.rel_subject_parts = nn.Linear(evidence_width(config.part_evidence), config.head_dim)
            self.rel_object_parts = nn.Linear(evidence_width(config.part_evidence), config.head_dim)
        #: what gives the part evidence of boxes at inference (part_evidence; set by the loader)
        self.evidence = None
        self.part_head = nn.Conv2d(c, len(AFFORDANCES), 1) if config.part_weight > 0 else None

    # ------------------------------------------------------------------ pieces

    @property
    def device(self) -> torch.device:
        return next(self.parameters()).device

    def features(self, images: torch.Tensor) -> torch.Tensor:
        return self.backbone(images)

    def object_features(self, feat: torch.Tensor, boxes: torch.Tensor, b: int = 0) -> torch.Tensor:
        rois = torch.cat([torch.full((len(boxes), 1), float(b), device=boxes.device), to_continuous(boxes)], dim=1)
        x = roi_align(feat, rois, self.cfg.roi_size, self.cfg.input_scale / self.backbone.stride, self.cfg.sampling_ratio)
        return self.obj_fc(x.flatten(1))

    def subgraph_maps(self, reduced: torch.Tensor, boxes: torch.Tensor, b: int = 0) -> torch.Tensor:
        rois = torch.cat([torch.full((len(boxes), 1), float(b), device=boxes.device), to_continuous(boxes)], dim=1)
        x = roi_align(reduced, rois, self.cfg.sub_size, self.cfg.input_scale / self.backbone.stride, self.cfg.sampling_ratio)
        return self.sub_conv(x)

    def relation_logits(self, reduced: torch.Tensor, boxes: torch.Tensor, obj_feat: torch.Tensor, scores: torch.Tensor,
                        pairs: torch.Tensor, b: int = 0, evidence: torch.Tensor | None = None,
                        look: torch.Tensor | None = None) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Logits ``(P, R+1)`` of the ordered ``pairs`` of objects (boxes, features, scores;
        with ``part_evidence``, each object's ``evidence`` ``(N, C)`` adds
        ``W_s p_i + W_o p_j`` to eq. 4's sum). ``look`` ``(P,)`` in {0, 1} (training with
        ``look_dropout``) multiplies eq. 4's look terms: where it is 0 the pair's sum is the part
        evidence's alone."""
        cfg = self.cfg
        si, oi = pairs[:, 0], pairs[:, 1]
        unions = union_boxes(boxes[si], boxes[oi])
        assign, centres = cluster_subgraphs(unions, (scores[si] * scores[oi]).detach(), cfg.cluster_iou)
        centre_boxes = unions[centres]
        smap = self.subgraph_maps(reduced, centre_boxes, b)
        extra: dict[str, torch.Tensor] = {"assign": assign, "centres": centres}
        if self.context is not None:
            inside = intersection_over_first(boxes, centre_boxes).T >= cfg.inside_ioa  # (M, N)
            rows = torch.arange(len(centres), device=inside.device)
            inside[rows, si[centres]] = True
            inside[rows, oi[centres]] = True
            s_hat, attn = self.context(smap, obj_feat, inside)
            extra["attention"] = attn
        else:
            s_hat = smap.mean(dim=(2, 3))
        h = self.rel_subject(obj_feat)[si] + self.rel_subgraph(s_hat)[assign] + self.rel_object(obj_feat)[oi]
        if look is not None:
            h = h * look[:, None]
        if cfg.part_evidence:
            if evidence is None:
                raise MrgError("this AR-Net reads part evidence and none was given")
            h = h + self.rel_subject_parts(evidence)[si] + self.rel_object_parts(evidence)[oi]
        return self.rel_cls(F.relu(h)), extra

    # ------------------------------------------------------------------ inference

    def preprocess(self, rgb: np.ndarray) -> torch.Tensor:
        """``(1, 3, h, w)`` float input of an ``(H, W, 3)`` uint8 frame (resized by input_scale)."""
        return image_tensor(rgb, self.cfg.input_scale).unsqueeze(0).to(self.device)

    @torch.no_grad()
    def detect(self, images: torch.Tensor, width: int, height: int) -> tuple[torch.Tensor, torch.Tensor, list[Detections]]:
        cfg = self.cfg
        feat = self.features(images)
        reduced = self.sub_reduce(feat)
        logits, deltas = self.rpn(feat)
        anchors = self.rpn.anchors(feat.shape[2], feat.shape[3], cfg.input_scale, feat.device)
        dets = []
        for b in range(images.shape[0]):
            props, _ = self.rpn.proposals(anchors, logits[b], deltas[b], width, height, training=False)
            o = self.object_features(feat, props, b)
            scores = torch.sigmoid(self.objectness(o)).squeeze(1)
            boxes = clip_boxes(decode_boxes(props, self.box_reg(o), HEAD_WEIGHTS), width, height)
            keep = nms(boxes, scores, cfg.det_nms_iou)
            keep = keep[scores[keep] >= cfg.det_min_score] if (scores[keep] >= cfg.det_min_score).sum() >= 2 else keep[:2]
            keep = keep[: cfg.max_objects]
            dets.append(Detections(boxes[keep], props[keep], scores[keep], o[keep]))
        return feat, reduced, dets

    @torch.no_grad()
    def triplets(self, reduced: torch.Tensor, det: Detections, b: int = 0, evidence: torch.Tensor | None = None) -> Triplets:
        n = len(det.scores)
        dev = det.scores.device
        if n < 2:
            e = torch.zeros(0, dtype=torch.long, device=dev)
            return Triplets(e, e, e, torch.zeros(0, device=dev), torch.zeros(0, device=dev))
        pairs = all_pairs(n, dev)
        logits, _ = self.relation_logits(reduced, det.rois, det.features, det.scores, pairs, b, evidence)
        probs = torch.softmax(logits, dim=1)
        p_rel, r = probs[:, 1:].max(dim=1)
        rel = r + 1
        score = det.scores[pairs[:, 0]] * det.scores[pairs[:, 1]] * p_rel
        keep = triplet_nms(det.boxes[pairs[:, 0]], det.boxes[pairs[:, 1]], rel, score, self.cfg.triplet_nms_iou)
        return Triplets(pairs[keep, 0], pairs[keep, 1], rel[keep], score[keep], p_rel[keep])

    @torch.no_grad()
    def predict(self, rgb: np.ndarray) -> tuple[Detections, Triplets]:
        h, w = rgb.shape[:2]
        _, reduced, dets = self.detect(self.preprocess(rgb), w, h)
        evidence = None
        if self.cfg.part_evidence:
            if self.evidence is None:
                raise MrgError("this AR-Net reads part evidence and has no segmenter to give it")
            evidence = self.evidence(rgb, dets[0].boxes).to(self.device)
        return dets[0], self.triplets(reduced, dets[0], evidence=evidence)

    def build_graph(self, rgb: np.ndarray, checkpoint: str = "", threshold: float = 0.0) -> Graph:
        """The MRG of a frame: one node per kept detection, every triplet left by triplet NMS."""
        was = self.training
        self.eval()
        det, trip = self.predict(rgb)
        self.train(was)
        return to_graph(det, trip, self.cfg.variant, checkpoint, threshold)

    # ------------------------------------------------------------------ training

    def forward_train(self, images: torch.Tensor, targets: list[Mapping[str, torch.Tensor]], width: int, height: int,
                      generator: torch.Generator | None = None, rpn_only: bool = False) -> dict[str, torch.Tensor]:
        """Losses of a batch. ``targets[b]``: ``boxes`` (G, 4), ``attributes`` (G, R),
        ``attribute_valid`` (G,), ``relations`` (G, G, R) multi-hot (and with part evidence
        ``evidence`` (G, C): proposals matched to a GT box take its row, the others zeros)."""
        cfg = self.cfg
        feat = self.features(images)
        logits, deltas = self.rpn(feat)
        anchors = self.rpn.anchors(feat.shape[2], feat.shape[3], cfg.input_scale, feat.device)
        reduced = None if rpn_only else self.sub_reduce(feat)
        zero = feat.sum() * 0.0
        sums = {k: zero for k in ("rpn_cls", "rpn_box", "obj_cls", "obj_box", "attribute", "relation")}
        if self.part_head is not None:
            sums["parts"] = zero
        nb = images.shape[0]
        for b in range(nb):
            t = targets[b]
            gt = t["boxes"].to(feat.device)
            if self.part_head is not None:
                sums["parts"] = sums["parts"] + cfg.part_weight * self.part_loss(feat[b:b + 1], t["parts"][None].to(feat.device))
            c_loss, r_loss = self.rpn.loss(anchors, logits[b], deltas[b], gt, width, height, generator)
            sums["rpn_cls"] = sums["rpn_cls"] + c_loss
            sums["rpn_box"] = sums["rpn_box"] + r_loss
            if rpn_only:
                continue
            props, _ = self.rpn.proposals(anchors, logits[b], deltas[b], width, height, training=True)
            rois, matched, fg = self._sample_rois(props, gt, generator)
            o = self.object_features(feat, rois, b)
            obj_logit = self.objectness(o).squeeze(1)
            sums["obj_cls"] = sums["obj_cls"] + F.binary_cross_entropy_with_logits(obj_logit, fg.float())
            if fg.any():
                tgt = encode_boxes(rois[fg], gt[matched[fg]], HEAD_WEIGHTS)
                sums["obj_box"] = sums["obj_box"] + F.smooth_l1_loss(self.box_reg(o[fg]), tgt, beta=1.0, reduction="sum") / len(rois)
            if self.attribute is not None and fg.any():
                valid = fg.clone()
                valid[fg] = t["attribute_valid"].to(feat.device)[matched[fg]]
                if valid.any():
                    a_logit = self.attribute(o[valid])
                    a_tgt = t["attributes"].to(feat.device)[matched[valid]]
                    sums["attribute"] = sums["attribute"] + cfg.attribute_weight * F.binary_cross_entropy_with_logits(a_logit, a_tgt)
            evidence = None
            if cfg.part_evidence:
                if "evidence" not in t:
                    raise MrgError("this AR-Net reads part evidence and the training target has none")
                ev = t["evidence"].to(feat.device)
                evidence = torch.where(fg[:, None], ev[matched], torch.zeros((), device=feat.device))
            sums["relation"] = sums["relation"] + cfg.relation_weight * self._relation_loss(
                reduced, rois, o, torch.sigmoid(obj_logit), matched, fg, t["relations"].to(feat.device), generator, b,
                evidence)
        losses = {k: v / nb for k, v in sums.items()}
        losses["total"] = sum(losses.values())
        return losses

    def part_loss(self, feat: torch.Tensor, parts: torch.Tensor) -> torch.Tensor:
        """The auxiliary affordance-part loss (``part_weight`` > 0; not in the paper): a 1×1
        convolution of the backbone's stride-16 features gives logits over background + the 8
        affordances (:data:`AFFORDANCES`), bilinearly upsampled to the part mask ``parts``
        ``(B, h, w)`` (indices at the model's input scale), and the pixel-wise cross-entropy
        with background weighted :data:`PART_BACKGROUND_WEIGHT`. The part labels are the same
        on seen and novel categories (a blade is ``cut`` on every knife), so the features the
        RoIs read are pushed toward the parts that carry a relation, not a category's look."""
        logits = F.interpolate(self.part_head(feat), size=parts.shape[-2:], mode="bilinear", align_corners=False)
        w = torch.ones(len(AFFORDANCES), device=feat.device)
        w[0] = PART_BACKGROUND_WEIGHT
        return F.cross_entropy(logits, parts.long(), weight=w)

    def _sample_rois(self, props: torch.Tensor, gt: torch.Tensor, generator: torch.Generator | None):
        """Proposals + GT boxes, sampled: ``(rois, matched GT index, is foreground)``."""
        cfg = self.cfg
        cand = torch.cat([gt, props], dim=0) if gt.numel() else props
        if gt.numel():
            iou = box_iou(cand, gt)
            best, matched = iou.max(dim=1)
        else:
            best = torch.zeros(len(cand), device=cand.device)
            matched = torch.zeros(len(cand), dtype=torch.long, device=cand.device)
        fg_idx = torch.nonzero(best >= cfg.fg_iou).flatten()
        bg_idx = torch.nonzero(best < cfg.fg_iou).flatten()
        n_fg = min(len(fg_idx), int(cfg.roi_batch * cfg.roi_fg_fraction))
        # always keep the GT boxes themselves (the first rows), then random other foregrounds
        n_gt = len(gt)
        rest = fg_idx[fg_idx >= n_gt]
        rest = rest[torch.randperm(len(rest), generator=generator)[: max(0, n_fg - n_gt)].to(rest.device)]
        fg_idx = torch.cat([fg_idx[fg_idx < n_gt], rest])
        n_bg = min(len(bg_idx), cfg.roi_batch - len(fg_idx))
        bg_idx = bg_idx[torch.randperm(len(bg_idx), generator=generator)[:n_bg].to(bg_idx.device)]
        idx = torch.cat([fg_idx, bg_idx])
        fg = torch.zeros(len(idx), dtype=torch.bool, device=cand.device)
        fg[: len(fg_idx)] = True
        return cand[idx], matched[idx], fg

    def _relation_loss(self, reduced, rois, o, scores, matched, fg, rel_gt, generator, b, evidence=None):
        cfg = self.cfg
        n_fg = int(fg.sum())
        # the objects of the graph: foregrounds first (GT boxes among them), then backgrounds
        take = min(len(rois), cfg.rel_objects)
        objs = torch.arange(take, device=rois.device) if n_fg >= take else torch.cat(
            [torch.arange(n_fg, device=rois.device),
             n_fg + torch.randperm(len(rois) - n_fg, generator=generator)[: take - n_fg].to(rois.device)])
        if len(objs) < 2:
            return o.sum() * 0.0
        pairs = all_pairs(len(objs), rois.device)
        gi, gj = objs[pairs[:, 0]], objs[pairs[:, 1]]
        both = fg[gi] & fg[gj] & (matched[gi] != matched[gj])
        target = torch.zeros(len(pairs), NUM_RELATIONS + 1, device=rois.device)
        if rel_gt.numel():
            target[:, 1:] = rel_gt[matched[gi], matched[gj]] * both[:, None].float()
        pos = target[:, 1:].sum(dim=1) > 0
        target[~pos, 0] = 1.0
        target = target / target.sum(dim=1, keepdim=True)
        pos_idx = torch.nonzero(pos).flatten()
        neg_idx = torch.nonzero(~pos).flatten()
        n_pos = min(len(pos_idx), int(cfg.rel_pairs * cfg.rel_pos_fraction))
        pos_idx = pos_idx[torch.randperm(len(pos_idx), generator=generator)[:n_pos].to(pos_idx.device)]
        n_neg = min(len(neg_idx), cfg.rel_pairs - n_pos)
        neg_idx = neg_idx[torch.randperm(len(neg_idx), generator=generator)[:n_neg].to(neg_idx.device)]
        sel = torch.cat([pos_idx, neg_idx])
        look = None
        if cfg.look_dropout > 0:
            look = (torch.rand(len(sel), generator=generator) >= cfg.look_dropout).float().to(rois.device)
        logits, _ = self.relation_logits(reduced, rois[objs], o[objs], scores[objs], pairs[sel], b,
                                         None if evidence is None else evidence[objs], look)
        return -(target[sel] * F.log_softmax(logits, dim=1)).sum(dim=1).mean()


def image_tensor(rgb: np.ndarray, scale: float) -> torch.Tensor:
    """``(3, h, w)`` float in [0, 1] of an ``(H, W, 3)`` uint8 image resized by ``scale``."""
    import cv2

    if scale != 1.0:
        h, w = rgb.shape[:2]
        rgb = cv2.resize(rgb, (int(round(w * scale)), int(round(h * scale))), interpolation=cv2.INTER_AREA)
    return torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1).float() / 255.0


def to_graph(det: Detections, trip: Triplets, variant: str, checkpoint: str = "", threshold: float = 0.0) -> Graph:
    """A :class:`Graph` of detections and ranked triplets (scores as Python floats)."""
    b = det.boxes.detach().cpu().tolist()
    s = det.scores.detach().cpu().tolist()
    nodes = tuple(GraphNode(Box(*map(float, bb)), float(sc)) for bb, sc in zip(b, s))
    edges = tuple(
        GraphEdge(int(si), int(oi), Relation(int(r)), float(sc), rank=k)
        for k, (si, oi, r, sc) in enumerate(zip(trip.subjects.tolist(), trip.objects.tolist(),
                                                trip.relations.tolist(), trip.scores.tolist()))
    )
    return Graph(nodes=nodes, edges=edges, method="arnet", checkpoint=checkpoint, threshold=threshold)
