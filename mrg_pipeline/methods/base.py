"""The interface every MRG method implements, and the factory that names them.

A method fills two stages: *mrg* (an image → a scored MRG) and, for the affordance stage,
*segment* (a box of the image → a part mask of that crop). Learned methods see only the
capture; the oracle alone is constructed with the ground truth, which is what makes it the
upper bound that isolates manipulation from perception.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Protocol

from mrg_pipeline.errors import MrgError, UnknownNameError
from mrg_pipeline.stages.affordance import PartMask
from mrg_pipeline.types import Box, Capture, GroundTruth, Graph

METHODS: tuple[str, ...] = ("arnet", "dkg", "as", "oracle")
#: Environment variables naming the default checkpoint of a method instead of the shipped one
#: (a missing file then makes the method unavailable: how tests exercise that path end to end).
CHECKPOINT_ENV = {"dkg": "MRG_DKG_CHECKPOINT", "as": "MRG_AS_CHECKPOINT"}


class MethodUnavailable(MrgError):
    """A known method that this version cannot run yet (no model or checkpoint)."""


class Method(Protocol):
    name: str
    checkpoint: str
    variant: str
    affordance_method: str  # what produced the part masks: "gt-parts" (the oracle's) or "affnet@<checkpoint hash>"

    def build_mrg(self, capture: Capture) -> Graph:
        """The MRG of the capture: nodes (boxes, scores) and every edge after triplet NMS."""

    def segment(self, capture: Capture, box: Box, needs: tuple[tuple[str, ...], ...] = ()) -> PartMask:
        """Affordance parts of the crop ``box`` of the capture. ``needs``: groups of parts the
        caller needs from this object (the grasped tool's working end, its handle:
        :func:`~mrg_pipeline.stages.affordance.needed_parts`); a learned method whose crop shows
        almost none of one group segments the box grown to the object's extent instead."""


def make_method(name: str, ground_truth: GroundTruth | None = None, variant: str | None = None,
                checkpoint: str | None = None) -> Method:
    """The method called ``name``. The oracle needs the capture's ground truth; AR-Net, DKG and AS
    ignore it (their MRGs come from their checkpoints, their part masks from the AffNet
    segmenter's). ``checkpoint``: AR-Net's, DKG's detector (default the shipped
    ``dkg-detector.safetensors``, or ``$MRG_DKG_CHECKPOINT``), or for AS the AR-Net checkpoint
    whose detections give the boxes (default the shipped att+ct, or ``$MRG_AS_CHECKPOINT``);
    a missing one makes the method :class:`MethodUnavailable` (one line)."""
    if name == "arnet":
        from mrg_pipeline.methods.arnet import DEFAULT_VARIANT, ARNetMethod, default_checkpoint

        path = checkpoint or default_checkpoint(variant or DEFAULT_VARIANT)
        if checkpoint is None and not default_checkpoint(variant or DEFAULT_VARIANT).exists():
            raise MethodUnavailable(f"no shipped AR-Net checkpoint {path.name} yet (train one with mrg-train arnet)")
        return ARNetMethod(variant or DEFAULT_VARIANT, path, ground_truth)
    if name == "oracle":
        from mrg_pipeline.methods.oracle import OracleMethod

        if ground_truth is None:
            raise MrgError("the oracle method needs the capture's ground truth")
        return OracleMethod(ground_truth)
    if name in ("dkg", "as"):
        from mrg_pipeline.methods.arnet import default_checkpoint as arnet_default
        from mrg_pipeline.models.detector import default_checkpoint as dkg_default

        default = dkg_default() if name == "dkg" else arnet_default()
        path = Path(checkpoint or os.environ.get(CHECKPOINT_ENV[name]) or default)
        if not path.is_file():
            how = "mrg-train detector --data DIR" if name == "dkg" else "mrg-train arnet --data DIR"
            raise MethodUnavailable(f"no {'DKG detector' if name == 'dkg' else 'AR-Net (for the AS boxes)'} "
                                    f"checkpoint {path} (train one with {how} --out {path})")
        if name == "dkg":
            from mrg_pipeline.methods.dkg import DKGMethod

            return DKGMethod(path, ground_truth)
        from mrg_pipeline.methods.as_ import ASMethod

        return ASMethod(path, ground_truth)
    raise UnknownNameError(f"unknown method {name!r} (known: {', '.join(METHODS)})")
