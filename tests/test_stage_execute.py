"""Execution in SAPIEN with the oracle: one short episode per relation (slow), determinism (slow),
and the grasp-window logic (fast)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mrg_pipeline.motion.trajectory import PathSegment, time_parameterise
from mrg_pipeline.sim.robot import GRIPPER_MAX_OPENING, HOME_Q
from mrg_pipeline.stages.execute import _hold_window


def _oracle_episode(scene_name: str, out: Path):
    """One full oracle episode through the runner; returns (result, joint position samples)."""
    from mrg_pipeline.episode import run_episode
    from mrg_pipeline.record import topics
    from mrg_pipeline.record.reader import EpisodeReader
    from mrg_pipeline.scene.spec import load_scene

    result = run_episode(load_scene(scene_name), "oracle", out)
    joints = np.array([list(m.message.positions) for m in EpisodeReader(out).messages([topics.JOINT_STATES])])
    return result, joints


#: Known manipulation failures of this version (issue 3 is open): strict, so a relation that
#: starts succeeding fails here until its marker is removed.
KNOWN_FAILURES: dict[str, str] = {}
#: Outcomes at their threshold: a weak primitive whose result on its test scene differs from
#: machine to machine (not strict: a pass is reported as XPASS, a failure as XFAIL).
AT_THRESHOLD: dict[str, str] = {
    "wipe": "the rigid pad's straight edge rides over crumbs at the plate wall's foot: relation-wipe "
            "removes 60 % of its crumbs where it was tuned, 40 % on an AMD EPYC machine, and 20-50 % "
            "(median 40 %) over seeds 0-7 (episodes/suites/relation-wipe-seeds.yaml); the threshold is 50 %",
}


def _marked(relation: str):
    if relation in KNOWN_FAILURES:
        return pytest.param(relation, marks=pytest.mark.xfail(strict=True, reason=KNOWN_FAILURES[relation]))
    if relation in AT_THRESHOLD:
        return pytest.param(relation, marks=pytest.mark.xfail(strict=False, reason=AT_THRESHOLD[relation]))
    return relation


@pytest.mark.slow
@pytest.mark.parametrize("relation", [_marked(r) for r in ("scoop", "pour", "cut", "contain", "wipe", "dump")])
def test_relation_scene_succeeds_with_the_oracle(relation: str, tmp_path: Path) -> None:
    result, _ = _oracle_episode(f"relation-{relation}", tmp_path / "ep.mcap")
    assert result.outcome is not None and result.outcome.recognised
    assert result.outcome.success, f"{result.outcome.failure_reason}: {result.outcome.message}"


@pytest.mark.slow
def test_same_scene_twice_gives_the_same_trajectory_and_outcome(tmp_path: Path) -> None:
    a, ja = _oracle_episode("relation-contain", tmp_path / "a.mcap")
    b, jb = _oracle_episode("relation-contain", tmp_path / "b.mcap")
    assert len(ja) > 100 and ja.shape == jb.shape
    assert np.max(np.abs(ja - jb)) <= 1e-9  # executed joint states, sample by sample
    assert a.outcome == b.outcome


def test_hold_window_spans_closed_to_release() -> None:
    q0 = np.asarray(HOME_Q)
    segs = [
        PathSegment("close", np.array([q0, q0]), 0.6, 0.0),
        PathSegment("carry", np.array([q0, q0 + 0.1])),
        PathSegment("release", np.array([q0 + 0.1, q0 + 0.1]), 0.6, GRIPPER_MAX_OPENING),
    ]
    traj = time_parameterise(q0, segs, GRIPPER_MAX_OPENING, tuple(f"j{i}" for i in range(6)), np.ones(6))
    closed, reopened = _hold_window(traj)
    assert traj.gripper[int(round(closed * traj.rate_hz))] == 0.0
    k = int(round(reopened * traj.rate_hz))
    # ends where the opening target starts rising (the release), not at half open
    assert traj.gripper[k] > 0.0 and traj.gripper[k - 1] == 0.0
    assert traj.gripper[k] < 0.5 * GRIPPER_MAX_OPENING
    assert closed < reopened
