"""Which episodes of a suite a perception change touches (:mod:`mrg_pipeline.bench.touched`).

    python benchmarks/touched.py --suite episodes/suites/paper-val.yaml --methods arnet,dkg,as \\
        --out before.json [--only NAME,...] [--jobs 2]        # in a checkout of the old code
    python benchmarks/touched.py ... --out after.json          # in a checkout of the new code
    python benchmarks/touched.py --compare before.json after.json

Per scene and method it runs an episode's stages up to the affordance points (no motion, no
execution: about 7 s a scene on one core) and writes every field of the points to ``--out``
(JSON, ``"scene:method"`` keys); ``--compare`` prints the episodes whose points differ, with
the fields that changed, then how many: the episodes to record again to measure the change.
A progress line per scene goes to stderr, with its wall time.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


_LOADED: dict[str, object] = {}  # a worker's learned methods, loaded once


def _observe(job: tuple[object, tuple[str, ...]]) -> tuple[str, dict, float]:
    from mrg_pipeline.bench.touched import observe_scene
    from mrg_pipeline.methods import make_method

    spec, names = job
    loaded = _LOADED
    for n in names:
        if n != "oracle" and n not in loaded:
            loaded[n] = make_method(n)
    factories = {n: (lambda gt, n=n: loaded[n] if n in loaded else make_method(n, ground_truth=gt)) for n in names}
    t0 = time.perf_counter()
    return spec.name, observe_scene(spec, factories), time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--suite", type=Path, help="suite YAML")
    p.add_argument("--methods", default="arnet", help="comma-separated methods (default arnet)")
    p.add_argument("--only", help="comma-separated scene names of the suite")
    p.add_argument("--out", type=Path, help="JSON file of the points")
    p.add_argument("--jobs", type=int, default=1, help="processes (default 1)")
    p.add_argument("--compare", nargs=2, type=Path, metavar=("OLD.json", "NEW.json"))
    args = p.parse_args(argv)

    from mrg_pipeline.bench.touched import flatten, touched

    if args.compare:
        old, new = (json.loads(path.read_text()) for path in args.compare)
        changes = touched(old, new)
        for key, fields in changes:
            print(f"{key:34s} " + "; ".join(f"{f}: {d}" for f, d in fields.items()))
        print(f"{len(changes)} of {len(set(old) | set(new))} episodes touched")
        return 0
    if args.suite is None or args.out is None:
        p.error("--suite and --out are needed (or --compare OLD NEW)")

    from mrg_pipeline.scene.suite import load_suite

    specs = load_suite(args.suite).scenes
    if args.only:
        wanted = set(args.only.split(","))
        missing = wanted - {s.name for s in specs}
        if missing:
            p.error(f"not in {args.suite}: {', '.join(sorted(missing))}")
        specs = tuple(s for s in specs if s.name in wanted)
    names = tuple(args.methods.split(","))
    results = []
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for name, recs, wall in pool.map(_observe, [(s, names) for s in specs]):
            results.append((name, recs))
            print(f"{name}: {wall:.1f} s", file=sys.stderr, flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile("w", dir=args.out.parent, suffix=".partial", delete=False) as f:
        json.dump(flatten(results), f, indent=0, sort_keys=True)
    Path(f.name).replace(args.out)  # whole or not at all
    print(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
