"""AR-Net as an MRG method: the project's trained checkpoint builds the MRG from the RGB image.

The MRG's edges are the triplets left after triplet NMS; the score threshold that turns them
into the MRG used for task recognition is the one stored with the checkpoint (chosen on
training images by ``mrg-train``). Until the learned affordance segmenter exists (issue 5),
the affordance stage of this method uses the ground-truth part masks, and the recorded
``/affordance/result`` says so (method ``gt-parts``).
"""

from __future__ import annotations

from pathlib import Path

import torch

from mrg_pipeline.methods.oracle import OracleMethod
from mrg_pipeline.models.checkpoint import load_arnet
from mrg_pipeline.stages.affordance import PartMask
from mrg_pipeline.types import Box, Capture, GroundTruth, Graph

CHECKPOINT_DIR = Path(__file__).resolve().parents[1] / "models" / "checkpoints"
DEFAULT_VARIANT = "att+ct"


def default_checkpoint(variant: str = DEFAULT_VARIANT) -> Path:
    return CHECKPOINT_DIR / f"arnet-{variant}.safetensors"


class ARNetMethod:
    name = "arnet"
    affordance_method = "gt-parts"

    def __init__(self, variant: str = DEFAULT_VARIANT, checkpoint: str | Path | None = None,
                 ground_truth: GroundTruth | None = None) -> None:
        torch.set_num_threads(1)  # 20 ms a frame; two threads were 5–50× slower on a busy 2-core machine
        self.net, self.meta = load_arnet(checkpoint or default_checkpoint(variant))
        self.variant = str(self.meta.get("config", {}).get("variant", variant))
        self.checkpoint = str(self.meta["hash"])
        self.threshold = float(self.meta.get("threshold", 0.5))
        self._parts = OracleMethod(ground_truth) if ground_truth is not None else None

    def build_mrg(self, capture: Capture) -> Graph:
        with torch.no_grad():
            return self.net.build_graph(capture.rgb, checkpoint=self.checkpoint, threshold=self.threshold)

    def segment(self, capture: Capture, box: Box) -> PartMask:
        if self._parts is None:
            from mrg_pipeline.methods.base import MethodUnavailable

            raise MethodUnavailable("arnet has no learned affordance segmenter yet (issue 5)")
        return self._parts.segment(capture, box)
