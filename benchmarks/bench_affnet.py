"""Benchmark the AffNet affordance segmenter: milliseconds per episode on the CPU.

    python benchmarks/bench_affnet.py [--data /work/data/smrd/test] [--checkpoint FILE]
                                      [--episodes 20] [--warmup 3] [--threads 1 2]

An episode's affordance stage segments two crops, the matched edge's subject and object boxes,
with one ``segment`` call each (flip-averaged logits: a batch of two per call, then the labels'
speck removal), then turns the two masks into points (``affordance_points``). For each torch
thread count this times, per episode, after ``--warmup`` episodes and over ``--episodes``:

* ``2 x segment``: the two calls as the stage makes them (what an episode pays);
* ``segment_many``: both crops in one call (a batch of four), for comparison;
* ``points``: ``affordance_points`` on the two masks (region middles, depth-edge cut, lifting);
* ``extent``: :func:`~mrg_pipeline.stages.extent.object_extent` on the two masks (what the
  learned methods' ``segment`` adds to each call; a box that grows is segmented once more), and
  how many of the GT boxes it grows (they are whole, so each one is a false growth).

An "episode" is an image and one GT relationship of it (subject and object GT boxes), with the
image's depth, taken in order from ``--data`` (a ``mrg-dataset`` folder); without ``--data`` the
pairs of kitchen-demo's GT triplets on frames rendered by the capture stage. Prints the median
and the 90th percentile. The machine is shared and noisy: compare rows of one run, not runs.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _episodes(data: Path | None, n: int) -> list[tuple]:
    """``(capture, relation, subject box, object box)`` × n."""
    from mrg_pipeline.types import Box, Relation

    out = []
    if data is not None:
        from mrg_pipeline.models.affnet_eval import capture_from_record
        from mrg_pipeline.models.affnet_train import record_arrays
        from mrg_pipeline.models.data import load_dataset

        for r in load_dataset(data).records:
            if not r.relations:
                continue
            rgb, depth, _, _ = record_arrays(r)
            cap = capture_from_record(r, rgb, depth)
            s, rid, o = r.relations[len(out) % len(r.relations)]
            out.append((cap, Relation(rid), Box(*map(float, r.boxes[s])), Box(*map(float, r.boxes[o]))))
            if len(out) == n:
                return out
        if not out:
            raise SystemExit(f"bench_affnet: no image with a relationship in {data}")
        return [out[k % len(out)] for k in range(n)]
    from mrg_pipeline.scene.instantiate import instantiate
    from mrg_pipeline.scene.spec import load_scene
    from mrg_pipeline.sim import layout
    from mrg_pipeline.sim.world import World
    from mrg_pipeline.stages.capture import capture

    scene = instantiate(load_scene("kitchen-demo"))
    world = World(scene, layout.camera_pose())
    world.settle()
    cap, gt = capture(world, np.random.default_rng(0))
    pairs = [t for t in scene.triplets if t.subject in gt.boxes and t.object in gt.boxes]
    return [(cap, pairs[k % len(pairs)].relation, gt.boxes[pairs[k % len(pairs)].subject],
             gt.boxes[pairs[k % len(pairs)].object]) for k in range(n)]


def _stats(times: list[float]) -> tuple[float, float]:
    return statistics.median(times), sorted(times)[int(0.9 * (len(times) - 1))]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, default=None)
    ap.add_argument("--checkpoint", type=Path, default=None, help="default: the shipped affnet.safetensors")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--threads", type=int, nargs="*", default=[1, 2])
    args = ap.parse_args(argv)

    import torch

    from mrg_pipeline.models.affnet import AffordanceSegmenter, default_checkpoint
    from mrg_pipeline.stages.affordance import AffordanceError, affordance_points
    from mrg_pipeline.stages.extent import object_extent

    path = args.checkpoint or default_checkpoint()
    seg = AffordanceSegmenter.load(path)
    episodes = _episodes(args.data, args.episodes + args.warmup)
    cfg = seg.net.cfg
    print(f"AffNet {path.name} ({seg.checkpoint[:19]}…), {cfg.size}×{cfg.size} crops, flip={seg.flip}, "
          f"clean={seg.clean}; {len(episodes)} episodes from {args.data or 'kitchen-demo (rendered)'}; "
          f"median of {args.episodes} after {args.warmup} warm-up\n")
    print(f"{'threads':>7} {'2 x segment ms':>15} {'p90':>7} {'segment_many ms':>16} {'p90':>7} {'points ms':>10} {'p90':>7}"
          f" {'extent ms':>10} {'p90':>7} {'GT boxes grown':>15}")
    for threads in args.threads:
        torch.set_num_threads(threads)
        two, many, pts, ext = [], [], [], []
        grown = 0
        for k, (cap, rel, sb, ob) in enumerate(episodes):
            t0 = time.perf_counter()
            sub, obj = seg.segment(cap, sb), seg.segment(cap, ob)
            t1 = time.perf_counter()
            seg.segment_many(cap, [sb, ob])
            t2 = time.perf_counter()
            try:
                affordance_points(rel, sub, obj, cap)
            except AffordanceError:
                pass
            t3 = time.perf_counter()
            n_grown = sum(object_extent(cap, box, mask.labels > 0) != box for box, mask in ((sb, sub), (ob, obj)))
            t4 = time.perf_counter()
            if k >= args.warmup:
                two.append(1e3 * (t1 - t0))
                many.append(1e3 * (t2 - t1))
                pts.append(1e3 * (t3 - t2))
                ext.append(1e3 * (t4 - t3))
                grown += n_grown
        (a, ap90), (b, bp90), (c, cp90), (d, dp90) = _stats(two), _stats(many), _stats(pts), _stats(ext)
        print(f"{threads:>7} {a:>15.1f} {ap90:>7.1f} {b:>16.1f} {bp90:>7.1f} {c:>10.1f} {cp90:>7.1f}"
              f" {d:>10.1f} {dp90:>7.1f} {f'{grown} of {2 * args.episodes}':>15}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
