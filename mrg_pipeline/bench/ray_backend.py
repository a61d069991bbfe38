"""Ray backend: each attempt of a job a Ray task on an existing cluster (``--ray ADDRESS``).

``ray.init(address=ADDRESS)`` joins a running cluster (``ray start --head`` on one machine is
enough); nothing is started here. Each task runs :func:`mrg_pipeline.bench.worker.run_job`
with one CPU, ``max_retries=0`` (the bench retries, so that it can say so) and
``max_calls=1``, so every episode gets a fresh worker process, as with the local backend.
The episode file is written by the worker straight into the output folder, which must be a
folder every node sees at the same path (a shared file system); the package must be
installed on every node. At most ``slots`` tasks are in flight (default: the cluster's CPUs),
so a task's ``--timeout`` counts from its start, not from its time in Ray's queue. A task
past its deadline is cancelled with ``force=True`` (its worker process is killed).

A cluster started with token authentication (Ray's default from 2.5x) needs the same token
here: ``RAY_AUTH_TOKEN_PATH`` or ``~/.ray/auth_token``, as for any Ray client.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

from mrg_pipeline.bench.jobs import Job
from mrg_pipeline.errors import MrgError


class RayError(MrgError):
    """The Ray cluster cannot be reached or used."""


@dataclass
class _Task:
    job: Job
    attempt: int
    ref: Any
    started: float
    deadline: float | None


def _probe(address: str, timeout_s: float = 5.0) -> None:
    """A one-line error at once when nothing listens at HOST:PORT (``ray.init`` would retry
    for minutes). ``auto`` (the cluster this machine is part of) is left to Ray."""
    import socket

    if address == "auto":
        return
    if "://" in address:
        raise RayError(f"--ray {address}: expected HOST:PORT of the cluster's head (the GCS port of ray start "
                       "--head), not a Ray Client address")
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise RayError(f"--ray {address}: expected HOST:PORT (e.g. 127.0.0.1:6379) or auto")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as err:
        raise RayError(f"--ray {address}: no Ray head answers there ({err.strerror or err}); "
                       "start one with ray start --head") from None


class RayBackend:
    """Runs attempts as Ray tasks on the cluster at ``address``."""

    name = "ray"

    def __init__(self, address: str, jobs: int | None = None) -> None:
        try:
            import ray
        except ImportError as err:  # pragma: no cover - ray is a dependency
            raise RayError(f"--ray: the ray package is not installed ({err})") from None
        self._ray = ray
        _probe(address)
        try:
            ray.init(address=address, logging_level=logging.WARNING, log_to_driver=False)
        except Exception as err:  # ConnectionError, ValueError, auth errors...
            first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
            raise RayError(f"--ray {address}: cannot join the Ray cluster: {first}") from None
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.slots = max(1, jobs or cpus)
        from mrg_pipeline.bench.worker import run_job

        self._remote = ray.remote(num_cpus=1, max_retries=0, max_calls=1)(run_job)
        self._tasks: list[_Task] = []

    @property
    def busy(self) -> int:
        return len(self._tasks)

    def start(self, job: Job, attempt: int, timeout_s: float | None) -> None:
        now = time.monotonic()
        ref = self._remote.remote(job, attempt)
        self._tasks.append(_Task(job, attempt, ref, now, now + timeout_s if timeout_s else None))

    def poll(self, timeout_s: float) -> list[tuple[Job, int, dict[str, Any]]]:
        ray = self._ray
        if not self._tasks:
            return []
        now = time.monotonic()
        deadlines = [t.deadline - now for t in self._tasks if t.deadline is not None]
        wait_s = max(0.0, min([timeout_s, *deadlines]))
        ready, _ = ray.wait([t.ref for t in self._tasks], num_returns=1, timeout=wait_s)
        ready_ids = {r.hex() for r in ready}
        if ready:  # collect every other task that is done too
            more, _ = ray.wait([t.ref for t in self._tasks], num_returns=len(self._tasks), timeout=0)
            ready_ids |= {r.hex() for r in more}
        done = []
        for t in list(self._tasks):
            if t.ref.hex() in ready_ids:
                try:
                    result = ray.get(t.ref)
                except ray.exceptions.WorkerCrashedError:
                    result = {"status": "died", "error": "worker died (its Ray worker process crashed or was killed)"}
                except ray.exceptions.RayError as err:
                    first = str(err).strip().splitlines()[0] if str(err).strip() else ""
                    result = {"status": "died", "error": f"Ray task failed: {type(err).__name__}: {first}"}
            elif t.deadline is not None and time.monotonic() >= t.deadline:
                ray.cancel(t.ref, force=True)
                result = {"status": "timeout", "error": f"timed out after {t.deadline - t.started:.0f} s (Ray task cancelled, worker killed)"}
            else:
                continue
            result.setdefault("wall_s", time.monotonic() - t.started)
            self._tasks.remove(t)
            done.append((t.job, t.attempt, result))
        return done

    def close(self, interrupt: bool = False) -> None:
        for t in self._tasks:
            try:
                self._ray.cancel(t.ref, force=True)
            except Exception:
                pass
        self._tasks.clear()
        try:
            self._ray.shutdown()
        except Exception:
            pass
