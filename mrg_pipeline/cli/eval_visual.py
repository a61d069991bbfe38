"""``mrg-eval-visual``: the paper's Table II (PR@1, PR@5, RR@1, RR@5) for AR-Net checkpoints on a dataset
(``--method dkg``: for the DKG baseline's detector and knowledge graph);
with ``--affordance``, the AffNet segmenter's per-class IoU, weighted F-measure and grasp/effect
point errors (:mod:`mrg_pipeline.models.affnet_eval`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Sequence

from mrg_pipeline.cli._common import run_main
from mrg_pipeline.errors import MrgError

PROG = "mrg-eval-visual"


def default_checkpoints() -> list[Path]:
    """The shipped checkpoints (``mrg_pipeline/models/checkpoints/arnet-*.safetensors``), one per variant."""
    root = Path(__file__).resolve().parent.parent / "models" / "checkpoints"
    order = {"base": 0, "att": 1, "ct": 2, "att+ct": 3}
    found = sorted(root.glob("arnet-*.safetensors"), key=lambda p: order.get(p.stem[len("arnet-"):], 9))
    return found


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Evaluate AR-Net checkpoints on a dataset rendered by mrg-dataset: phrase and relationship "
        "detection recall at 1 and 5 (Lu et al. 2016 protocol, IoU >= 0.5 with the +1 convention), one row per checkpoint. "
        "With --affordance: the affordance segmenter on the GT boxes (per-class IoU, weighted F-measure F^w_1 of "
        "Margolin et al. 2014, grasp and effect point errors in mm against the GT parts for each point choice).",
    )
    p.add_argument("--method", choices=("arnet", "dkg"), default="arnet",
                   help="whose graphs: arnet (AR-Net checkpoints, default) or dkg (the DKG baseline's detector + knowledge "
                   "graph; default checkpoint: the shipped dkg-detector.safetensors)")
    p.add_argument("--affordance", action="store_true",
                   help="evaluate the affordance segmenter (default checkpoint: the shipped affnet.safetensors)")
    p.add_argument("--no-points", action="store_true", help="with --affordance: segmentation metrics only")
    p.add_argument("--no-clean", action="store_true", help="with --affordance: plain argmax labels (no speck removal)")
    p.add_argument("--no-flip", action="store_true", help="with --affordance: no mirror-averaged logits")
    p.add_argument("--record", action="store_true",
                   help="with --affordance: also write the results into the checkpoint's JSON sidecar (key 'evaluation', "
                   "one entry per split; the weights and their hash are unchanged)")
    p.add_argument("--data", type=Path, action="append", required=True,
                   help="dataset folder (repeat for several: e.g. test, intra, inter)")
    p.add_argument("--checkpoint", type=Path, action="append",
                   help="checkpoint(s) to evaluate (repeatable; default: the shipped ones, one per variant)")
    p.add_argument("--average", choices=("micro", "image"), default="micro",
                   help="recall averaged over GT triplets (micro, DESIGN §10's protocol, default) or over images "
                   "(each image's recall, then their mean); max@1 and max@5 are that average's ceilings")
    p.add_argument("--max-images", type=int, default=0, help="evaluate only the first N images; 0 = all")
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1, fastest on a shared machine; 0 = torch's default)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _body(argv: Sequence[str] | None) -> int:
    args = _parser().parse_args(argv)
    import torch

    from mrg_pipeline.models.checkpoint import load_arnet
    from mrg_pipeline.models.data import load_dataset
    from mrg_pipeline.models.eval import evaluate, format_table

    if args.threads:
        torch.set_num_threads(args.threads)
    if args.affordance:
        return _affordance(args)
    if args.method == "dkg":
        from mrg_pipeline.models.detector import default_checkpoint as dkg_default, load_detector

        checkpoints = args.checkpoint or [dkg_default()]
        datasets = [load_dataset(d, limit=args.max_images or None) for d in args.data]
        nets = []
        for p in checkpoints:
            net, meta = load_detector(p)
            nets.append((p, net, {**meta, "variant": "dkg"}))
    else:
        checkpoints = args.checkpoint or default_checkpoints()
        if not checkpoints:
            raise MrgError("no checkpoint given and none shipped in mrg_pipeline/models/checkpoints (train one with mrg-train arnet)")
        datasets = [load_dataset(d, limit=args.max_images or None) for d in args.data]
        nets = [(p, *load_arnet(p)) for p in checkpoints]
    variants = [meta["variant"] for _, _, meta in nets]
    unique = len(set(variants)) == len(variants)
    result = []
    for ds in datasets:
        rows = []
        for path, net, meta in nets:
            m = evaluate(net, ds.records, progress=not args.quiet, desc=f"{ds.index.get('split')} {meta['variant']}",
                         average=args.average)
            rows.append((meta["variant"] if unique else f"{meta['variant']} {path.stem}", m))
            result.append({"data": str(ds.root), "split": ds.index.get("split"), "checkpoint": str(path),
                           "variant": meta["variant"], "hash": meta["hash"], **m})
        if args.format == "table":
            print(format_table(rows, f"{ds.index.get('split')} ({ds.root}, {len(ds.records)} images; "
                                     f"{'micro average' if args.average == 'micro' else 'averaged over images'})"))
            print()
    if args.format == "json":
        print(json.dumps(result, indent=1))
    return 0


def _affordance(args: argparse.Namespace) -> int:
    from mrg_pipeline.models.affnet import default_checkpoint, load_affnet
    from mrg_pipeline.models.affnet_eval import evaluate_checkpoint_on, format_points, format_segmentation
    from mrg_pipeline.models.data import load_dataset

    if args.checkpoint and len(args.checkpoint) > 1:
        raise MrgError("--affordance evaluates one segmenter checkpoint at a time")
    path = args.checkpoint[0] if args.checkpoint else default_checkpoint()
    net, meta = load_affnet(path)
    datasets = [load_dataset(d, limit=args.max_images or None) for d in args.data]
    rows, result = [], []
    for ds in datasets:
        split = str(ds.index.get("split"))
        m = evaluate_checkpoint_on(net, ds.records, progress=not args.quiet, desc=f"affnet {split}",
                                   points=not args.no_points, clean=not args.no_clean, flip=not args.no_flip)
        rows.append((split, m))
        result.append({"data": str(ds.root), "split": split, "checkpoint": str(path), "hash": meta["hash"],
                       "clean": not args.no_clean, "flip": not args.no_flip, **m})
    if args.record:
        from mrg_pipeline.models.checkpoint import _atomic_json, sidecar

        side = json.loads(sidecar(Path(path)).read_text())
        side.setdefault("evaluation", {}).update({r["split"]: {k: v for k, v in r.items() if k != "checkpoint"} for r in result})
        _atomic_json(sidecar(Path(path)), side)
    if args.format == "json":
        print(json.dumps(result, indent=1))
    else:
        print(f"affordance segmenter {path} ({meta['hash']}); labels: "
              f"{'plain argmax' if args.no_clean else 'cleaned'}, {'no flip' if args.no_flip else 'flip-averaged'}")
        print(format_segmentation(rows))
        if not args.no_points:
            print()
            print(format_points(rows))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run_main(PROG, _body, argv)


if __name__ == "__main__":
    raise SystemExit(main())
