"""Task recognition rate (TRR) of an MRG method on a whole suite, without manipulation.

    python benchmarks/trr_suite.py [--suite episodes/suites/paper.yaml] [--method arnet|dkg|as|oracle]
                                   [--variant att+ct] [--checkpoint FILE ...] [--only NAME,...]

Each scene runs the stages an episode runs up to task recognition (scene → settle → capture →
MRG → recognition, DESIGN §3.1–3.4), with the same code as ``mrg-run``, and nothing is recorded.
Recognition is what TRR counts, so this gives ``mrg-run``'s TRR on the suite in a few seconds
per scene instead of a minute. Prints one line per scene (recognised or not, the matched
edge's score, the number of MRG edges above the threshold) and TRR per split and relation
with 95 % Wilson intervals.

With several ``--checkpoint`` files each scene is captured once and every checkpoint builds its
MRG from the same frame; the per-split table is printed per checkpoint, then a matrix of
which checkpoint recognises which scene and, per scene, by how many of them. A scene none of
several trainings recognises is a limit of the model family, not of one training's draw.

With ``--thresholds T1,T2,…`` recognition is also re-decided from the same MRGs at each score
threshold τ in place of the method's own (the graphs are built once), and TRR per split is
printed per τ: how much of TRR the threshold, not the ranking, decides.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--suite", default=str(ROOT / "episodes" / "suites" / "paper.yaml"))
    ap.add_argument("--method", default="arnet", help="arnet (default), dkg, as or oracle (make_method's names)")
    ap.add_argument("--variant", default=None)
    ap.add_argument("--checkpoint", action="append", default=None,
                    help="arnet: its checkpoint; dkg: the detector's; as: the AR-Net whose detections give the boxes "
                    "(repeatable: every checkpoint on the same captures)")
    ap.add_argument("--only", default="", help="comma-separated scene names (default: all)")
    ap.add_argument("--thresholds", default="",
                    help="comma-separated MRG score thresholds to re-decide recognition at (default: none)")
    args = ap.parse_args(argv)
    try:
        taus = [float(t) for t in args.thresholds.split(",") if t.strip()]
    except ValueError:
        ap.error(f"--thresholds must be comma-separated numbers, got {args.thresholds!r}")

    import dataclasses

    import numpy as np

    from mrg_pipeline.methods import make_method
    from mrg_pipeline.methods.base import Method
    from mrg_pipeline.scene.instantiate import instantiate
    from mrg_pipeline.scene.suite import load_suite
    from mrg_pipeline.sim import layout
    from mrg_pipeline.sim.world import World
    from mrg_pipeline.stages.capture import capture
    from mrg_pipeline.stages.recognition import recognise
    from mrg_pipeline.types import TaskRequest

    specs = list(load_suite(args.suite).scenes)
    if args.only:
        keep = set(args.only.split(","))
        specs = [s for s in specs if s.name in keep]
    checkpoints: list[str | None] = list(args.checkpoint or [None])
    hits: list[dict[tuple[str, str], list[bool]]] = [defaultdict(list) for _ in checkpoints]
    swept: list[dict[float, dict[str, list[bool]]]] = [{t: defaultdict(list) for t in taus} for _ in checkpoints]
    labels = [args.method for _ in checkpoints]
    per_scene: list[tuple[str, list[bool]]] = []
    methods: dict[int, Method] = {}
    t0 = time.perf_counter()
    for k, spec in enumerate(specs, 1):
        scene = instantiate(spec)
        world = World(scene, layout.camera_pose())
        world.settle()
        cap, gt = capture(world, np.random.default_rng(spec.seed))
        task = scene.task
        request = TaskRequest(task, gt.boxes[task.subject], gt.boxes[task.object])
        row = []
        for c, checkpoint in enumerate(checkpoints):
            if c not in methods or args.method == "oracle":  # only the oracle's MRG depends on the scene's ground truth
                methods[c] = make_method(args.method, gt, args.variant, checkpoint)
                labels[c] = f"{args.method} {getattr(methods[c], 'variant', '')} {getattr(methods[c], 'checkpoint', '')[:19]}".strip()
            method = methods[c]
            graph = method.build_mrg(cap)
            rec = recognise(graph, request)
            n_edges = sum(1 for e in graph.edges if e.score >= graph.threshold)
            hits[c][(spec.split, task.relation.label)].append(rec.recognised)
            row.append(rec.recognised)
            for t in taus:
                swept[c][t][spec.split].append(recognise(dataclasses.replace(graph, threshold=t), request).recognised)
            score = f"{rec.score:.3f}" if rec.recognised else "  -  "
            tag = f" #{c}" if len(checkpoints) > 1 else ""
            print(f"[{k:2d}/{len(specs)}]{tag} {'ok  ' if rec.recognised else 'miss'} {spec.name:<18} {task.relation.label:<8} "
                  f"score {score}  edges {n_edges:2d}  {'' if rec.recognised else rec.message}", flush=True)
        per_scene.append((spec.name, row))

    for c, checkpoint in enumerate(checkpoints):
        _print_rates(hits[c], labels[c] + (f"; #{c} {checkpoint}" if len(checkpoints) > 1 else ""))
        if taus:
            _print_sweep(swept[c])
    if len(checkpoints) > 1:
        _print_matrix(per_scene, len(checkpoints))
    print(f"total {time.perf_counter() - t0:.0f} s for {len(specs)} scenes")
    return 0


def _print_rates(hits: dict[tuple[str, str], list[bool]], label: str) -> None:
    """TRR per split and relation with 95 % Wilson intervals."""
    from mrg_pipeline.scoring.rates import wilson_interval

    def cell(rows: list[bool]) -> str:
        if not rows:
            return "-"
        lo, hi = wilson_interval(sum(rows), len(rows)) or (0.0, 0.0)
        return f"{100 * sum(rows) / len(rows):.1f}% ({sum(rows)}/{len(rows)}) [{100 * lo:.0f}, {100 * hi:.0f}]"

    rels = sorted({r for _, r in hits})
    splits = [s for s in ("seen", "intra", "inter") if any(k[0] == s for k in hits)]
    print(f"\nTRR per split and relation ({label}; 95 % Wilson intervals)")
    print(f"{'split':<7}" + "".join(f"{r:>24}" for r in rels) + f"{'all':>26}")
    for s in splits:
        row = [hits.get((s, r), []) for r in rels]
        print(f"{s:<7}" + "".join(f"{cell(x):>24}" for x in row) + f"{cell(sum(row, [])):>26}")
    every = [v for rows in hits.values() for v in rows]
    print(f"{'all':<7}" + "".join(f"{cell(sum((hits.get((s, r), []) for s in splits), [])):>24}" for r in rels)
          + f"{cell(every):>26}")


def _print_sweep(swept: dict[float, dict[str, list[bool]]]) -> None:
    """Recognised / scenes per split with recognition re-decided at each threshold τ."""
    splits = [s for s in ("seen", "intra", "inter") if any(s in v for v in swept.values())]
    print("\nTRR re-decided at each MRG threshold τ (recognised / scenes)")
    print(f"{'tau':>7}" + "".join(f"{s:>9}" for s in splits) + f"{'all':>9}")
    for t, per in sorted(swept.items()):
        cells = [f"{sum(per[s])}/{len(per[s])}" for s in splits]
        every = sum((per[s] for s in splits), [])
        print(f"{t:>7.3f}" + "".join(f"{c:>9}" for c in cells) + f"{sum(every)}/{len(every)}".rjust(9))


def _print_matrix(per_scene: list[tuple[str, list[bool]]], n: int) -> None:
    """One row per scene: x where checkpoint #c recognises it, and by how many of the n."""
    print(f"\nrecognised per scene and checkpoint (x: recognised; last column: by how many of {n})")
    print(f"{'scene':<20}" + "".join(f"{c:>3}" for c in range(n)) + "    of n")
    for name, row in per_scene:
        print(f"{name:<20}" + "".join(f"{'x' if r else '.':>3}" for r in row) + f"  {sum(row):>2}/{n}")
    never = [name for name, row in per_scene if not any(row)]
    print(f"recognised by none: {len(never)} ({', '.join(never) or '-'})")


if __name__ == "__main__":
    raise SystemExit(main())
