"""The interface every MRG method implements, and the factory that names them.

A method fills two stages: *mrg* (an image → a scored MRG) and, for the affordance stage,
*segment* (a box of the image → a part mask of that crop). Learned methods see only the
capture; the oracle alone is constructed with the ground truth, which is what makes it the
upper bound that isolates manipulation from perception.
"""

from __future__ import annotations

from typing import Protocol

from mrg_pipeline import __version__
from mrg_pipeline.errors import MrgError, UnknownNameError
from mrg_pipeline.stages.affordance import PartMask
from mrg_pipeline.types import Box, Capture, GroundTruth, Graph

METHODS: tuple[str, ...] = ("arnet", "dkg", "as", "oracle")


class MethodUnavailable(MrgError):
    """A known method that this version cannot run yet (no model or checkpoint)."""


class Method(Protocol):
    name: str
    checkpoint: str
    variant: str
    affordance_method: str  # what produced the part masks: "gt-parts" (the oracle's) or "affnet@<checkpoint hash>"

    def build_mrg(self, capture: Capture) -> Graph:
        """The MRG of the capture: nodes (boxes, scores) and every edge after triplet NMS."""

    def segment(self, capture: Capture, box: Box) -> PartMask:
        """Affordance parts of the crop ``box`` of the capture."""


def make_method(name: str, ground_truth: GroundTruth | None = None, variant: str | None = None,
                checkpoint: str | None = None) -> Method:
    """The method called ``name``. The oracle needs the capture's ground truth; AR-Net ignores it
    (its MRG comes from its checkpoint, its part masks from the AffNet segmenter's)."""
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
    if name in METHODS:
        raise MethodUnavailable(f"method {name!r} is not implemented in mrg-pipeline {__version__} yet (try --method oracle)")
    raise UnknownNameError(f"unknown method {name!r} (known: {', '.join(METHODS)})")
