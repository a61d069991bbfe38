"""One mrg-bench job in its worker: a Ctrl-C that the episode's code reported as another error
still stops the worker as an interrupt, not as a failed episode to retry."""

from __future__ import annotations

from pathlib import Path

import pytest
from swallowed_ctrl_c import swallow_a_ctrl_c

from mrg_pipeline.bench.jobs import Job
from mrg_pipeline.bench.worker import run_job


def _job(tmp_path: Path) -> Job:
    return Job(name="x_oracle", method="oracle", out=str(tmp_path / "x_oracle.mcap"), scene=object())  # type: ignore[arg-type]


def test_a_swallowed_ctrl_c_in_the_episode_is_a_keyboard_interrupt(tmp_path, monkeypatch):
    from mrg_pipeline import episode

    monkeypatch.setattr(episode, "run_episode", lambda *args, **kwargs: swallow_a_ctrl_c())
    with pytest.raises(KeyboardInterrupt):
        run_job(_job(tmp_path), 1)


def test_an_error_of_the_episode_is_reported_failed(tmp_path, monkeypatch):
    from mrg_pipeline import episode

    def failing(*args, **kwargs):
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(episode, "run_episode", failing)
    result = run_job(_job(tmp_path), 1)
    assert result["status"] == "failed" and result["error"] == "RuntimeError: boom"
