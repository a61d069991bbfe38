"""The sample archive in episodes/archive scores from a fresh clone, and re-scores under other
criteria and other k to the values worked out here from its recorded measurements."""

from __future__ import annotations

import json
from pathlib import Path

import yaml

from mrg_pipeline.cli.score import main
from mrg_pipeline.outcome.criteria import DEFAULT_CRITERIA_FILE
from mrg_pipeline.record import topics
from mrg_pipeline.record.reader import EpisodeReader
from mrg_pipeline.scoring.sample_archive import ARCHIVE_METHODS, ARCHIVE_SCENES

ARCHIVE = Path(__file__).resolve().parents[1] / "episodes" / "archive"


def _score(capsys, *args: str) -> dict:
    assert main([str(ARCHIVE), "--format", "json", "--jobs", "1", *args]) == 0
    return json.loads(capsys.readouterr().out)


def _oracle(report: dict) -> dict:
    return next(c for c in report["overall"] if c["keys"] == {"method": "oracle"})


def _recorded() -> list[tuple[int, dict, str]]:
    """(GT edge count, outcome measurements, relation) of every oracle episode, read directly."""
    out = []
    for path in sorted(ARCHIVE.glob("*_oracle.mcap")):
        msgs = {m.topic: m.message for m in EpisodeReader(path).messages([topics.GT_MRG, topics.OUTCOME])}
        out.append((len(msgs[topics.GT_MRG].edges), dict(msgs[topics.OUTCOME].measurements), msgs[topics.OUTCOME].relation_name))
    return out


def test_archive_is_small_and_complete():
    files = sorted(ARCHIVE.glob("*.mcap"))
    assert len(files) == len(ARCHIVE_SCENES) * len(ARCHIVE_METHODS)
    assert sum(f.stat().st_size for f in files) < 12 * 1024 * 1024
    assert {EpisodeReader(f).episode["split"] for f in files} == {"seen", "intra", "inter"}
    assert {EpisodeReader(f).episode["method"] for f in files} == set(ARCHIVE_METHODS)
    results = [EpisodeReader(f).result for f in files]
    assert all(r["status"] == "finished" and r["outcome"] != "not available" for r in results)  # every method ran


def test_recall_at_other_k_by_hand(capsys):
    # every oracle edge is a GT edge with score 1: the top k of an image match min(k, n) of its n GT
    recorded = _recorded()
    total = sum(n for n, _, _ in recorded)
    for k in (1, 3, 5):
        rr = _oracle(_score(capsys, "--k", str(k)))["rr"][str(k)]
        assert (rr["matched"], rr["total"]) == (sum(min(k, n) for n, _, _ in recorded), total)


def _passes(criteria: dict, relation: str, m: dict) -> bool:
    """The criteria's min_/max_ thresholds applied by hand to recorded measurements."""
    if not m:  # never executed (e.g. unreachable): no measurement, no success
        return False
    for key, value in criteria[relation].items():
        kind, name = key.split("_", 1)
        if name not in m or not (m[name] >= value if kind == "min" else m[name] <= value):
            return False
    return True


def test_success_under_other_criteria_by_hand(capsys, tmp_path):
    default = yaml.safe_load(DEFAULT_CRITERIA_FILE.read_text())
    assert _oracle(_score(capsys))["tc"]["successes"] == sum(_passes(default, r, m) for _, m, r in _recorded())
    strict = yaml.safe_load(DEFAULT_CRITERIA_FILE.read_text())
    strict["pour"]["min_fraction_in_target"] = 1.01  # no pour can pass
    strict["contain"]["max_final_speed_mps"] = 1e-9
    path = tmp_path / "strict.yaml"
    path.write_text(yaml.safe_dump(strict))
    report = _score(capsys, "--criteria", str(path))
    assert _oracle(report)["tc"]["successes"] == sum(_passes(strict, r, m) for _, m, r in _recorded())
    assert report["redecided"]
    assert any(r == "pour" and _passes(default, r, m) for _, m, r in _recorded())  # so the count must drop
    assert _oracle(report)["tc"]["successes"] < _oracle(_score(capsys))["tc"]["successes"]
