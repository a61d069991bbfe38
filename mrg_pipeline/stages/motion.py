"""Stage 6, *motion*: the affordance stage's observations → the relation's motion primitive →
a mink IK plan with a timed joint trajectory (:func:`mrg_pipeline.motion.plan.plan`).

Everything the primitive needs comes from :class:`AffordancePoints`, i.e. from the masks and
the recorded depth; nothing is read from the simulator's state. The other objects of the MRG
(nodes other than the task's subject and object) become coarse obstacles lifted from the
recorded depth (:func:`observed_obstacles`, :mod:`mrg_pipeline.motion.obstacles`), which the
planner keeps the hand and held tool clear of. Every caller (the episode runner, the oracle
suite) passes them the same way: ``plan_motion(points, q, observed_obstacles(graph, recog,
capture, points))``.
"""

from __future__ import annotations

from typing import Sequence

from mrg_pipeline.motion.obstacles import Obstacle, obstacles_from_graph
from mrg_pipeline.motion.plan import MotionPlan, plan
from mrg_pipeline.motion.primitives import PrimitiveInputs
from mrg_pipeline.stages.affordance import AffordancePoints
from mrg_pipeline.types import Capture, Graph, Recognition


def observed_obstacles(graph: Graph, recognition: Recognition, capture: Capture,
                       points: AffordancePoints) -> tuple[Obstacle, ...]:
    """The MRG's other objects as obstacles, from their boxes and the recorded depth."""
    return obstacles_from_graph(graph, recognition, capture, points)


def primitive_inputs(points: AffordancePoints, obstacles: Sequence[Obstacle] = ()) -> PrimitiveInputs:
    """Map the affordance stage's observations (and the observed obstacles) onto the
    primitive's inputs."""
    return PrimitiveInputs(
        relation=points.relation,
        grasp_point=points.grasp_point,
        grasp_axis=points.grasp_axis,
        effect_point=points.effect_point,
        held_height=points.grasped_top_z,
        target_height=points.target_top_z,
        target_rim_height=points.target_top_z if points.target_rim_z is None else points.target_rim_z,
        target_floor_height=points.target_floor_z,
        target_opening_radius=points.target_radius,
        functional_offset=points.functional_offset,
        functional_half_width=points.functional_half_width,
        functional_half_length=points.functional_half_length,
        functional_tip=points.functional_tip,
        held_center=points.held_center,
        held_opening_radius=points.held_opening_radius,
        grasp_part=points.grasp_part,
        held_body_radius=points.held_body_radius,
        contents_point=points.contents_point,
        obstacles=tuple(obstacles),
    )


def plan_motion(points: AffordancePoints, start_q: Sequence[float], obstacles: Sequence[Obstacle] = ()) -> MotionPlan:
    """Plan the task's primitive from the arm's current configuration, clear of ``obstacles``
    (never raises when the task is unreachable: the plan says so)."""
    return plan(primitive_inputs(points, obstacles), start_q)
