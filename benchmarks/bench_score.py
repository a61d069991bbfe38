"""Benchmark of ``mrg-score``: episodes scored per second, bytes read per episode vs file size.

    python benchmarks/bench_score.py [--episodes 1000] [--jobs 2] [--keep DIR]

1. Makes N small synthetic episodes (:func:`mrg_pipeline.record.synthetic.write_synthetic_episode`,
   20 steps, one colour + depth frame each; methods × splits varied through the metadata) in a
   temporary folder, in parallel processes — timed separately, it is not part of scoring.
2. Scores them in-process exactly as ``mrg-score DIR --jobs J`` does (find, read in J worker
   processes, score, render), timed as a whole, and once more through the console script
   (``mrg-score DIR --format json``: interpreter start and imports included).
3. Prints episodes/second and the bytes read per episode against the mean file size.

Target (issue 7): 1,000 episodes in under 10 s on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

METHODS = ("arnet", "dkg", "as", "oracle")
SPLITS = ("seen", "intra", "inter")


def _make(args: tuple[str, int]) -> int:
    from mrg_pipeline.record.synthetic import write_synthetic_episode

    folder, i = args
    method, split = METHODS[i % len(METHODS)], SPLITS[(i // len(METHODS)) % len(SPLITS)]
    ep = write_synthetic_episode(Path(folder) / split / f"ep{i:05d}_{method}.mcap", steps=20, image_every=20, seed=i,
                                 info={"method": method, "split": split, "episode_id": f"bench-{i}"})
    return ep.path.stat().st_size


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=1000)
    p.add_argument("--jobs", type=int, default=2, help="scoring processes (and creation processes)")
    p.add_argument("--keep", type=Path, default=None, help="make the episodes here and keep them")
    args = p.parse_args()

    from mrg_pipeline.scoring import archive, tables

    folder = args.keep or Path(tempfile.mkdtemp(prefix="bench_score_"))
    folder.mkdir(parents=True, exist_ok=True)
    try:
        t0 = time.perf_counter()
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            sizes = list(pool.map(_make, [(str(folder), i) for i in range(args.episodes)], chunksize=16))
        t_make = time.perf_counter() - t0
        print(f"created {args.episodes} synthetic episodes in {t_make:.1f} s "
              f"({args.episodes / t_make:.1f} /s, {args.jobs} processes), mean file {sum(sizes) / len(sizes) / 1024:.0f} KiB")

        t0 = time.perf_counter()
        items = archive.load([folder], jobs=args.jobs)
        t_read = time.perf_counter() - t0
        report = tables.score(items)
        text = tables.render(report, "table")
        t_total = time.perf_counter() - t0
        n = report.files["scored"] + report.files[archive.NOT_AVAILABLE]
        assert n == args.episodes, report.files
        print(f"scored {n} episodes in {t_total:.2f} s in-process (read {t_read:.2f} s, score + render "
              f"{t_total - t_read:.2f} s): {n / t_total:.0f} episodes/s with --jobs {args.jobs}")
        per_read = report.bytes_read / n
        per_size = report.bytes_total / n
        print(f"bytes read per episode: {per_read / 1024:.1f} KiB of {per_size / 1024:.1f} KiB "
              f"({100 * per_read / per_size:.1f}% of the file)")

        exe = Path(sys.executable).with_name("mrg-score")
        cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "mrg_pipeline.cli.score"]
        t0 = time.perf_counter()
        proc = subprocess.run([*cmd, str(folder), "--jobs", str(args.jobs), "--format", "json"],
                              capture_output=True, text=True)
        t_cli = time.perf_counter() - t0
        print(f"mrg-score {folder} --jobs {args.jobs}: exit {proc.returncode}, {t_cli:.2f} s wall "
              f"({args.episodes / t_cli:.0f} episodes/s, interpreter start and imports included)")
        print(f"CPUs available: {len(os.sched_getaffinity(0))}")
        print(text.splitlines()[0])
        return 0 if proc.returncode == 0 else 1
    finally:
        if args.keep is None:
            shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
