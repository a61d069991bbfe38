"""Task recognition against hand-made graphs."""

from __future__ import annotations

from mrg_pipeline.stages.recognition import recognise
from mrg_pipeline.types import Box, Graph, GraphEdge, GraphNode, Relation, TaskRequest, Triplet

S_BOX, O_BOX = Box(0, 0, 9, 9), Box(50, 50, 69, 69)
TASK = TaskRequest(Triplet(0, Relation.SCOOP, 1), S_BOX, O_BOX)


def graph(edges, threshold=0.3, s_box=S_BOX, o_box=O_BOX):
    nodes = (GraphNode(s_box, 0.9), GraphNode(o_box, 0.9), GraphNode(Box(100, 100, 120, 120), 0.9))
    return Graph(nodes, tuple(edges), method="test", threshold=threshold)


def test_recognised_by_the_best_matching_edge():
    g = graph([GraphEdge(0, 1, Relation.SCOOP, 0.4), GraphEdge(0, 1, Relation.SCOOP, 0.8), GraphEdge(0, 2, Relation.SCOOP, 0.95)])
    r = recognise(g, TASK)
    assert r.recognised and r.matched_edge == 1 and r.score == 0.8
    assert r.subject_box == S_BOX and r.object_box == O_BOX


def test_wrong_relation_or_low_score_is_not_recognised():
    assert not recognise(graph([GraphEdge(0, 1, Relation.POUR, 0.9)]), TASK).recognised
    r = recognise(graph([GraphEdge(0, 1, Relation.SCOOP, 0.2)]), TASK)
    assert not r.recognised and "above 0.3" in r.message


def test_boxes_must_overlap_the_pointed_ones_by_half():
    half = Box(0, 0, 9, 19)  # IoU exactly 0.5 with S_BOX: accepted
    assert recognise(graph([GraphEdge(0, 1, Relation.SCOOP, 0.9)], s_box=half), TASK).recognised
    less = Box(0, 0, 9, 20)  # IoU 100/210 < 0.5
    assert not recognise(graph([GraphEdge(0, 1, Relation.SCOOP, 0.9)], s_box=less), TASK).recognised


def test_direction_matters():
    assert not recognise(graph([GraphEdge(1, 0, Relation.SCOOP, 0.9)]), TASK).recognised
