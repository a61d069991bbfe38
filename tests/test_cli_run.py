"""``mrg-run`` on bad input: one line on stderr, non-zero exit, and no file left behind."""

from __future__ import annotations

import pytest

from mrg_pipeline.cli.run import main


def _bad_scene(tmp_path, text: str) -> str:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return str(path)


CASES = {
    "unknown scene": (lambda t: ["--scene", "no-such-scene"], "unknown scene 'no-such-scene'"),
    "missing file": (lambda t: ["--scene", str(t / "missing.yaml")], "no such file"),
    "unknown key": (lambda t: ["--scene", _bad_scene(t, "name: x\nobjects: [{category: cup}]\nlighting: dim\n")], "lighting: unknown key"),
    "unknown category": (lambda t: ["--scene", _bad_scene(t, "name: x\nobjects: [{category: spork}]\n")], "objects[0].category: unknown category 'spork'"),
    "impossible placement": (lambda t: ["--scene", _bad_scene(t, "name: x\nobjects:\n" + "  - {category: pan}\n" * 7)], "no free place"),
    "task not GT": (lambda t: ["--scene", "kitchen-demo", "--task", "cut:0:4"], "is not a GT triplet"),
    "bad task option": (lambda t: ["--scene", "kitchen-demo", "--task", "cut:0"], "--task: value"),
    "unknown method": (lambda t: ["--scene", "kitchen-demo", "--method", "magic"], "unknown method 'magic'"),
    "bad out": (lambda t: ["--scene", "kitchen-demo", "--out", str(t / "x.txt")], "expected a directory or a file ending in .mcap"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_and_leaves_nothing(case, tmp_path, capsys):
    make_args, expected = CASES[case]
    out_dir = tmp_path / "out"
    args = make_args(tmp_path)
    if "--out" not in args:
        args += ["--out", str(out_dir)]
    code = main(args)
    err = capsys.readouterr().err
    assert code != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mrg-run: error: "), err
    assert expected in lines[0]
    assert not out_dir.exists() or not any(out_dir.iterdir())


def test_dry_run_prints_objects_and_gt_mrg(capsys):
    assert main(["--scene", "kitchen-demo", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "spoon_1 --scoop--> bowl_1  <- task" in out
    assert "knife_1 --cut--> apple_1" in out


@pytest.mark.slow
def test_point_choice_is_recorded_and_kept_by_a_rerun(tmp_path, monkeypatch, capsys):
    import mrg_pipeline.episode as episode
    from mrg_pipeline.record.reader import EpisodeReader
    from mrg_pipeline.types import Graph

    class Empty:  # a learned-looking method whose MRG is empty: each episode ends at recognition
        name, variant, checkpoint, affordance_method = "arnet", "att+ct", "sha256:aa", "affnet@sha256:bb"

        def build_mrg(self, capture):
            return Graph((), (), method="arnet", checkpoint=self.checkpoint, threshold=0.5)

    monkeypatch.setattr(episode, "make_method", lambda *a, **k: Empty())
    parent, kept, other = (tmp_path / f"{n}.mcap" for n in ("parent", "kept", "other"))
    assert main(["--scene", "kitchen-demo", "--point-choice", "peak", "--out", str(parent), "--quiet"]) == 0
    assert main(["--from-episode", str(parent), "--from-stage", "mrg", "--out", str(kept), "--quiet"]) == 0
    assert main(["--from-episode", str(parent), "--from-stage", "mrg", "--point-choice", "medoid",
                 "--out", str(other), "--quiet"]) == 0
    assert [EpisodeReader(p).episode["point_choice"] for p in (parent, kept, other)] == ["peak", "peak", "medoid"]
    assert EpisodeReader(kept).episode["parent_id"] == "parent"
    capsys.readouterr()
    with pytest.raises(SystemExit) as bad:  # argparse's usage error
        main(["--scene", "kitchen-demo", "--point-choice", "mode", "--out", str(tmp_path / "x")])
    assert bad.value.code == 2 and "invalid choice: 'mode'" in capsys.readouterr().err


@pytest.mark.slow
def test_the_default_command_completes_kitchen_demos_task(tmp_path, capsys):
    """``mrg-run --scene kitchen-demo``: the shipped AR-Net and AffNet, mink, SAPIEN; the task
    (spoon scoop bowl) is recognised and completed, and the file says so."""
    from mrg_pipeline.record.reader import EpisodeReader

    out = tmp_path / "demo.mcap"
    assert main(["--scene", "kitchen-demo", "--out", str(out), "--quiet"]) == 0
    reader = EpisodeReader(out)
    assert reader.episode["method"] == "arnet"
    assert reader.result["outcome"] == "success", reader.result
    outcome = [m.message for m in reader.messages(["/outcome"])][-1]
    assert dict(outcome.measurements)["beads_on_head"] >= 1
