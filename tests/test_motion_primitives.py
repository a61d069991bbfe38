"""Motion primitives and the planner: every relation plans in the workspace within the
residual and table limits; unreachable tasks are reported, not raised."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrg_pipeline.motion.ik import IKSolver
from mrg_pipeline.motion.plan import MotionPlan, plan
from mrg_pipeline.motion.primitives import (
    POUR_ANGLE,
    GraspVariant,
    PrimitiveInputs,
    carry,
    grasp_frame,
    held_and_target,
    rot,
    waypoints,
)
from mrg_pipeline.types import Relation

SUBJECT = (0.35, -0.15)
OBJECT = (0.40, 0.15)

#: Plausible observations for each relation: subject near (0.35, −0.15), object near (0.40, 0.15);
#: effect points at the target's top, as the affordance stage reports them.
CASES: dict[Relation, PrimitiveInputs] = {
    # spoon lying along +x, handle grasped 3 cm behind its centre, head 8 cm ahead; bowl with beads
    Relation.SCOOP: PrimitiveInputs(
        Relation.SCOOP, (SUBJECT[0] - 0.03, SUBJECT[1], 0.012), (1.0, 0.0, 0.0), (OBJECT[0], OBJECT[1], 0.06),
        held_height=0.02, target_height=0.06, target_floor_height=0.008, target_opening_radius=0.07,
        functional_offset=(0.08, 0.0, -0.002),
    ),
    # cup (r 3.5 cm, 9 cm tall) seen on its +x wall (vertical wrap-grasp axis) → rim grasp; bowl
    Relation.POUR: PrimitiveInputs(
        Relation.POUR, (SUBJECT[0] + 0.035, SUBJECT[1], 0.05), (0.0, 0.0, 1.0), (OBJECT[0], OBJECT[1], 0.06),
        held_height=0.09, target_height=0.06, target_opening_radius=0.07, functional_offset=(-0.035, 0.0, 0.04),
        held_center=(SUBJECT[0], SUBJECT[1], 0.0), held_opening_radius=0.035,
    ),
    # knife along +x, blade centre 11 cm ahead and toward its edge (−y); apple 7 cm tall
    Relation.CUT: PrimitiveInputs(
        Relation.CUT, (SUBJECT[0] - 0.05, SUBJECT[1], 0.02), (1.0, 0.0, 0.0), (OBJECT[0], OBJECT[1], 0.07),
        held_height=0.02, target_height=0.07, functional_offset=(0.11, -0.012, -0.015), functional_half_width=0.016,
    ),
    # contain: the held body is the item (an apple at the subject's place), the target the bowl
    Relation.CONTAIN: PrimitiveInputs(
        Relation.CONTAIN, (SUBJECT[0], SUBJECT[1], 0.07), (1.0, 0.0, 0.0), (OBJECT[0], OBJECT[1], 0.07),
        held_height=0.07, target_height=0.07, target_opening_radius=0.08,
    ),
    # brush: handle grasped, bristles 5 cm ahead and 3 cm below; plate (r 10 cm, surface 1.2 cm)
    Relation.WIPE: PrimitiveInputs(
        Relation.WIPE, (SUBJECT[0], SUBJECT[1], 0.03), (1.0, 0.0, 0.0), (OBJECT[0], OBJECT[1], 0.02),
        held_height=0.03, target_height=0.02, target_floor_height=0.008, target_opening_radius=0.10, functional_offset=(0.05, 0.0, -0.03),
    ),
    # pan held by its handle along +x, contents centre 10 cm ahead; bowl
    Relation.DUMP: PrimitiveInputs(
        Relation.DUMP, (SUBJECT[0] - 0.10, SUBJECT[1], 0.04), (1.0, 0.0, 0.0), (OBJECT[0], OBJECT[1], 0.07),
        held_height=0.05, target_height=0.07, target_opening_radius=0.08, functional_offset=(0.10, 0.0, -0.03),
    ),
}


@pytest.fixture(scope="module")
def solver() -> IKSolver:
    return IKSolver()


@pytest.fixture(scope="module")
def plans(solver: IKSolver) -> dict[Relation, MotionPlan]:
    return {rel: plan(inputs, solver=solver) for rel, inputs in CASES.items()}


@pytest.mark.parametrize("relation", list(Relation), ids=lambda r: r.label)
def test_plans_reachable_within_residuals(plans: dict[Relation, MotionPlan], relation: Relation) -> None:
    p = plans[relation]
    assert p.reachable, p.error
    assert p.error == "" and p.primitive == relation.label and p.trajectory is not None
    names = [w.name for w in p.waypoints]
    assert names[:4] == ["pre_grasp", "descend", "close", "lift"]
    assert len(names) == len(waypoints(CASES[relation], GraspVariant()))
    for w in p.waypoints:
        assert w.accepted and w.position_error_m <= 0.005 and w.angle_error_rad <= math.radians(3.0), w.name


@pytest.mark.parametrize("relation", list(Relation), ids=lambda r: r.label)
def test_tool_path_above_table(plans: dict[Relation, MotionPlan], solver: IKSolver, relation: Relation) -> None:
    traj = plans[relation].trajectory
    assert traj is not None
    for q in traj.positions[::10]:
        assert solver.forward(q).p[2] >= 0.01
        assert solver.clearance(q) >= 0.001
    for w in plans[relation].waypoints:
        if not w.waypoint.contact:
            assert w.reached_pose.p[2] >= 0.01, w.name


@pytest.mark.parametrize("relation", list(Relation), ids=lambda r: r.label)
def test_trajectory_within_limits_and_through_waypoints(plans: dict[Relation, MotionPlan], solver: IKSolver, relation: Relation) -> None:
    p = plans[relation]
    traj = p.trajectory
    assert traj is not None and traj.joint_names == solver.joint_names
    assert np.all(np.abs(traj.velocities) <= solver.velocity_limits + 1e-9)
    assert np.array_equal(traj.positions[0], np.asarray(p.start_q))
    assert np.array_equal(traj.positions[-1], np.asarray(p.waypoints[-1].q))
    # gripper: open until the close waypoint, then closed (contain: opened again at release)
    assert traj.gripper[0] == pytest.approx(0.096)
    assert traj.gripper.min() == 0.0
    assert (traj.gripper[-1] == pytest.approx(0.096)) == (relation is Relation.CONTAIN)


def test_plan_is_deterministic(solver: IKSolver) -> None:
    a = plan(CASES[Relation.CUT], solver=solver)
    b = plan(CASES[Relation.CUT], solver=IKSolver())
    assert a.trajectory is not None and b.trajectory is not None
    assert np.max(np.abs(a.trajectory.positions - b.trajectory.positions)) <= 1e-12
    assert a.variant == b.variant


def test_unreachable_reported_not_raised(solver: IKSolver) -> None:
    far = PrimitiveInputs(
        Relation.SCOOP, (1.2, 0.0, 0.012), (1.0, 0.0, 0.0), (OBJECT[0], OBJECT[1], 0.01),
        held_height=0.02, target_height=0.06, target_opening_radius=0.07, functional_offset=(0.08, 0.0, 0.0),
    )
    p = plan(far, solver=solver)
    assert not p.reachable and p.trajectory is None
    assert "waypoint 'pre_grasp'" in p.error and "mm" in p.error
    assert not p.waypoints[-1].accepted and p.waypoints[-1].position_error_m > 0.005


def test_target_below_table_is_unreachable(solver: IKSolver) -> None:
    sunk = PrimitiveInputs(
        Relation.CUT, (0.30, -0.15, 0.02), (1.0, 0.0, 0.0), (0.40, 0.15, -0.2),
        held_height=0.02, target_height=-0.2, functional_offset=(0.11, -0.012, -0.015),
    )
    p = plan(sunk, solver=solver)
    assert not p.reachable and "unreachable" in p.error


def test_top_down_grasp_closes_across_the_axis() -> None:
    inputs = CASES[Relation.SCOOP]
    g = grasp_frame(inputs)
    assert np.allclose(g.r[:, 2], (0, 0, -1))
    assert abs(g.r[:, 0] @ np.asarray(inputs.grasp_axis)) < 1e-12  # fingers close across the handle
    assert g.p[2] == pytest.approx(max(inputs.grasp_point[2] - 0.005, 0.013))
    assert np.allclose(g.r.T @ g.r, np.eye(3)) and np.linalg.det(g.r) == pytest.approx(1.0)


def test_rim_grasp_for_containers() -> None:
    from dataclasses import replace

    from mrg_pipeline.motion.primitives.base import RIM_HALF_WALL, RIM_PINCH_DEPTH

    inputs = replace(CASES[Relation.POUR], grasp_part="wrap-grasp")  # a bowl's wall, no handle
    g = grasp_frame(inputs)
    centre = np.asarray(inputs.held_center)
    radial = (g.p - centre)[:2]
    assert np.linalg.norm(radial) == pytest.approx(inputs.held_opening_radius - RIM_HALF_WALL)
    assert abs(g.r[:2, 0] @ radial) == pytest.approx(np.linalg.norm(radial), rel=0.03)  # closing across the wall
    assert g.p[2] == pytest.approx(inputs.held_height - RIM_PINCH_DEPTH)


def test_carry_moves_body_point_rigidly() -> None:
    g = grasp_frame(CASES[Relation.POUR])
    q = rot(np.array([0.0, 1.0, 0.0]), 1.9)
    b0, target = np.array([0.3, -0.1, 0.09]), np.array([0.4, 0.15, 0.09])
    pose = carry(g, q, b0, target)
    m = pose.matrix()
    moved = m[:3, 3] + m[:3, :3] @ g.r.T @ (b0 - g.p)  # rigid in the hand
    assert np.allclose(moved, target, atol=1e-12)


def test_small_cup_is_held_across_its_body_from_the_side() -> None:
    from dataclasses import replace

    inputs = replace(CASES[Relation.POUR], held_body_radius=0.036)
    g = grasp_frame(inputs)
    assert abs(g.r[2, 2]) < 1e-9 and abs(g.r[2, 0]) < 1e-9  # horizontal approach and closing
    assert np.allclose(g.p[:2], inputs.held_center[:2]) and g.p[2] == pytest.approx(0.045)


def test_pour_lip_over_target() -> None:
    inputs = CASES[Relation.POUR]
    wps = {w.name: w for w in waypoints(inputs, GraspVariant())}
    tilt = wps["tilt"].tool_pose.matrix()
    g = grasp_frame(inputs)
    opening = np.asarray(inputs.grasp_point) + np.asarray(inputs.functional_offset)
    up = tilt[:3, :3] @ g.r.T @ np.array([0.0, 0.0, 1.0])  # the cup's axis after the tilt
    assert math.degrees(math.acos(up[2])) == pytest.approx(math.degrees(POUR_ANGLE))
    centre = tilt[:3, 3] + tilt[:3, :3] @ g.r.T @ (opening - g.p)
    assert np.hypot(*(centre[:2] - np.asarray(OBJECT))) < inputs.target_opening_radius


def test_held_and_target() -> None:
    assert held_and_target(Relation.CONTAIN) == ("object", "subject")
    assert held_and_target(Relation.POUR) == ("subject", "object")


def test_cut_edge_down_and_pressed_deep_enough() -> None:
    from mrg_pipeline.motion.primitives.cut import HAND_CLEARANCE, hand_lowest, handle_grasp

    inputs = CASES[Relation.CUT]
    g = grasp_frame(handle_grasp(inputs))  # the handle is held on its axis, near the blade
    wps = {w.name: w for w in waypoints(inputs, GraspVariant())}
    m = wps["press"].tool_pose.matrix()
    to_world = m[:3, :3] @ g.r.T  # the knife's rotation from rest
    edge_dir = np.array([0.0, -1.0, 0.0])  # across the handle, toward the blade centre's side
    assert (to_world @ edge_dir)[2] < -0.5  # the edge faces down (leaned, pitched tip-down)
    edge0 = np.asarray(inputs.grasp_point) + np.asarray(inputs.functional_offset) + inputs.functional_half_width * edge_dir
    edge = m[:3, 3] + to_world @ (edge0 - g.p)
    assert edge[2] <= 0.2 * inputs.target_height
    assert np.allclose(edge[:2], OBJECT, atol=1e-9)
    assert hand_lowest(wps["press"].tool_pose) >= HAND_CLEARANCE - 1e-9  # the hand clears the table
    assert wps["press"].contact and wps["press"].linear
    # the press runs down the blade's own plane
    start = wps["align"].tool_pose.matrix()[:3, 3]
    normal = to_world @ np.array([0.0, 0.0, 1.0])
    assert abs((m[:3, 3] - start) @ normal) < 1e-9 and (m[:3, 3] - start)[2] < 0


def test_cut_scales_a_tilt_across_the_handle() -> None:
    """A variant's tilt about tool y (across the handle) is scaled by CROSS_TILT_SCALE for the
    cut's grasp (a 25° tilted pinch wedged a flat handle out); a tilt about x is kept."""
    import dataclasses

    from mrg_pipeline.motion.primitives.cut import CROSS_TILT_SCALE, handle_grasp

    inputs = CASES[Relation.CUT]
    for axis, scale in (("y", CROSS_TILT_SCALE), ("x", 1.0)):
        v = GraspVariant(tilt_rad=math.radians(25.0), tilt_axis=axis)
        descend = {w.name: w for w in waypoints(inputs, v)}["descend"].tool_pose.matrix()
        want = grasp_frame(handle_grasp(inputs), dataclasses.replace(v, tilt_rad=scale * v.tilt_rad))
        assert np.allclose(descend[:3, :3], want.r, atol=1e-9) and np.allclose(descend[:3, 3], want.p, atol=1e-9)


def test_scoop_dips_to_the_floor_and_wipe_presses_the_surface() -> None:
    for rel, name in ((Relation.SCOOP, "dip"), (Relation.WIPE, "press")):
        inputs = CASES[rel]
        g = grasp_frame(inputs)
        wp = {w.name: w for w in waypoints(inputs, GraspVariant())}[name]
        m = wp.tool_pose.matrix()
        f0 = np.asarray(inputs.grasp_point) + np.asarray(inputs.functional_offset)
        q = m[:3, :3] @ g.r.T  # the held body's rotation from rest
        f = m[:3, 3] + q @ (f0 - g.p)
        if rel is Relation.SCOOP:
            # the head's lowest point (pitched past the dish's rim slope: its tip's rim, at rest
            # DISH_LIP_RATIO × f0_z high and ahead of the head point along the handle) reaches
            # the floor; the head point itself stays above it
            from mrg_pipeline.motion.primitives.scoop import DISH_LIP_RATIO
            tip = inputs.functional_tip or inputs.functional_half_length or 0.025
            dh = np.asarray(inputs.functional_offset) / np.linalg.norm(inputs.functional_offset)
            tip_rest = f0 + tip * np.array([dh[0], dh[1], 0.0]) + np.array([0.0, 0.0, (DISH_LIP_RATIO - 1.0) * f0[2]])
            low = (m[:3, 3] + q @ (tip_rest - g.p))[2]
            assert inputs.floor_height - 0.005 <= low <= inputs.floor_height + 0.005
            assert f[2] > inputs.floor_height
        else:
            assert inputs.floor_height - 0.005 <= f[2] <= inputs.floor_height + 0.011
        assert wp.contact


def test_scoop_dish_lowest_point_model() -> None:
    from mrg_pipeline.motion.primitives.scoop import _below_tip

    h, ell = 0.014, 0.03
    assert _below_tip(0.0, h, ell) == pytest.approx(h)  # level: the bottom, the bowl's depth below the rim
    assert _below_tip(math.atan(2 * h / ell) + 0.01, h, ell) == pytest.approx(0.0)  # past the rim's slope: the rim
    mid = _below_tip(math.radians(30.0), h, ell)
    assert 0.0 < mid < h
    assert _below_tip(math.radians(30.0), 0.0, ell) == 0.0  # a flat head: its tip's edge


def test_scoop_pushes_the_tip_toward_the_contents_along_the_floor(monkeypatch) -> None:
    import dataclasses

    import importlib

    scoop_mod = importlib.import_module("mrg_pipeline.motion.primitives.scoop")
    monkeypatch.setattr(scoop_mod, "DIP", False)  # the push along the floor (not the default)
    base = CASES[Relation.SCOOP]
    cp = (OBJECT[0] - 0.03, OBJECT[1] - 0.01, 0.012)  # beads settled toward the base
    inputs = dataclasses.replace(base, contents_point=cp)
    g = grasp_frame(inputs)
    wps = {w.name: w for w in waypoints(inputs, GraspVariant())}
    assert wps["dip"].contact and wps["push"].contact and wps["push"].linear
    f0 = np.asarray(inputs.grasp_point) + np.asarray(inputs.functional_offset)
    tip = inputs.functional_tip or inputs.functional_half_length or 0.025
    dh = np.asarray(inputs.functional_offset) / np.linalg.norm(inputs.functional_offset)
    from mrg_pipeline.motion.primitives.scoop import DISH_LIP_RATIO

    tip_rest = f0 + tip * np.array([dh[0], dh[1], 0.0]) + np.array([0.0, 0.0, (DISH_LIP_RATIO - 1.0) * f0[2]])

    def tip_at(name: str) -> np.ndarray:
        m = wps[name].tool_pose.matrix()
        return m[:3, 3] + (m[:3, :3] @ g.r.T) @ (tip_rest - g.p)

    start, end = tip_at("dip"), tip_at("push")
    toward = np.asarray(cp[:2]) - np.asarray(OBJECT)
    toward /= np.linalg.norm(toward)
    assert (end[:2] - start[:2]) @ toward > 0.01  # pushed toward the contents' side
    assert np.linalg.norm(end[:2] - np.asarray(cp[:2])) < 0.012  # ends at the contents
    assert abs(start[2] - end[2]) < 1e-6 and abs(end[2] - inputs.floor_height) < 0.003  # along the floor


def test_contain_food_opens_narrow_and_tilted_grasp_keeps_the_fingers_off_the_table() -> None:
    from mrg_pipeline.motion.primitives.contain import FOOD_MAX_Y_TILT, FOOD_OPENING_MARGIN, FOOD_TIP_CLEARANCE

    # a cucumber (r 1.65 cm) lying tangentially 0.56 m from the base, put into a wok
    inputs = PrimitiveInputs(
        Relation.CONTAIN, (0.557, 0.043, 0.033), (0.13, -0.99, 0.0), (0.36, -0.10, 0.09),
        held_height=0.033, target_height=0.09, target_floor_height=0.006, target_opening_radius=0.097,
        functional_half_width=0.0178, functional_half_length=0.064, held_center=(0.556, 0.042, 0.0), grasp_part="body",
    )
    width = 2 * 0.0178 + FOOD_OPENING_MARGIN
    for variant in (GraspVariant(), GraspVariant(tilt_rad=math.radians(45), tilt_axis="y")):
        wps = waypoints(inputs, variant)
        opens = [w for w in wps if w.gripper == "open"]
        assert opens and all(w.opening == pytest.approx(width) for w in opens)
    wps = {w.name: w for w in waypoints(inputs, GraspVariant(tilt_rad=math.radians(45), tilt_axis="y"))}
    m = wps["descend"].tool_pose.matrix()
    assert math.acos(-m[2, 2]) == pytest.approx(FOOD_MAX_Y_TILT)  # the tilt clamped
    tips = [m[:3, 3] + s * 0.5 * width * m[:3, 0] + 0.01 * m[:3, 2] for s in (-1.0, 1.0)]
    assert min(t[2] for t in tips) >= FOOD_TIP_CLEARANCE - 1e-9


def test_teapot_side_lip_alternatives_keep_the_approach_off_vertical() -> None:
    from mrg_pipeline.motion.primitives import ACTION_VARIANTS
    from mrg_pipeline.motion.primitives.base import shoulder_pinch

    # a teapot (opening r 3.5 cm, body r 5.7 cm, 9 cm tall) held by its loop handle, poured into a wok
    inputs = PrimitiveInputs(
        Relation.POUR, (0.412, -0.093, 0.066), (-0.055, -0.195, 0.979), (0.361, 0.050, 0.089),
        held_height=0.0914, target_height=0.089, target_floor_height=0.0055, target_opening_radius=0.090,
        functional_offset=(-0.027, -0.097, 0.003), held_center=(0.400, -0.168, 0.0), held_opening_radius=0.0345,
        held_body_radius=0.0573,
    )
    assert shoulder_pinch(inputs) and ACTION_VARIANTS[Relation.POUR] == 12

    def approach_up(action: int) -> float:
        wps = {w.name: w for w in waypoints(inputs, GraspVariant(action=action))}
        return float(wps["tilt"].tool_pose.matrix()[2, 2])

    assert approach_up(0) > 0.99  # over the lip opposite the pinch: straight up
    assert approach_up(4) < 0.95 and approach_up(8) < 0.95  # over a lip turned ±45°


def test_scoop_climbs_the_wall_while_levelling(monkeypatch) -> None:
    import dataclasses

    import importlib

    scoop_mod = importlib.import_module("mrg_pipeline.motion.primitives.scoop")
    monkeypatch.setattr(scoop_mod, "DIP", False)  # the push's climb (not the default)
    from mrg_pipeline.motion.primitives.scoop import CLIMB_STEPS

    base = CASES[Relation.SCOOP]
    cp = (OBJECT[0] - 0.03, OBJECT[1] - 0.01, 0.012)
    for offset_z, dish in ((-0.002, True), (-0.009, False)):  # spoon head (a dish), fork head (flat)
        inputs = dataclasses.replace(base, contents_point=cp, functional_offset=(0.08, 0.0, offset_z))
        g = grasp_frame(inputs)
        wps = {w.name: w for w in waypoints(inputs, GraspVariant())}
        dh = np.array([1.0, 0.0, 0.0])  # the handle's direction at rest (grasp axis +x)
        names = ["level"] + [f"climb{k}" for k in range(1, CLIMB_STEPS + 1)]
        pts = [wps[n].tool_pose.matrix() for n in names]
        # the head's direction (tip-down pitch = −its z) and a point fixed to the tool
        pitch = [-float((m[:3, :3] @ g.r.T @ dh)[2]) for m in pts]
        assert all(wps[n].contact and wps[n].linear for n in names[1:])
        assert all(b < a + 1e-9 for a, b in zip(pitch, pitch[1:]))  # levels as it climbs
        assert pitch[-1] == pytest.approx(0.0, abs=1e-6)  # level at the top
        from mrg_pipeline.motion.primitives.scoop import DEFAULT_TIP, DISH_LIP_RATIO

        f0 = np.asarray(inputs.grasp_point) + np.asarray(inputs.functional_offset)
        tip_rest = f0 + DEFAULT_TIP * dh
        tip_rest[2] = DISH_LIP_RATIO * f0[2] if dish else 0.0
        tip = [m[:3, 3] + (m[:3, :3] @ g.r.T) @ (tip_rest - g.p) for m in pts]
        assert all(b[2] > a[2] - 1e-9 for a, b in zip(tip, tip[1:])) and tip[-1][2] > tip[0][2] + 0.02  # up the wall
        out = [float(np.linalg.norm(t[:2] - np.asarray(OBJECT))) for t in tip]
        assert all(b > a - 1e-9 for a, b in zip(out, out[1:]))  # toward the wall, not away from it
        assert wps["scoop_lift"].dwell_s >= 1.0


def _dish_tip(inputs: PrimitiveInputs):
    """The held dish's tip (its rim DEFAULT_TIP ahead of the head's centroid along the +x handle,
    DISH_LIP_RATIO × the centroid's height up) as a function of a tool pose's matrix."""
    from mrg_pipeline.motion.primitives.scoop import DEFAULT_TIP, DISH_LIP_RATIO

    g = grasp_frame(inputs)
    f0 = np.asarray(inputs.grasp_point) + np.asarray(inputs.functional_offset)
    tip_rest = f0 + DEFAULT_TIP * np.array([1.0, 0.0, 0.0])
    tip_rest[2] = DISH_LIP_RATIO * f0[2]
    return lambda m: m[:3, 3] + (m[:3, :3] @ g.r.T) @ (tip_rest - g.p)


def test_scoop_dips_into_the_bed_sweeps_scoops_along_the_opening_and_lifts_out_tipped_up() -> None:
    import dataclasses

    from mrg_pipeline.motion.primitives.scoop import (
        DEFAULT_TIP, DIP_DEPTH, DIP_FLOOR_MIN, DIP_OUT, DIP_SWEEP, DIP_SWEEP_REACH, DIP_SWEEP_SLOPE, DISH_LIP_RATIO,
        HOLD_PITCH, LIFT_STEPS, _below_tip,
    )

    base = CASES[Relation.SCOOP]
    surf = 0.045
    inputs = dataclasses.replace(base, contents_point=(OBJECT[0], OBJECT[1], surf), functional_offset=(0.08, 0.0, -0.002))
    g = grasp_frame(inputs)
    wps = {w.name: w for w in waypoints(inputs, GraspVariant())}
    dh = np.array([1.0, 0.0, 0.0])  # the handle's direction at rest (grasp axis +x)
    h = DISH_LIP_RATIO * (inputs.grasp_point[2] + inputs.functional_offset[2])
    tip_of = _dish_tip(inputs)

    def tip_pitch(name: str) -> tuple[np.ndarray, float]:
        m = wps[name].tool_pose.matrix()
        return tip_of(m), -float((m[:3, :3] @ g.r.T @ dh)[2])

    (dip, th), (sw, th_w), (sc, th_s) = tip_pitch("dip"), tip_pitch("sweep"), tip_pitch("scoop")
    theta = math.asin(th)
    # the head's lowest point DIP_DEPTH under the seen surface (not below DIP_FLOOR_MIN)
    low = dip[2] - _below_tip(theta, h, DEFAULT_TIP)
    assert low == pytest.approx(max(surf - DIP_DEPTH, DIP_FLOOR_MIN), abs=1e-6)
    assert all(wps[n].contact and wps[n].linear for n in ("dip", "sweep", "scoop"))
    # the sweep: forward along the head's direction (away from the base here), rising at
    # DIP_SWEEP_SLOPE, at the dip's pitch, by a fraction of DIP_SWEEP, the tip within
    # DIP_SWEEP_REACH of the radius
    c = np.array([OBJECT[0], OBJECT[1]])
    d = c / np.linalg.norm(c)
    step = sw - dip
    run = float(step[:2] @ d)
    assert step[2] == pytest.approx(run * math.tan(DIP_SWEEP_SLOPE), abs=1e-9) and th_w == pytest.approx(th, abs=1e-6)
    assert run in [pytest.approx(f * DIP_SWEEP, abs=1e-9) for f in (1.0, 0.75, 0.5, 0.25)]
    assert np.linalg.norm(step[:2] - float(step[:2] @ d) * d) < 1e-9
    assert np.linalg.norm(sw[:2] - c) <= DIP_SWEEP_REACH * inputs.target_opening_radius + 1e-9
    # the scoop moves along the opening's normal (forward and up), at the dip's pitch, until the
    # tip is DIP_OUT over the surface
    move = sc - sw
    assert th_s == pytest.approx(th, abs=1e-6)
    fwd = np.linalg.norm(move[:2])
    assert move[2] > 0 and math.atan2(fwd, move[2]) == pytest.approx(theta, abs=1e-3)
    assert sc[2] == pytest.approx(surf + DIP_OUT, abs=1e-6) or sc[2] < surf + DIP_OUT
    # lifted out in steps, tipped up at the end, held 1 s
    zs = [tip_pitch(f"lift{k}")[0][2] for k in range(1, LIFT_STEPS + 1)]
    assert all(b > a for a, b in zip([sc[2]] + zs, zs))
    assert tip_pitch("scoop_lift")[1] == pytest.approx(math.sin(HOLD_PITCH), abs=1e-6)
    assert wps["scoop_lift"].dwell_s >= 1.0


def test_scoop_sweep_is_shortened_by_its_reach_and_left_out_where_none_fits(monkeypatch) -> None:
    """The sweep takes the longest of 1, ¾, ½, ¼ of DIP_SWEEP that clears and keeps the tip
    within DIP_SWEEP_REACH of the opening's radius from its centre; where none does, none."""
    import dataclasses
    import importlib

    scoop_mod = importlib.import_module("mrg_pipeline.motion.primitives.scoop")
    inputs = dataclasses.replace(CASES[Relation.SCOOP], contents_point=(OBJECT[0], OBJECT[1], 0.045),
                                 functional_offset=(0.08, 0.0, -0.002))
    tip_of = _dish_tip(inputs)
    c = np.array([OBJECT[0], OBJECT[1]])
    S, R = scoop_mod.DIP_SWEEP, inputs.target_opening_radius

    def tips(reach: float) -> tuple[float, float | None]:
        """The dip's tip's distance from the centre, and the sweep's length (None: no sweep)."""
        monkeypatch.setattr(scoop_mod, "DIP_SWEEP_REACH", reach)
        wps = {w.name: w.tool_pose.matrix() for w in waypoints(inputs, GraspVariant())}
        tip = {n: tip_of(m) for n, m in wps.items()}
        r = float(np.linalg.norm(tip["dip"][:2] - c))
        return r, None if "sweep" not in tip else float(np.linalg.norm(tip["sweep"][:2] - tip["dip"][:2]))

    r, free = tips(1.0)
    assert free is not None and any(free == pytest.approx(f * S, abs=1e-9) for f in (1.0, 0.75, 0.5))
    assert tips((r + free - 0.2 * S) / R)[1] == pytest.approx(free - 0.25 * S, abs=1e-9)  # a step shorter
    assert tips((r + 0.2 * S) / R)[1] is None  # not even ¼ fits


def test_scoop_dip_fallback_rung_models_the_wall_from_the_container_floor() -> None:
    """Actions from len(SCOOP_YAWS) on (tried after every variant of the first) model the wall's
    cone from the container's floor under the bed (DIP_FLOOR_MIN over the table), not from the
    observed floor (the bed's surface): the same dip depth at a flatter pitch."""
    import dataclasses

    from mrg_pipeline.motion.primitives.scoop import DIP_DEPTH, DIP_FLOOR_MIN, SCOOP_YAWS

    base = CASES[Relation.SCOOP]
    surf = 0.024  # a bed of beads: the observed floor is its surface
    inputs = dataclasses.replace(base, target_floor_height=surf, contents_point=(OBJECT[0], OBJECT[1], surf),
                                 target_opening_radius=0.05)  # a small deep bowl (rim 6 cm)
    g = grasp_frame(inputs)
    dh = np.array([1.0, 0.0, 0.0])

    def dip(action: int) -> tuple[list[str], float, float]:
        wps = waypoints(inputs, GraspVariant(action=action))
        m = {w.name: w for w in wps}["dip"].tool_pose.matrix()
        q = m[:3, :3] @ g.r.T
        return [w.name for w in wps], math.asin(-float((q @ dh)[2])), float(m[2, 3])

    names0, th0, _ = dip(0)
    names1, th1, _ = dip(len(SCOOP_YAWS))
    assert "tip_down" in names0 and "tip_down" not in names1
    assert th1 < th0 - math.radians(3.0)
    assert surf - DIP_DEPTH < DIP_FLOOR_MIN  # both dips go down to DIP_FLOOR_MIN (the bed's bottom)


def test_scoop_rung_yaws_point_the_head_sideways() -> None:
    """Actions from 2·len(SCOOP_YAWS) on (tried after every other variant) are the fallback
    rung with the head yawed by RUNG_YAWS from the direction away from the base."""
    import dataclasses

    from mrg_pipeline.motion.primitives import ACTION_VARIANTS
    from mrg_pipeline.motion.primitives.scoop import RUNG_YAWS, SCOOP_YAWS

    assert ACTION_VARIANTS[Relation.SCOOP] == 2 * len(SCOOP_YAWS) + len(RUNG_YAWS)
    base = CASES[Relation.SCOOP]
    inputs = dataclasses.replace(base, contents_point=(OBJECT[0], OBJECT[1], 0.024))
    c = np.array([OBJECT[0], OBJECT[1]])

    def heading(action: int) -> float:
        wps = {w.name: w for w in waypoints(inputs, GraspVariant(action=action))}
        assert "tip_down" not in wps
        tip = np.array(wps["dip"].tool_pose.p[:2]) - np.array(wps["over"].tool_pose.p[:2])  # in along the axis
        return math.degrees(math.atan2(tip[1], tip[0]) - math.atan2(c[1], c[0]))

    for k, yaw in enumerate(RUNG_YAWS):
        assert (heading(2 * len(SCOOP_YAWS) + k) - yaw + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1.0)


def test_scoop_dip_into_a_deep_pot_takes_the_cylinder_as_its_wall(monkeypatch) -> None:
    """Where no pitch clears the cone from the floor's edge to the rim (a deep pot, its contents
    unseen), the dip is sought with the cylinder under the rim as the wall, its tip at
    DIP_POT_TIPS; a bowl's dip clears the cone and does not use them."""
    import dataclasses
    import importlib

    scoop_mod = importlib.import_module("mrg_pipeline.motion.primitives.scoop")
    base = CASES[Relation.SCOOP]
    pot = dataclasses.replace(base, target_height=0.10, target_rim_height=0.10, target_floor_height=0.0235,
                              target_opening_radius=0.05, contents_point=None)
    bowl = dataclasses.replace(base, target_floor_height=0.024, contents_point=(OBJECT[0], OBJECT[1], 0.024))

    def dip(inputs: PrimitiveInputs, tips: tuple[float, ...]) -> np.ndarray:
        monkeypatch.setattr(scoop_mod, "DIP_POT_TIPS", tips)
        return np.array({w.name: w for w in waypoints(inputs, GraspVariant(action=0))}["dip"].tool_pose.p)

    far, near = dip(pot, (0.7,)), dip(pot, (0.3,))
    c = np.array([OBJECT[0], OBJECT[1]])
    d = c / np.linalg.norm(c)  # the head points away from the base
    assert float((far[:2] - c) @ d) > float((near[:2] - c) @ d) + 0.01  # the tip further out
    assert np.allclose(dip(bowl, (0.7,)), dip(bowl, (0.3,)))


def test_scoop_flat_head_lifts_out_over_the_rim_seen_over_the_opening(monkeypatch) -> None:
    """A flat head (fork, turner) in a pan takes the rim seen over the opening
    (``target_rim_height``, the pan's handle left out) and, lifted out, moves out toward the far
    wall where that lets it be flatter (LIFT_REACH): tipped down, the beads roll off it. A dish
    keeps the target's top as its rim."""
    import dataclasses
    import importlib

    scoop_mod = importlib.import_module("mrg_pipeline.motion.primitives.scoop")
    monkeypatch.setattr(scoop_mod, "DIP_SWEEP", 0.0)  # the head at the dip's place (the sweep moves it out)
    base = CASES[Relation.SCOOP]
    pan = dict(target_height=0.062, target_floor_height=0.02, target_opening_radius=0.09,
               contents_point=(OBJECT[0], OBJECT[1], 0.023))
    flat = dataclasses.replace(base, functional_offset=(0.08, 0.0, -0.009), **pan)  # head centroid 3 mm up
    dh = np.array([1.0, 0.0, 0.0])

    def lift_pitches(inputs: PrimitiveInputs) -> list[float]:
        g = grasp_frame(inputs)
        wps = {w.name: w for w in waypoints(inputs, GraspVariant())}
        out = []
        for k in range(1, scoop_mod.LIFT_STEPS + 1):
            q = wps[f"lift{k}"].tool_pose.matrix()[:3, :3] @ g.r.T
            out.append(-float((q @ dh)[2]))  # sin of the tip-down pitch
        return out

    seen_top = lift_pitches(flat)
    seen_rim = lift_pitches(dataclasses.replace(flat, target_rim_height=0.042))
    assert seen_rim[0] < seen_top[0] - math.sin(math.radians(2.0))
    monkeypatch.setattr(scoop_mod, "LIFT_REACH", 0.0)
    in_place = lift_pitches(dataclasses.replace(flat, target_rim_height=0.042))
    assert all(a <= b + 1e-9 for a, b in zip(seen_rim, in_place)) and seen_rim[0] < in_place[0] - 1e-3
    dish = dataclasses.replace(base, **pan)
    names = lambda i: [(w.name, np.round(w.tool_pose.matrix(), 9).tolist()) for w in waypoints(i, GraspVariant())]  # noqa: E731
    assert names(dataclasses.replace(dish, target_rim_height=0.042)) == names(dish)
