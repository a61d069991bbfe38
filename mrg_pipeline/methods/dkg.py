"""DKG as an MRG method: detect categories, look the relations up in the knowledge graph.

The paper's DKG baseline (§V-B, after Saxena et al.'s RoboBrain): an object detector trained on
the dataset names each object's category, and a knowledge graph of (category, relation,
category) triples counted from the training GT gives the relations of every detected pair.
The detector is AR-Net's own detection path with a category head over the seen categories
(:mod:`mrg_pipeline.models.detector`, shipped as ``models/checkpoints/dkg-detector.safetensors``,
trained by ``mrg-train detector``); the knowledge graph and the MRG threshold τ are stored in its
sidecar. A triplet's score is the paper's product of subject, object and relation confidences::

    score(i, r, j) = (s_i · p_i) × (s_j · p_j) × KG(ĉ_i, r, ĉ_j)

(``s`` objectness, ``p`` the top-1 category's probability, ``KG`` the triple's frequency in the
training GT); triplet NMS as AR-Net's; the MRG is the edges scoring at least τ. An object of a
novel category is named as some seen category, so its relations are that category's.

The affordance stage's part masks come from the AffNet segmenter on the matched edge's boxes,
as for AR-Net (``affordance_method`` = ``affnet@<hash>``). No ground truth is used; a missing
detector or segmenter checkpoint makes the method unavailable with a one-line error.
"""

from __future__ import annotations

from pathlib import Path

from mrg_pipeline.methods.arnet import LearnedMethod
from mrg_pipeline.types import GroundTruth


class DKGMethod(LearnedMethod):
    name = "dkg"
    variant = ""

    def __init__(self, checkpoint: str | Path | None = None, ground_truth: GroundTruth | None = None,
                 affordance_checkpoint: str | Path | None = None) -> None:
        """``ground_truth`` is accepted for the common factory signature and not used."""
        from mrg_pipeline.models.detector import default_checkpoint, load_detector

        self._load_segmenter(affordance_checkpoint)
        self.net, self.meta = load_detector(checkpoint or default_checkpoint())
        self.checkpoint = str(self.meta["hash"])
        self.threshold = float(self.net.threshold)
        self.categories = tuple(self.net.categories)
