"""Open an episode for replay: its identity, its stages and the small context topics.

Replay reads a file twice through :class:`~mrg_pipeline.record.reader.EpisodeReader`: first
the few small topics every view needs to give the other messages their meaning
(:data:`CONTEXT_TOPICS`: the URDF, the scene, the stage events, the calibration, both graphs, the task),
which skips the image chunks, then every message in log order. Topics the file does not hold
are simply absent from the context (``None``) and from the replay.

The *stage* timeline
--------------------
Perception happens at one instant of simulation time (capture, MRG, recognition, affordance
and planning all carry the capture's time), so sim time alone cannot step through the
pipeline. The ``stage`` timeline is a sequence over :data:`PIPELINE_STAGES` (the order of
``mrg_pipeline.episode.STAGES``; stage names the file has beyond these follow in the order
seen). A message of a *product* topic (:data:`TOPIC_STAGE`) gets the index of the stage that
produced it; a message of a continuous topic (``/tf``, joint states, sim state) gets the first
stage, in that order, whose recorded ``[start, end]`` sim-time span holds its log time, or else
the last stage that ended before it (0 when the file has no stage events).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any, Iterable, Sequence

from mrg_pipeline.record import topics
from mrg_pipeline.record.foxglove import ros2_string_from_cdr
from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.record.reader import EpisodeReader

#: The pipeline's stage order (the same as ``mrg_pipeline.episode.STAGES``).
PIPELINE_STAGES: tuple[str, ...] = (
    "scene", "capture", "mrg", "recognition", "affordance", "motion", "execute", "outcome",
)

#: The stage that produces each product topic.
TOPIC_STAGE: dict[str, str] = {
    topics.ROBOT_DESCRIPTION: "scene",
    topics.SCENE: "scene",
    topics.GT_MRG: "scene",
    topics.CAMERA_COLOR: "capture",
    topics.CAMERA_DEPTH: "capture",
    topics.CAMERA_CALIBRATION: "capture",
    topics.MRG_GRAPH: "mrg",
    topics.TASK: "recognition",
    topics.AFFORDANCE: "affordance",
    topics.MOTION_PLAN: "motion",
    topics.OUTCOME: "outcome",
}

#: Small topics read before the replay proper.
CONTEXT_TOPICS: frozenset[str] = frozenset(
    {topics.ROBOT_DESCRIPTION, topics.SCENE, topics.STAGE, topics.CAMERA_CALIBRATION, topics.GT_MRG, topics.TASK,
     topics.MRG_GRAPH}
)


@dataclass(frozen=True)
class StageSpan:
    """One ``/stage`` event."""

    name: str
    status: str
    start_ns: int
    end_ns: int
    wall_s: float
    message: str

    @staticmethod
    def from_msg(msg: mrg_pb2.StageEvent) -> "StageSpan":
        return StageSpan(msg.stage, msg.status, int(msg.start_ns), int(msg.end_ns), float(msg.wall_s), msg.message)


class StageTimeline:
    """Maps messages to indices of the ``stage`` timeline (see the module docstring)."""

    def __init__(self, spans: Iterable[StageSpan]) -> None:
        self.spans: tuple[StageSpan, ...] = tuple(spans)
        names = list(PIPELINE_STAGES)
        for span in self.spans:
            if span.name not in names:
                names.append(span.name)
        self.names: tuple[str, ...] = tuple(names)
        self._index = {name: i for i, name in enumerate(self.names)}
        # one span per stage name (the last event of a name wins), in stage order
        by_name = {span.name: span for span in self.spans}
        self._ordered = sorted(by_name.values(), key=lambda s: self._index[s.name])

    def index_of(self, name: str) -> int:
        """The timeline index of a stage name (unknown names go after the known ones)."""
        return self._index.get(name, len(self.names))

    def index_at(self, topic: str, log_time_ns: int) -> int:
        """The stage index of a message of ``topic`` logged at ``log_time_ns``."""
        product = TOPIC_STAGE.get(topic)
        if product is not None:
            return self._index[product]
        for span in self._ordered:
            if span.start_ns <= log_time_ns <= span.end_ns:
                return self._index[span.name]
        before = [s for s in self._ordered if s.end_ns < log_time_ns]
        if before:
            return max(self._index[s.name] for s in before)
        return 0


@dataclass
class EpisodeContext:
    """What replay knows of an episode before logging its messages."""

    path: str
    partial: bool
    problem: str
    episode: dict[str, str]
    result: dict[str, str]
    counts: dict[str, int]
    stages: StageTimeline
    scene: mrg_pb2.Scene | None = None
    calibration: Any | None = None  # foxglove.CameraCalibration
    gt_graph: mrg_pb2.Graph | None = None
    graph: mrg_pb2.Graph | None = None
    task: mrg_pb2.Task | None = None
    urdf: str = ""
    notes: list[str] = field(default_factory=list)

    @property
    def total_messages(self) -> int:
        return sum(self.counts.values())

    @property
    def missing_topics(self) -> list[str]:
        """The topics of DESIGN §8 this file does not hold, in the table's order."""
        return [t for t in topics.SCHEMAS if self.counts.get(t, 0) == 0]

    @property
    def label(self) -> str:
        """A short name for the recording: episode id and method."""
        ident = self.episode.get("episode_id") or os.path.basename(self.path)
        method = self.episode.get("method", "")
        return f"{ident} ({method})" if method else ident

    @property
    def robot_name(self) -> str:
        """The ``<robot name>`` of the URDF ("" without one)."""
        try:
            return ET.fromstring(self.urdf).get("name", "") if self.urdf else ""
        except ET.ParseError:
            return ""

    def object_name(self, index: int) -> str:
        """The scene name of object ``index`` (``obj<index>`` without a scene)."""
        if self.scene is not None and 0 <= index < len(self.scene.objects):
            return self.scene.objects[index].name
        return f"obj{index}"


def open_episode(path: str | os.PathLike[str]) -> tuple[EpisodeReader, EpisodeContext]:
    """Open ``path`` and read its context topics. Raises ``RecordingError`` for an unreadable file."""
    reader = EpisodeReader(path)
    spans: list[StageSpan] = []
    ctx_fields: dict[str, Any] = {}
    held = set(reader.topics())
    wanted = CONTEXT_TOPICS & held
    if wanted:
        for item in reader.messages(topics=wanted):
            msg = item.message
            if item.topic == topics.STAGE:
                spans.append(StageSpan.from_msg(msg))
            elif item.topic == topics.SCENE:
                ctx_fields.setdefault("scene", msg)
            elif item.topic == topics.CAMERA_CALIBRATION:
                ctx_fields.setdefault("calibration", msg)
            elif item.topic == topics.GT_MRG:
                ctx_fields["gt_graph"] = msg
            elif item.topic == topics.MRG_GRAPH:
                ctx_fields["graph"] = msg
            elif item.topic == topics.TASK:
                ctx_fields["task"] = msg
            elif item.topic == topics.ROBOT_DESCRIPTION and isinstance(msg, (bytes, bytearray)):
                ctx_fields.setdefault("urdf", ros2_string_from_cdr(msg))
    ctx = EpisodeContext(
        path=str(reader.path),
        partial=reader.partial,
        problem=reader.problem,
        episode=reader.episode,
        result=reader.result,
        counts=reader.counts(),
        stages=StageTimeline(spans),
        **ctx_fields,
    )
    return reader, ctx


def stage_names(ctx: EpisodeContext) -> Sequence[str]:
    """The stage timeline's names, index order."""
    return ctx.stages.names
