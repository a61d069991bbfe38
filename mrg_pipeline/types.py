"""Frozen dataclasses passed between the stages of an episode.

Conventions used everywhere:

* World frame: z up, metres. The table top is the plane z = 0; the arm's base sits on it at
  the table's near edge, its x axis pointing across the table.
* Poses are (position xyz, quaternion wxyz), the SAPIEN convention.
* Image boxes are pixel corners ``(x0, y0, x1, y1)`` with inclusive integer pixel indices:
  a box of one pixel is ``(u, v, u, v)``. IoU follows Lu et al. 2016 (``+1`` on widths).
* The camera frame is OpenCV's: x right, y down, z forward (optical axis).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Mapping

import numpy as np


class Relation(enum.IntEnum):
    """The manipulation relationships of the paper, with its ids 1–6."""

    SCOOP = 1
    POUR = 2
    CUT = 3
    CONTAIN = 4
    WIPE = 5
    DUMP = 6

    @property
    def label(self) -> str:
        return self.name.lower()

    @classmethod
    def parse(cls, name: str) -> "Relation":
        try:
            return cls[name.strip().upper()]
        except KeyError:
            from mrg_pipeline.errors import UnknownNameError

            known = ", ".join(r.label for r in cls)
            raise UnknownNameError(f"unknown relation {name!r} (known: {known})") from None


#: Affordance part labels of the AffordanceNet-style segmenter; index 0 is background.
AFFORDANCES: tuple[str, ...] = (
    "background",
    "grasp",
    "wrap-grasp",
    "scoop",
    "pour",
    "cut",
    "contain",
    "wipe",
    "support",
)

SPLITS: tuple[str, ...] = ("seen", "intra", "inter")


@dataclass(frozen=True)
class Pose:
    """A rigid transform: position ``p`` (m) and unit quaternion ``q`` (w, x, y, z)."""

    p: tuple[float, float, float] = (0.0, 0.0, 0.0)
    q: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    def matrix(self) -> np.ndarray:
        """The 4×4 homogeneous matrix of this pose."""
        w, x, y, z = self.q
        rot = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )
        out = np.eye(4)
        out[:3, :3] = rot
        out[:3, 3] = self.p
        return out

    @staticmethod
    def from_matrix(m: np.ndarray) -> "Pose":
        """The pose of a 4×4 homogeneous matrix (Shepperd's method for the quaternion)."""
        r = np.asarray(m, dtype=float)[:3, :3]
        tr = np.trace(r)
        if tr > 0:
            s = 2.0 * np.sqrt(tr + 1.0)
            q = (0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s)
        elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
            s = 2.0 * np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
            q = ((r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s)
        elif r[1, 1] > r[2, 2]:
            s = 2.0 * np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
            q = ((r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s)
        else:
            s = 2.0 * np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
            q = ((r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s)
        qa = np.asarray(q)
        qa = qa / np.linalg.norm(qa)
        if qa[0] < 0:
            qa = -qa
        t = np.asarray(m, dtype=float)[:3, 3]
        return Pose(tuple(float(v) for v in t), tuple(float(v) for v in qa))  # type: ignore[arg-type]


@dataclass(frozen=True)
class Triplet:
    """A directed manipulation relationship: ``subject`` —relation→ ``object`` (object indices)."""

    subject: int
    relation: Relation
    object: int

    def __str__(self) -> str:
        return f"({self.subject}, {self.relation.label}, {self.object})"


@dataclass(frozen=True)
class Box:
    """An image box in inclusive pixel corners."""

    x0: float
    y0: float
    x1: float
    y1: float

    def as_tuple(self) -> tuple[float, float, float, float]:
        return (self.x0, self.y0, self.x1, self.y1)


@dataclass(frozen=True)
class StageEvent:
    """One stage of an episode: its name, status and timing (sim time and wall time)."""

    stage: str
    status: str  # "ok", "failed", "skipped", "not available", "interrupted"
    start_ns: int
    end_ns: int
    wall_s: float
    message: str = ""


@dataclass(frozen=True)
class CameraIntrinsics:
    """A pinhole camera: image size and the 3×3 matrix K = [[fx,0,cx],[0,fy,cy],[0,0,1]]."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Capture:
    """What the RGB-D camera saw: colour, aligned depth (metres, 0 = no reading), calibration."""

    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32, metres
    intrinsics: CameraIntrinsics
    camera_pose: Pose  # world ← camera (OpenCV optical frame)
    stamp_ns: int


@dataclass(frozen=True)
class GroundTruth:
    """Ground truth produced alongside a capture, for recording and scoring only."""

    boxes: Mapping[int, Box]  # object index -> tight box of its visible instance mask
    instance_mask: np.ndarray  # (H, W) int16: object index, -1 elsewhere
    part_mask: np.ndarray  # (H, W) uint8: index into AFFORDANCES (0 = background)
    triplets: tuple[Triplet, ...]


@dataclass(frozen=True)
class GraphNode:
    """A node of an MRG: an object's image box with its objectness score."""

    box: Box
    score: float = 1.0
    object_index: int = -1  # the scene object it is (GT graphs only; -1 for predictions)


@dataclass(frozen=True)
class GraphEdge:
    """A scored, directed edge between two nodes (indices into ``Graph.nodes``)."""

    subject: int
    object: int
    relation: Relation
    score: float = 1.0
    rank: int = 0


@dataclass(frozen=True)
class Graph:
    """A Manipulation Relationship Graph: boxes and scored relation edges."""

    nodes: tuple[GraphNode, ...]
    edges: tuple[GraphEdge, ...]
    method: str = "gt"
    checkpoint: str = ""
    threshold: float = 0.0


@dataclass(frozen=True)
class TaskRequest:
    """The task a person points at: a GT triplet and the image boxes of its two objects."""

    triplet: Triplet
    subject_box: Box
    object_box: Box


@dataclass(frozen=True)
class EpisodeInfo:
    """The identity of an episode, written as the ``episode`` metadata record."""

    episode_id: str
    scene: str
    split: str
    method: str
    seed: int
    parent_id: str = ""
    checkpoints: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class SceneObject:
    """One instantiated object: its identity, generated model and initial table pose."""

    index: int
    name: str  # e.g. "bowl_1", unique within the scene, the name of its frame in /tf
    category: str
    kind: str  # "tool" or "food"
    params: Mapping[str, float]
    model: "ObjectModel"
    pose: Pose  # placement before settling (world frame; z = 0 is the table top)
    beads: int = 0
    crumbs: int = 0


@dataclass(frozen=True)
class Scene:
    """A concrete scene: the validated spec, its objects, the GT triplets and the task."""

    spec: "SceneSpec"
    objects: tuple[SceneObject, ...]
    triplets: tuple[Triplet, ...]
    task: Triplet


#: The fixed list of failure reasons of an episode's outcome ("" on success).
FAILURE_REASONS: tuple[str, ...] = (
    "not recognised",
    "unreachable",
    "grasp slipped",
    "dropped",
    "predicate not met",
    "physics unstable",
)


@dataclass(frozen=True)
class Outcome:
    """Stage 8's result: recognised, success, the predicate's measurements and thresholds."""

    relation: Relation
    recognised: bool
    success: bool
    measurements: Mapping[str, float] = field(default_factory=dict)
    thresholds: Mapping[str, float] = field(default_factory=dict)
    failure_reason: str = ""  # one of FAILURE_REASONS, "" on success
    message: str = ""


if TYPE_CHECKING:  # pragma: no cover - imports for annotations only
    from mrg_pipeline.scene.library.model import ObjectModel
    from mrg_pipeline.scene.spec import SceneSpec


@dataclass(frozen=True)
class Recognition:
    """Stage 4's result: whether the MRG holds the pointed-at task, and the edge that matched."""

    recognised: bool
    matched_edge: int | None = None  # index into Graph.edges
    subject_box: Box | None = None  # the matched edge's predicted boxes (these drive the next stages)
    object_box: Box | None = None
    score: float = 0.0
    iou_threshold: float = 0.5
    message: str = ""
