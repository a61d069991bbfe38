"""The paper's Table II on a dataset: PR@1, PR@5, RR@1, RR@5 (DESIGN §10, Lu et al. 2016).

For every image the model's graph (every triplet after triplet NMS, each ordered pair's top-1
relation) is matched against the GT MRG of the visible objects with
:mod:`mrg_pipeline.scoring.matching`: the top-k triplets by score, greedy one-to-one matching,
IoU ≥ 0.5 with the ``+1`` convention, micro-averaged over the set (or, ``average="image"``,
averaged over images), each with its ceiling ``max@k``. No graph constraint beyond the model's
own top-1 relation per pair (``per_pair=None``).

The score threshold τ that forms the MRG (the edges an episode's task recognition uses) is chosen
on training images by :func:`mrg_pipeline.models.threshold.choose_threshold`.
"""

from __future__ import annotations

import time
from typing import Iterable, Sequence

import numpy as np

from mrg_pipeline.models.data import ImageRecord, read_rgb
from mrg_pipeline.scoring.matching import (ImageRelations, image_averaged_recall, image_from_graphs, recall_at_k,
                                           recall_ceiling)

TABLE_COLUMNS = ("PR@1", "PR@5", "RR@1", "RR@5")
#: The protocol's ceilings at k = 1, 5 (the best any method can reach on the set)
CEILING_COLUMNS = ("max@1", "max@5")


def predict_images(net, records: Sequence[ImageRecord], progress: bool = False, desc: str = "eval") -> tuple[list[ImageRelations], list[float]]:
    """The (GT, predicted) triplets of every image and the model's seconds per image."""
    from tqdm import tqdm

    out, times = [], []
    for r in tqdm(records, desc=desc, unit="img", disable=not progress):
        rgb = read_rgb(r.image_path)
        t0 = time.perf_counter()
        graph = net.build_graph(rgb)
        times.append(time.perf_counter() - t0)
        out.append(image_from_graphs(r.gt_graph(), graph))
    return out, times


AVERAGES = ("micro", "image")


def table_metrics(images: Iterable[ImageRelations], iou_threshold: float = 0.5,
                  average: str = "micro") -> dict[str, float | str | None]:
    """PR@k and RR@k (k = 1, 5) in percent, averaged over GT triplets (``micro``, DESIGN §10) or
    over images (``image``), with ``max@k``, the protocol's ceiling at k for that average
    (:func:`~mrg_pipeline.scoring.matching.recall_ceiling`)."""
    if average not in AVERAGES:
        raise ValueError(f"average must be one of {AVERAGES}, got {average!r}")
    images = list(images)
    res: dict[str, float | str | None] = {}
    pct = (lambda v: None if v is None else 100.0 * v)
    for k in (1, 5):
        for name, phrase in (("PR", True), ("RR", False)):
            if average == "image":
                res[f"{name}@{k}"] = pct(image_averaged_recall(images, k, iou_threshold, phrase=phrase))
            else:
                res[f"{name}@{k}"] = pct(recall_at_k(images, k, iou_threshold, phrase=phrase).value)
        res[f"max@{k}"] = pct(recall_ceiling(images, k, image_averaged=average == "image"))
    res["gt"] = sum(len(i.gt) for i in images)
    res["images"] = len(images)
    if average != "micro":
        res["average"] = average
    return res


def evaluate(net, records: Sequence[ImageRecord], progress: bool = False, desc: str = "eval",
             average: str = "micro") -> dict[str, float | str | None]:
    """Table II metrics (percent) of ``net`` on ``records``, with the median inference time."""
    images, times = predict_images(net, records, progress, desc)
    res = table_metrics(images, average=average)
    res["ms_per_image_median"] = 1000.0 * float(np.median(times)) if times else None
    return res


def format_table(rows: Sequence[tuple[str, dict]], title: str = "") -> str:
    """A plain-text Table II: one row per (name, metrics)."""
    head = f"{'method':<18}" + "".join(f"{c:>9}" for c in TABLE_COLUMNS + CEILING_COLUMNS) + f"{'GT':>7}{'ms/img':>9}"
    lines = [title, head, "-" * len(head)] if title else [head, "-" * len(head)]
    for name, m in rows:
        vals = "".join(f"{m[c]:>9.2f}" if m.get(c) is not None else f"{'-':>9}" for c in TABLE_COLUMNS + CEILING_COLUMNS)
        ms = m.get("ms_per_image_median")
        lines.append(f"{name:<18}{vals}{m.get('gt', 0):>7}{(f'{ms:.0f}' if ms is not None else '-'):>9}")
    return "\n".join(lines)
