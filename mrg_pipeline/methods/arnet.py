"""AR-Net as an MRG method: the project's trained checkpoint builds the MRG from the RGB image.

The MRG's edges are the triplets left after triplet NMS; the score threshold that turns them
into the MRG used for task recognition is the one stored with the checkpoint (chosen on
training images by ``mrg-train``). The affordance stage's part masks come from the learned
segmenter AffNet (:mod:`mrg_pipeline.models.affnet`, shipped as
``models/checkpoints/affnet.safetensors``) on the crops of the matched edge's predicted boxes
(the grasped tool's grown to its extent in depth when its crop shows almost none of the part it
works with, :mod:`mrg_pipeline.stages.extent`); ``affordance_method`` records it as
``affnet@<checkpoint hash>`` (the hash is also ``affordance_checkpoint``). No ground truth is used: a missing segmenter checkpoint makes the
method unavailable with a one-line error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from mrg_pipeline.models.checkpoint import load_arnet
from mrg_pipeline.stages.affordance import HANDLE_PARTS, PartMask
from mrg_pipeline.stages.extent import object_extent
from mrg_pipeline.types import AFFORDANCES, Box, Capture, GroundTruth, Graph

CHECKPOINT_DIR = Path(__file__).resolve().parents[1] / "models" / "checkpoints"
DEFAULT_VARIANT = "att+ct"


def default_checkpoint(variant: str = DEFAULT_VARIANT) -> Path:
    return CHECKPOINT_DIR / f"arnet-{variant}.safetensors"


def load_segmenter(path: str | Path | None = None):
    """The AffNet segmenter of ``path`` (default: the shipped one); :class:`MethodUnavailable`
    in one line when the checkpoint is missing."""
    from mrg_pipeline.methods.base import MethodUnavailable
    from mrg_pipeline.models.affnet import AffordanceSegmenter, default_checkpoint as affnet_default

    path = Path(path) if path is not None else affnet_default()
    if not path.is_file():
        raise MethodUnavailable(f"no affordance segmenter checkpoint {path} (train one with "
                                f"mrg-train affnet --data DIR --out {path})")
    return AffordanceSegmenter.load(path)


#: The fraction of a grasped tool's labelled pixels under which its crop has lost its working
#: part. On the shipped AR-Net's crops of paper-val's recognised scoops and cuts the part covers
#: 0 % (four ladles' boxes cut short of the head) or 6.3 % (paper-val-inter-13's ladle: its head
#: 86 px, measured 4 mm long against the GT's 32, 0 beads where the oracle's carried some), then
#: 24.9 % and more (19.4 % on paper-fresh; pours 27–90 % on the three suites). At 5 % (a361ad4 to
#: 7b199da) that ladle was not grown.
WORKING_END_FRACTION = 0.12
#: The same for a tool's handle (``HANDLE_PARTS``): a cleaver's handle is small beside its blade
#: (6.9 and 7.9 % of paper-val's two recognised cleavers), a box that held only the blade
#: 0.3–4.1 % (paper-inter-11's: 29 px).
HANDLE_FRACTION = 0.05


def needed_fraction(parts: tuple[str, ...]) -> float:
    """The share of a crop's labelled pixels that ``parts`` must cover (:data:`HANDLE_FRACTION`
    for the handle, else :data:`WORKING_END_FRACTION`)."""
    return HANDLE_FRACTION if tuple(parts) == tuple(HANDLE_PARTS) else WORKING_END_FRACTION


def shows(mask: PartMask, parts: tuple[str, ...]) -> bool:
    """Whether ``parts`` cover at least :func:`needed_fraction` of the mask's labelled pixels."""
    labels = np.asarray(mask.labels)
    labelled = int((labels > 0).sum())
    needed = sum(int((labels == AFFORDANCES.index(p)).sum()) for p in parts)
    return labelled > 0 and needed >= needed_fraction(parts) * labelled


class LearnedMethod:
    """What the learned methods share: part masks from the AffNet segmenter on a box's crop
    (``affordance_method`` = ``affnet@<hash>``), and an MRG from ``self.net.build_graph`` at
    the checkpoint's threshold (a method whose graph is built otherwise overrides
    :meth:`build_mrg`)."""

    net: torch.nn.Module
    checkpoint: str
    threshold: float

    def _load_segmenter(self, affordance_checkpoint: str | Path | None) -> None:
        torch.set_num_threads(1)  # 20 ms a frame; two threads were 5–50× slower on a busy 2-core machine
        self.segmenter = load_segmenter(affordance_checkpoint)
        self.affordance_checkpoint = self.segmenter.checkpoint
        self.affordance_method = f"affnet@{self.affordance_checkpoint}"

    def build_mrg(self, capture: Capture) -> Graph:
        with torch.no_grad():
            return self.net.build_graph(capture.rgb, checkpoint=self.checkpoint, threshold=self.threshold)

    def segment(self, capture: Capture, box: Box, needs: tuple[tuple[str, ...], ...] = ()) -> PartMask:
        """AffNet's parts of ``box``. When a group of ``needs`` covers under
        :func:`needed_fraction` of the object's labelled pixels (a box that stops short of a tool's
        working end or handle), the parts of ``box`` grown to the object's extent in depth instead
        (:func:`~mrg_pipeline.stages.extent.object_extent`, seeded with the pixels AffNet labels
        in ``box``). The mask's box is the one segmented."""
        mask = self.segmenter.segment(capture, box)
        if all(shows(mask, parts) for parts in needs):
            return mask
        grown = object_extent(capture, box, mask.labels > 0)
        return mask if grown == box else self.segmenter.segment(capture, grown)


class ARNetMethod(LearnedMethod):
    name = "arnet"

    def __init__(self, variant: str = DEFAULT_VARIANT, checkpoint: str | Path | None = None,
                 ground_truth: GroundTruth | None = None, affordance_checkpoint: str | Path | None = None) -> None:
        """``ground_truth`` is accepted for the common factory signature and not used."""
        self._load_segmenter(affordance_checkpoint)
        self.net, self.meta = load_arnet(checkpoint or default_checkpoint(variant))
        self.variant = str(self.meta.get("config", {}).get("variant", variant))
        self.checkpoint = str(self.meta["hash"])
        self.threshold = float(self.meta.get("threshold", 0.5))
