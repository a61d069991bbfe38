"""Stage 4, *task recognition* (DESIGN §3.4).

The robot is told the task relation r and shown the GT subject and object as image boxes
(s*, o*), as a person pointing at them. Its MRG's edges are the triplets left after triplet
NMS whose score passes the method's threshold τ. The task is *recognised* when some edge
e = (s, r_e, o, score) has

    r_e = r,  score ≥ τ,  IoU(box(s), s*) ≥ 0.5  and  IoU(box(o), o*) ≥ 0.5

(IoU with inclusive pixel corners, :mod:`mrg_pipeline.boxes`). Among several such edges the
highest-scored one is matched; its *predicted* boxes, not the GT ones, drive the next stages.
"""

from __future__ import annotations

from mrg_pipeline.boxes import iou
from mrg_pipeline.types import Graph, Recognition, TaskRequest

TASK_IOU = 0.5


def recognise(graph: Graph, task: TaskRequest, iou_threshold: float = TASK_IOU) -> Recognition:
    """Match the pointed-at task against the MRG's edges above ``graph.threshold``."""
    best: tuple[float, int] | None = None
    for k, e in enumerate(graph.edges):
        if e.relation is not task.triplet.relation or e.score < graph.threshold:
            continue
        s, o = graph.nodes[e.subject].box, graph.nodes[e.object].box
        if iou(s, task.subject_box) >= iou_threshold and iou(o, task.object_box) >= iou_threshold:
            if best is None or e.score > best[0]:
                best = (e.score, k)
    if best is None:
        n = sum(1 for e in graph.edges if e.score >= graph.threshold)
        return Recognition(False, iou_threshold=iou_threshold,
                           message=f"no {task.triplet.relation.label} edge among the {n} edges above {graph.threshold:.3g} matches the pointed-at boxes")
    score, k = best
    e = graph.edges[k]
    return Recognition(True, k, graph.nodes[e.subject].box, graph.nodes[e.object].box, score, iou_threshold,
                       f"matched edge {k} (score {score:.3f})")
