"""mrg-bench's job list, fault hook, resume rule and one-line errors (no simulation)."""

from __future__ import annotations

from pathlib import Path

import pytest

from mrg_pipeline.bench import jobs as J
from mrg_pipeline.bench.resume import file_state
from mrg_pipeline.bench.worker import fault_for
from mrg_pipeline.cli import bench as bench_cli
from mrg_pipeline.cli import run as run_cli
from mrg_pipeline.errors import MrgError, UnknownNameError
from mrg_pipeline.record.synthetic import write_synthetic_episode
from mrg_pipeline.record.writer import EpisodeWriter
from mrg_pipeline.scene.suite import load_suite

REPO = Path(__file__).resolve().parents[1]
ARCHIVED = REPO / "episodes" / "archive" / "paper-seen-06_oracle.mcap"

TINY = """name: tiny
scenes:
- name: tiny-a
  split: seen
  seed: 3
  objects: [{category: bowl}, {category: apple}]
  task: {relation: contain, subject: 0, object: 1}
- name: tiny-b
  split: intra
  seed: 5
  objects: [{category: bowl}, {category: apple}]
  task: {relation: contain, subject: 0, object: 1}
"""


@pytest.fixture
def tiny(tmp_path) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    return path


def test_methods_accept_every_runner_method_and_name_the_unknown():
    assert J.parse_methods("arnet,dkg,as,oracle") == ("arnet", "dkg", "as", "oracle")
    assert J.parse_methods("oracle, oracle,dkg") == ("oracle", "dkg")
    with pytest.raises(UnknownNameError, match="unknown method 'magic'"):
        J.parse_methods("oracle,magic")
    with pytest.raises(MrgError):
        J.parse_methods(" , ")


def test_jobs_are_scene_by_method_with_one_file_each(tiny, tmp_path):
    suite = load_suite(tiny)
    jobs = J.suite_jobs(suite.scenes, ("dkg", "oracle"), tmp_path / "out")
    assert [j.name for j in jobs] == ["tiny-a_dkg", "tiny-a_oracle", "tiny-b_dkg", "tiny-b_oracle"]
    assert all(Path(j.out) == (tmp_path / "out" / f"{j.name}.mcap").resolve() for j in jobs)
    seeded = J.suite_jobs(suite.scenes[:1], ("as",), tmp_path, seeds=J.parse_seeds("7,8"))
    assert [(j.name, j.scene.seed) for j in seeded] == [("tiny-a_as_s7", 7), ("tiny-a_as_s8", 8)]
    with pytest.raises(MrgError):
        J.parse_seeds("-1")


def test_point_choices_run_each_episode_once_per_choice_in_its_own_file(tiny, tmp_path):
    suite = load_suite(tiny)
    jobs = J.suite_jobs(suite.scenes[:1], ("oracle",), tmp_path, point_choices=J.parse_point_choices("centroid,peak"))
    assert [(j.name, j.point_choice) for j in jobs] == [("tiny-a_oracle_pcentroid", "centroid"), ("tiny-a_oracle_ppeak", "peak")]
    assert [j.point_choice for j in J.suite_jobs(suite.scenes[:1], ("oracle",), tmp_path)] == [None]
    assert J.parse_point_choices(None) == ()
    with pytest.raises(UnknownNameError, match="--point-choice 'middle'"):
        J.parse_point_choices("middle")


def test_jitter_seeds_run_each_scene_once_per_seed_in_its_own_file(tiny, tmp_path):
    suite = load_suite(tiny)
    jobs = J.suite_jobs(suite.scenes[:1], ("oracle",), tmp_path, jitters=J.parse_seeds("1,2", "--jitter", lowest=1),
                        jitter_um=4.0)
    assert [(j.name, j.scene.placement_jitter.seed, j.scene.placement_jitter.radius_um) for j in jobs] == [
        ("tiny-a_oracle_j1", 1, 4.0), ("tiny-a_oracle_j2", 2, 4.0)]
    assert not J.suite_jobs(suite.scenes[:1], ("oracle",), tmp_path)[0].scene.placement_jitter.active
    with pytest.raises(MrgError, match="--jitter '0'"):
        J.parse_seeds("0", "--jitter", lowest=1)
    with pytest.raises(MrgError, match="--jitter-um 0"):
        J.parse_jitter_um(0.0)


def test_fault_hook_only_fires_for_the_named_job_and_attempts():
    job = J.Job("tiny-a_dkg", "/x/tiny-a_dkg.mcap", "dkg", fault="tiny-a_dkg:1:kill,tiny-b_dkg:2:hang")
    assert fault_for(job, 1) == "kill" and fault_for(job, 2) == ""
    other = J.Job("tiny-b_dkg", "/x/tiny-b_dkg.mcap", "dkg", fault=job.fault)
    assert fault_for(other, 2) == "hang" and fault_for(other, 3) == ""
    assert fault_for(J.Job("tiny-a_dkg", "/x", "dkg"), 1) == ""  # production: no hook value


def test_resume_counts_only_finished_files_of_the_same_job(tiny, tmp_path):
    spec = load_suite(tiny).scenes[0]
    (job,) = J.suite_jobs([spec], ("dkg",), tmp_path)
    assert not file_state(job).complete and "no file" in file_state(job).detail
    info = {"scene": spec.name, "method": "dkg", "seed": spec.seed}
    write_synthetic_episode(job.out, steps=5, info=info)
    state = file_state(job)
    assert state.complete, state.detail
    (other,) = J.suite_jobs([spec], ("as",), tmp_path)
    Path(job.out).rename(other.out)
    assert not file_state(other).complete and "method 'dkg'" in file_state(other).detail
    with EpisodeWriter(job.out, {"episode_id": "x", **info}) as w:
        w.close({"status": "interrupted"})
    assert not file_state(job).complete and "interrupted" in file_state(job).detail
    Path(job.out).unlink()
    w = EpisodeWriter(job.out, {"episode_id": "x", **info})  # left open: only the .partial exists
    assert not file_state(job).complete and "partial" in file_state(job).detail
    w.abort()


def _one_line(capsys, prog: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"{prog}: error: "), err
    return err[0]


BENCH_CASES = {
    "unknown method": (lambda t, s: ["--suite", str(s), "--methods", "oracle,magic"], "unknown method 'magic'"),
    "missing suite": (lambda t, s: ["--suite", str(t / "nope.yaml"), "--methods", "oracle"], "nope.yaml"),
    "no methods": (lambda t, s: ["--suite", str(s)], "--suite needs --methods"),
    "bad from-stage": (lambda t, s: ["--from-archive", str(t), "--from-stage", "capture"], "--from-stage 'capture'"),
    "missing archive": (lambda t, s: ["--from-archive", str(t / "none"), "--from-stage", "mrg"], "no such folder"),
    "out inside archive": (lambda t, s: ["--from-archive", str(t), "--from-stage", "mrg"], "is inside the archive"),
    "both": (lambda t, s: ["--suite", str(s), "--methods", "dkg", "--from-archive", str(t)], "either --suite"),
    "bad timeout": (lambda t, s: ["--suite", str(s), "--methods", "dkg", "--timeout", "0"], "--timeout"),
    "no ray head": (lambda t, s: ["--suite", str(s), "--methods", "dkg", "--ray", "127.0.0.1:1"], "no Ray head answers"),
    "bad ray address": (lambda t, s: ["--suite", str(s), "--methods", "dkg", "--ray", "ray://x:10001"], "not a Ray Client"),
    "missing checkpoint": (lambda t, s: ["--suite", str(s), "--methods", "arnet", "--checkpoint", str(t / "x.safetensors")],
                           "no such file"),
    "bad point choice": (lambda t, s: ["--suite", str(s), "--methods", "oracle", "--point-choice", "middle"],
                         "--point-choice 'middle'"),
    "jitter seed 0": (lambda t, s: ["--suite", str(s), "--methods", "oracle", "--jitter", "0"], "--jitter '0'"),
    "jitter radius": (lambda t, s: ["--suite", str(s), "--methods", "oracle", "--jitter", "1", "--jitter-um", "5000"],
                      "--jitter-um 5000"),
    "jitter from archive": (lambda t, s: ["--from-archive", str(t), "--from-stage", "mrg", "--jitter", "1"],
                            "--jitter does not go with --from-archive"),
    "point choice from motion": (lambda t, s: ["--from-archive", str(t), "--from-stage", "motion", "--point-choice", "peak"],
                                 "--point-choice does not go with --from-stage motion"),
}


@pytest.mark.parametrize("case", sorted(BENCH_CASES))
def test_bench_bad_input_is_one_line(case, tiny, tmp_path, capsys):
    make, expected = BENCH_CASES[case]
    out = tmp_path / "out"
    code = bench_cli.main(make(tmp_path, tiny) + ["--out", str(out)])
    assert code == 2
    assert expected in _one_line(capsys, "mrg-bench")
    assert not out.exists() or not any(out.iterdir())


def _partial_episode(tmp_path) -> Path:
    w = EpisodeWriter(tmp_path / "cut.mcap", {"episode_id": "cut", "scene": "x", "method": "oracle", "seed": 1})
    w.write_robot_description("<robot name='x'/>", 0)
    w._stream.flush()  # what a killed worker leaves: a .partial with the header and the episode record
    return w.partial_path


RUN_CASES = {
    "bad from-stage": (lambda t: ["--from-episode", str(ARCHIVED), "--from-stage", "capture"],
                       "--from-stage 'capture': expected one of mrg, affordance, motion"),
    "stage without episode": (lambda t: ["--from-stage", "mrg"], "go together"),
    "missing OLD": (lambda t: ["--from-episode", str(t / "gone.mcap"), "--from-stage", "mrg"], "no such episode file"),
    "partial OLD": (lambda t: ["--from-episode", str(_partial_episode(t)), "--from-stage", "mrg"], "a partial episode"),
    "not an episode": (lambda t: ["--from-episode", str(REPO / "pyproject.toml"), "--from-stage", "mrg"], "not an MCAP file"),
    "downscaled OLD": (lambda t: ["--from-episode", str(ARCHIVED), "--from-stage", "mrg"], "downscaled"),
    "unknown method": (lambda t: ["--from-episode", str(ARCHIVED), "--from-stage", "mrg", "--method", "magic"],
                       "unknown method 'magic'"),
    "scene with episode": (lambda t: ["--from-episode", str(ARCHIVED), "--from-stage", "mrg", "--scene", "kitchen-demo"],
                           "--scene does not go with --from-episode"),
}


@pytest.mark.parametrize("case", sorted(RUN_CASES))
def test_from_episode_bad_input_is_one_line(case, tmp_path, capsys):
    args = RUN_CASES[case][0](tmp_path)
    out = tmp_path / "out"
    code = run_cli.main(args + ["--out", str(out)])
    assert code != 0
    assert RUN_CASES[case][1] in _one_line(capsys, "mrg-run")
    assert not out.exists() or not any(out.iterdir())
