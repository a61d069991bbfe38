from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class Vec2(_message.Message):
    __slots__ = ("x", "y")
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    x: float
    y: float
    def __init__(self, x: _Optional[float] = ..., y: _Optional[float] = ...) -> None: ...

class Vec3(_message.Message):
    __slots__ = ("x", "y", "z")
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    Z_FIELD_NUMBER: _ClassVar[int]
    x: float
    y: float
    z: float
    def __init__(self, x: _Optional[float] = ..., y: _Optional[float] = ..., z: _Optional[float] = ...) -> None: ...

class Quat(_message.Message):
    __slots__ = ("w", "x", "y", "z")
    W_FIELD_NUMBER: _ClassVar[int]
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    Z_FIELD_NUMBER: _ClassVar[int]
    w: float
    x: float
    y: float
    z: float
    def __init__(self, w: _Optional[float] = ..., x: _Optional[float] = ..., y: _Optional[float] = ..., z: _Optional[float] = ...) -> None: ...

class Pose(_message.Message):
    __slots__ = ("position", "orientation")
    POSITION_FIELD_NUMBER: _ClassVar[int]
    ORIENTATION_FIELD_NUMBER: _ClassVar[int]
    position: Vec3
    orientation: Quat
    def __init__(self, position: _Optional[_Union[Vec3, _Mapping]] = ..., orientation: _Optional[_Union[Quat, _Mapping]] = ...) -> None: ...

class Box(_message.Message):
    __slots__ = ("x0", "y0", "x1", "y1")
    X0_FIELD_NUMBER: _ClassVar[int]
    Y0_FIELD_NUMBER: _ClassVar[int]
    X1_FIELD_NUMBER: _ClassVar[int]
    Y1_FIELD_NUMBER: _ClassVar[int]
    x0: float
    y0: float
    x1: float
    y1: float
    def __init__(self, x0: _Optional[float] = ..., y0: _Optional[float] = ..., x1: _Optional[float] = ..., y1: _Optional[float] = ...) -> None: ...

class Triplet(_message.Message):
    __slots__ = ("subject", "relation", "relation_name", "object")
    SUBJECT_FIELD_NUMBER: _ClassVar[int]
    RELATION_FIELD_NUMBER: _ClassVar[int]
    RELATION_NAME_FIELD_NUMBER: _ClassVar[int]
    OBJECT_FIELD_NUMBER: _ClassVar[int]
    subject: int
    relation: int
    relation_name: str
    object: int
    def __init__(self, subject: _Optional[int] = ..., relation: _Optional[int] = ..., relation_name: _Optional[str] = ..., object: _Optional[int] = ...) -> None: ...

class Part(_message.Message):
    __slots__ = ("name", "affordance")
    NAME_FIELD_NUMBER: _ClassVar[int]
    AFFORDANCE_FIELD_NUMBER: _ClassVar[int]
    name: str
    affordance: str
    def __init__(self, name: _Optional[str] = ..., affordance: _Optional[str] = ...) -> None: ...

class Interior(_message.Message):
    __slots__ = ("shape", "pose", "radius", "bottom_radius", "size", "depth", "volume_m3")
    SHAPE_FIELD_NUMBER: _ClassVar[int]
    POSE_FIELD_NUMBER: _ClassVar[int]
    RADIUS_FIELD_NUMBER: _ClassVar[int]
    BOTTOM_RADIUS_FIELD_NUMBER: _ClassVar[int]
    SIZE_FIELD_NUMBER: _ClassVar[int]
    DEPTH_FIELD_NUMBER: _ClassVar[int]
    VOLUME_M3_FIELD_NUMBER: _ClassVar[int]
    shape: str
    pose: Pose
    radius: float
    bottom_radius: float
    size: Vec3
    depth: float
    volume_m3: float
    def __init__(self, shape: _Optional[str] = ..., pose: _Optional[_Union[Pose, _Mapping]] = ..., radius: _Optional[float] = ..., bottom_radius: _Optional[float] = ..., size: _Optional[_Union[Vec3, _Mapping]] = ..., depth: _Optional[float] = ..., volume_m3: _Optional[float] = ...) -> None: ...

class SceneObject(_message.Message):
    __slots__ = ("index", "name", "category", "kind", "split", "params", "text_params", "pose", "footprint_radius", "height", "interior", "parts", "bead_count", "crumb_count", "mass_kg")
    class ParamsEntry(_message.Message):
        __slots__ = ("key", "value")
        KEY_FIELD_NUMBER: _ClassVar[int]
        VALUE_FIELD_NUMBER: _ClassVar[int]
        key: str
        value: float
        def __init__(self, key: _Optional[str] = ..., value: _Optional[float] = ...) -> None: ...
    class TextParamsEntry(_message.Message):
        __slots__ = ("key", "value")
        KEY_FIELD_NUMBER: _ClassVar[int]
        VALUE_FIELD_NUMBER: _ClassVar[int]
        key: str
        value: str
        def __init__(self, key: _Optional[str] = ..., value: _Optional[str] = ...) -> None: ...
    INDEX_FIELD_NUMBER: _ClassVar[int]
    NAME_FIELD_NUMBER: _ClassVar[int]
    CATEGORY_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    SPLIT_FIELD_NUMBER: _ClassVar[int]
    PARAMS_FIELD_NUMBER: _ClassVar[int]
    TEXT_PARAMS_FIELD_NUMBER: _ClassVar[int]
    POSE_FIELD_NUMBER: _ClassVar[int]
    FOOTPRINT_RADIUS_FIELD_NUMBER: _ClassVar[int]
    HEIGHT_FIELD_NUMBER: _ClassVar[int]
    INTERIOR_FIELD_NUMBER: _ClassVar[int]
    PARTS_FIELD_NUMBER: _ClassVar[int]
    BEAD_COUNT_FIELD_NUMBER: _ClassVar[int]
    CRUMB_COUNT_FIELD_NUMBER: _ClassVar[int]
    MASS_KG_FIELD_NUMBER: _ClassVar[int]
    index: int
    name: str
    category: str
    kind: str
    split: str
    params: _containers.ScalarMap[str, float]
    text_params: _containers.ScalarMap[str, str]
    pose: Pose
    footprint_radius: float
    height: float
    interior: Interior
    parts: _containers.RepeatedCompositeFieldContainer[Part]
    bead_count: int
    crumb_count: int
    mass_kg: float
    def __init__(self, index: _Optional[int] = ..., name: _Optional[str] = ..., category: _Optional[str] = ..., kind: _Optional[str] = ..., split: _Optional[str] = ..., params: _Optional[_Mapping[str, float]] = ..., text_params: _Optional[_Mapping[str, str]] = ..., pose: _Optional[_Union[Pose, _Mapping]] = ..., footprint_radius: _Optional[float] = ..., height: _Optional[float] = ..., interior: _Optional[_Union[Interior, _Mapping]] = ..., parts: _Optional[_Iterable[_Union[Part, _Mapping]]] = ..., bead_count: _Optional[int] = ..., crumb_count: _Optional[int] = ..., mass_kg: _Optional[float] = ...) -> None: ...

class Scene(_message.Message):
    __slots__ = ("spec_yaml", "name", "split", "seed", "objects", "task", "relation_rules_version")
    SPEC_YAML_FIELD_NUMBER: _ClassVar[int]
    NAME_FIELD_NUMBER: _ClassVar[int]
    SPLIT_FIELD_NUMBER: _ClassVar[int]
    SEED_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_FIELD_NUMBER: _ClassVar[int]
    TASK_FIELD_NUMBER: _ClassVar[int]
    RELATION_RULES_VERSION_FIELD_NUMBER: _ClassVar[int]
    spec_yaml: str
    name: str
    split: str
    seed: int
    objects: _containers.RepeatedCompositeFieldContainer[SceneObject]
    task: Triplet
    relation_rules_version: str
    def __init__(self, spec_yaml: _Optional[str] = ..., name: _Optional[str] = ..., split: _Optional[str] = ..., seed: _Optional[int] = ..., objects: _Optional[_Iterable[_Union[SceneObject, _Mapping]]] = ..., task: _Optional[_Union[Triplet, _Mapping]] = ..., relation_rules_version: _Optional[str] = ...) -> None: ...

class GraphNode(_message.Message):
    __slots__ = ("box", "score", "object_index")
    BOX_FIELD_NUMBER: _ClassVar[int]
    SCORE_FIELD_NUMBER: _ClassVar[int]
    OBJECT_INDEX_FIELD_NUMBER: _ClassVar[int]
    box: Box
    score: float
    object_index: int
    def __init__(self, box: _Optional[_Union[Box, _Mapping]] = ..., score: _Optional[float] = ..., object_index: _Optional[int] = ...) -> None: ...

class GraphEdge(_message.Message):
    __slots__ = ("subject", "object", "relation", "relation_name", "score", "rank")
    SUBJECT_FIELD_NUMBER: _ClassVar[int]
    OBJECT_FIELD_NUMBER: _ClassVar[int]
    RELATION_FIELD_NUMBER: _ClassVar[int]
    RELATION_NAME_FIELD_NUMBER: _ClassVar[int]
    SCORE_FIELD_NUMBER: _ClassVar[int]
    RANK_FIELD_NUMBER: _ClassVar[int]
    subject: int
    object: int
    relation: int
    relation_name: str
    score: float
    rank: int
    def __init__(self, subject: _Optional[int] = ..., object: _Optional[int] = ..., relation: _Optional[int] = ..., relation_name: _Optional[str] = ..., score: _Optional[float] = ..., rank: _Optional[int] = ...) -> None: ...

class Graph(_message.Message):
    __slots__ = ("nodes", "edges", "method", "checkpoint", "threshold", "variant")
    NODES_FIELD_NUMBER: _ClassVar[int]
    EDGES_FIELD_NUMBER: _ClassVar[int]
    METHOD_FIELD_NUMBER: _ClassVar[int]
    CHECKPOINT_FIELD_NUMBER: _ClassVar[int]
    THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    VARIANT_FIELD_NUMBER: _ClassVar[int]
    nodes: _containers.RepeatedCompositeFieldContainer[GraphNode]
    edges: _containers.RepeatedCompositeFieldContainer[GraphEdge]
    method: str
    checkpoint: str
    threshold: float
    variant: str
    def __init__(self, nodes: _Optional[_Iterable[_Union[GraphNode, _Mapping]]] = ..., edges: _Optional[_Iterable[_Union[GraphEdge, _Mapping]]] = ..., method: _Optional[str] = ..., checkpoint: _Optional[str] = ..., threshold: _Optional[float] = ..., variant: _Optional[str] = ...) -> None: ...

class Task(_message.Message):
    __slots__ = ("relation", "relation_name", "subject", "object", "subject_box", "object_box", "recognised", "matched_edge", "matched_subject_box", "matched_object_box", "matched_score", "iou_threshold")
    RELATION_FIELD_NUMBER: _ClassVar[int]
    RELATION_NAME_FIELD_NUMBER: _ClassVar[int]
    SUBJECT_FIELD_NUMBER: _ClassVar[int]
    OBJECT_FIELD_NUMBER: _ClassVar[int]
    SUBJECT_BOX_FIELD_NUMBER: _ClassVar[int]
    OBJECT_BOX_FIELD_NUMBER: _ClassVar[int]
    RECOGNISED_FIELD_NUMBER: _ClassVar[int]
    MATCHED_EDGE_FIELD_NUMBER: _ClassVar[int]
    MATCHED_SUBJECT_BOX_FIELD_NUMBER: _ClassVar[int]
    MATCHED_OBJECT_BOX_FIELD_NUMBER: _ClassVar[int]
    MATCHED_SCORE_FIELD_NUMBER: _ClassVar[int]
    IOU_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    relation: int
    relation_name: str
    subject: int
    object: int
    subject_box: Box
    object_box: Box
    recognised: bool
    matched_edge: int
    matched_subject_box: Box
    matched_object_box: Box
    matched_score: float
    iou_threshold: float
    def __init__(self, relation: _Optional[int] = ..., relation_name: _Optional[str] = ..., subject: _Optional[int] = ..., object: _Optional[int] = ..., subject_box: _Optional[_Union[Box, _Mapping]] = ..., object_box: _Optional[_Union[Box, _Mapping]] = ..., recognised: _Optional[bool] = ..., matched_edge: _Optional[int] = ..., matched_subject_box: _Optional[_Union[Box, _Mapping]] = ..., matched_object_box: _Optional[_Union[Box, _Mapping]] = ..., matched_score: _Optional[float] = ..., iou_threshold: _Optional[float] = ...) -> None: ...

class ObjectAffordance(_message.Message):
    __slots__ = ("object_index", "role", "box", "mask_png", "mask_ref", "grasp_point_px", "grasp_point", "grasp_axis", "effect_point_px", "effect_point", "effect_part")
    OBJECT_INDEX_FIELD_NUMBER: _ClassVar[int]
    ROLE_FIELD_NUMBER: _ClassVar[int]
    BOX_FIELD_NUMBER: _ClassVar[int]
    MASK_PNG_FIELD_NUMBER: _ClassVar[int]
    MASK_REF_FIELD_NUMBER: _ClassVar[int]
    GRASP_POINT_PX_FIELD_NUMBER: _ClassVar[int]
    GRASP_POINT_FIELD_NUMBER: _ClassVar[int]
    GRASP_AXIS_FIELD_NUMBER: _ClassVar[int]
    EFFECT_POINT_PX_FIELD_NUMBER: _ClassVar[int]
    EFFECT_POINT_FIELD_NUMBER: _ClassVar[int]
    EFFECT_PART_FIELD_NUMBER: _ClassVar[int]
    object_index: int
    role: str
    box: Box
    mask_png: bytes
    mask_ref: str
    grasp_point_px: Vec2
    grasp_point: Vec3
    grasp_axis: Vec3
    effect_point_px: Vec2
    effect_point: Vec3
    effect_part: str
    def __init__(self, object_index: _Optional[int] = ..., role: _Optional[str] = ..., box: _Optional[_Union[Box, _Mapping]] = ..., mask_png: _Optional[bytes] = ..., mask_ref: _Optional[str] = ..., grasp_point_px: _Optional[_Union[Vec2, _Mapping]] = ..., grasp_point: _Optional[_Union[Vec3, _Mapping]] = ..., grasp_axis: _Optional[_Union[Vec3, _Mapping]] = ..., effect_point_px: _Optional[_Union[Vec2, _Mapping]] = ..., effect_point: _Optional[_Union[Vec3, _Mapping]] = ..., effect_part: _Optional[str] = ...) -> None: ...

class Affordance(_message.Message):
    __slots__ = ("objects", "labels", "method", "checkpoint")
    OBJECTS_FIELD_NUMBER: _ClassVar[int]
    LABELS_FIELD_NUMBER: _ClassVar[int]
    METHOD_FIELD_NUMBER: _ClassVar[int]
    CHECKPOINT_FIELD_NUMBER: _ClassVar[int]
    objects: _containers.RepeatedCompositeFieldContainer[ObjectAffordance]
    labels: _containers.RepeatedScalarFieldContainer[str]
    method: str
    checkpoint: str
    def __init__(self, objects: _Optional[_Iterable[_Union[ObjectAffordance, _Mapping]]] = ..., labels: _Optional[_Iterable[str]] = ..., method: _Optional[str] = ..., checkpoint: _Optional[str] = ...) -> None: ...

class Waypoint(_message.Message):
    __slots__ = ("name", "target", "reached", "position_error_m", "angle_error_rad", "joints", "reached_ok")
    NAME_FIELD_NUMBER: _ClassVar[int]
    TARGET_FIELD_NUMBER: _ClassVar[int]
    REACHED_FIELD_NUMBER: _ClassVar[int]
    POSITION_ERROR_M_FIELD_NUMBER: _ClassVar[int]
    ANGLE_ERROR_RAD_FIELD_NUMBER: _ClassVar[int]
    JOINTS_FIELD_NUMBER: _ClassVar[int]
    REACHED_OK_FIELD_NUMBER: _ClassVar[int]
    name: str
    target: Pose
    reached: Pose
    position_error_m: float
    angle_error_rad: float
    joints: _containers.RepeatedScalarFieldContainer[float]
    reached_ok: bool
    def __init__(self, name: _Optional[str] = ..., target: _Optional[_Union[Pose, _Mapping]] = ..., reached: _Optional[_Union[Pose, _Mapping]] = ..., position_error_m: _Optional[float] = ..., angle_error_rad: _Optional[float] = ..., joints: _Optional[_Iterable[float]] = ..., reached_ok: _Optional[bool] = ...) -> None: ...

class JointTrajectory(_message.Message):
    __slots__ = ("times_ns", "positions", "velocities")
    TIMES_NS_FIELD_NUMBER: _ClassVar[int]
    POSITIONS_FIELD_NUMBER: _ClassVar[int]
    VELOCITIES_FIELD_NUMBER: _ClassVar[int]
    times_ns: _containers.RepeatedScalarFieldContainer[int]
    positions: _containers.RepeatedScalarFieldContainer[float]
    velocities: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, times_ns: _Optional[_Iterable[int]] = ..., positions: _Optional[_Iterable[float]] = ..., velocities: _Optional[_Iterable[float]] = ...) -> None: ...

class MotionPlan(_message.Message):
    __slots__ = ("primitive", "joint_names", "waypoints", "trajectory", "reachable", "error", "position_tolerance_m", "angle_tolerance_rad")
    PRIMITIVE_FIELD_NUMBER: _ClassVar[int]
    JOINT_NAMES_FIELD_NUMBER: _ClassVar[int]
    WAYPOINTS_FIELD_NUMBER: _ClassVar[int]
    TRAJECTORY_FIELD_NUMBER: _ClassVar[int]
    REACHABLE_FIELD_NUMBER: _ClassVar[int]
    ERROR_FIELD_NUMBER: _ClassVar[int]
    POSITION_TOLERANCE_M_FIELD_NUMBER: _ClassVar[int]
    ANGLE_TOLERANCE_RAD_FIELD_NUMBER: _ClassVar[int]
    primitive: str
    joint_names: _containers.RepeatedScalarFieldContainer[str]
    waypoints: _containers.RepeatedCompositeFieldContainer[Waypoint]
    trajectory: JointTrajectory
    reachable: bool
    error: str
    position_tolerance_m: float
    angle_tolerance_rad: float
    def __init__(self, primitive: _Optional[str] = ..., joint_names: _Optional[_Iterable[str]] = ..., waypoints: _Optional[_Iterable[_Union[Waypoint, _Mapping]]] = ..., trajectory: _Optional[_Union[JointTrajectory, _Mapping]] = ..., reachable: _Optional[bool] = ..., error: _Optional[str] = ..., position_tolerance_m: _Optional[float] = ..., angle_tolerance_rad: _Optional[float] = ...) -> None: ...

class JointStates(_message.Message):
    __slots__ = ("stamp_ns", "names", "positions", "velocities", "efforts", "gripper_opening_m")
    STAMP_NS_FIELD_NUMBER: _ClassVar[int]
    NAMES_FIELD_NUMBER: _ClassVar[int]
    POSITIONS_FIELD_NUMBER: _ClassVar[int]
    VELOCITIES_FIELD_NUMBER: _ClassVar[int]
    EFFORTS_FIELD_NUMBER: _ClassVar[int]
    GRIPPER_OPENING_M_FIELD_NUMBER: _ClassVar[int]
    stamp_ns: int
    names: _containers.RepeatedScalarFieldContainer[str]
    positions: _containers.RepeatedScalarFieldContainer[float]
    velocities: _containers.RepeatedScalarFieldContainer[float]
    efforts: _containers.RepeatedScalarFieldContainer[float]
    gripper_opening_m: float
    def __init__(self, stamp_ns: _Optional[int] = ..., names: _Optional[_Iterable[str]] = ..., positions: _Optional[_Iterable[float]] = ..., velocities: _Optional[_Iterable[float]] = ..., efforts: _Optional[_Iterable[float]] = ..., gripper_opening_m: _Optional[float] = ...) -> None: ...

class NamedPose(_message.Message):
    __slots__ = ("name", "pose")
    NAME_FIELD_NUMBER: _ClassVar[int]
    POSE_FIELD_NUMBER: _ClassVar[int]
    name: str
    pose: Pose
    def __init__(self, name: _Optional[str] = ..., pose: _Optional[_Union[Pose, _Mapping]] = ...) -> None: ...

class SimState(_message.Message):
    __slots__ = ("stamp_ns", "objects", "bead_positions", "bead_owners", "crumb_positions")
    STAMP_NS_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_FIELD_NUMBER: _ClassVar[int]
    BEAD_POSITIONS_FIELD_NUMBER: _ClassVar[int]
    BEAD_OWNERS_FIELD_NUMBER: _ClassVar[int]
    CRUMB_POSITIONS_FIELD_NUMBER: _ClassVar[int]
    stamp_ns: int
    objects: _containers.RepeatedCompositeFieldContainer[NamedPose]
    bead_positions: _containers.RepeatedScalarFieldContainer[float]
    bead_owners: _containers.RepeatedScalarFieldContainer[int]
    crumb_positions: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, stamp_ns: _Optional[int] = ..., objects: _Optional[_Iterable[_Union[NamedPose, _Mapping]]] = ..., bead_positions: _Optional[_Iterable[float]] = ..., bead_owners: _Optional[_Iterable[int]] = ..., crumb_positions: _Optional[_Iterable[float]] = ...) -> None: ...

class Outcome(_message.Message):
    __slots__ = ("recognised", "success", "relation", "relation_name", "measurements", "thresholds", "failure_reason", "message")
    class MeasurementsEntry(_message.Message):
        __slots__ = ("key", "value")
        KEY_FIELD_NUMBER: _ClassVar[int]
        VALUE_FIELD_NUMBER: _ClassVar[int]
        key: str
        value: float
        def __init__(self, key: _Optional[str] = ..., value: _Optional[float] = ...) -> None: ...
    class ThresholdsEntry(_message.Message):
        __slots__ = ("key", "value")
        KEY_FIELD_NUMBER: _ClassVar[int]
        VALUE_FIELD_NUMBER: _ClassVar[int]
        key: str
        value: float
        def __init__(self, key: _Optional[str] = ..., value: _Optional[float] = ...) -> None: ...
    RECOGNISED_FIELD_NUMBER: _ClassVar[int]
    SUCCESS_FIELD_NUMBER: _ClassVar[int]
    RELATION_FIELD_NUMBER: _ClassVar[int]
    RELATION_NAME_FIELD_NUMBER: _ClassVar[int]
    MEASUREMENTS_FIELD_NUMBER: _ClassVar[int]
    THRESHOLDS_FIELD_NUMBER: _ClassVar[int]
    FAILURE_REASON_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    recognised: bool
    success: bool
    relation: int
    relation_name: str
    measurements: _containers.ScalarMap[str, float]
    thresholds: _containers.ScalarMap[str, float]
    failure_reason: str
    message: str
    def __init__(self, recognised: _Optional[bool] = ..., success: _Optional[bool] = ..., relation: _Optional[int] = ..., relation_name: _Optional[str] = ..., measurements: _Optional[_Mapping[str, float]] = ..., thresholds: _Optional[_Mapping[str, float]] = ..., failure_reason: _Optional[str] = ..., message: _Optional[str] = ...) -> None: ...

class StageEvent(_message.Message):
    __slots__ = ("stage", "status", "start_ns", "end_ns", "wall_s", "message")
    STAGE_FIELD_NUMBER: _ClassVar[int]
    STATUS_FIELD_NUMBER: _ClassVar[int]
    START_NS_FIELD_NUMBER: _ClassVar[int]
    END_NS_FIELD_NUMBER: _ClassVar[int]
    WALL_S_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    stage: str
    status: str
    start_ns: int
    end_ns: int
    wall_s: float
    message: str
    def __init__(self, stage: _Optional[str] = ..., status: _Optional[str] = ..., start_ns: _Optional[int] = ..., end_ns: _Optional[int] = ..., wall_s: _Optional[float] = ..., message: _Optional[str] = ...) -> None: ...
