"""``mrg-score``: table, JSON and CSV output, the plot, exit codes and one-line errors."""

from __future__ import annotations

import csv
import io
import json
import random
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mrg_pipeline.cli.score import main
from mrg_pipeline.record import topics
from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.record.synthetic import write_synthetic_episode
from mrg_pipeline.scoring.sample_archive import rewrite_episode


def unreachable(topic, msg):
    if topic == topics.OUTCOME:
        return mrg_pb2.Outcome(recognised=True, success=False, relation=msg.relation,
                               relation_name=msg.relation_name, failure_reason="unreachable")
    return msg


def not_available(topic, msg):
    if topic in (topics.MRG_GRAPH, topics.OUTCOME):
        return None
    if topic == topics.STAGE and msg.stage == "mrg":
        return mrg_pb2.StageEvent(stage="mrg", status="not available", message="method 'arnet' is not implemented")
    return msg


@pytest.fixture(scope="module")
def arch(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("cli")
    base = write_synthetic_episode(root / "base.mcap", steps=5, image_every=100).path
    a = root / "archive"
    keep = lambda topic, msg: msg  # noqa: E731
    for split in ("seen", "intra", "inter"):
        rewrite_episode(base, a / f"oracle_{split}_ok.mcap", keep, info={"method": "oracle", "split": split})
        rewrite_episode(base, a / f"oracle_{split}_unreach.mcap", unreachable, info={"method": "oracle", "split": split})
        rewrite_episode(base, a / f"arnet_{split}.mcap", not_available, info={"method": "arnet", "split": split})
    return a


@pytest.fixture(scope="module")
def broken(arch, tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("broken")
    shutil.copytree(arch, root / "archive")
    data = (arch / "oracle_seen_ok.mcap").read_bytes()
    (root / "archive" / "cut.mcap").write_bytes(data[: len(data) // 2])
    (root / "archive" / "noise.mcap").write_bytes(random.Random(3).randbytes(3000))
    return root / "archive"


def test_table_has_the_papers_layout(arch, capsys):
    assert main([str(arch), "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("9 files, 6 episodes scored, 3 not scored (method not available)")
    for split in ("seen", "intra", "inter"):
        assert f"Table: split {split}" in out
    assert out.index("split seen") < out.index("split intra") < out.index("split inter") < out.index("Overall")
    oracle = [line for line in out.splitlines() if line.startswith("oracle")]
    assert len(oracle) == 4  # three split tables and the overall one
    # 2 episodes per split: TRR 2/2, TC 1/2; overall 6/6 and 3/6 (Wilson 3/6: 18.8–81.2)
    assert "100.0 [34.2, 100.0]" in oracle[0] and "50.0 [9.5, 90.5]" in oracle[0]
    assert "50.0 [18.8, 81.2]" in oracle[3]
    assert "RR@1" in out and "RR@3" in out and "PR@1" in out
    assert "Not scored: method not available (3 episodes)" in out
    arnet = [line for line in out.splitlines() if line.startswith("arnet")]
    assert arnet and all("–" in line for line in arnet)


def test_json_output(arch, capsys):
    assert main([str(arch), "--format", "json", "--k", "1,2,5", "--jobs", "2"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["settings"]["k"] == [1, 2, 5] and data["settings"]["iou"] == 0.5
    assert data["files"]["scored"] == 6 and data["files"]["not available"] == 3
    total = data["total"]
    assert total["trr"]["successes"] == 6 and total["tc"]["successes"] == 3 and total["tc"]["n"] == 6
    # each synthetic image: 2 GT (pour, contain), predictions pour 0.81 / contain 0.12
    assert total["rr"]["1"] == {"value": 0.5, "matched": 6, "total": 12}
    assert total["rr"]["2"]["value"] == 1.0
    assert {c["keys"]["method"] for c in data["overall"]} == {"arnet", "oracle"}
    assert len(data["not_scored"]) == 3 and all(n["reason"] == "method not available" for n in data["not_scored"])
    assert data["bytes_read"] < data["bytes_total"]


def test_csv_output_and_grouping(arch, capsys):
    assert main([str(arch), "--format", "csv", "--by", "relation"]) == 0
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    scopes = [r["scope"] for r in rows]
    assert scopes.count("total") == 1
    pour = [r for r in rows if r["scope"] == "overall" and r["relation"] == "pour"]
    assert pour and pour[0]["episodes"] == "6" and float(pour[0]["tc"]) == 0.5 and pour[0]["not_scored"] == "3"
    assert float(pour[0]["tc_low"]) == pytest.approx(0.18761, abs=1e-4)


def test_rows_by_point_choice(arch, capsys):
    assert main([str(arch), "--format", "json", "--by", "point_choice"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {c["keys"]["point_choice"] for c in data["overall"]} == {"centroid"}  # the archive's episodes: the default


def test_rows_by_machine(arch, capsys):
    assert main([str(arch), "--format", "json", "--by", "machine"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {c["keys"]["machine"] for c in data["overall"]} == {"unrecorded"}  # recorded before episodes named it


def test_rows_by_jitter(arch, capsys, tmp_path):
    def jittered(topic, msg):
        if topic == topics.SCENE:
            msg.spec_yaml += "placement_jitter: {seed: 2, radius_um: 1.0}\n"
        return msg

    shutil.copytree(arch, tmp_path / "archive")
    rewrite_episode(arch / "oracle_seen_ok.mcap", tmp_path / "archive" / "oracle_seen_ok_j2.mcap", jittered,
                    info={"method": "oracle", "split": "seen"})
    assert main([str(tmp_path / "archive"), "--format", "json", "--by", "jitter,method"]) == 0
    oracle = {c["keys"]["jitter"]: c for c in json.loads(capsys.readouterr().out)["cells"] if c["keys"]["method"] == "oracle"}
    assert set(oracle) == {"none", "2"}  # the archive's scenes run as written, and the one jittered copy
    assert oracle["2"]["episodes"] == 1 and oracle["none"]["episodes"] == 6


def test_redecided_results_are_announced(arch, capsys, tmp_path):
    assert main([str(arch), "--mrg-threshold", "0.9"]) == 0
    out = capsys.readouterr().out
    assert "re-decided: recognition re-decided from the recorded edges (MRG threshold 0.9): 6 episodes, 6 changed" in out


def test_plot_writes_a_png(arch, tmp_path, capsys):
    out = tmp_path / "overall.png"
    assert main([str(arch), "--plot", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 5000
    assert "wrote" in capsys.readouterr().err


def test_bad_files_are_listed_and_strict_fails(broken, capsys):
    assert main([str(broken)]) == 0
    out = capsys.readouterr().out
    assert "1 not MCAP, 1 partial" in out
    assert "noise.mcap" in out and "cut.mcap" in out
    assert main([str(broken), "--strict"]) == 1
    assert "--strict" in capsys.readouterr().err


@pytest.mark.parametrize("args, needle", [
    (["/nonexistent/dir"], "could be read"),
    (["{arch}", "--k", "0"], "--k"),
    (["{arch}", "--k", "a,b"], "--k"),
    (["{arch}", "--iou", "1.5"], "--iou"),
    (["{arch}", "--by", "colour"], "--by"),
    (["{arch}", "--format", "xml"], "--format"),
    (["{arch}", "--criteria", "/nonexistent.yaml"], "--criteria"),
    (["{arch}", "--criteria", "{bad_criteria}"], "pour"),
    (["{arch}", "--plot", "/nonexistent/dir/x.png"], "--plot"),
    (["{noise}"], "not an MCAP file"),
])
def test_errors_are_one_line(arch, broken, tmp_path, capsys, args, needle):
    bad = tmp_path / "bad.yaml"
    bad.write_text("pour: {min_fraction_in_target: lots}\n")
    argv = [a.format(arch=arch, bad_criteria=bad, noise=broken / "noise.mcap") for a in args]
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mrg-score: error: ") and needle in lines[0]
    assert captured.out == ""


def test_console_script(arch):
    exe = Path(sys.executable).with_name("mrg-score")
    if not exe.exists():
        pytest.skip("mrg-score console script not installed (pip install -e .)")
    proc = subprocess.run([str(exe), str(arch), "--format", "json"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and json.loads(proc.stdout)["files"]["scored"] == 6
