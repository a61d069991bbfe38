"""Benchmark ``mrg-run``: wall time per stage, file size, and the recorder's share.

Runs ``mrg-run --scene SCENE`` N times as fresh processes (so each pays SAPIEN's start-up and
first-render cost, as a user does), reads every file's ``/stage`` events and ``result`` record,
and prints medians. Start-up = process wall time − the stages' sum (imports, renderer start).

    python benchmarks/bench_run.py [--scene kitchen-demo] [--method arnet|oracle] [--runs 5]

Physics steps per second = simulated steps of the execute stage / its wall time (recording
included), for episodes that reach execution.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mrg_pipeline.record import topics
from mrg_pipeline.record.reader import EpisodeReader


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scene", default="kitchen-demo")
    p.add_argument("--method", default="arnet")
    p.add_argument("--runs", type=int, default=5)
    args = p.parse_args()
    stage_times: dict[str, list[float]] = {}
    walls, sizes, rec_shares, rec_s, steps_per_s, outcomes = [], [], [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.runs):
            out = Path(tmp) / f"run{k}.mcap"
            t = time.perf_counter()
            subprocess.run([sys.executable, "-m", "mrg_pipeline.cli.run", "--scene", args.scene, "--method", args.method, "--out", str(out), "--quiet"],
                           check=True, stdout=subprocess.DEVNULL)
            wall = time.perf_counter() - t
            reader = EpisodeReader(out)
            stages = [m.message for m in reader.messages([topics.STAGE])]
            for ev in stages:
                stage_times.setdefault(ev.stage, []).append(ev.wall_s)
                if ev.stage == "execute" and ev.status in ("ok", "failed") and ev.wall_s > 0:
                    steps_per_s.append((ev.end_ns - ev.start_ns) / 2e6 / ev.wall_s)  # dt = 2 ms
            outcomes.append(reader.result.get("outcome", "") + (f" ({reader.result['failure_reason']})" if reader.result.get("failure_reason") else ""))
            stage_times.setdefault("start-up", []).append(wall - sum(ev.wall_s for ev in stages))
            walls.append(wall)
            sizes.append(out.stat().st_size)
            recorder = float(reader.result["recorder_wall_s"])
            rec_s.append(recorder)
            rec_shares.append(recorder / float(reader.result["wall_time_s"]))
    print(f"mrg-run --scene {args.scene} --method {args.method}: median of {args.runs} runs, {len(__import__('os').sched_getaffinity(0))} cores")
    print(f"{'stage':<14}{'median s':>10}{'min s':>10}{'max s':>10}")
    for stage, values in stage_times.items():
        print(f"{stage:<14}{statistics.median(values):>10.3f}{min(values):>10.3f}{max(values):>10.3f}")
    print(f"{'process total':<14}{statistics.median(walls):>10.3f}{min(walls):>10.3f}{max(walls):>10.3f}")
    print(f"file size per episode: median {statistics.median(sizes) / 1024:.1f} KiB")
    if steps_per_s:
        print(f"physics (execute stage, with recording): median {statistics.median(steps_per_s):.0f} steps/s")
    print(f"outcomes: {', '.join(outcomes)}")
    print(f"recorder: median {statistics.median(rec_s) * 1000:.1f} ms = {100 * statistics.median(rec_shares):.2f} % of the episode's wall time")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
