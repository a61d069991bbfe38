"""``mrg-dataset``: render a synthetic SMRD-like dataset (format: :mod:`mrg_pipeline.models.dataset_gen`)."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Sequence

from mrg_pipeline.cli._common import run_main

PROG = "mrg-dataset"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Render random kitchen scenes of a split and write images, depth, boxes, instance masks, "
        "affordance part masks, per-object attributes and the GT MRG (one JSON per image + index.json). "
        "Deterministic per --seed; re-running the same command resumes (finished images are kept).",
    )
    p.add_argument("--out", type=Path, required=True, help="output folder (created)")
    p.add_argument("--split", required=True, choices=("train", "test", "intra", "inter"),
                   help="train/test: seen categories and ranges; intra: held-out ranges; inter: novel categories")
    p.add_argument("--images", type=int, required=True, help="number of images (SMRD: 988 train, 183 test)")
    p.add_argument("--seed", type=int, default=0, help="dataset seed (default 0)")
    p.add_argument("--bed-fraction", type=float, default=0.0, metavar="F",
                   help="fraction of the empty bowls, pots, pans and woks that hold a bed of 1-3 layers of beads, "
                   "as the suite's scoop targets do (default 0: a few beads at most)")
    p.add_argument("--look-fraction", type=float, default=0.0, metavar="L",
                   help="fraction of the objects that get one random surface look (roughness, metallic) in place of "
                   "their material's; colours and annotations unchanged (not in the paper; default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _body(argv: Sequence[str] | None) -> int:
    args = _parser().parse_args(argv)
    from mrg_pipeline.models.dataset_gen import Variations, generate

    variations = Variations(bed_fraction=args.bed_fraction, look_fraction=args.look_fraction)
    t0 = time.perf_counter()
    index = generate(args.out, args.split, args.images, args.seed, progress=not args.quiet, variations=variations)
    summary = {k: index[k] for k in ("split", "count", "relationships", "objects", "relations_per_class", "data_hash")}
    summary["rendered_now"] = index["rendered_now"]
    summary["seconds_per_rendered_image"] = round(index["seconds_per_rendered_image"], 3)
    summary["wall_s"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(summary))
    print(f"wrote {args.out / 'index.json'}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run_main(PROG, _body, argv)


if __name__ == "__main__":
    raise SystemExit(main())
