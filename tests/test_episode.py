"""End to end: one real kitchen-demo episode through SAPIEN into an MCAP file, read back.

Marked slow: each episode builds and settles a real SAPIEN world and renders (≈ 5–10 s).
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mrg_pipeline.episode import STAGES, run_episode
from mrg_pipeline.record import topics
from mrg_pipeline.record.reader import EpisodeReader
from mrg_pipeline.scene.spec import load_scene
from rerun_cli import run_rerun

pytestmark = pytest.mark.slow

PRODUCED_TOPICS = {
    topics.ROBOT_DESCRIPTION, topics.TF, topics.CAMERA_COLOR, topics.CAMERA_DEPTH, topics.CAMERA_CALIBRATION,
    topics.SCENE, topics.GT_MRG, topics.TASK, topics.STAGE,
}


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("episodes")
    spec = load_scene("kitchen-demo")
    # dkg with its detector checkpoint missing: the method is recorded as not available after the capture
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MRG_DKG_CHECKPOINT", str(out / "missing-dkg-detector.safetensors"))
        return [run_episode(spec, "dkg", out / f"run{k}.mcap") for k in range(2)]


def _messages(path: Path, topic: str):
    return [m.message for m in EpisodeReader(path).messages([topic])]


def test_episode_file_is_complete_and_self_describing(two_runs):
    result = two_runs[0]
    assert result.path.exists() and not result.path.with_name(result.path.name + ".partial").exists()
    reader = EpisodeReader(result.path)
    assert not reader.partial
    assert set(reader.counts()) == PRODUCED_TOPICS
    assert reader.episode["scene"] == "kitchen-demo" and reader.episode["seed"] == "7"
    assert reader.episode["schema_version"] == topics.SCHEMA_VERSION
    assert reader.result["status"] == "finished"
    stages = {m.stage: m.status for m in _messages(result.path, topics.STAGE)}
    assert list(stages) == list(STAGES)
    assert stages["scene"] == stages["capture"] == "ok"
    assert all(stages[s] == "not available" for s in STAGES[2:])
    scene = _messages(result.path, topics.SCENE)[0]
    assert [o.category for o in scene.objects] == ["spoon", "bowl", "cup", "knife", "apple"]
    gt = _messages(result.path, topics.GT_MRG)[0]
    assert len(gt.edges) == 6 and len(gt.nodes) == 5
    task = _messages(result.path, topics.TASK)[0]
    assert (task.relation_name, task.subject, task.object) == ("scoop", 0, 1)


def test_tf_covers_every_link_object_and_the_camera(two_runs):
    frames = set()
    for msg in _messages(two_runs[0].path, topics.TF):
        frames.update(t.child_frame_id for t in msg.transforms)
    assert {"base_link", "end_effector_link", "tool_frame", "left_finger_link", "right_finger_link"} <= frames
    assert {"spoon_1", "bowl_1", "cup_1", "knife_1", "apple_1", "camera_color_optical_frame"} <= frames


def test_same_scene_and_seed_give_the_same_episode(two_runs):
    a, b = (r.path for r in two_runs)
    for topic in (topics.TF, topics.SCENE, topics.GT_MRG, topics.CAMERA_DEPTH, topics.CAMERA_COLOR):
        assert [m.SerializeToString() for m in _messages(a, topic)] == [m.SerializeToString() for m in _messages(b, topic)], topic


def test_recorder_share_is_reported(two_runs):
    r = two_runs[0]
    assert 0 < r.recorder_wall_s < r.total_wall_s
    assert float(EpisodeReader(r.path).result["recorder_wall_s"]) > 0


def test_truncated_episode_recovers_whole_chunks_and_says_partial(two_runs, tmp_path):
    data = two_runs[0].path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    reader = EpisodeReader(cut)
    assert reader.partial and reader.problem
    got = list(reader.messages())
    full = list(EpisodeReader(two_runs[0].path).messages())
    assert 0 < len(got) < len(full)
    # what was recovered is exactly a prefix-consistent subset of the real messages
    full_set = {(m.topic, m.log_time_ns, bytes(m.message) if isinstance(m.message, bytes) else m.message.SerializeToString()) for m in full}
    assert all((m.topic, m.log_time_ns, bytes(m.message) if isinstance(m.message, bytes) else m.message.SerializeToString()) in full_set for m in got)


@pytest.mark.parametrize("delay", [0.3, 2.0])  # 2 s is inside the capture's rendering (exited SIGSEGV once)
def test_ctrl_c_leaves_a_readable_file_marked_interrupted(tmp_path, delay):
    out = tmp_path / "int.mcap"
    partial = tmp_path / "int.mcap.partial"
    # a shell that starts a job in the background ignores SIGINT in it, and the child would
    # inherit that: give the child the default disposition, as a terminal's Ctrl-C finds it
    proc = subprocess.Popen([sys.executable, "-m", "mrg_pipeline.cli.run", "--scene", "kitchen-demo", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while not partial.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert partial.exists(), "the episode never started writing"
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and out.exists() and not partial.exists()
    reader = EpisodeReader(out)
    assert reader.result["status"] == "interrupted"
    assert reader.counts().get(topics.ROBOT_DESCRIPTION) == 1


def test_rerun_checks_converts_and_verifies_a_real_episode(two_runs, tmp_path):
    check = run_rerun("mcap", "check", str(two_runs[0].path))
    rows = [line.split() for line in check.stdout.splitlines() if line.strip().split()[-2:-1] and line.split()[0] in ("ok", "error", "warn")]
    assert {r[3] for r in rows} == PRODUCED_TOPICS and all(r[0] == "ok" for r in rows), check.stdout
    rrd = tmp_path / "x.rrd"
    run_rerun("mcap", "convert", str(two_runs[0].path), "-o", str(rrd))
    run_rerun("rrd", "verify", str(rrd))


class _StubMethod:
    """A learned-looking method whose MRG is empty: the episode ends at recognition (no physics)."""

    name, variant = "arnet", "att+ct"
    checkpoint = "sha256:aa"
    affordance_method = "affnet@sha256:bb"

    def build_mrg(self, capture):
        from mrg_pipeline.types import Graph

        return Graph((), (), method="arnet", checkpoint=self.checkpoint, threshold=0.5)


def test_method_checkpoints_name_the_arnet_part_evidence_and_affnet_hashes():
    import json as _json

    from mrg_pipeline.episode import method_checkpoints
    from mrg_pipeline.methods import make_method
    from mrg_pipeline.methods.arnet import default_checkpoint
    from mrg_pipeline.models.affnet import default_checkpoint as affnet_checkpoint
    from mrg_pipeline.models.checkpoint import sidecar

    arnet = make_method("arnet")
    meta = _json.loads(sidecar(default_checkpoint()).read_text())
    assert method_checkpoints(arnet) == {
        "arnet": meta["sha256"], "part_evidence": meta["part_evidence"]["sha256"],
        "affnet": _json.loads(sidecar(affnet_checkpoint()).read_text())["sha256"]}
    assert method_checkpoints(_StubMethod()) == {"arnet": "sha256:aa", "affnet": "sha256:bb"}

    class Oracle:
        name, checkpoint, affordance_method = "oracle", "", "gt-parts"

    assert method_checkpoints(Oracle()) == {}


def test_episode_record_holds_the_checkpoints_point_choice_and_machine(tmp_path, monkeypatch):
    import json as _json

    import mrg_pipeline.episode as episode
    from mrg_pipeline.errors import UnknownNameError

    made = []
    monkeypatch.setattr(episode, "make_method", lambda *a, **k: made.append(k) or _StubMethod())
    spec = load_scene("kitchen-demo")
    with pytest.raises(UnknownNameError, match="unknown point choice 'mode'"):
        run_episode(spec, "arnet", tmp_path / "bad.mcap", point_choice="mode")
    assert not any(tmp_path.iterdir())
    result = run_episode(spec, "arnet", tmp_path / "ep.mcap", point_choice="medoid")
    ep = EpisodeReader(result.path).episode
    assert ep["point_choice"] == "medoid"
    assert ep["machine"] == episode.machine() and ep["machine"].endswith(")") and " x" in ep["machine"]
    assert _json.loads(ep["checkpoints"]) == {"arnet": "sha256:aa", "affnet": "sha256:bb"}
    assert made == [{"ground_truth": None, "variant": None, "checkpoint": None}]  # loaded once, before the file
    assert result.outcome is not None and result.outcome.failure_reason == "not recognised"
