"""Drawing an MRG: which edges to show, node names, and the graph-view layout.

Rerun's ``GraphEdges`` carry no labels, so every shown edge ``subject → object`` becomes two
graph edges through a small *relation node* labelled ``"<relation> <score>"``; the task edge's
relation node is larger and coloured :data:`TASK_COLOR`. Node positions are the boxes' centres
in image pixels, so the graph reads like the camera picture; relation nodes sit beside the
middle of their edge, parallel edges of one pair spread apart.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mrg_pipeline.record.proto import mrg_pb2

TASK_COLOR = (255, 140, 0, 255)
EDGE_COLOR = (80, 160, 255, 255)
WEAK_EDGE_COLOR = (150, 150, 150, 255)
NODE_COLOR = (230, 230, 230, 255)
GT_COLOR = (60, 200, 90, 255)
#: Graph-view positions are image pixels times this (spreads the nodes against their labels).
POSITION_SCALE = 1.0
#: At most this many edges of a predicted graph are drawn (the best-ranked; the task edge always).
MAX_EDGES = 12


def box_centre(box: mrg_pb2.Box) -> tuple[float, float]:
    """The centre of an inclusive-corner box."""
    return ((box.x0 + box.x1) / 2.0, (box.y0 + box.y1) / 2.0)


def iou(a: mrg_pb2.Box, b: mrg_pb2.Box) -> float:
    """Intersection over union of two inclusive-corner boxes."""
    ix = max(0.0, min(a.x1, b.x1) - max(a.x0, b.x0) + 1.0)
    iy = max(0.0, min(a.y1, b.y1) - max(a.y0, b.y0) + 1.0)
    inter = ix * iy
    area = lambda r: max(0.0, r.x1 - r.x0 + 1.0) * max(0.0, r.y1 - r.y0 + 1.0)  # noqa: E731
    union = area(a) + area(b) - inter
    return inter / union if union > 0 else 0.0


def gt_task_edge(gt: mrg_pb2.Graph, task: mrg_pb2.Task | None) -> int | None:
    """The index of the GT edge that is the task triplet, if any."""
    if task is None:
        return None
    for i, edge in enumerate(gt.edges):
        if not (0 <= edge.subject < len(gt.nodes) and 0 <= edge.object < len(gt.nodes)):
            continue
        s, o = gt.nodes[edge.subject].object_index, gt.nodes[edge.object].object_index
        if s == task.subject and o == task.object and edge.relation == task.relation:
            return i
    return None


def predicted_task_edge(graph: mrg_pb2.Graph, task: mrg_pb2.Task | None) -> int | None:
    """The predicted edge matched to the task by recognition (``Task.matched_edge``), if any."""
    if task is None or not task.HasField("matched_edge"):
        return None
    return task.matched_edge if 0 <= task.matched_edge < len(graph.edges) else None


def shown_edges(graph: mrg_pb2.Graph, task_edge: int | None, max_edges: int = MAX_EDGES) -> list[int]:
    """Edge indices to draw: the ``max_edges`` best-ranked ones and the task edge, best first."""
    valid = [i for i, e in enumerate(graph.edges)
             if 0 <= e.subject < len(graph.nodes) and 0 <= e.object < len(graph.nodes)]
    order = sorted(valid, key=lambda i: (graph.edges[i].rank, -graph.edges[i].score, i))
    out = order[:max_edges]
    if task_edge is not None and task_edge in valid and task_edge not in out:
        out.append(task_edge)
    return out


def node_labels(graph: mrg_pb2.Graph, names: list[str], gt: mrg_pb2.Graph | None = None) -> list[str]:
    """One label per node: GT nodes by object name; predictions by index and score, with the
    name of the GT object they overlap best (IoU ≥ 0.5) when a GT graph is given."""
    labels = []
    for i, node in enumerate(graph.nodes):
        if node.object_index >= 0:
            labels.append(names[node.object_index] if node.object_index < len(names) else f"obj{node.object_index}")
            continue
        label = f"#{i} {node.score:.2f}"
        if gt is not None and gt.nodes:
            best = max(gt.nodes, key=lambda g: iou(node.box, g.box))
            if iou(node.box, best.box) >= 0.5 and 0 <= best.object_index < len(names):
                label = f"#{i} {names[best.object_index]} {node.score:.2f}"
        labels.append(label)
    return labels


def edge_label(edge: mrg_pb2.GraphEdge) -> str:
    name = edge.relation_name or f"rel{edge.relation}"
    return f"{name} {edge.score:.2f}"


@dataclass
class GraphLayout:
    """Everything ``GraphNodes`` and ``GraphEdges`` need."""

    node_ids: list[str] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)
    positions: list[tuple[float, float]] = field(default_factory=list)
    colors: list[tuple[int, int, int, int]] = field(default_factory=list)
    radii: list[float] = field(default_factory=list)
    edges: list[tuple[str, str]] = field(default_factory=list)


def graph_layout(graph: mrg_pb2.Graph, labels: list[str], task_edge: int | None,
                 node_color: tuple[int, int, int, int] = NODE_COLOR,
                 max_edges: int = MAX_EDGES) -> GraphLayout:
    """The nodes (objects and relation nodes) and edges of a graph view of ``graph``."""
    out = GraphLayout()
    for i, node in enumerate(graph.nodes):
        out.node_ids.append(f"n{i}")
        out.labels.append(labels[i])
        cx, cy = box_centre(node.box)
        out.positions.append((cx * POSITION_SCALE, cy * POSITION_SCALE))
        out.colors.append(node_color)
        out.radii.append(12.0)
    per_pair: dict[tuple[int, int], int] = {}
    for k in shown_edges(graph, task_edge, max_edges):
        edge = graph.edges[k]
        a = np.array(box_centre(graph.nodes[edge.subject].box))
        b = np.array(box_centre(graph.nodes[edge.object].box))
        pair = (min(edge.subject, edge.object), max(edge.subject, edge.object))
        slot = per_pair.get(pair, 0)
        per_pair[pair] = slot + 1
        lo = np.array(box_centre(graph.nodes[pair[0]].box))
        hi = np.array(box_centre(graph.nodes[pair[1]].box))
        d = hi - lo  # the pair's canonical direction: parallel edges of a pair spread to both sides
        length = float(np.linalg.norm(d))
        normal = np.array([-d[1], d[0]]) / length if length > 1e-9 else np.array([0.0, 1.0])
        offset = 30.0 * (slot // 2 + 1) * (1 if slot % 2 == 0 else -1)
        mid = ((a + b) / 2.0 + normal * offset) * POSITION_SCALE
        is_task = k == task_edge
        above = graph.threshold <= 0 or edge.score >= graph.threshold
        rel = f"e{k}"
        out.node_ids.append(rel)
        out.labels.append(("TASK " if is_task else "") + edge_label(edge))
        out.positions.append((float(mid[0]), float(mid[1])))
        out.colors.append(TASK_COLOR if is_task else (EDGE_COLOR if above else WEAK_EDGE_COLOR))
        out.radii.append(9.0 if is_task else 5.0)
        out.edges.append((f"n{edge.subject}", rel))
        out.edges.append((rel, f"n{edge.object}"))
    return out
