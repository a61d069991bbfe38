"""Benchmark AR-Net inference: milliseconds per 640×480 frame on the CPU.

    python benchmarks/bench_arnet.py [--data data/smrd/test] [--checkpoint FILE ...]
                                     [--frames 20] [--warmup 3] [--threads 1 2]

For each checkpoint (default: every shipped ``arnet-*.safetensors`` and candidate) and each
torch thread count, runs ``build_graph`` (preprocessing, backbone, RPN, detection, subgraphs,
relation head, triplet NMS, graph) on ``--frames`` dataset images after ``--warmup`` frames, and
prints the median, the 90th percentile and the ratio to the first row measured in this run.
Without ``--data`` it uses frames rendered from the kitchen-demo scene by the capture stage.
The machine is shared and noisy: compare rows of one run, not runs.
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


def _frames(data: Path | None, n: int) -> list[np.ndarray]:
    if data is not None:
        import cv2

        paths = sorted((data / "images").glob("*.png"))[:n]
        if not paths:
            raise SystemExit(f"bench_arnet: no images in {data / 'images'}")
        return [cv2.cvtColor(cv2.imread(str(p)), cv2.COLOR_BGR2RGB) for p in paths]
    from mrg_pipeline.scene.instantiate import instantiate
    from mrg_pipeline.scene.spec import load_scene
    from mrg_pipeline.sim import layout
    from mrg_pipeline.sim.world import World
    from mrg_pipeline.stages.capture import capture

    world = World(instantiate(load_scene("kitchen-demo")), layout.camera_pose())
    world.settle()
    return [capture(world, np.random.default_rng(k))[0].rgb for k in range(min(n, 4))]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, default=None)
    ap.add_argument("--checkpoint", type=Path, nargs="*", action="extend", default=None)
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--threads", type=int, nargs="*", default=[1, 2])
    args = ap.parse_args(argv)

    import torch

    from mrg_pipeline.models.checkpoint import load_arnet

    ck_dir = ROOT / "mrg_pipeline" / "models" / "checkpoints"
    found = sorted(ck_dir.glob("arnet-*.safetensors")) + sorted((ck_dir / "candidates").glob("arnet-*.safetensors"))
    checkpoints = args.checkpoint or [p for p in found if ".resume" not in p.name]  # not training states
    if not checkpoints:
        raise SystemExit("bench_arnet: no AR-Net checkpoint found (train one with mrg-train arnet)")
    frames = _frames(args.data, args.frames + args.warmup)
    print(f"{len(frames)} distinct frames of {frames[0].shape[1]}×{frames[0].shape[0]}; "
          f"median of {args.frames} after {args.warmup} warm-up\n")
    print(f"{'checkpoint':<28} {'variant':<8} {'threads':>7} {'median ms':>10} {'p90 ms':>8} {'ratio':>6}")
    first = None
    for ck in checkpoints:
        net, meta = load_arnet(ck)
        for threads in args.threads:
            torch.set_num_threads(threads)
            times = []
            with torch.no_grad():
                for k in range(args.warmup + args.frames):
                    t0 = time.perf_counter()
                    net.build_graph(frames[k % len(frames)])
                    if k >= args.warmup:
                        times.append(1e3 * (time.perf_counter() - t0))
            med = statistics.median(times)
            p90 = sorted(times)[int(0.9 * (len(times) - 1))]
            first = first or med
            print(f"{ck.name[:28]:<28} {meta['config']['variant']:<8} {threads:>7} {med:>10.1f} {p90:>8.1f} {med / first:>6.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
