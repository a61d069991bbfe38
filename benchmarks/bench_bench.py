"""Episodes per hour of mrg-bench's local pool: ``--jobs 2`` against ``--jobs 1``.

    python benchmarks/bench_bench.py [--scenes 4] [--method dkg] [--suite paper]

What it measures: the first ``--scenes`` scenes of the suite (default: 4 of ``paper.yaml``,
taken round-robin over its splits) × one method, run by :func:`mrg_pipeline.bench.runner.run_jobs`
on the local backend, once with one worker process at a time and once with two, each into a
fresh empty folder (no resume). The wall time covers everything a bench run does per
episode: spawning a fresh Python process, importing the package (SAPIEN, torch), building
and settling the world, rendering the capture, the method's stages and writing the file; it
leaves out the final scoring. The default method ``dkg`` is recorded as *not available* right
after the capture, so the benchmark takes minutes, and what it measures is the per-episode
overhead that every method pays (for the oracle, physics execution adds 10–60 s per episode,
which parallelises the same way). The load average is printed beside, because on a shared
machine other processes take CPU from the workers.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from mrg_pipeline.bench.jobs import suite_jobs
from mrg_pipeline.bench.local import LocalBackend
from mrg_pipeline.bench.runner import run_jobs
from mrg_pipeline.scene.suite import load_suite


def _pick(suite, n: int):
    by_split = list(suite.by_split().values())
    out = []
    k = 0
    while len(out) < n and any(k < len(s) for s in by_split):
        out.extend(s[k] for s in by_split if k < len(s))
        k += 1
    return out[:n]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--suite", default="paper")
    p.add_argument("--scenes", type=int, default=4)
    p.add_argument("--method", default="dkg")
    p.add_argument("--jobs", default="1,2", help="worker counts to compare (default 1,2)")
    args = p.parse_args()
    scenes = _pick(load_suite(args.suite), args.scenes)
    rows = []
    for jobs in (int(j) for j in args.jobs.split(",")):
        with tempfile.TemporaryDirectory(prefix="bench-bench-") as tmp:
            job_list = suite_jobs(scenes, (args.method,), Path(tmp))
            load0 = os.getloadavg()[0]
            t0 = time.monotonic()
            summary = run_jobs(job_list, LocalBackend(jobs), timeout_s=1800, log=lambda s: print("  " + s, flush=True))
            wall = time.monotonic() - t0
            load1 = os.getloadavg()[0]
            done = len(summary.finished)
            rows.append((jobs, len(job_list), done, len(summary.errors), wall, 3600.0 * done / wall, load0, load1))
    print(f"\n{len(scenes)} scenes of {args.suite} x method {args.method}, local pool, {os.cpu_count()} CPUs\n")
    print("| --jobs | episodes | finished | errors | wall s | s per episode | episodes per hour | load avg start / end |")
    print("|---|---|---|---|---|---|---|---|")
    for jobs, n, done, errors, wall, rate, l0, l1 in rows:
        print(f"| {jobs} | {n} | {done} | {errors} | {wall:.1f} | {wall / max(done, 1):.1f} | {rate:.0f} | {l0:.1f} / {l1:.1f} |")
    if len(rows) >= 2 and rows[0][5] > 0:
        print(f"\nspeed-up of --jobs {rows[-1][0]} over --jobs {rows[0][0]}: {rows[-1][5] / rows[0][5]:.2f}x")


if __name__ == "__main__":
    main()
