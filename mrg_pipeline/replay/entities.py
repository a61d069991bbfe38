"""Entity paths and timeline names of a replay recording (one table for logger, blueprint, tests).

Spatial data lives in named coordinate frames (Rerun ≥ 0.41): ``/tf`` carries the episode's
transforms (parent frame ← child frame, as in the file), every 3-D entity declares the frame it
is drawn in, and the camera overlays are drawn in the pinhole's image-plane frame.
"""

from __future__ import annotations

from typing import Final

APPLICATION_ID: Final[str] = "mrg-replay"

#: Timeline of simulation time (a duration from the episode's t = 0).
TIMELINE_SIM: Final[str] = "sim_time"
#: Timeline of the pipeline stage (a sequence: index into the stage order, see load.py).
TIMELINE_STAGE: Final[str] = "stage"

WORLD_FRAME: Final[str] = "world"

# -- 3-D
TF: Final[str] = "/tf"
ROBOT: Final[str] = "/robot"
WORLD: Final[str] = "/world"
OBJECTS: Final[str] = "/world/objects"
BEADS: Final[str] = "/world/beads"
CRUMBS: Final[str] = "/world/crumbs"
GRASP_POINT: Final[str] = "/world/affordance/grasp_point"
GRASP_AXIS: Final[str] = "/world/affordance/grasp_axis"
EFFECT_POINT: Final[str] = "/world/affordance/effect_point"
WAYPOINTS: Final[str] = "/world/motion/waypoints"
PLANNED_PATH: Final[str] = "/world/motion/planned_tool_path"
TOOL_PATH: Final[str] = "/world/motion/tool_path"

# -- camera (the pinhole on CAMERA, images and overlays in its image plane)
CAMERA: Final[str] = "/camera"
COLOR: Final[str] = "/camera/color"
DEPTH: Final[str] = "/camera/depth"
GT_BOXES: Final[str] = "/camera/gt_boxes"
PRED_BOXES: Final[str] = "/camera/mrg/boxes"
PRED_EDGES: Final[str] = "/camera/mrg/edges"
AFFORDANCE: Final[str] = "/camera/affordance"
AFFORDANCE_MASK: Final[str] = "/camera/affordance/mask"
AFFORDANCE_POINTS: Final[str] = "/camera/affordance/points"

# -- graphs
GRAPH_PRED: Final[str] = "/graph/predicted"
GRAPH_GT: Final[str] = "/graph/gt"

# -- plots
PLOTS: Final[str] = "/plots"
JOINTS: Final[str] = "/plots/joints"
PLANNED_JOINTS: Final[str] = "/plots/planned_joints"
GRIPPER: Final[str] = "/plots/gripper/opening_m"
IK: Final[str] = "/plots/ik"
MEASUREMENTS: Final[str] = "/plots/outcome"

# -- text
LOG_STAGES: Final[str] = "/log/stages"
LOG_OUTCOME: Final[str] = "/log/outcome"
LOG_REPLAY: Final[str] = "/log/replay"
LOG_PLAN: Final[str] = "/log/motion"


#: The frame of the pinhole's image plane, child of the episode's camera frame. One name for
#: every episode, so that one blueprint serves recordings whose camera frames differ.
IMAGE_PLANE_FRAME: Final[str] = "replay_image_plane"
