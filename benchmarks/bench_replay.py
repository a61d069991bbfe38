"""Benchmark of ``mrg-replay --save``: conversion time and ``.rrd`` size per episode.

Usage::

    python benchmarks/bench_replay.py [EPISODE.mcap ...] [--repeat 5]

Without files it writes synthetic episodes (every topic, 50 Hz /tf, joint states and sim
state; a colour + depth frame every 5 s) of 10 s and 60 s of sim time. Each file is converted
``--repeat`` times in-process (open, read, log, write the .rrd); the table gives the median
wall time, the messages per second, and the .rrd size against the .mcap size.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from mrg_pipeline.replay.log import replay_file


def _synthetic(folder: Path) -> list[Path]:
    from mrg_pipeline.record.synthetic import write_synthetic_episode

    out = []
    for seconds in (10, 60):
        steps = seconds * 50
        out.append(write_synthetic_episode(folder / f"synthetic_{seconds}s.mcap", steps=steps, image_every=250).path)
    return out


def bench(path: Path, repeat: int, folder: Path) -> dict[str, float | str | int]:
    times, size, messages = [], 0, 0
    for i in range(repeat):
        rrd = folder / f"{path.stem}_{i}.rrd"
        start = time.perf_counter()
        report = replay_file(path, rrd)
        times.append(time.perf_counter() - start)
        size, messages = rrd.stat().st_size, report.messages
        rrd.unlink()
    median = statistics.median(times)
    mcap = path.stat().st_size
    return {"file": path.name, "messages": messages, "median_s": median, "min_s": min(times),
            "msg_per_s": messages / median if median > 0 else 0.0, "mcap_mb": mcap / 1e6, "rrd_mb": size / 1e6,
            "ratio": size / mcap if mcap else 0.0}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("files", nargs="*", type=Path)
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench-replay-") as tmp:
        folder = Path(tmp)
        files = list(args.files) or _synthetic(folder)
        rows = [bench(f, args.repeat, folder) for f in files]
    header = f"{'episode':32} {'messages':>8} {'median s':>9} {'min s':>7} {'msg/s':>9} {'mcap MB':>8} {'rrd MB':>8} {'rrd/mcap':>8}"
    print(header)
    print("-" * len(header))
    for r in rows:
        print(f"{r['file']:32} {r['messages']:>8} {r['median_s']:>9.3f} {r['min_s']:>7.3f} {r['msg_per_s']:>9.0f} "
              f"{r['mcap_mb']:>8.2f} {r['rrd_mb']:>8.2f} {r['ratio']:>8.2f}")
    print(f"(median of {args.repeat} conversions each; python {sys.version.split()[0]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
