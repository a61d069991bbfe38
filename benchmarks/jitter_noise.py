"""The outcomes' noise floor: how many flip between repeats that should not matter.

    mrg-bench --suite paper-val --methods arnet --jitter 1,2 --out runs/jitter   # the repeats
    python benchmarks/jitter_noise.py runs/jitter [runs/as-written]               # this table

Reads every episode under the paths (the scene as written counts as the repeat ``none``) and
prints, per method and split and over all splits: scenes with at least two repeats, those that
succeed always / never / sometimes, the successes of the worst and best repeat, the expected
number of flips between two runs D and √D, the standard deviation of the net change in
successes a change that does nothing shows (:mod:`mrg_pipeline.scoring.stability`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("paths", nargs="+", help="episode files or folders")
    p.add_argument("--jobs", type=int, default=2, help="reading processes (default 2)")
    args = p.parse_args(argv)

    from mrg_pipeline.scoring.archive import EpisodeRecord, load
    from mrg_pipeline.scoring.stability import stability

    records = [r for r in load(args.paths, jobs=args.jobs) if isinstance(r, EpisodeRecord)]
    rows = stability(records) + stability(records, per_split=False)
    if not rows:
        print("no scene has two repeats (run mrg-bench --jitter 1,2)", file=sys.stderr)
        return 1
    head = f"{'method':<12} {'split':<6} {'scenes':>6} {'repeats':>7} {'always':>6} {'never':>6} {'mixed':>6} " \
           f"{'successes':>10} {'D':>6} {'sqrt D':>6}"
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r.method:<12} {r.split:<6} {r.scenes:>6} {r.repeats:>7} {r.always:>6} {r.never:>6} {r.mixed:>6} "
              f"{f'{r.successes_low}-{r.successes_high}':>10} {r.expected_flips:>6.2f} {r.net_sd:>6.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
