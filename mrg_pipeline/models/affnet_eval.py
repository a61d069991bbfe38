"""Evaluating AffNet on a ``mrg-dataset`` folder: segmentation quality and grasp/effect point errors.

Every visible object is segmented from its **GT box** (so detection errors are left out), at the
box's full-resolution pixels, labelled as the pipeline's segmenter labels them (flip-averaged
logits, :func:`~mrg_pipeline.models.affnet.clean_labels`; both can be turned off), and compared
with its own GT part labels (other objects' pixels are background, as in the oracle's masks).

* **Per-class IoU** (:func:`iou_table`): for each affordance class c, the pixels of all boxes of
  the split with prediction (argmax) c and GT c, over those with either: ``IoU_c = Σ|P_c ∩ G_c| /
  Σ|P_c ∪ G_c|`` (accumulated over the split, not averaged per image). ``mIoU`` is the mean over
  the affordance classes present in the split's GT (background excluded).
* **Weighted F-measure** F^w_β (Margolin, Zelnik-Manor and Tal, CVPR 2014), β = 1, as in
  AffordanceNet's evaluation: per (object, class c present in its GT) with the *softmax
  probability* of c as the non-binary map D and G = (GT == c), by :func:`weighted_f_measure`;
  then averaged per class over those (object, class) pairs, and ``mean`` over the classes.
* **Points** (:func:`point_errors`): for each GT relationship of an image, the affordance stage
  (:func:`mrg_pipeline.stages.affordance.affordance_points`, the same code path as an episode)
  is run twice, on the GT part masks and on the predicted ones, with the image's depth,
  intrinsics and camera pose; the 3-D distance between the two grasp points (per point choice
  of :data:`~mrg_pipeline.stages.affordance.POINT_CHOICES`, each against the GT point of the
  same choice) and between the two effect points. Also the distance from the predicted grasp
  point to the nearest 3-D point of the GT grasp region ("off-region": 0 when it lies on it).
  A grasped object counts once per image (the grasp point does not depend on the relation);
  an effect point once per (target, effect parts) of an image. Grasped foods (no grasp part in
  the GT: grasped at the ridge of the body, the same for every choice) are reported apart.
  The effect point does not depend on the point choice (it is the centre of the effect region's
  3-D horizontal extent, stage 5's rule), so it has one row. For a grasped object with a rim
  (``pour`` part: a held container, what pour and dump carry) also the errors of its footprint
  centre (``held_center``, horizontal) and its rim radius (``held_opening_radius``), once per
  grasped object of an image.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

import numpy as np
import torch

from mrg_pipeline.models.affnet import NUM_CLASSES, AffNet, capture_tensors, clean_labels, predict_probabilities
from mrg_pipeline.models.data import ImageRecord
from mrg_pipeline.types import AFFORDANCES, Box, CameraIntrinsics, Capture, Pose, Relation

CLASSES = AFFORDANCES[1:]


# ----------------------------------------------------------------------------- metrics


def _gaussian_kernel(size: int = 7, sigma: float = 5.0) -> np.ndarray:
    """MATLAB's ``fspecial('gaussian', size, sigma)``."""
    r = (size - 1) / 2
    y, x = np.mgrid[-r:r + 1, -r:r + 1]
    k = np.exp(-(x * x + y * y) / (2 * sigma * sigma))
    return k / k.sum()


def weighted_f_measure(fg: np.ndarray, gt: np.ndarray, beta: float = 1.0) -> float:
    """Margolin et al.'s weighted F-measure F^w_β of a map ``fg`` in [0, 1] against a binary ``gt``.

    As the authors' reference code (WFb.m): E = |fg − gt|; *dependency*: a background pixel takes
    the error of its nearest GT pixel, the result is smoothed by a 7×7 Gaussian (σ = 5, zero
    padding) and, inside the GT, the smaller of E and the smoothed error is kept; *importance*:
    background errors are weighted by ``2 − exp(ln(0.5)/5 · d)`` (d = distance to the GT);
    R^w = 1 − mean of the weighted errors on the GT, P^w = TP^w / (TP^w + FP^w) with TP^w =
    |G| − their sum and FP^w = the weighted errors off the GT; F^w = (1 + β²) P^w R^w / (β² P^w + R^w)
    (the reference code writes β·P^w, the same at β = 1). NaN when ``gt`` is empty."""
    from scipy import ndimage

    gt = np.asarray(gt, bool)
    fg = np.clip(np.asarray(fg, float), 0.0, 1.0)
    if not gt.any():
        return float("nan")
    eps = np.finfo(float).eps
    e = np.abs(fg - gt)
    dst, idx = ndimage.distance_transform_edt(~gt, return_indices=True)
    et = e.copy()
    bg = ~gt
    et[bg] = e[idx[0][bg], idx[1][bg]]
    ea = ndimage.correlate(et, _gaussian_kernel(), mode="constant", cval=0.0)
    min_e = e.copy()
    sel = gt & (ea < e)
    min_e[sel] = ea[sel]
    b = np.ones_like(e)
    b[bg] = 2.0 - np.exp(np.log(0.5) / 5.0 * dst[bg])
    ew = min_e * b
    tpw = gt.sum() - ew[gt].sum()
    fpw = ew[bg].sum()
    r = 1.0 - ew[gt].mean()
    p = tpw / (eps + tpw + fpw)
    return float((1 + beta ** 2) * r * p / (eps + r + beta ** 2 * p))


def confusion_update(acc: np.ndarray, pred: np.ndarray, gt: np.ndarray) -> None:
    """Add the (GT, prediction) pixel counts of one mask to ``acc`` ``(C, C)``."""
    acc += np.bincount(gt.astype(np.int64).ravel() * NUM_CLASSES + pred.astype(np.int64).ravel(),
                       minlength=NUM_CLASSES * NUM_CLASSES).reshape(NUM_CLASSES, NUM_CLASSES)


def iou_table(conf: np.ndarray) -> dict[str, float | None]:
    """Per-class IoU (percent; None when a class is in neither GT nor prediction) and mIoU over
    the affordance classes present in the GT."""
    inter = np.diag(conf).astype(float)
    union = conf.sum(0) + conf.sum(1) - inter
    out: dict[str, float | None] = {}
    present = []
    for c in range(1, NUM_CLASSES):
        out[AFFORDANCES[c]] = None if union[c] == 0 else 100.0 * inter[c] / union[c]
        if conf[c].sum() > 0:
            present.append(out[AFFORDANCES[c]])
    out["mIoU"] = float(np.mean(present)) if present else None
    return out


# ----------------------------------------------------------------------------- dataset access


def capture_from_record(r: ImageRecord, rgb: np.ndarray, depth: np.ndarray) -> Capture:
    ann = r.annotation
    k = ann["intrinsics"]
    pose = ann["camera_pose"]
    intr = CameraIntrinsics(int(ann["width"]), int(ann["height"]), float(k["fx"]), float(k["fy"]), float(k["cx"]), float(k["cy"]))
    return Capture(rgb=rgb, depth=depth, intrinsics=intr, camera_pose=Pose(tuple(pose["p"]), tuple(pose["q"])), stamp_ns=0)


def gt_part_mask(instance: np.ndarray, parts: np.ndarray, object_index: int, box: Box):
    """The GT :class:`PartMask` of one object in its box (what the oracle's ``segment`` gives)."""
    from mrg_pipeline.models.affnet_train import object_labels
    from mrg_pipeline.stages.affordance import PartMask

    y0, y1, x0, x1 = int(box.y0), int(box.y1) + 1, int(box.x0), int(box.x1) + 1
    return PartMask(box, object_labels(instance[y0:y1, x0:x1], parts[y0:y1, x0:x1], object_index))


def _boxes(r: ImageRecord) -> list[Box]:
    return [Box(*map(float, b)) for b in r.boxes.tolist()]


# ----------------------------------------------------------------------------- evaluation


def evaluate_segmentation(net: AffNet, records: Sequence[ImageRecord], progress: bool = False, desc: str = "affnet",
                          points: bool = False, choices: Sequence[str] | None = None, clean: bool = True,
                          flip: bool = True) -> dict[str, Any]:
    """Segmentation metrics of ``net`` on the GT boxes of ``records`` (module docstring); with
    ``points``, the point errors too. Labels as :class:`AffordanceSegmenter` gives them (``clean``,
    ``flip``: the pipeline's defaults); F^w from the (flip-averaged) probabilities."""
    from tqdm import tqdm

    from mrg_pipeline.models.affnet_train import record_arrays
    from mrg_pipeline.stages.affordance import POINT_CHOICES, PartMask

    choices = tuple(choices or POINT_CHOICES)
    conf = np.zeros((NUM_CLASSES, NUM_CLASSES), np.int64)
    fw: dict[str, list[float]] = {c: [] for c in CLASSES}
    times: list[float] = []
    pts = _PointAccumulator(choices) if points else None
    net.eval()
    for r in tqdm(records, desc=desc, unit="img", disable=not progress):
        rgb, depth, inst, parts = record_arrays(r)
        boxes = _boxes(r)
        if not boxes:
            continue
        t0 = time.perf_counter()
        rgb_t, dep_t = capture_tensors(capture_from_record(r, rgb, depth))
        probs = predict_probabilities(net, rgb_t, dep_t, boxes, flip)
        labels = [clean_labels(p) if clean else p.argmax(0).astype(np.uint8) for p in probs]
        times.append((time.perf_counter() - t0) / len(boxes))
        gts, preds = [], []
        for box, obj, p, pred in zip(boxes, r.object_indices, probs, labels):
            g = gt_part_mask(inst, parts, obj, box)
            confusion_update(conf, pred, g.labels)
            for c in np.unique(g.labels):
                if c > 0:
                    fw[AFFORDANCES[int(c)]].append(weighted_f_measure(p[int(c)], g.labels == c))
            gts.append(g)
            preds.append(PartMask(box, pred))
        if pts is not None:
            pts.add(r, capture_from_record(r, rgb, depth), gts, preds)
    fw_mean = {c: (100.0 * float(np.mean(v)) if v else None) for c, v in fw.items()}
    present = [v for v in fw_mean.values() if v is not None]
    res: dict[str, Any] = {
        "images": len(records), "objects": int(sum(len(r.boxes) for r in records)),
        "iou": iou_table(conf), "fw": {**fw_mean, "mean": float(np.mean(present)) if present else None},
        "fw_counts": {c: len(v) for c, v in fw.items()},
        "pixel_accuracy": 100.0 * float(np.trace(conf)) / max(1, int(conf.sum())),
        "ms_per_object_median": 1000.0 * float(np.median(times)) if times else None,
    }
    if pts is not None:
        res["points"] = pts.summary()
    return res


def _stats_mm(values: Sequence[float]) -> dict[str, float | int | None]:
    v = np.asarray(values, float) * 1000.0
    if v.size == 0:
        return {"n": 0, "median_mm": None, "p90_mm": None, "mean_mm": None}
    return {"n": int(v.size), "median_mm": float(np.median(v)), "p90_mm": float(np.percentile(v, 90)),
            "mean_mm": float(v.mean())}


class _PointAccumulator:
    """Grasp and effect point errors (module docstring), collected image by image."""

    def __init__(self, choices: Sequence[str]):
        self.choices = tuple(choices)
        self.grasp: dict[str, list[float]] = {c: [] for c in self.choices}
        self.off_region: dict[str, list[float]] = {c: [] for c in self.choices}
        self.food: list[float] = []
        self.effect: list[float] = []
        self.held_center: list[float] = []
        self.held_radius: list[float] = []
        self.part_agree = [0, 0]
        self.failures = {"gt": 0, "pred": 0}

    def add(self, r: ImageRecord, cap: Capture, gts: list, preds: list) -> None:
        from mrg_pipeline.stages.affordance import EFFECT_PART, AffordanceError, _points, _region, affordance_points

        seen_grasp: set[int] = set()
        seen_effect: set[tuple] = set()
        for s, rid, o in r.relations:
            rel = Relation(rid)
            grasped = o if rel is Relation.CONTAIN else s
            target = s if rel is Relation.CONTAIN else o
            new_grasp = grasped not in seen_grasp
            ekey = (target, EFFECT_PART[rel])
            new_effect = ekey not in seen_effect
            if not (new_grasp or new_effect):
                continue
            seen_grasp.add(grasped)
            seen_effect.add(ekey)
            gmask = gts[grasped]
            gpts = _points(gmask, _region(gmask, ("grasp", "wrap-grasp"))[0], cap)
            for k, choice in enumerate(self.choices):
                if k and not new_grasp:
                    break
                try:
                    g = affordance_points(rel, gts[s], gts[o], cap, choice)
                except AffordanceError:
                    self.failures["gt"] += 1
                    break
                try:
                    p = affordance_points(rel, preds[s], preds[o], cap, choice)
                except AffordanceError:
                    self.failures["pred"] += 1
                    break
                if k == 0 and new_effect:
                    self.effect.append(float(np.linalg.norm(np.subtract(p.effect_point, g.effect_point))))
                if not new_grasp:
                    break
                if k == 0 and g.held_opening_radius > 0:
                    self.held_center.append(float(np.linalg.norm(np.subtract(p.held_center[:2], g.held_center[:2]))))
                    self.held_radius.append(abs(p.held_opening_radius - g.held_opening_radius))
                err = float(np.linalg.norm(np.subtract(p.grasp_point, g.grasp_point)))
                if g.grasp_part == "body":  # a food: the ridge point, the same for every choice
                    self.food.append(err)
                    break
                self.grasp[choice].append(err)
                if k == 0:
                    self.part_agree[0] += int(p.grasp_part == g.grasp_part)
                    self.part_agree[1] += 1
                if len(gpts):
                    self.off_region[choice].append(float(np.min(np.linalg.norm(gpts - np.asarray(p.grasp_point), axis=1))))

    def summary(self) -> dict[str, Any]:
        return {
            "grasp": {c: _stats_mm(v) for c, v in self.grasp.items()},
            "grasp_off_region": {c: _stats_mm(v) for c, v in self.off_region.items()},
            "grasp_food": _stats_mm(self.food),
            "effect": _stats_mm(self.effect),
            "held_center": _stats_mm(self.held_center),
            "held_opening_radius": _stats_mm(self.held_radius),
            "grasp_part_agreement": (100.0 * self.part_agree[0] / self.part_agree[1]) if self.part_agree[1] else None,
            "failures": dict(self.failures),
        }


# ----------------------------------------------------------------------------- tables


def format_segmentation(rows: Sequence[tuple[str, dict[str, Any]]]) -> str:
    """One row per split: per-class IoU, mIoU and mean F^w (percent)."""
    cols = list(CLASSES)
    head = f"{'split':<8}" + "".join(f"{c:>11}" for c in cols) + f"{'mIoU':>8}{'Fw':>8}{'objects':>9}"
    lines = ["IoU per class (%), mIoU, mean weighted F-measure F^w_1 (%) on GT boxes", head, "-" * len(head)]
    for name, m in rows:
        vals = "".join(f"{m['iou'][c]:>11.1f}" if m["iou"].get(c) is not None else f"{'-':>11}" for c in cols)
        miou, fwm = m["iou"].get("mIoU"), m["fw"].get("mean")
        lines.append(f"{name:<8}{vals}{(f'{miou:.1f}' if miou is not None else '-'):>8}"
                     f"{(f'{fwm:.1f}' if fwm is not None else '-'):>8}{m['objects']:>9}")
    lines.append("")
    lines.append("F^w_1 per class (%)")
    head2 = f"{'split':<8}" + "".join(f"{c:>11}" for c in cols)
    lines += [head2, "-" * len(head2)]
    for name, m in rows:
        lines.append(f"{name:<8}" + "".join(f"{m['fw'][c]:>11.1f}" if m["fw"].get(c) is not None else f"{'-':>11}" for c in cols))
    return "\n".join(lines)


def format_points(rows: Sequence[tuple[str, dict[str, Any]]]) -> str:
    """Point errors (mm) per split and point choice."""
    def cell(s: dict) -> str:
        if not s or not s.get("n"):
            return f"{'-':>17}"
        return f"{s['median_mm']:>7.1f} /{s['p90_mm']:>7.1f}  "

    lines = ["Point errors, predicted masks vs GT masks, 3-D (mm): median / p90 (n)",
             f"{'split':<8}{'point':<22}{'error':>17}{'off GT region':>17}{'n':>6}", "-" * 70]
    for name, m in rows:
        p = m.get("points")
        if not p:
            continue
        for c, s in p["grasp"].items():
            lines.append(f"{name:<8}{'grasp ' + c:<22}{cell(s)}{cell(p['grasp_off_region'][c])}{s['n']:>6}")
        lines.append(f"{name:<8}{'grasp (foods, ridge)':<22}{cell(p['grasp_food'])}{'':>17}{p['grasp_food']['n']:>6}")
        lines.append(f"{name:<8}{'effect':<22}{cell(p['effect'])}{'':>17}{p['effect']['n']:>6}")
        for key, label in (("held_center", "held rim centre"), ("held_opening_radius", "held rim radius")):
            if key in p:
                lines.append(f"{name:<8}{label:<22}{cell(p[key])}{'':>17}{p[key]['n']:>6}")
        agree = p.get("grasp_part_agreement")
        lines.append(f"{name:<8}grasp part agrees with GT: {agree:.1f}%   failures: {p['failures']}" if agree is not None
                     else f"{name:<8}failures: {p['failures']}")
    return "\n".join(lines)


def evaluate_checkpoint_on(net: AffNet, records: Sequence[ImageRecord], progress: bool, desc: str,
                           points: bool = True, clean: bool = True, flip: bool = True) -> dict[str, Any]:
    with torch.no_grad():
        return evaluate_segmentation(net, records, progress=progress, desc=desc, points=points, clean=clean, flip=flip)
