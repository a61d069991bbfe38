"""The MRG threshold τ: choosing it on training images, and re-fitting a saved checkpoint's.

An MRG's edges are the triplets left by triplet NMS whose score is at least τ (DESIGN §3.4).
:func:`choose_threshold` picks τ maximising F_β of relationship detection over training images,
a triplet being a true positive when the greedy matching over *all* of its image's triplets
(:mod:`mrg_pipeline.scoring.matching`) matches it.

A training run ends by choosing τ on its first ``threshold_images`` training images;
:func:`refit` (``mrg-train threshold``) chooses it again from the saved weights, without
training, for a β other than the one the run used: on the same images (the dataset must be the
one trained on, its data hash is checked; for AR-Net the images after ``skip_images``), and the
sidecar is rewritten atomically with the new τ, its fit (``metrics.threshold_fit``) and
``training.threshold_beta``, so that the training command with that β gives the same sidecar.
The weights and their hash are unchanged. With the run's own β the run's τ comes back, up to
the float16 rounding of the saved BatchNorm statistics.

Both AR-Net and the DKG detector build their graphs with ``build_graph(rgb)``; AS has no
checkpoint of its own and is re-fitted by ``mrg-train as``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from mrg_pipeline.errors import MrgError
from mrg_pipeline.scoring.matching import ImageRelations, match_image, top_k

#: β of the F-measure :func:`choose_threshold` maximises (rule 27, docs/arnet_candidates.md): recall
#: weighted above precision, because the paper measures an MRG by recall only (RR@k, TRR) and a
#: task is always a GT triplet: a missed edge refuses a feasible task, a spurious one costs only
#: when a task asks for it.
THRESHOLD_BETA = 2.0


def choose_threshold(images: Sequence[ImageRelations], iou_threshold: float = 0.5,
                     beta: float = THRESHOLD_BETA) -> tuple[float, dict[str, float]]:
    """τ maximising the F_β of relationship detection over ``images``;
    ``(τ, {precision, recall, f, beta})``.

    With the triplets ranked by score and P(n), R(n) the precision and recall of the top n,

        F_β(n) = (1 + β²) · P · R / (β² · P + R)

    (van Rijsbergen 1979; β = 1 is F1, β = 2 weighs recall four times as much as precision), and
    τ is halfway between the n*-th and the next score, n* = argmax F_β, so that the best prefix is
    exactly kept."""
    if beta <= 0:
        raise ValueError(f"beta must be positive, got {beta}")
    scored: list[tuple[float, bool]] = []
    n_gt = 0
    for im in images:
        n_gt += len(im.gt)
        if not im.predictions:
            continue
        ranked = top_k(im.predictions, len(im.predictions))
        matches = match_image(im.gt, ranked, iou_threshold)
        scored += [(p.score, m is not None) for p, m in zip(ranked, matches)]
    if not scored or n_gt == 0:
        return 0.5, {"precision": 0.0, "recall": 0.0, "f": 0.0, "beta": beta}
    scored.sort(key=lambda t: -t[0])
    scores = np.array([s for s, _ in scored])
    tp = np.cumsum([m for _, m in scored])
    n = np.arange(1, len(scored) + 1)
    prec, rec = tp / n, tp / n_gt
    b2 = beta * beta
    f = np.where(prec + rec > 0, (1 + b2) * prec * rec / np.maximum(b2 * prec + rec, 1e-12), 0.0)
    best = int(np.argmax(f))
    tau = float(scores[best] if best + 1 == len(scores) else 0.5 * (scores[best] + scores[best + 1]))
    return tau, {"precision": float(prec[best]), "recall": float(rec[best]), "f": float(f[best]), "beta": beta}


#: The checkpoint kinds whose sidecar holds an MRG threshold.
REFITTABLE = ("arnet", "dkg-detector")


def refit(path: str | Path, data_dir: str | Path, beta: float, progress: bool = False,
          other_data: bool = False) -> tuple[float | None, dict[str, Any]]:
    """Re-choose the MRG threshold of the checkpoint at ``path`` with F_β on its training images in
    ``data_dir`` and rewrite its sidecar; ``(the τ it held before, the new metadata)``.

    ``other_data``: fit on ``data_dir`` although its data hash is not the training run's (the same
    scenes rendered on another machine differ in pixels, so in hash); the sidecar then records
    the folder and hash τ was fitted on as ``metrics.threshold_data``."""
    from mrg_pipeline.models import checkpoint as ckpt
    from mrg_pipeline.models.data import load_dataset
    from mrg_pipeline.models.eval import predict_images

    path = Path(path)
    side = ckpt.sidecar(path)
    meta = ckpt._load_json(side, ckpt.SCHEMA)
    kind = meta.get("model")
    if kind not in REFITTABLE:
        raise MrgError(f"{path} is a {kind!r} checkpoint, which has no MRG threshold (refittable: {', '.join(REFITTABLE)})")
    training = meta.get("training") or {}
    if "threshold_images" not in training:
        raise MrgError(f"checkpoint metadata {side} does not say how many training images fitted its threshold")
    data = load_dataset(data_dir)
    same = data.data_hash == meta.get("data_hash")
    if not same and not other_data:
        raise MrgError(f"{data_dir} has data hash {data.data_hash[:12]}…, but {path.name} was trained on "
                       f"{str(meta.get('data_hash'))[:12]}… ({meta.get('data')}; --other-data fits on it anyway)")
    if kind == "arnet":
        net, _ = ckpt.load_arnet(path)
    else:
        from mrg_pipeline.models.detector import load_detector

        net, _ = load_detector(path)
    skip = int(training.get("skip_images", 0))
    records = data.records[skip: skip + int(training["threshold_images"])]
    images, _ = predict_images(net, records, progress, desc="threshold")
    tau, fit = choose_threshold(images, beta=beta)
    new = dict(meta)
    new["threshold"] = tau
    new["training"] = {**training, "threshold_beta": beta}
    new["metrics"] = {**(meta.get("metrics") or {}), "threshold_fit": fit}
    if same:
        new["metrics"].pop("threshold_data", None)
    else:
        new["metrics"]["threshold_data"] = {"data": str(data_dir), "data_hash": data.data_hash,
                                            "images": len(records)}
    ckpt._atomic_json(side, new)
    return meta.get("threshold"), new
