"""Obstacles from observed geometry (boxes + recorded depth) and the planner's check of the hand
and held tool against them (mrg_pipeline.motion.obstacles, motion.plan). No physics."""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from mrg_pipeline.motion import obstacles as obst
from mrg_pipeline.motion.ik import IKSolver
from mrg_pipeline.motion.plan import plan
from mrg_pipeline.motion.primitives import PrimitiveInputs
from mrg_pipeline.stages.affordance import PartMask
from mrg_pipeline.types import (
    Box,
    CameraIntrinsics,
    Capture,
    Graph,
    GraphEdge,
    GraphNode,
    Pose,
    Recognition,
    Relation,
)

H = W = 200
F = 400.0
CAM_Z = 1.0


def _down_camera() -> Pose:
    """A camera 1 m above the world origin looking straight down (optical z = −world z)."""
    r = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = r, (0.0, 0.0, CAM_Z)
    return Pose.from_matrix(m)


def _pixel(x: float, y: float, z: float = 0.0) -> tuple[int, int]:
    """(u, v) of the world point (x, y, z) seen by :func:`_down_camera`."""
    d = CAM_Z - z
    return int(round(F * x / d + W / 2)), int(round(-F * y / d + H / 2))


def _capture(tops: list[tuple[float, float, float, float]]) -> Capture:
    """Depth of a table at z = 0 with square blocks (x, y, half side, height) on it."""
    depth = np.full((H, W), CAM_Z, np.float32)
    for x, y, hs, h in tops:
        (u0, v0), (u1, v1) = _pixel(x - hs, y + hs, h), _pixel(x + hs, y - hs, h)
        depth[v0:v1 + 1, u0:u1 + 1] = CAM_Z - h
    k = CameraIntrinsics(width=W, height=H, fx=F, fy=F, cx=W / 2, cy=H / 2)
    return Capture(np.zeros((H, W, 3), np.uint8), depth, k, _down_camera(), 0)


def _box(x: float, y: float, hs: float, h: float) -> Box:
    (u0, v0), (u1, v1) = _pixel(x - hs, y + hs, h), _pixel(x + hs, y - hs, h)
    return Box(u0, v0, u1, v1)


def _scene(extra_block: tuple[float, float, float, float]):
    """Subject (knife) block, object (food) block and one other block, with their nodes."""
    subject, obj = (0.0, -0.15, 0.02, 0.02), (0.0, 0.10, 0.03, 0.05)
    cap = _capture([subject, obj, extra_block])
    boxes = [_box(*b) for b in (subject, obj, extra_block)]
    graph = Graph(tuple(GraphNode(b, 1.0, k) for k, b in enumerate(boxes)), (GraphEdge(0, 1, Relation.CUT),))
    rec = Recognition(True, 0, boxes[0], boxes[1], 1.0)
    masks = [PartMask(b, np.ones((int(b.y1 - b.y0) + 1, int(b.x1 - b.x0) + 1), np.uint8)) for b in boxes[:2]]
    points = SimpleNamespace(subject_mask=masks[0], object_mask=masks[1], grasp_point=(0.0, -0.15, 0.02),
                             effect_point=(0.0, 0.10, 0.05), grasped="subject")
    return graph, rec, cap, points


def _others(obstacles) -> tuple:
    """The obstacles other than the task's target (``until_grasp``)."""
    return tuple(o for o in obstacles if not o.until_grasp)


def test_obstacle_from_another_objects_box_and_depth() -> None:
    graph, rec, cap, points = _scene((0.15, 0.0, 0.04, 0.09))
    (ob,) = _others(obst.obstacles_from_graph(graph, rec, cap, points))
    assert ob.center == pytest.approx((0.15, 0.0), abs=0.01)
    assert ob.radius == pytest.approx(0.04, abs=0.01)
    assert ob.top == pytest.approx(0.09, abs=0.005)
    assert "node 2" in ob.label


def test_flat_objects_and_supports_are_not_obstacles() -> None:
    graph, rec, cap, points = _scene((0.15, 0.0, 0.04, 0.015))  # a cloth
    assert _others(obst.obstacles_from_graph(graph, rec, cap, points)) == ()
    # a board under the food (its footprint holds the effect point) is a support
    graph, rec, cap, points = _scene((0.0, 0.10, 0.08, 0.03))
    assert _others(obst.obstacles_from_graph(graph, rec, cap, points)) == ()


def test_the_target_is_an_obstacle_until_the_grasp() -> None:
    graph, rec, cap, points = _scene((0.15, 0.0, 0.04, 0.09))
    (target,) = [o for o in obst.obstacles_from_graph(graph, rec, cap, points) if o.until_grasp]
    assert target.center == pytest.approx((0.0, 0.10), abs=0.01)  # the food block, not the knife
    assert target.radius == pytest.approx(0.03, abs=0.01) and target.top == pytest.approx(0.05, abs=0.005)
    assert target.as_dict()["until_grasp"] is True
    # a target under the grasp point (the held body rests on or in it) is none
    assert obst.target_obstacle(replace_ns(points, grasp_point=(0.0, 0.10, 0.06)), cap) is None
    # grasping the object makes the subject the target
    held_object = obst.target_obstacle(replace_ns(points, grasped="object", grasp_point=(0.0, 0.10, 0.05)), cap)
    assert held_object is None  # the knife block is 2 cm high: flat


def replace_ns(ns: SimpleNamespace, **kw) -> SimpleNamespace:
    return SimpleNamespace(**{**vars(ns), **kw})


def test_not_recognised_gives_no_obstacles() -> None:
    graph, _, cap, points = _scene((0.15, 0.0, 0.04, 0.09))
    assert obst.obstacles_from_graph(graph, Recognition(False), cap, points) == ()


def test_cylinder_from_the_seen_half_of_a_cylinder() -> None:
    ang = np.linspace(-math.pi / 2, math.pi / 2, 40)  # the half facing a camera at −x
    z = np.linspace(0.02, 0.10, 20)
    a, zz = np.meshgrid(ang, z)
    pts = np.column_stack([0.4 - 0.04 * np.cos(a.ravel()), 0.1 + 0.04 * np.sin(a.ravel()), zz.ravel()])
    ob = obst.cylinder_from_points(pts, (-0.5, 0.1))
    assert ob is not None
    assert ob.center == pytest.approx((0.4, 0.1), abs=0.005)
    assert ob.radius == pytest.approx(0.04, abs=0.005)
    assert ob.top == pytest.approx(0.10, abs=0.005)


def test_largest_component_leaves_a_neighbour_behind_a_depth_jump() -> None:
    world = np.zeros((20, 20, 3))
    world[..., 0], world[..., 1] = np.meshgrid(np.arange(20) * 0.002, np.arange(20) * 0.002)
    world[:, :12, 2] = 0.05  # this object
    world[:, 12:, 2] = 0.10  # a taller neighbour seen in the same box, 5 cm higher
    keep = np.ones((20, 20), bool)
    comp = obst.largest_component(world, keep)
    assert comp[:, :12].all() and not comp[:, 12:].any()
    others = np.zeros((20, 20), bool)
    others[:, :12] = True  # ... unless the lower part lies inside another node's box (it is that node's)
    assert obst.largest_component(world, keep, others)[:, 12:].all()


def test_hand_hits_an_obstacle_under_it_only() -> None:
    ob = obst.Obstacle((0.4, 0.0), 0.04, 0.10)
    down = np.diag([1.0, -1.0, -1.0])  # tool z (approach) pointing down
    m = np.eye(4)
    m[:3, :3] = down
    m[:3, 3] = (0.4, 0.0, 0.115)  # fingertips (1 cm beyond the tool frame) 5 mm above its top: within the margin
    assert obst.hand_hits(Pose.from_matrix(m), [ob]) is ob
    m[:3, 3] = (0.4, 0.0, 0.30)
    assert obst.hand_hits(Pose.from_matrix(m), [ob]) is None
    m[:3, 3] = (0.4, 0.2, 0.05)
    assert obst.hand_hits(Pose.from_matrix(m), [ob]) is None


def test_one_hand_model_sampled_for_obstacles_and_scoop() -> None:
    """obstacles.hand_samples samples HAND_BOXES' surfaces (all: HAND_SAMPLES, the obstacle
    check's); scoop's rim check samples the base and collar of the same boxes (not the fingers,
    closed on the handle, which the tool's own samples check)."""
    import sys

    import mrg_pipeline.motion.primitives  # noqa: F401  (registers the scoop module)

    scoop_mod = sys.modules["mrg_pipeline.motion.primitives.scoop"]
    assert np.array_equal(obst.hand_samples(), obst.HAND_SAMPLES)
    for i, (xs, ys, zs) in enumerate(obst.HAND_BOXES):
        pts = obst.hand_samples((i,))
        lo, hi = np.array([xs[0], ys[0], zs[0]]), np.array([xs[1], ys[1], zs[1]])
        assert np.all(pts >= lo - 1e-12) and np.all(pts <= hi + 1e-12)
        assert pts.min(axis=0) == pytest.approx(lo) and pts.max(axis=0) == pytest.approx(hi)
        on_face = np.isclose(pts, lo).any(axis=1) | np.isclose(pts, hi).any(axis=1)
        assert on_face.all()
    assert np.array_equal(scoop_mod.HAND_POINTS, obst.hand_samples((obst.HAND_BASE, obst.HAND_COLLAR)))
    tool = Pose((0.4, 0.1, 0.2), (0.0, 1.0, 0.0, 0.0))
    assert obst.hand_points(tool) == pytest.approx(obst.hand_points(tool, obst.HAND_SAMPLES))
    assert obst.hand_points(tool, scoop_mod.HAND_POINTS).shape == scoop_mod.HAND_POINTS.shape


def test_held_points_are_carried_rigidly() -> None:
    pts = obst.held_points((0.3, 0.0, 0.01), (0.1, 0.0, 0.0), (1.0, 0.0, 0.0), 0.05)
    assert pts[0] == pytest.approx((0.3, 0.0, 0.01)) and pts[-1] == pytest.approx((0.45, 0.0, 0.01))
    g = Pose((0.3, 0.0, 0.02), (0.0, 1.0, 0.0, 0.0))
    lifted = Pose((0.3, 0.0, 0.12), (0.0, 1.0, 0.0, 0.0))
    assert obst.carried(pts, g, lifted) == pytest.approx(pts + [0.0, 0.0, 0.10])


CUT = PrimitiveInputs(
    Relation.CUT, (0.30, -0.15, 0.02), (1.0, 0.0, 0.0), (0.40, 0.15, 0.07),
    held_height=0.02, target_height=0.07, functional_offset=(0.11, -0.012, -0.015), functional_half_width=0.016,
)


@pytest.fixture(scope="module")
def solver() -> IKSolver:
    return IKSolver()


def test_planner_rejects_a_variant_whose_hand_hits_an_obstacle(solver: IKSolver) -> None:
    free = plan(CUT, solver=solver)
    assert free.reachable and free.obstacle_warning == ""
    # an obstacle where the first variant's hand is at the press: that variant is rejected
    first = next(w for w in free.waypoints if w.name == "press").reached_pose
    hand = obst.hand_points(first)
    low = hand[np.argmin(hand[:, 2])]
    ob = obst.Obstacle((float(low[0]), float(low[1])), 0.02, 0.2, "test")
    blocked = plan(replace(CUT, obstacles=(ob,)), solver=solver)
    assert blocked.reachable
    assert blocked.variant != free.variant or blocked.obstacle_warning
    if not blocked.obstacle_warning:  # an obstacle-free variant was found: its waypoints keep clear
        assert all(obst.hand_hits(w.reached_pose, [ob]) is None for w in blocked.waypoints)


def test_the_targets_obstacle_counts_for_the_hand_only_until_the_grasp(solver: IKSolver) -> None:
    free = plan(CUT, solver=solver)
    # at the press the hand is over the target: as the target, the obstacle there is ignored
    hand = obst.hand_points(next(w for w in free.waypoints if w.name == "press").reached_pose)
    low = hand[np.argmin(hand[:, 2])]
    target = obst.Obstacle((float(low[0]), float(low[1])), 0.02, 0.2, "target", until_grasp=True)
    after = plan(replace(CUT, obstacles=(target,)), solver=solver)
    assert after.variant == free.variant and after.obstacle_warning == ""
    # over the knife it blocks every variant's descent, as any obstacle would
    over = obst.Obstacle((0.30, -0.15), 0.05, 0.5, "target over the knife", until_grasp=True)
    assert "target over the knife" in plan(replace(CUT, obstacles=(over,)), solver=solver).obstacle_warning


def test_planner_plans_without_obstacles_when_none_is_clear(solver: IKSolver) -> None:
    # a tall obstacle over the grasp: every variant's hand descends into it
    ob = obst.Obstacle((0.30, -0.15), 0.05, 0.5, "over the knife")
    p = plan(replace(CUT, obstacles=(ob,)), solver=solver)
    assert p.reachable
    assert "no variant kept clear" in p.obstacle_warning and "over the knife" in p.obstacle_warning
    assert p.obstacles == (ob,)


def test_cut_leans_further_where_the_steepest_pitch_leaves_the_hand_on_the_table() -> None:
    """paper-seen-15's observations (a far knife, a 2.8 cm banana): with the approach tilted 45°
    no pitch at the action's 30° lean keeps the hand up, and the steepest pitch (30°) leaves it
    at the table's top with the straight edge's tip ~3.5 cm under it; the blade is leaned 15°
    more at a smaller pitch instead, which keeps the hand up and the tip far higher."""
    from mrg_pipeline.motion.primitives import GraspVariant, waypoints
    from mrg_pipeline.motion.primitives.base import (
        carry,
        functional_point,
        grasp_frame,
        handle_direction,
    )
    from mrg_pipeline.motion.primitives.cut import (
        CUT_DEPTH_FRACTION,
        HAND_MIN_CLEARANCE,
        PITCHES_DEG,
        cut_rotation,
        edge_rest_direction,
        hand_lowest,
        handle_grasp,
    )

    knife = PrimitiveInputs(
        Relation.CUT, (0.5257, -0.204, 0.0215), (-0.923, -0.3832, -0.0365), (0.4562, 0.1779, 0.0278),
        held_height=0.0234, target_height=0.0278, functional_offset=(-0.1051, -0.0392, -0.0183),
        functional_half_width=0.0148, functional_half_length=0.0705, functional_tip=0.0781,
    )
    variant = GraspVariant(tilt_rad=math.radians(45))
    inp = handle_grasp(knife)
    g = grasp_frame(inp, variant)
    edge0 = functional_point(inp) + inp.functional_half_width * edge_rest_direction(inp)
    tip0 = edge0 + inp.functional_tip * handle_direction(inp)
    target = np.array([*inp.effect_point[:2], CUT_DEPTH_FRACTION * inp.target_height])
    q30, _ = cut_rotation(inp, math.radians(30), math.radians(PITCHES_DEG[-1]), 0.0)
    assert hand_lowest(carry(g, q30, edge0, target)) < 0.0  # the old fall-through

    press = next(w for w in waypoints(knife, variant) if w.name == "press").tool_pose
    assert hand_lowest(press) >= HAND_MIN_CLEARANCE
    rel = press.matrix()[:3, :3] @ g.r.T  # the knife's rotation from rest
    tip_z = float((target + rel @ (tip0 - edge0))[2])
    assert tip_z > float((target + q30 @ (tip0 - edge0))[2]) + 0.015


def test_an_obstacle_centred_in_the_held_containers_footprint_is_the_held_body() -> None:
    # a learned method's second box of the held teapot: its points beyond the task box's mask
    # give a cylinder 5 cm from the teapot's axis, inside its 5.6 cm body radius
    ob = obst.Obstacle((0.4665, -0.146), 0.016, 0.057, "node 5")
    held = SimpleNamespace(held_center=(0.470, -0.199, 0.0), held_body_radius=0.056)
    assert obst.held_body(ob, held)
    assert not obst.held_body(replace(ob, center=(0.40, -0.10)), held)  # a neighbour 11 cm away
    assert not obst.held_body(ob, SimpleNamespace(held_center=(0.470, -0.199, 0.0), held_body_radius=0.0))  # no container
