"""Local backend: each attempt of a job in a fresh spawned process, at most ``jobs`` at once.

A fresh process per attempt (``spawn`` context: no state forked from the bench process, a
SAPIEN and torch of its own) means a crash or a leak of one episode cannot touch another,
and a dead process is seen at once by its sentinel. Its result comes back over a pipe; a
process that ends without sending one died (killed, segfault, ``os._exit``). A process past
its deadline is killed (SIGKILL) and reported as timed out.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import time
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

from mrg_pipeline.bench.jobs import Job

_CTX = mp.get_context("spawn")


def _child(conn: Connection, job: Job, attempt: int) -> None:
    from mrg_pipeline.bench.worker import run_job

    try:
        conn.send(run_job(job, attempt))
    finally:
        conn.close()


def death_reason(exitcode: int | None) -> str:
    """Why a worker process ended without a result, from its exit code."""
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"worker died ({name})"
    return f"worker exited with code {exitcode} without a result"


@dataclass
class _Running:
    job: Job
    attempt: int
    process: Any
    conn: Connection
    deadline: float | None
    started: float


class LocalBackend:
    """Runs attempts in spawned processes. ``slots`` is how many may run at once."""

    name = "local"

    def __init__(self, jobs: int = 1) -> None:
        self.slots = max(1, int(jobs))
        self._running: list[_Running] = []

    def start(self, job: Job, attempt: int, timeout_s: float | None) -> None:
        recv, send = _CTX.Pipe(duplex=False)
        proc = _CTX.Process(target=_child, args=(send, job, attempt), name=f"mrg-bench {job.name}", daemon=False)
        proc.start()
        send.close()  # the child holds the only write end: EOF when it dies
        now = time.monotonic()
        self._running.append(_Running(job, attempt, proc, recv, now + timeout_s if timeout_s else None, now))

    @property
    def busy(self) -> int:
        return len(self._running)

    def poll(self, timeout_s: float) -> list[tuple[Job, int, dict[str, Any]]]:
        """Attempts that ended (finished, failed, died or timed out) within ``timeout_s``."""
        if not self._running:
            return []
        now = time.monotonic()
        deadlines = [r.deadline - now for r in self._running if r.deadline is not None]
        wait_s = max(0.0, min([timeout_s, *deadlines]))
        ready = set(wait([r.process.sentinel for r in self._running] + [r.conn for r in self._running], wait_s))
        done = []
        for r in list(self._running):
            result = None
            if r.conn in ready or r.process.sentinel in ready:
                try:
                    if r.conn.poll():
                        result = r.conn.recv()
                except (EOFError, OSError):
                    result = None
                if result is None and r.process.is_alive() and r.process.sentinel not in ready:
                    continue  # the pipe closed first; the sentinel follows
                r.process.join(10)
                if result is None:
                    result = {"status": "died", "error": death_reason(r.process.exitcode)}
            elif r.deadline is not None and time.monotonic() >= r.deadline:
                r.process.kill()
                r.process.join(10)
                result = {"status": "timeout",
                          "error": f"timed out after {r.deadline - r.started:.0f} s (worker killed)"}
            if result is None:
                continue
            result.setdefault("wall_s", time.monotonic() - r.started)
            r.conn.close()
            self._running.remove(r)
            done.append((r.job, r.attempt, result))
        return done

    def close(self, interrupt: bool = False) -> None:
        """Stop every running attempt (none are left after a normal run): SIGINT first (the
        episode closes its file as interrupted), SIGKILL after 10 s."""
        for r in self._running:
            if r.process.is_alive() and r.process.pid is not None:
                try:
                    os.kill(r.process.pid, signal.SIGINT)
                except OSError:
                    pass
        deadline = time.monotonic() + 10
        for r in self._running:
            r.process.join(max(0.0, deadline - time.monotonic()))
            if r.process.is_alive():
                r.process.kill()
                r.process.join(5)
            r.conn.close()
        self._running.clear()
