"""Part evidence for AR-Net's relation head (``ARNetConfig.part_evidence``; not in the paper).

The evidence of a box is a statistic of an RGB-only AffNet segmenter's softmax ``q_c(x)`` over
the box's pixels x, for C = background + the 8 affordances of
:data:`~mrg_pipeline.types.AFFORDANCES`: ``mean`` gives ``p_c = mean_x q_c(x)`` (Σ p = 1), the
expected fraction of the box that each part covers; ``mean+max`` appends ``m_c = max_x q_c(x)``,
whether the part is there at all (a long-handled spoon's bowl is 2 % of its box but its most
confident pixel says scoop). The relation head adds ``W_s p_subject + W_o p_object`` to its eq. 4
sum, so a spoon's bowl that the segmenter finds on a spoon of an unseen colour can speak for
``scoop`` where the RoI features alone take the spoon for a brush. The segmenter must not read depth:
the MRG stays a function of the RGB image, as issue 4 asks.

Training reads the evidence of each GT box from the same segmenter on the training images
(:func:`dataset_evidence`); proposals matched to a GT object take its evidence, background
proposals zeros. The segmenter should not have been trained on those images (its parts would
be near perfect there and the head would learn to trust them more than it may on new scenes).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch

from mrg_pipeline.errors import MrgError
from mrg_pipeline.types import AFFORDANCES, Box

NUM_PART_CLASSES = len(AFFORDANCES)
#: The statistics of the part probabilities over a box that the relation head may read.
EVIDENCE_STATS = ("mean", "mean+max")


def evidence_width(stats: str) -> int:
    """Length of a box's evidence vector for the statistics ``stats`` (``mean`` or ``mean+max``)."""
    return NUM_PART_CLASSES * len(stats.split("+"))


class PartEvidence:
    """The part evidence of boxes from a loaded RGB-only AffNet segmenter."""

    def __init__(self, path: str | Path, stats: str = "mean+max") -> None:
        from mrg_pipeline.models.affnet import load_affnet

        if stats not in EVIDENCE_STATS:
            raise MrgError(f"unknown part-evidence statistics {stats!r} (known: {', '.join(EVIDENCE_STATS)})")
        self.path, self.stats = Path(path), stats
        self.net, self.meta = load_affnet(self.path)
        if self.net.cfg.use_depth:
            raise MrgError(f"{self.path}: part evidence needs an AffNet trained without depth "
                           f"(mrg-train affnet --no-depth); this one reads depth")
        self.checkpoint = str(self.meta.get("hash", ""))

    def __call__(self, rgb: np.ndarray, boxes: torch.Tensor | Sequence[Sequence[float]]) -> torch.Tensor:
        """``(N, evidence_width(stats))`` evidence of ``boxes`` (full-resolution inclusive
        corners) in the ``(H, W, 3)`` uint8 frame ``rgb``."""
        from mrg_pipeline.models.affnet import predict_probabilities

        corners = boxes.tolist() if torch.is_tensor(boxes) else [list(b) for b in boxes]
        if not corners:
            return torch.zeros(0, evidence_width(self.stats))
        src = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1)[None].float() / 255.0
        probs = predict_probabilities(self.net, src, None, [Box(*map(float, b)) for b in corners])  # type: ignore[arg-type]
        stats = []
        for p in probs:
            q = p.reshape(p.shape[0], -1)  # (C, pixels of the box)
            stats.append(np.concatenate([q.mean(axis=1), q.max(axis=1)]) if self.stats == "mean+max" else q.mean(axis=1))
        return torch.from_numpy(np.stack(stats)).float()


def dataset_evidence(records: Sequence[Any], evidence: PartEvidence, progress: bool = False) -> dict[str, np.ndarray]:
    """``{image id: (G, width) float32}``: the evidence of every GT box of ``records``."""
    from tqdm import tqdm

    from mrg_pipeline.models.data import read_rgb

    out = {}
    for r in tqdm(records, desc="part evidence", unit="img", disable=not progress):
        out[r.id] = evidence(read_rgb(r.image_path), r.boxes).numpy().astype(np.float32)
    return out


def resolve(path: str, checkpoint: Path) -> Path:
    """The segmenter file a checkpoint's metadata names: absolute, or relative to the checkpoint's folder."""
    p = Path(path)
    return p if p.is_absolute() else checkpoint.parent / p


def attach(net: Any, meta: dict[str, Any], checkpoint: Path) -> None:
    """Give a loaded AR-Net whose config asks for part evidence the segmenter its metadata names
    (``meta["part_evidence"]``: ``path`` and ``sha256``); a missing or other file is a one-line error."""
    if not net.cfg.part_evidence:
        return
    info = meta.get("part_evidence") or {}
    if not info.get("path"):
        raise MrgError(f"{checkpoint}: an AR-Net with part evidence, but its metadata names no segmenter")
    path = resolve(str(info["path"]), Path(checkpoint))
    if not path.is_file():
        raise MrgError(f"{checkpoint}: its part-evidence segmenter {path} is missing")
    ev = PartEvidence(path, net.cfg.part_evidence)
    if info.get("sha256") and ev.checkpoint != info["sha256"]:
        raise MrgError(f"{checkpoint}: its part-evidence segmenter {path} is another checkpoint "
                       f"({ev.checkpoint[:19]}…, trained with {str(info['sha256'])[:19]}…)")
    net.evidence = ev
