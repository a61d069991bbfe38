"""Topic names, schema names and the schema version of the episode file (DESIGN §8).

Every topic an episode may carry is listed here with the schema of its messages, so the
writer, the reader, the scorer and the replay agree on one table. Topics are split into
*image* topics (big, written in their own chunks) and *small* topics (everything else;
what scoring reads), see :mod:`mrg_pipeline.record.writer`.
"""

from __future__ import annotations

from typing import Final, Mapping

#: Version of the episode-file contract (topics, schemas, metadata keys). Bump the major part
#: when a reader of the previous version would misread a new file.
SCHEMA_VERSION: Final[str] = "1.0"

#: Name of the metadata record written right after the header (episode identity).
META_EPISODE: Final[str] = "episode"
#: Name of the metadata record written when the file is closed (how the episode ended).
META_RESULT: Final[str] = "result"

ROBOT_DESCRIPTION: Final[str] = "/robot_description"
TF: Final[str] = "/tf"
CAMERA_COLOR: Final[str] = "/camera/color"
CAMERA_DEPTH: Final[str] = "/camera/depth"
CAMERA_CALIBRATION: Final[str] = "/camera/calibration"
SCENE: Final[str] = "/scene"
GT_MRG: Final[str] = "/gt/mrg"
TASK: Final[str] = "/task"
MRG_GRAPH: Final[str] = "/mrg/graph"
AFFORDANCE: Final[str] = "/affordance/result"
MOTION_PLAN: Final[str] = "/motion/plan"
JOINT_STATES: Final[str] = "/robot/joint_states"
SIM_STATE: Final[str] = "/sim/state"
OUTCOME: Final[str] = "/outcome"
STAGE: Final[str] = "/stage"

#: The ROS 2 schema of ``/robot_description`` (CDR-encoded, ros2msg schema text below).
ROS2_STRING_SCHEMA: Final[str] = "std_msgs/msg/String"
ROS2_STRING_SCHEMA_TEXT: Final[str] = "string data"

#: topic -> schema name (the MCAP Schema record's name).
SCHEMAS: Final[Mapping[str, str]] = {
    ROBOT_DESCRIPTION: ROS2_STRING_SCHEMA,
    TF: "foxglove.FrameTransforms",
    CAMERA_COLOR: "foxglove.CompressedImage",
    CAMERA_DEPTH: "foxglove.RawImage",
    CAMERA_CALIBRATION: "foxglove.CameraCalibration",
    SCENE: "mrg.Scene",
    GT_MRG: "mrg.Graph",
    TASK: "mrg.Task",
    MRG_GRAPH: "mrg.Graph",
    AFFORDANCE: "mrg.Affordance",
    MOTION_PLAN: "mrg.MotionPlan",
    JOINT_STATES: "mrg.JointStates",
    SIM_STATE: "mrg.SimState",
    OUTCOME: "mrg.Outcome",
    STAGE: "mrg.StageEvent",
}

ALL_TOPICS: Final[frozenset[str]] = frozenset(SCHEMAS)

#: The big topics; they are written in chunks of their own.
IMAGE_TOPICS: Final[frozenset[str]] = frozenset({CAMERA_COLOR, CAMERA_DEPTH})

#: Every topic except the images: what scoring and summaries read.
SMALL_TOPICS: Final[frozenset[str]] = ALL_TOPICS - IMAGE_TOPICS

#: The topics `mrg-score` needs (a subset of the small ones).
SCORING_TOPICS: Final[frozenset[str]] = frozenset(
    {SCENE, GT_MRG, TASK, MRG_GRAPH, OUTCOME, STAGE}
)


def is_image_topic(topic: str) -> bool:
    """Whether ``topic`` carries images (and so goes into image chunks)."""
    return topic in IMAGE_TOPICS
