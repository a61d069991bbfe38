"""What one job does in its worker process: run the episode, report how it went.

:func:`run_job` is the whole of a worker's work, the same in a spawned local process and in a
Ray task. It returns a small dict (picklable, and plain for Ray):
``{"status": "finished" | "failed", "outcome": ..., "error": ..., "wall_s": ...}``. A failed run
(an exception inside the episode) leaves the episode file closed with ``result.status =
failed``, as :func:`~mrg_pipeline.episode.run_episode` does; a worker that dies leaves
whatever the writer had on disk (``NAME.mcap.partial``). A Ctrl-C (the bench stopping its
workers) is raised as ``KeyboardInterrupt`` and the file says ``interrupted``, also when a C
extension reported it as another exception (:func:`mrg_pipeline.interrupts.raised`).

Test-only fault hook
--------------------
A test needs a worker that dies or hangs. The bench process reads the environment variable
:data:`FAULT_ENV` (``MRG_BENCH_TEST_FAULT``) once and hands its value to every job;
``"JOB:N:kill"`` makes the first ``N`` attempts of job ``JOB`` SIGKILL their own process when
the scene stage is recorded (the episode file is open, so a ``.partial`` is left behind),
``"JOB:N:hang"`` makes them sleep there instead (for ``--timeout``). Several entries are
separated by commas. Nothing in the package sets this variable; with it unset (production)
the hook does nothing.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path
from typing import Any

from mrg_pipeline import interrupts
from mrg_pipeline.bench.jobs import Job

FAULT_ENV = "MRG_BENCH_TEST_FAULT"
FAULT_STAGE = "scene"


def fault_for(job: Job, attempt: int) -> str:
    """The hook's action for this attempt of the job ("" for none)."""
    for entry in filter(None, (e.strip() for e in job.fault.split(","))):
        parts = entry.rsplit(":", 2)
        if len(parts) == 3 and parts[0] == job.name and parts[1].isdigit() and attempt <= int(parts[1]):
            return parts[2]
    return ""


def _outcome_text(result: Any) -> str:
    o = result.outcome
    if o is None:
        return "not available"
    if o.success:
        return "success"
    return f"failure: {o.failure_reason}" if o.failure_reason else "failure"


def run_job(job: Job, attempt: int) -> dict[str, Any]:
    """Run the job's episode in this process; the file goes to ``job.out``."""
    t0 = time.perf_counter()
    action = fault_for(job, attempt)

    def progress(stage: str, status: str, wall: float) -> None:
        if action and stage == FAULT_STAGE:
            if action == "kill":
                os.kill(os.getpid(), signal.SIGKILL)
            elif action == "hang":
                time.sleep(3600)

    try:
        with interrupts.raised():  # the bench's SIGINT at close: the file says interrupted, not failed
            if job.parent:
                from mrg_pipeline.bench.restage import rerun_episode

                result = rerun_episode(Path(job.parent), job.from_stage, Path(job.out), method=job.method,
                                       variant=job.variant, checkpoint=job.checkpoint, progress=progress,
                                       point_choice=job.point_choice)
            else:
                from mrg_pipeline.episode import run_episode

                assert job.scene is not None
                result = run_episode(job.scene, job.method, Path(job.out), progress=progress,
                                     variant=job.variant, checkpoint=job.checkpoint,
                                     point_choice=job.point_choice or "centroid")
    except Exception as err:  # the episode's own failure: reported, and retried by the runner
        first = str(err).splitlines()[0] if str(err) else ""
        return {"status": "failed", "outcome": "", "error": f"{type(err).__name__}: {first}",
                "wall_s": time.perf_counter() - t0}
    return {"status": "finished", "outcome": _outcome_text(result), "error": "", "wall_s": time.perf_counter() - t0}
