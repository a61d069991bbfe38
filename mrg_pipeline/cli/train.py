"""``mrg-train arnet|affnet|detector|as|threshold``: train AR-Net (:mod:`mrg_pipeline.models.train`),
the affordance segmenter AffNet (:mod:`mrg_pipeline.models.affnet_train`) or the DKG baseline's
category detector (:mod:`mrg_pipeline.models.detector`: AR-Net's frozen detection path + a
category head, and the knowledge graph of the training GT) on a ``mrg-dataset`` folder; fit the
AS baseline's MRG threshold (:func:`mrg_pipeline.methods.as_.fit`), or re-fit a trained
checkpoint's (:mod:`mrg_pipeline.models.threshold`)."""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import Sequence

from mrg_pipeline.cli._common import run_main
from mrg_pipeline.errors import MrgError, UnknownNameError
from mrg_pipeline.models.threshold import THRESHOLD_BETA

PROG = "mrg-train"
MODELS = ("arnet", "affnet", "detector", "as", "threshold")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Train a perception model on a dataset rendered by mrg-dataset and write a safetensors checkpoint "
        "with its JSON config, data hash, metrics (and, for arnet, the MRG threshold). arnet uses CUDA when present; "
        "affnet trains on the CPU unless --device says otherwise. Re-running the same command resumes from the last "
        "saved state.",
    )
    p.add_argument("model", help="arnet (AR-Net), affnet (the affordance segmenter) or detector (the DKG baseline: "
                   "a category head on AR-Net's frozen detection path, plus the knowledge graph of the training GT); as: fit the "
                   "AS baseline's MRG threshold on training images (writes as.json, default in the shipped checkpoints folder); "
                   "threshold: re-fit the MRG threshold of the AR-Net or DKG detector --checkpoint on the images it was "
                   "trained on, rewriting its JSON sidecar (the weights are unchanged)")
    p.add_argument("--variant", default="att+ct", choices=("base", "att", "ct", "att+ct"),
                   help="AR-Net ablation (default att+ct, the paper's AR-Net)")
    p.add_argument("--data", type=Path, required=True, help="training dataset folder (mrg-dataset --split train)")
    p.add_argument("--epochs", type=int, default=None,
                   help="epochs (arnet: default 15 as the paper, lr x0.1 every ceil(epochs/3); affnet: default 20, cosine lr)")
    p.add_argument("--out", type=Path, help="checkpoint path (default: arnet-VARIANT.safetensors or affnet.safetensors "
                   "in the current folder)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--lr", type=float, default=None, help="learning rate (arnet default 1e-3, affnet 2e-3)")
    p.add_argument("--batch-size", type=int, default=32, help="affnet: object crops per step (default 32)")
    p.add_argument("--size", type=int, default=64, help="affnet: crop side in pixels (default 64)")
    p.add_argument("--no-depth", action="store_true", help="affnet: RGB only (default: RGB + depth channels)")
    p.add_argument("--rpn-only-epochs", type=int, default=0,
                   help="train the RPN alone for the first N epochs, as the paper does (default 0: jointly from the start)")
    p.add_argument("--color-jitter", type=float, default=0.0, metavar="P",
                   help="arnet: probability per step of a random hue rotation, saturation and brightness change "
                   "of the training image (default 0: off)")
    p.add_argument("--object-color", type=float, default=0.0, metavar="P",
                   help="arnet: probability per object and step of its own random hue, saturation and brightness "
                   "change (instance masks; not in the paper; default 0: off)")
    p.add_argument("--object-tint", type=float, default=0.0, metavar="P",
                   help="arnet: probability per object and step of a random tint that keeps its luma and colours "
                   "grey objects too (instance masks; not in the paper; default 0: off)")
    p.add_argument("--scale-jitter", type=float, default=0.0, metavar="P",
                   help="arnet: probability per step of resizing the training image and its boxes by a factor in "
                   "[0.8, 1.25] (not in the paper; default 0: off)")
    p.add_argument("--input-scale", type=float, default=None, metavar="S",
                   help="arnet: the 640×480 frame is resized by S before the backbone (default: ARNetConfig's 0.5)")
    p.add_argument("--widths", type=str, default=None, metavar="C1,C2,C3,C4",
                   help="arnet: channels of the backbone's four stages (default: ARNetConfig's 16,32,64,128)")
    p.add_argument("--part-weight", type=float, default=0.0, metavar="W",
                   help="arnet: weight of an auxiliary affordance-part loss on the backbone's features (training "
                   "only; not in the paper; default 0: off)")
    p.add_argument("--part-evidence", type=Path, default=None, metavar="AFFNET",
                   help="arnet: the relation head also reads each object's part evidence from this RGB-only AffNet "
                   "checkpoint (mrg-train affnet --no-depth; not in the paper; default: none)")
    p.add_argument("--evidence-stats", default="mean+max", choices=("mean", "mean+max"),
                   help="arnet with --part-evidence: the statistics of the part probabilities over a box the "
                   "relation head reads (default mean+max)")
    p.add_argument("--look-dropout", type=float, default=0.0, metavar="P",
                   help="arnet with --part-evidence: probability per sampled pair that the relation head's look "
                   "terms are left out, so the part evidence alone must carry the relation (training only; not in "
                   "the paper; default 0: off)")
    p.add_argument("--skip-images", type=int, default=0, metavar="N",
                   help="arnet: leave out the first N images (those the --part-evidence segmenter was trained on)")
    p.add_argument("--max-steps", type=int, default=0, help="stop after this many steps (smoke runs); 0 = no limit")
    p.add_argument("--max-images", type=int, default=0, help="use only the first N images; 0 = all")
    p.add_argument("--save-every", type=int, default=None, help="steps between resume states (arnet 200, affnet 100)")
    p.add_argument("--restart", action="store_true", help="ignore a saved resume state and start over")
    p.add_argument("--device", default="auto", help="auto (CUDA when present), cpu or cuda")
    p.add_argument("--threads", type=int, default=1,
                   help="torch CPU threads (default 1: on a shared 2-core machine one thread ran a step in 0.08 s, "
                   "two threads in 0.3-1.4 s; 0 = torch's default)")
    p.add_argument("--arnet", type=Path, default=None,
                   help="detector: the AR-Net checkpoint whose detection path is reused (default: the shipped arnet-att+ct)")
    p.add_argument("--eval-data", type=Path, action="append", default=[],
                   help="detector: after training, evaluate on this dataset (repeatable; category accuracy, PR/RR@1,5) "
                   "and record it in the checkpoint's JSON sidecar")
    p.add_argument("--threshold-beta", type=float, default=THRESHOLD_BETA, metavar="B",
                   help="arnet, detector, as, threshold: the MRG threshold maximises F_B of relationship detection on "
                   f"training images (default {THRESHOLD_BETA:g}: recall weighted above precision; 1: F1)")
    p.add_argument("--checkpoint", type=Path, default=None,
                   help="threshold: the AR-Net or DKG detector checkpoint whose threshold is re-fitted")
    p.add_argument("--other-data", action="store_true",
                   help="threshold: fit on --data although its data hash is not the training run's (e.g. the same "
                   "scenes rendered on another machine); the sidecar records the hash it was fitted on")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _widths(text: str) -> tuple[int, int, int, int]:
    """``--widths C1,C2,C3,C4``: four positive channel counts."""
    try:
        w = tuple(int(t) for t in text.split(","))
    except ValueError:
        w = ()
    if len(w) != 4 or not all(1 <= c <= 1024 for c in w):
        raise MrgError(f"--widths must be four channel counts in [1, 1024] separated by commas, got {text!r}")
    return w  # type: ignore[return-value]


def _body(argv: Sequence[str] | None) -> int:
    args = _parser().parse_args(argv)
    if args.model not in MODELS:
        raise UnknownNameError(f"unknown model {args.model!r} (known: {', '.join(MODELS)})")
    if args.epochs is not None and args.epochs < 1:
        raise MrgError(f"--epochs must be at least 1, got {args.epochs}")
    for option in ("color_jitter", "object_color", "object_tint", "scale_jitter"):
        if not 0.0 <= getattr(args, option) <= 1.0:
            raise MrgError(f"--{option.replace('_', '-')} is a probability in [0, 1], got {getattr(args, option)}")
    if args.input_scale is not None and not 0.1 <= args.input_scale <= 2.0:
        raise MrgError(f"--input-scale must be in [0.1, 2], got {args.input_scale}")
    widths = _widths(args.widths) if args.widths is not None else None
    if args.skip_images < 0:
        raise MrgError(f"--skip-images must be at least 0, got {args.skip_images}")
    if args.part_evidence is not None and not args.part_evidence.is_file():
        raise MrgError(f"--part-evidence: no AffNet checkpoint {args.part_evidence}")
    if args.look_dropout and (args.part_evidence is None or not 0.0 < args.look_dropout < 1.0):
        raise MrgError(f"--look-dropout needs --part-evidence and a probability in (0, 1), got {args.look_dropout}")
    if not 0.0 < args.threshold_beta <= 100.0:
        raise MrgError(f"--threshold-beta must be in (0, 100], got {args.threshold_beta}")
    if args.model == "threshold" and (args.checkpoint is None or not args.checkpoint.is_file()):
        raise MrgError(f"threshold needs --checkpoint naming a checkpoint file, got {args.checkpoint}")
    if not 0.0 <= args.part_weight <= 100.0:
        raise MrgError(f"--part-weight must be in [0, 100], got {args.part_weight}")
    import torch

    from mrg_pipeline.models.train import TrainConfig, default_device, log_path, train

    if args.threads:
        torch.set_num_threads(args.threads)
    if args.model == "affnet":
        return _affnet(args)
    if args.model == "detector":
        return _detector(args)
    if args.model == "as":
        return _as(args)
    if args.model == "threshold":
        return _threshold(args)
    device = default_device() if args.device == "auto" else torch.device(args.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise MrgError("--device cuda asked but no CUDA device is available")
    out = args.out or Path(f"arnet-{args.variant}.safetensors")
    cfg = TrainConfig(epochs=args.epochs or 15, lr=args.lr or 1e-3, seed=args.seed, max_steps=args.max_steps,
                      rpn_only_epochs=args.rpn_only_epochs, color_jitter=args.color_jitter,
                      object_color=args.object_color, object_tint=args.object_tint, scale_jitter=args.scale_jitter,
                      max_images=args.max_images, save_every=args.save_every or 200, skip_images=args.skip_images,
                      part_evidence=str(args.part_evidence) if args.part_evidence else "",
                      evidence_stats=args.evidence_stats, threshold_beta=args.threshold_beta)
    from mrg_pipeline.models.arnet import ARNetConfig

    mcfg = ARNetConfig(part_weight=args.part_weight, look_dropout=args.look_dropout)
    if args.input_scale is not None:
        mcfg = dataclasses.replace(mcfg, input_scale=args.input_scale)
    if widths is not None:
        mcfg = dataclasses.replace(mcfg, widths=widths)
    meta = train(args.data, out, args.variant, cfg, model_config=mcfg, restart=args.restart, progress=not args.quiet, device=device)
    m = meta["metrics"]
    print(json.dumps({"checkpoint": str(out), "sha256": meta["sha256"], "threshold": round(meta["threshold"], 4),
                      "steps": m["steps"], "train_subset": m["train_subset"], "log": str(log_path(out))}))
    return 0


def _affnet(args: argparse.Namespace) -> int:
    import torch

    from mrg_pipeline.models.affnet import AffNetConfig
    from mrg_pipeline.models.affnet_train import AffTrainConfig, train_affnet
    from mrg_pipeline.models.train import log_path

    device = torch.device("cpu") if args.device == "auto" else torch.device(args.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise MrgError("--device cuda asked but no CUDA device is available")
    if args.batch_size < 1 or args.size < 16:
        raise MrgError(f"--batch-size must be at least 1 and --size at least 16, got {args.batch_size} and {args.size}")
    out = args.out or Path("affnet.safetensors")
    cfg = AffTrainConfig(epochs=args.epochs or 20, lr=args.lr or 2e-3, batch_size=args.batch_size, seed=args.seed,
                         max_steps=args.max_steps, max_images=args.max_images, save_every=args.save_every or 100)
    meta = train_affnet(args.data, out, cfg, AffNetConfig(size=args.size, use_depth=not args.no_depth),
                        restart=args.restart, progress=not args.quiet, device=device)
    m = meta["metrics"]
    print(json.dumps({"checkpoint": str(out), "sha256": meta["sha256"], "steps": m["steps"], "samples": m["samples"],
                      "final_loss": m["final_loss"], "train_subset_mIoU": m["train_subset"]["iou"]["mIoU"],
                      "train_subset_Fw": m["train_subset"]["fw"]["mean"], "log": str(log_path(out))}))
    return 0


def _detector(args: argparse.Namespace) -> int:
    from mrg_pipeline.models.detector import DetectorTrainConfig, train_detector
    from mrg_pipeline.models.train import log_path

    if args.arnet is not None and not args.arnet.is_file():
        raise MrgError(f"--arnet {args.arnet}: no such file")
    out = args.out or Path("dkg-detector.safetensors")
    cfg = DetectorTrainConfig(epochs=args.epochs or 40, lr=args.lr or 1e-3, seed=args.seed, max_images=args.max_images,
                              threshold_beta=args.threshold_beta)
    meta = train_detector(args.data, out, args.arnet, cfg, progress=not args.quiet, eval_dirs=args.eval_data)
    m = meta["metrics"]
    print(json.dumps({"checkpoint": str(out), "sha256": meta["sha256"], "threshold": round(meta["threshold"], 4),
                      "categories": len(meta["categories"]), "kg_triples": m["kg_triples"], "samples": m["samples"],
                      "train_seconds": round(m["train_seconds"], 1), "log": str(log_path(out)),
                      "evaluation": {k: {c: v.get(c) for c in ("gt_box_accuracy", "RR@1", "RR@5")}
                                     for k, v in meta.get("evaluation", {}).items()}}))
    return 0


def _as(args: argparse.Namespace) -> int:
    from mrg_pipeline.methods.as_ import SIDECAR, fit

    if args.arnet is not None and not args.arnet.is_file():
        raise MrgError(f"--arnet {args.arnet}: no such file")
    out = args.out or SIDECAR
    if out.suffix != ".json":
        raise MrgError(f"--out must name a .json file for as, got {out}")
    meta = fit(args.data, out, images=args.max_images or 200, eval_dirs=args.eval_data, arnet_checkpoint=args.arnet,
               progress=not args.quiet, beta=args.threshold_beta)
    print(json.dumps({"out": str(out), "threshold": round(meta["threshold"], 4), "fit": meta["threshold_fit"],
                      "evaluation": {k: {c: v.get(c) for c in ("RR@1", "RR@5")} for k, v in meta.get("evaluation", {}).items()}}))
    return 0


def _threshold(args: argparse.Namespace) -> int:
    from mrg_pipeline.models.threshold import refit

    before, meta = refit(args.checkpoint, args.data, args.threshold_beta, progress=not args.quiet,
                         other_data=args.other_data)
    print(json.dumps({"checkpoint": str(args.checkpoint), "threshold": round(meta["threshold"], 4),
                      "previous_threshold": None if before is None else round(before, 4),
                      "fit": meta["metrics"]["threshold_fit"]}))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run_main(PROG, _body, argv)


if __name__ == "__main__":
    raise SystemExit(main())
