"""The oracle: the GT MRG and GT affordance parts, as an upper bound on perception.

*mrg*: one node per visible object (its GT box, score 1) and one edge per GT triplet
(score 1), threshold 0.5 — exactly the GT MRG. *segment*: the GT part mask inside the box,
restricted to the GT instance whose box overlaps the given box most (IoU).
"""

from __future__ import annotations

import numpy as np

from mrg_pipeline.boxes import iou
from mrg_pipeline.stages.affordance import PartMask
from mrg_pipeline.types import Box, Capture, GroundTruth, Graph, GraphEdge, GraphNode


class OracleMethod:
    name = "oracle"
    checkpoint = ""
    variant = ""
    affordance_method = "gt-parts"

    def __init__(self, ground_truth: GroundTruth) -> None:
        self.gt = ground_truth

    def build_mrg(self, capture: Capture) -> Graph:
        return gt_graph(self.gt, method="oracle", threshold=0.5)

    def segment(self, capture: Capture, box: Box, needs: tuple[tuple[str, ...], ...] = ()) -> PartMask:
        """The GT parts, inside ``box``, of the GT instance whose box overlaps it most (GT boxes
        are whole: ``needs`` is not used)."""
        if not self.gt.boxes:
            return PartMask(box, np.zeros((1, 1), np.uint8))
        index = max(self.gt.boxes, key=lambda i: iou(self.gt.boxes[i], box))
        y0, y1, x0, x1 = int(box.y0), int(box.y1) + 1, int(box.x0), int(box.x1) + 1
        labels = np.where(self.gt.instance_mask[y0:y1, x0:x1] == index, self.gt.part_mask[y0:y1, x0:x1], 0)
        return PartMask(box, labels.astype(np.uint8))


def gt_graph(gt: GroundTruth, method: str = "gt", threshold: float = 0.0) -> Graph:
    """The GT MRG over the visible objects: one node per object, one edge per GT triplet."""
    index = sorted(gt.boxes)
    node_of = {obj: k for k, obj in enumerate(index)}
    nodes = tuple(GraphNode(box=gt.boxes[obj], score=1.0, object_index=obj) for obj in index)
    visible = [t for t in gt.triplets if t.subject in node_of and t.object in node_of]
    edges = tuple(
        GraphEdge(subject=node_of[t.subject], object=node_of[t.object], relation=t.relation, score=1.0, rank=k)
        for k, t in enumerate(visible)
    )
    return Graph(nodes=nodes, edges=edges, method=method, threshold=threshold)
