"""Runs a job list on a backend: resume, one retry, a progress line per episode, the errors.

Each job's attempt runs on the backend (:class:`~mrg_pipeline.bench.local.LocalBackend` or
:class:`~mrg_pipeline.bench.ray_backend.RayBackend`). An attempt that does not finish (the
worker died, it passed ``--timeout``, or the episode raised) is retried once; when the second
attempt does not finish either, the job is an *error episode*: listed with its reason, no
episode file is made up for it. What the dead worker left stays on disk as it was, clearly
marked: a ``NAME.mcap.partial`` (the writer's name for an unfinished file; ``mrg-score``
lists it as partial, the reader recovers its whole chunks) or a closed file whose
``result.status`` is ``failed``. A rerun of the same command runs such jobs again and
overwrites what they left. A worker that died after its file was closed and finished (a
rare race) counts as finished: the file is whole.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Protocol, Sequence

from mrg_pipeline.bench.jobs import Job
from mrg_pipeline.bench.resume import file_state
from mrg_pipeline.record.writer import partial_path

MAX_ATTEMPTS = 2


class Backend(Protocol):
    name: str
    slots: int

    @property
    def busy(self) -> int: ...

    def start(self, job: Job, attempt: int, timeout_s: float | None) -> None: ...

    def poll(self, timeout_s: float) -> list[tuple[Job, int, dict[str, Any]]]: ...

    def close(self, interrupt: bool = False) -> None: ...


@dataclass(frozen=True)
class ErrorEpisode:
    job: Job
    reasons: tuple[str, ...]  # one per attempt
    left: str  # what is on disk for it ("" when nothing)


@dataclass
class BenchSummary:
    finished: list[tuple[Job, str]] = field(default_factory=list)  # (job, outcome)
    skipped: list[tuple[Job, str]] = field(default_factory=list)  # complete before this run
    retried: list[tuple[Job, str]] = field(default_factory=list)  # (job, first attempt's reason)
    errors: list[ErrorEpisode] = field(default_factory=list)
    wall_s: float = 0.0

    @property
    def outcomes(self) -> dict[str, str]:
        """Job name → outcome of every job with a complete file (skipped ones included)."""
        return {j.name: o for j, o in self.finished + self.skipped}


def _left_behind(job: Job) -> str:
    path = Path(job.out)
    if path.exists():
        return f"{path} (closed, not finished)"
    if partial_path(path).exists():
        return f"{partial_path(path)} (partial: the worker stopped while writing)"
    return ""


def run_jobs(jobs: Sequence[Job], backend: Backend, timeout_s: float | None = None,
             log: Callable[[str], None] = print, resume: bool = True) -> BenchSummary:
    """Run every job not already complete; return what happened to each."""
    t0 = time.monotonic()
    summary = BenchSummary()
    total = len(jobs)
    width = len(str(total))
    index = {j.name: k + 1 for k, j in enumerate(jobs)}
    namew = max((len(j.name) for j in jobs), default=10)

    def line(job: Job, status: str, detail: str) -> None:
        log(f"[{index[job.name]:>{width}}/{total}] {job.name:<{namew}}  {status:<9} {detail}")

    pending: deque[tuple[Job, int]] = deque()
    for job in jobs:
        state = file_state(job) if resume else None
        if state is not None and state.complete:
            summary.skipped.append((job, state.detail))
            line(job, "skipped", f"already complete: {state.detail}")
        else:
            pending.append((job, 1))
    first_reason: dict[str, str] = {}
    try:
        while pending or backend.busy:
            while pending and backend.busy < backend.slots:
                job, attempt = pending.popleft()
                backend.start(job, attempt, timeout_s)
            for job, attempt, result in backend.poll(1.0):
                wall = f"({result.get('wall_s', 0.0):.1f} s)"
                status = result.get("status")
                if status == "finished":
                    summary.finished.append((job, result["outcome"]))
                    line(job, "finished", f"{result['outcome']} {wall}")
                    continue
                reason = result.get("error") or str(status)
                if status in ("died", "timeout"):
                    state = file_state(job)
                    if state.complete:
                        summary.finished.append((job, state.detail))
                        line(job, "finished", f"{state.detail} {wall}; the worker then {reason}")
                        continue
                if attempt < MAX_ATTEMPTS:
                    first_reason[job.name] = reason
                    summary.retried.append((job, reason))
                    line(job, "retry", f"attempt {attempt} did not finish: {reason} {wall}")
                    pending.appendleft((job, attempt + 1))
                else:
                    reasons = (first_reason.get(job.name, ""), reason)
                    err = ErrorEpisode(job, tuple(r for r in reasons if r), _left_behind(job))
                    summary.errors.append(err)
                    line(job, "ERROR", f"attempt {attempt} did not finish either: {reason} {wall}")
    except BaseException:
        backend.close(interrupt=True)
        raise
    backend.close()
    summary.wall_s = time.monotonic() - t0
    return summary


def error_report(summary: BenchSummary) -> str:
    """The error episodes, one line each (and what each left on disk)."""
    if not summary.errors:
        return ""
    lines = [f"Error episodes: {len(summary.errors)} (no episode file was made up for them; "
             f"a rerun of the same command runs them again)"]
    for e in summary.errors:
        lines.append(f"  {e.job.name}: {'; then '.join(e.reasons)}")
        if e.left:
            lines.append(f"    left on disk: {e.left}")
    return "\n".join(lines) + "\n"
