"""Re-scoring an archive under other criteria, k, IoU and MRG threshold, against hand-worked values.

The archive: six episodes derived from the synthetic one. Every GT graph has two triplets,
(cup pour bowl) and (cup contain bowl); every MRG has the same two edges over the same boxes,
pour (score 0.81, unless said) and contain (0.12), threshold 0.3; the task is the pour.

    episode  pour score  subject box          recognised  measurement fraction_in_target  success
    e1       0.81        GT                   yes         0.80                            yes
    e2       0.81        GT                   yes         0.55                            yes
    e3       0.81        GT                   yes         0.30                            no (predicate)
    e4       0.81        GT                   yes         —  (unreachable: never executed)  no
    e5       0.25        GT                   no          —                                no
    e6       0.81        IoU 0.5 with GT      yes         0.70                            yes
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from mrg_pipeline.outcome.criteria import DEFAULT_CRITERIA_FILE, load_criteria
from mrg_pipeline.record import topics
from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.record.synthetic import write_synthetic_episode
from mrg_pipeline.scoring.archive import EpisodeRecord, load
from mrg_pipeline.scoring.redecide import Settings, decide, recognised_again
from mrg_pipeline.scoring.sample_archive import rewrite_episode
from mrg_pipeline.scoring.tables import Report, ScoreOptions, score

# measurement, recognised, success, failure reason, pour score, shrink the subject box
EPISODES = {
    "e1": (0.80, True, True, "", 0.81, False),
    "e2": (0.55, True, True, "", 0.81, False),
    "e3": (0.30, True, False, "predicate not met", 0.81, False),
    "e4": (None, True, False, "unreachable", 0.81, False),
    "e5": (None, False, False, "not recognised", 0.25, False),
    "e6": (0.70, True, True, "", 0.81, True),
}


def variant(measurement, recognised, success, reason, pour_score, shrink):
    def transform(topic, msg):
        if topic == topics.MRG_GRAPH:
            g = mrg_pb2.Graph()
            g.CopyFrom(msg)
            g.edges[0].score = pour_score
            if shrink:  # (180,150,299,329) -> (180,150,299,239): 120x90 of 120x180, IoU exactly 0.5
                g.nodes[0].box.y1 = 239
            return g
        if topic == topics.TASK:
            t = mrg_pb2.Task()
            t.CopyFrom(msg)
            t.recognised = recognised
            if not recognised:
                t.ClearField("matched_edge")
            return t
        if topic == topics.OUTCOME:
            o = mrg_pb2.Outcome(recognised=recognised, success=success, relation=msg.relation,
                                relation_name=msg.relation_name, failure_reason=reason)
            if measurement is not None:
                o.measurements["fraction_in_target"] = measurement
                o.thresholds["min_fraction_in_target"] = 0.5
            return o
        return msg

    return transform


@pytest.fixture(scope="module")
def arch(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("redecide")
    base = write_synthetic_episode(root / "base" / "base.mcap", steps=5, image_every=100).path
    for name, spec in EPISODES.items():
        rewrite_episode(base, root / "archive" / f"{name}.mcap", variant(*spec), info={"episode_id": name})
    return root / "archive"


@pytest.fixture(scope="module")
def items(arch):
    return load([arch], jobs=1)


def criteria_file(tmp_path: Path, pour_min: float) -> Path:
    """The default criteria with pour's ``min_fraction_in_target`` replaced."""
    data = {r.label: dict(t) for r, t in load_criteria().thresholds.items()}
    data["pour"] = {"min_fraction_in_target": pour_min}
    p = tmp_path / f"criteria_{pour_min}.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def run(items, **kw) -> Report:
    settings = Settings(**{k: kw.pop(k) for k in ("mrg_threshold", "criteria") if k in kw},
                        iou=kw.get("iou"))
    return score(items, ScoreOptions(settings=settings, **kw))


def counts(report: Report):
    t = report.total
    return (t.trr.successes, t.trr.n), (t.tc.successes, t.tc.n)


def test_as_recorded(items):
    report = run(items, ks=(1, 2))
    assert counts(report) == ((5, 6), (3, 6))
    assert report.redecided.recognition_redecided == report.redecided.success_redecided == 0
    rr = dict(report.total.rr)
    # top-1 is the pour edge in every episode (e5's 0.25 still beats contain's 0.12): 6 of 12 GT
    assert (rr[1].matched, rr[1].total) == (6, 12) and rr[1].value == 0.5
    # top-2 adds contain: 12 of 12 (e6's subject box is at IoU 0.5 exactly, which matches)
    assert (rr[2].matched, rr[2].total) == (12, 12)


def test_other_k_and_the_graph_constraint(items):
    rr = dict(run(items, ks=(1, 2, 5), per_pair=1).total.rr)
    # one relation per (cup, bowl) pair: only the pour edge survives, at any k
    assert [(rr[k].matched, rr[k].total) for k in (1, 2, 5)] == [(6, 12), (6, 12), (6, 12)]


def test_other_criteria_redecide_success_from_the_measurements(items, tmp_path):
    stricter = run(items, criteria=load_criteria(criteria_file(tmp_path, 0.6)))
    # ≥ 0.6: e1 (0.80) and e6 (0.70) pass, e2 (0.55) now fails; e3 fails; e4 and e5 have no measurements
    assert counts(stricter) == ((5, 6), (2, 6))
    s = stricter.redecided
    assert (s.success_redecided, s.success_changed, s.recognition_redecided) == (4, 1, 0)
    looser = run(items, criteria=load_criteria(criteria_file(tmp_path, 0.25)))
    assert counts(looser) == ((5, 6), (4, 6))  # e3 (0.30) passes now
    assert looser.redecided.success_changed == 1
    same = run(items, criteria=load_criteria(DEFAULT_CRITERIA_FILE))
    assert counts(same) == ((5, 6), (3, 6)) and same.redecided.success_changed == 0
    assert any("success re-decided" in line for line in stricter.redecided.lines(Settings(criteria=load_criteria())))


def test_other_mrg_threshold_redecides_recognition(items):
    r = run(items, mrg_threshold=0.8)  # every 0.81 pour edge passes, e5's 0.25 does not: as recorded
    assert counts(r) == ((5, 6), (3, 6))
    assert (r.redecided.recognition_redecided, r.redecided.recognition_changed) == (6, 0)
    r = run(items, mrg_threshold=0.9)  # no pour edge passes: nothing recognised, nothing succeeds
    assert counts(r) == ((0, 6), (0, 6))
    assert r.redecided.recognition_changed == 5 and r.redecided.success_changed == 3
    r = run(items, mrg_threshold=0.2)  # e5 becomes recognised but was never executed
    assert counts(r) == ((6, 6), (3, 6))
    assert r.redecided.never_executed == 1
    assert any("lower bound" in line for line in r.redecided.lines(Settings(mrg_threshold=0.2)))


def test_other_iou_redecides_recognition_and_matching(items):
    r = run(items, ks=(2,), iou=0.6)
    # e6's subject box (IoU 0.5) fails both its triplets and its recognition
    rr = dict(r.total.rr)
    assert (rr[2].matched, rr[2].total) == (10, 12)
    assert counts(r) == ((4, 6), (2, 6))
    assert r.redecided.recognition_changed == 1


def test_decide_uses_the_online_recognition_rule(items):
    records = {i.episode_id: i for i in items if isinstance(i, EpisodeRecord)}
    e6 = records["e6"]
    assert recognised_again(e6, None, None) and recognised_again(e6, None, 0.5)
    assert not recognised_again(e6, None, 0.51)
    d = decide(records["e2"], Settings(criteria=load_criteria()))
    assert d.success and d.success_redecided and not d.success_changed
    d = decide(records["e4"], Settings(criteria=load_criteria()))
    assert not d.success and not d.success_redecided  # unreachable: nothing to re-decide from
