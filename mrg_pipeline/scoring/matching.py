"""Relationship and phrase detection recall, RR@k and PR@k, by the protocol of Lu et al. 2016.

An *image* has GT triplets g = (s*, r*, o*) and scored predicted triplets p = (s, r, o, score),
each s, o an image box (inclusive pixel corners, IoU with the ``+1`` convention of
:func:`mrg_pipeline.boxes.iou`).

1. **Candidates.** With the graph constraint ``per_pair = K`` only the K best-scored
   relations of every ordered pair of predicted nodes (subject node, object node) are kept
   first. Then the top ``k`` triplets of the image by score are taken. Order: score
   descending; *ties keep the recorded order* (the edge order of the graph, a stable sort),
   so results never depend on chance. A non-finite score ranks last.
2. **Greedy matching** in that order: prediction p matches the not yet matched GT g with
   r = r* whose overlap

       relationship detection:  ov(p, g) = min(IoU(s, s*), IoU(o, o*))
       phrase detection:        ov(p, g) = IoU(s ∪ o, s* ∪ o*)   (∪ = the union box)

   is ≥ the IoU threshold (0.5; inclusive) and largest (the first such GT on a tie). Each GT
   and each prediction is used at most once, so a prediction overlapping two GTs counts once.
3. **Micro average.** RR@k = Σ_images matched GT / Σ_images GT (PR@k the same with phrase
   overlaps). An image without GT adds nothing to either sum; recall over no GT at all is
   undefined (``None``).

PR@k here is *phrase-detection recall* (the paper's "PR"), not precision.

**Ceiling.** Only ``k`` predictions of an image are ranked, so at most ``min(k, |GT_i|)`` of
its GT can match: no method exceeds ``Σ_i min(k, |GT_i|) / Σ_i |GT_i|``
(:func:`recall_ceiling`). At k = 1 on images with 5.5 GT triplets each (this version's seen
test set: 183 images, 1,009 triplets) that is 18.1 %; the paper's Table II reports PR@1 = 37.4 % on SMRD,
whose own ceiling by this protocol is 183 / 865 = 21.2 %, so the paper's figure is not this
protocol's micro average. :func:`image_averaged_recall` is the other common reading, the mean
over images (with GT) of each image's recall, whose ceiling is ``mean_i min(k, |GT_i|) /
|GT_i|``; it is reported beside the micro average, never instead of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Hashable, Iterable, Sequence

from mrg_pipeline.boxes import iou, union_box
from mrg_pipeline.types import Box, Graph

DEFAULT_IOU = 0.5


@dataclass(frozen=True)
class GtRelation:
    """A GT triplet of an image: subject box, relation id, object box."""

    subject_box: Box
    relation: int
    object_box: Box


@dataclass(frozen=True)
class PredRelation:
    """A predicted, scored triplet; ``subject_id``/``object_id`` name its nodes (for ``per_pair``)."""

    subject_box: Box
    relation: int
    object_box: Box
    score: float
    subject_id: int = -1
    object_id: int = -1

    def pair(self) -> Hashable:
        """The ordered pair of nodes it relates (the boxes when the node ids are unknown)."""
        if self.subject_id >= 0 and self.object_id >= 0:
            return (self.subject_id, self.object_id)
        return (self.subject_box, self.object_box)


@dataclass(frozen=True)
class ImageRelations:
    """The GT and predicted triplets of one image (one episode's capture)."""

    gt: tuple[GtRelation, ...]
    predictions: tuple[PredRelation, ...]


@dataclass(frozen=True)
class Recall:
    """``matched`` of ``total`` GT triplets; ``value`` is their ratio, ``None`` without GT."""

    matched: int
    total: int

    @property
    def value(self) -> float | None:
        return self.matched / self.total if self.total else None

    def __add__(self, other: "Recall") -> "Recall":
        return Recall(self.matched + other.matched, self.total + other.total)


def _rank_key(indexed: tuple[int, PredRelation]) -> tuple[float, int]:
    i, p = indexed
    score = p.score if math.isfinite(p.score) else -math.inf
    return (-score, i)


def top_k(predictions: Sequence[PredRelation], k: int, per_pair: int | None = None) -> tuple[PredRelation, ...]:
    """The candidates of step 1: at most ``per_pair`` per node pair, then the ``k`` best, in rank order."""
    if k < 1:
        raise ValueError(f"k must be >= 1, got {k}")
    ranked = [p for _, p in sorted(enumerate(predictions), key=_rank_key)]
    if per_pair is not None:
        if per_pair < 1:
            raise ValueError(f"per_pair must be >= 1, got {per_pair}")
        seen: dict[Hashable, int] = {}
        kept = []
        for p in ranked:
            n = seen.get(p.pair(), 0)
            if n < per_pair:
                kept.append(p)
                seen[p.pair()] = n + 1
        ranked = kept
    return tuple(ranked[:k])


def overlap(p: PredRelation, g: GtRelation, phrase: bool = False) -> float:
    """ov(p, g) of step 2 (relation equality is checked by the caller)."""
    if phrase:
        return iou(union_box(p.subject_box, p.object_box), union_box(g.subject_box, g.object_box))
    return min(iou(p.subject_box, g.subject_box), iou(p.object_box, g.object_box))


def match_image(
    gt: Sequence[GtRelation],
    ranked: Sequence[PredRelation],
    iou_threshold: float = DEFAULT_IOU,
    phrase: bool = False,
) -> tuple[int | None, ...]:
    """Greedy one-to-one matching of ``ranked`` predictions (already in rank order) to ``gt``.

    Returns, per prediction, the index of the GT it matched or ``None``.
    """
    used = [False] * len(gt)
    out: list[int | None] = []
    for p in ranked:
        best, best_ov = None, -1.0
        for j, g in enumerate(gt):
            if used[j] or g.relation != p.relation:
                continue
            ov = overlap(p, g, phrase)
            if ov >= iou_threshold and ov > best_ov:
                best, best_ov = j, ov
        if best is not None:
            used[best] = True
        out.append(best)
    return tuple(out)


def image_recall(
    image: ImageRelations,
    k: int,
    iou_threshold: float = DEFAULT_IOU,
    per_pair: int | None = None,
    phrase: bool = False,
) -> Recall:
    """Matched and total GT of one image at ``k``."""
    matches = match_image(image.gt, top_k(image.predictions, k, per_pair), iou_threshold, phrase)
    return Recall(sum(m is not None for m in matches), len(image.gt))


def recall_at_k(
    images: Iterable[ImageRelations],
    k: int,
    iou_threshold: float = DEFAULT_IOU,
    per_pair: int | None = None,
    phrase: bool = False,
) -> Recall:
    """RR@k (``phrase=False``) or PR@k (``phrase=True``), micro-averaged over ``images``."""
    total = Recall(0, 0)
    for image in images:
        total = total + image_recall(image, k, iou_threshold, per_pair, phrase)
    return total


def image_averaged_recall(
    images: Iterable[ImageRelations],
    k: int,
    iou_threshold: float = DEFAULT_IOU,
    per_pair: int | None = None,
    phrase: bool = False,
) -> float | None:
    """RR@k or PR@k averaged over images instead of over GT triplets (images without GT are
    left out; ``None`` when none has GT)."""
    values = [r.value for r in (image_recall(i, k, iou_threshold, per_pair, phrase) for i in images) if r.total]
    return sum(values) / len(values) if values else None


def recall_ceiling(images: Iterable[ImageRelations], k: int, image_averaged: bool = False) -> float | None:
    """The highest RR@k (and PR@k) any prediction can reach on ``images``: ``Σ min(k, |GT_i|) /
    Σ |GT_i|``, or with ``image_averaged`` the mean over images with GT of ``min(k, |GT_i|) / |GT_i|``."""
    if k < 1:
        raise ValueError(f"k must be >= 1, got {k}")
    sizes = [len(i.gt) for i in images if i.gt]
    if not sizes:
        return None
    if image_averaged:
        return sum(min(k, n) / n for n in sizes) / len(sizes)
    return sum(min(k, n) for n in sizes) / sum(sizes)


def relationship_recall(images: Iterable[ImageRelations], k: int, iou_threshold: float = DEFAULT_IOU,
                        per_pair: int | None = None) -> Recall:
    """RR@k: relationship detection recall."""
    return recall_at_k(images, k, iou_threshold, per_pair, phrase=False)


def phrase_recall(images: Iterable[ImageRelations], k: int, iou_threshold: float = DEFAULT_IOU,
                  per_pair: int | None = None) -> Recall:
    """PR@k: phrase detection recall (union boxes)."""
    return recall_at_k(images, k, iou_threshold, per_pair, phrase=True)


def image_from_graphs(gt: Graph, predicted: Graph | None) -> ImageRelations:
    """The triplets of an image from its GT graph and a method's graph (every recorded edge).

    Edges pointing at missing nodes raise :class:`IndexError` (the caller reports the file).
    """
    gts = tuple(GtRelation(gt.nodes[e.subject].box, int(e.relation), gt.nodes[e.object].box) for e in gt.edges)
    preds: tuple[PredRelation, ...] = ()
    if predicted is not None:
        preds = tuple(
            PredRelation(predicted.nodes[e.subject].box, int(e.relation), predicted.nodes[e.object].box,
                         float(e.score), e.subject, e.object)
            for e in predicted.edges
        )
    return ImageRelations(gts, preds)
