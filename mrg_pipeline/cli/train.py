"""``mrg-train arnet``: train AR-Net on a ``mrg-dataset`` folder (see :mod:`mrg_pipeline.models.train`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Sequence

from mrg_pipeline.cli._common import run_main
from mrg_pipeline.errors import MrgError, UnknownNameError

PROG = "mrg-train"
MODELS = ("arnet", "affnet", "detector")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Train a perception model on a dataset rendered by mrg-dataset and write a safetensors checkpoint "
        "with its JSON config, data hash, MRG threshold and metrics. Uses CUDA when present. Re-running the same "
        "command resumes from the last saved state.",
    )
    p.add_argument("model", help="arnet (affnet and detector: other issues)")
    p.add_argument("--variant", default="att+ct", choices=("base", "att", "ct", "att+ct"),
                   help="AR-Net ablation (default att+ct, the paper's AR-Net)")
    p.add_argument("--data", type=Path, required=True, help="training dataset folder (mrg-dataset --split train)")
    p.add_argument("--epochs", type=int, default=15, help="epochs (paper: 15; lr x0.1 every ceil(epochs/3))")
    p.add_argument("--out", type=Path, help="checkpoint path (default: arnet-VARIANT.safetensors in the current folder)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--rpn-only-epochs", type=int, default=0,
                   help="train the RPN alone for the first N epochs, as the paper does (default 0: jointly from the start)")
    p.add_argument("--max-steps", type=int, default=0, help="stop after this many steps (smoke runs); 0 = no limit")
    p.add_argument("--max-images", type=int, default=0, help="use only the first N images; 0 = all")
    p.add_argument("--save-every", type=int, default=200, help="steps between resume states")
    p.add_argument("--restart", action="store_true", help="ignore a saved resume state and start over")
    p.add_argument("--device", default="auto", help="auto (CUDA when present), cpu or cuda")
    p.add_argument("--threads", type=int, default=1,
                   help="torch CPU threads (default 1: on a shared 2-core machine one thread ran a step in 0.08 s, "
                   "two threads in 0.3-1.4 s; 0 = torch's default)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _body(argv: Sequence[str] | None) -> int:
    args = _parser().parse_args(argv)
    if args.model not in MODELS:
        raise UnknownNameError(f"unknown model {args.model!r} (known: {', '.join(MODELS)})")
    if args.model != "arnet":
        raise MrgError(f"training {args.model!r} is not implemented in this version yet (try: mrg-train arnet)")
    if args.epochs < 1:
        raise MrgError(f"--epochs must be at least 1, got {args.epochs}")
    import torch

    from mrg_pipeline.models.train import TrainConfig, default_device, log_path, train

    if args.threads:
        torch.set_num_threads(args.threads)
    device = default_device() if args.device == "auto" else torch.device(args.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise MrgError("--device cuda asked but no CUDA device is available")
    out = args.out or Path(f"arnet-{args.variant}.safetensors")
    cfg = TrainConfig(epochs=args.epochs, lr=args.lr, seed=args.seed, max_steps=args.max_steps,
                      rpn_only_epochs=args.rpn_only_epochs,
                      max_images=args.max_images, save_every=args.save_every)
    meta = train(args.data, out, args.variant, cfg, restart=args.restart, progress=not args.quiet, device=device)
    m = meta["metrics"]
    print(json.dumps({"checkpoint": str(out), "sha256": meta["sha256"], "threshold": round(meta["threshold"], 4),
                      "steps": m["steps"], "train_subset": m["train_subset"], "log": str(log_path(out))}))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run_main(PROG, _body, argv)


if __name__ == "__main__":
    raise SystemExit(main())
