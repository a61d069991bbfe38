"""mrg-bench end to end (slow): the local pool, a Ray cluster on loopback, killed and hung
workers, resume, and re-running archived episodes from the mrg stage.

Every episode is real (SAPIEN world, render, physics for the oracle). The suite is two small
scenes; the fault tests use ``dkg`` with its detector checkpoint missing (``$MRG_DKG_CHECKPOINT``
names no file, :data:`MISSING_DKG`), which is recorded as not available after the capture,
and the fault hook fires at the scene stage, so a killed attempt costs only a process start.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from mrg_pipeline.bench.jobs import Job, suite_jobs
from mrg_pipeline.bench.local import LocalBackend
from mrg_pipeline.bench.runner import run_jobs
from mrg_pipeline.bench.worker import FAULT_ENV
from mrg_pipeline.record.reader import EpisodeReader
from mrg_pipeline.record.writer import partial_path
from mrg_pipeline.scene.suite import load_suite

pytestmark = pytest.mark.slow

BIN = Path(sys.executable).parent
TINY = """name: tiny
description: two small scenes for the mrg-bench tests
scenes:
- name: tiny-a
  split: seen
  seed: 3
  objects:
  - {category: bowl, pose: {x: 0.42, y: 0.10, yaw_deg: 0}}
  - {category: apple, pose: {x: 0.33, y: -0.13, yaw_deg: 0}}
  task: {relation: contain, subject: 0, object: 1}
  camera: {jitter_m: 0.0, jitter_deg: 0.0, depth_noise: false}
- name: tiny-b
  split: intra
  seed: 5
  objects:
  - {category: bowl, pose: {x: 0.42, y: 0.10, yaw_deg: 0}}
  - {category: apple, pose: {x: 0.33, y: -0.13, yaw_deg: 0}}
  task: {relation: contain, subject: 0, object: 1}
"""
CAMERA_TOPICS = ["/camera/color", "/camera/depth", "/camera/calibration", "/gt/mrg"]


#: dkg made unavailable (its detector checkpoint missing), so that its episodes stop after the capture.
MISSING_DKG = {"MRG_DKG_CHECKPOINT": "/nonexistent/dkg-detector.safetensors"}


def _bench(*args: str, env: dict | None = None, timeout: float = 900) -> subprocess.CompletedProcess:
    full = {**os.environ, **MISSING_DKG, **(env or {})}
    return subprocess.run([str(BIN / "mrg-bench"), *args], capture_output=True, text=True, env=full, timeout=timeout)


def _results(folder: Path) -> dict[str, tuple[str, ...]]:
    out = {}
    for f in sorted(folder.glob("*.mcap")):
        r = EpisodeReader(f)
        res = r.result
        out[f.stem] = (res["status"], res["outcome"], res["recognised"], res["success"], res["failure_reason"])
    return out


def _raw(path: Path, topics: list[str]) -> dict[str, list[tuple[int, bytes]]]:
    out: dict[str, list[tuple[int, bytes]]] = {}
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=topics):
            out.setdefault(channel.topic, []).append((message.log_time, message.data))
    return out


@pytest.fixture(scope="module")
def suite_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("suite") / "tiny.yaml"
    path.write_text(TINY)
    return path


@pytest.fixture(scope="module")
def local_run(suite_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    proc = _bench("--suite", str(suite_file), "--methods", "oracle", "--jobs", "2", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_local_pool_runs_every_job_and_prints_the_tables(local_run):
    out, proc = local_run
    assert sorted(p.name for p in out.iterdir()) == ["tiny-a_oracle.mcap", "tiny-b_oracle.mcap"]
    assert all(v[0] == "finished" for v in _results(out).values())
    assert proc.stderr.count(" finished ") == 2
    assert "Overall (by method, everything else pooled)" in proc.stdout and "oracle" in proc.stdout


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def ray_cluster():
    """``ray start --head --block`` on loopback with 2 CPUs, token auth with a token of its own."""
    tmp = Path(tempfile.mkdtemp(prefix="rt", dir="/tmp"))  # short: Ray's socket paths are limited
    token = tmp / "token"
    token.write_text(os.urandom(32).hex())
    env = dict(os.environ, RAY_AUTH_TOKEN_PATH=str(token), RAY_USAGE_STATS_ENABLED="0")
    port = _free_port()
    head = subprocess.Popen(
        [str(BIN / "ray"), "start", "--head", "--block", "--port", str(port), "--num-cpus", "2",
         "--node-ip-address", "127.0.0.1", "--include-dashboard=false", "--disable-usage-stats",
         "--object-store-memory", str(100 * 1024 * 1024), "--temp-dir", str(tmp / "ray")],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    address = f"127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            probe = subprocess.run([str(BIN / "ray"), "status", "--address", address], env=env,
                                   capture_output=True, text=True)
            if probe.returncode == 0:
                break
            assert head.poll() is None, "ray start --head exited"
            time.sleep(2)
        else:
            pytest.fail("the Ray head did not come up in 120 s")
        yield address, env
    finally:
        os.killpg(head.pid, signal.SIGTERM)  # --block: the head takes its Ray processes down
        try:
            head.wait(60)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)
            head.wait(10)


def test_ray_cluster_gives_the_same_outcomes_as_the_local_pool(local_run, suite_file, ray_cluster, tmp_path):
    address, env = ray_cluster
    local_out, _ = local_run
    out = tmp_path / "ray"
    proc = _bench("--suite", str(suite_file), "--methods", "oracle", "--ray", address, "--out", str(out), env=env)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    assert "on ray (2 at once)" in proc.stderr
    assert _results(out) == _results(local_out)
    for name in ("tiny-a_oracle", "tiny-b_oracle"):  # the same capture, byte for byte
        a, b = _raw(local_out / f"{name}.mcap", CAMERA_TOPICS), _raw(out / f"{name}.mcap", CAMERA_TOPICS)
        assert all(a[t][0] == b[t][0] for t in CAMERA_TOPICS)


def test_killed_worker_is_retried_then_an_error_episode_and_a_rerun_resumes(suite_file, tmp_path):
    out = tmp_path / "faults"
    fault = {FAULT_ENV: "tiny-a_dkg:1:kill,tiny-b_dkg:2:kill"}
    proc = _bench("--suite", str(suite_file), "--methods", "dkg", "--jobs", "2", "--out", str(out), env=fault)
    assert proc.returncode == 1, proc.stderr
    err = proc.stderr
    assert "tiny-a_dkg  retry     attempt 1 did not finish: worker died (SIGKILL)" in err
    assert "tiny-a_dkg  finished  not available" in err
    assert "tiny-b_dkg  retry" in err and "tiny-b_dkg  ERROR     attempt 2 did not finish either: worker died (SIGKILL)" in err
    assert "Error episodes: 1" in proc.stdout and "worker died (SIGKILL); then worker died (SIGKILL)" in proc.stdout
    assert (out / "tiny-a_dkg.mcap").exists()
    assert not (out / "tiny-b_dkg.mcap").exists()  # no episode made up for it
    assert partial_path(out / "tiny-b_dkg.mcap").exists()  # what the dead worker left, kept as partial
    assert "partial" in proc.stdout  # mrg-score's tables list it among the errors

    again = _bench("--suite", str(suite_file), "--methods", "dkg", "--jobs", "2", "--out", str(out))
    assert again.returncode == 0, again.stderr
    assert "tiny-a_dkg  skipped   already complete: not available" in again.stderr
    assert "tiny-b_dkg  finished  not available" in again.stderr
    assert not partial_path(out / "tiny-b_dkg.mcap").exists()
    assert _results(out)["tiny-b_dkg"][0] == "finished"


def test_a_hung_worker_is_killed_at_the_timeout(suite_file, tmp_path, monkeypatch):
    monkeypatch.setenv("MRG_DKG_CHECKPOINT", MISSING_DKG["MRG_DKG_CHECKPOINT"])
    spec = load_suite(suite_file).scenes[0]
    (job,) = suite_jobs([spec], ("dkg",), tmp_path)
    job = Job(job.name, job.out, job.method, scene=job.scene, fault=f"{job.name}:2:hang")
    lines: list[str] = []
    t0 = time.monotonic()
    summary = run_jobs([job], LocalBackend(1), timeout_s=20, log=lines.append)
    assert time.monotonic() - t0 < 120
    assert [e.job.name for e in summary.errors] == [job.name]
    assert summary.errors[0].reasons == ("timed out after 20 s (worker killed)",) * 2
    assert "partial" in summary.errors[0].left
    assert any("retry" in line for line in lines)


def test_rerun_from_the_mrg_stage_reuses_the_capture_bit_for_bit(local_run, tmp_path):
    archive, _ = local_run
    out = tmp_path / "rerun"
    proc = _bench("--from-archive", str(archive), "--from-stage", "mrg", "--methods", "dkg", "--jobs", "2",
                  "--out", str(out))
    assert proc.returncode == 0, proc.stderr + proc.stdout
    for name in ("tiny-a_oracle", "tiny-b_oracle"):
        parent = archive / f"{name}.mcap"
        child = out / f"{name}__from-mrg_dkg.mcap"
        a, b = _raw(parent, CAMERA_TOPICS), _raw(child, CAMERA_TOPICS)
        for topic in CAMERA_TOPICS:
            assert b[topic][0] == a[topic][0], topic  # same log time, same bytes
        assert len(b["/camera/color"]) == 1  # dkg stops after the capture: only the reused frame
        r = EpisodeReader(child)
        ep = r.episode
        assert ep["parent_id"] == name and ep["parent_path"] == str(parent) and ep["from_stage"] == "mrg"
        assert len(ep["parent_sha256"]) == 64 and ep["method"] == "dkg"
        stages = {m.message.stage: m.message for m in r.messages("/stage")}
        assert stages["capture"].status == "reused" and "byte for byte" in stages["capture"].message
        assert stages["mrg"].status == "not available"
    again = _bench("--from-archive", str(archive), "--from-stage", "mrg", "--methods", "dkg", "--out", str(out))
    assert again.returncode == 0 and again.stderr.count("skipped   already complete") == 2, again.stderr


def test_rerun_from_the_motion_stage_reuses_mrg_and_affordance(local_run, tmp_path):
    archive, _ = local_run
    parent = archive / "tiny-a_oracle.mcap"
    child = tmp_path / "child.mcap"
    proc = subprocess.run([str(BIN / "mrg-run"), "--from-episode", str(parent), "--from-stage", "motion",
                           "--out", str(child)], capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    topics = ["/mrg/graph", "/task", "/affordance/result", *CAMERA_TOPICS]
    a, b = _raw(parent, topics), _raw(child, topics)
    for topic in topics:
        assert b[topic][0] == a[topic][0], topic
    r = EpisodeReader(child)
    stages = {m.message.stage: m.message.status for m in r.messages("/stage")}
    assert [stages[s] for s in ("scene", "capture", "mrg", "recognition", "affordance")] == ["reused"] * 5
    assert stages["motion"] in ("ok", "failed") and r.result["status"] == "finished"
    assert r.episode["from_stage"] == "motion" and r.episode["method"] == "oracle"
