"""Training AR-Net on a ``mrg-dataset`` folder: one command, resumable, deterministic.

Schedule (the paper's §IV, scaled to the number of epochs): Adam (β₁ = 0.9, weight decay
1e-5), learning rate 1e-3 multiplied by 0.1 every ``ceil(epochs / 3)`` epochs (the paper: every
5 of 15), one image per step, horizontal flips with probability 0.5, the RPN and every head
trained jointly (``rpn_only_epochs`` trains the RPN alone first, as the paper does; default 0,
since GT boxes are added to the RoIs from the first step). Losses: RPN objectness + box,
detection objectness + box, attribute (variants ``att``/``att+ct``) and relation.

Determinism: epoch *e* visits the images in the permutation of ``torch.Generator(seed·1000 +
e)`` (the flips come from the same generator), and step *t*'s samplers use
``torch.Generator(seed·10⁶ + t)``; so a run resumed from its state continues exactly as if it
had not stopped (on the same machine and device).

Files, beside ``--out NAME.safetensors``:

* ``NAME.resume.safetensors`` / ``NAME.resume.json`` — the state, written every ``save_every``
  steps and at each epoch's end; a rerun of the same command resumes from it (``--restart``
  starts over); removed when training finishes;
* ``NAME.log.jsonl`` — one JSON line every ``log_every`` steps (mean losses, lr, s/step) and one
  per epoch;
* ``NAME.safetensors`` + ``NAME.json`` — the final model (float16 weights, a few MB), with its
  config, training config, data hash, the MRG threshold τ chosen on training images
  (:func:`mrg_pipeline.models.threshold.choose_threshold`) and training metrics.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import torch
import torch.nn.functional as F

from mrg_pipeline.errors import MrgError
from mrg_pipeline.models import checkpoint as ckpt
from mrg_pipeline.models.arnet import ARNet, ARNetConfig, check_variant
from mrg_pipeline.models.data import ARNetDataset, flip_horizontal, load_dataset
from mrg_pipeline.models.threshold import THRESHOLD_BETA, choose_threshold


@dataclass(frozen=True)
class TrainConfig:
    epochs: int = 15
    lr: float = 1e-3
    weight_decay: float = 1e-5
    lr_gamma: float = 0.1
    lr_step_epochs: int = 0  # 0: ceil(epochs / 3)
    rpn_only_epochs: int = 0
    flip: bool = True
    color_jitter: float = 0.0  # probability per step of a random hue rotation, saturation and brightness change (0: off)
    object_color: float = 0.0  # probability per object and step of its own colour change (0: off)
    object_tint: float = 0.0  # probability per object and step of its own tint, which colours grey objects too (0: off)
    scale_jitter: float = 0.0  # probability per step of resizing the image and its boxes by SCALE_RANGE (0: off)
    seed: int = 0
    max_images: int = 0  # 0: all
    skip_images: int = 0  # leave out the dataset's first N images (those a part-evidence segmenter was trained on)
    # an RGB-only AffNet checkpoint whose part evidence the relation head reads ("": none, the paper's AR-Net)
    part_evidence: str = ""
    evidence_stats: str = "mean+max"  # what of the segmenter's part probabilities over a box it reads
    max_steps: int = 0  # 0: no limit (a smoke run stops after this many steps)
    save_every: int = 200
    log_every: int = 10
    threshold_images: int = 100
    threshold_beta: float = THRESHOLD_BETA  # τ maximises F_β on the threshold images (threshold.choose_threshold)
    grad_clip: float = 10.0
    bn_recalibrate: bool = True  # re-estimate the backbone's BatchNorm statistics on the clean training images at the end

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


#: Settings that may change between a run and its resumption.
RUN_INDEPENDENT = ("max_steps", "save_every", "log_every", "threshold_images", "threshold_beta")


def default_device() -> torch.device:
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


def lr_at(cfg: TrainConfig, epoch: int) -> float:
    step = cfg.lr_step_epochs or max(1, math.ceil(cfg.epochs / 3))
    return cfg.lr * (cfg.lr_gamma ** (epoch // step))


def _truncate_log(path: Path, iteration: int) -> None:
    if not path.exists():
        return
    keep = []
    for line in path.read_text().splitlines():
        try:
            if json.loads(line).get("step", 0) <= iteration:
                keep.append(line)
        except json.JSONDecodeError:
            continue
    path.write_text("".join(k + "\n" for k in keep))


def color_matrix(theta: float, sat: float, bright: float) -> torch.Tensor:
    """The 3×3 linear colour map ``bright · (sat · R + (1 − sat) · G R)``: ``R`` rotates RGB by
    ``theta`` about the grey axis (1, 1, 1)/√3 (Rodrigues' formula: a hue rotation that keeps
    grey grey), ``G`` projects on the grey axis (every entry 1/3), so ``sat`` scales the
    distance from grey (saturation) and ``bright`` every channel."""
    k = torch.full((3,), 1.0 / math.sqrt(3.0))
    kx = torch.tensor([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    rot = torch.eye(3) * math.cos(theta) + math.sin(theta) * kx + (1.0 - math.cos(theta)) * torch.outer(k, k)
    grey = torch.full((3, 3), 1.0 / 3.0)
    return bright * (sat * rot + (1.0 - sat) * grey @ rot)


def color_jitter(image: torch.Tensor, generator: torch.Generator, p: float = 0.8) -> torch.Tensor:
    """With probability ``p``, a random photometric change of a ``(3, h, w)`` image in [0, 1]:
    :func:`color_matrix` with a hue rotation by U(−180°, 180°), saturation × U(0.5, 1.5) and
    brightness × U(0.75, 1.25), clamped to [0, 1]. The held-out (intra) instances differ from
    the training ones in colour and material, which this augmentation varies; boxes and
    relations are unchanged."""
    u = torch.rand(4, generator=generator)
    if float(u[0]) >= p:
        return image
    m = color_matrix((2.0 * float(u[1]) - 1.0) * math.pi, 0.5 + float(u[2]), 0.75 + 0.5 * float(u[3]))
    out = torch.einsum("ij,jhw->ihw", m, image)
    return out.clamp_(0.0, 1.0)


#: Brightness factors of :func:`object_color`, drawn log-uniformly: 0.35 darkens a silver blade
#: toward the held-out black one, 2.0 brightens it toward white.
OBJECT_BRIGHTNESS = (0.35, 2.0)


def object_color(image: torch.Tensor, instance: torch.Tensor, generator: torch.Generator, p: float = 0.5) -> torch.Tensor:
    """Each object of a ``(3, h, w)`` image in [0, 1] (the pixels of one id > 0 of the
    ``(h, w)`` ``instance`` mask), with probability ``p`` on its own, gets its own
    :func:`color_matrix`: hue rotation U(−180°, 180°), saturation × U(0.3, 1.7) and brightness ×
    log-U(:data:`OBJECT_BRIGHTNESS`), clamped to [0, 1]; the table and the other objects are
    unchanged. Image-level jitter moves every colour together, so a silver knife stays the one
    grey object of the scene; this breaks what an object's colour says of its category (the
    held-out instances are other colours and materials), leaving its shape. Draws are made for
    every id 1…255 in order, so an object's change does not depend on which others are seen."""
    def change(x: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        m = color_matrix((2.0 * float(u[0]) - 1.0) * math.pi, 0.3 + 1.4 * float(u[1]), _brightness(float(u[2])))
        return m @ x

    return _per_object(image, instance, generator, p, 3, change)


def _brightness(u: float) -> float:
    """The factor at ``u`` in [0, 1] of the log-uniform range :data:`OBJECT_BRIGHTNESS`."""
    lo, hi = math.log(OBJECT_BRIGHTNESS[0]), math.log(OBJECT_BRIGHTNESS[1])
    return math.exp(lo + (hi - lo) * u)


def _per_object(image: torch.Tensor, instance: torch.Tensor, generator: torch.Generator, p: float, draws: int,
                change: Callable[[torch.Tensor, torch.Tensor], torch.Tensor]) -> torch.Tensor:
    """``image`` with each object (one id > 0 of ``instance``), with probability ``p`` on its own,
    replaced by ``change(its pixels (3, n), its draws (draws,))`` clamped to [0, 1]. ``1 + draws``
    uniforms are drawn for every id 1…255 in order, so an object's change does not depend on
    which others are present."""
    ids = torch.unique(instance)
    ids = ids[ids > 0]
    u = torch.rand(256, 1 + draws, generator=generator)
    out = image.clone()
    for k in ids.tolist():
        if float(u[k, 0]) >= p:
            continue
        sel = instance == k
        out[:, sel] = change(image[:, sel], u[k, 1:]).clamp_(0.0, 1.0)
    return out


#: Tint strength of :func:`object_tint`, drawn uniformly: the share of an object's colour that is
#: the tint's (the rest is its own).
TINT_STRENGTH = (0.5, 1.0)
#: Rec. 601 luma weights: the luminance ``Y = 0.299 R + 0.587 G + 0.114 B`` a tint keeps.
LUMA = (0.299, 0.587, 0.114)


def tint_color(hue: float, saturation: float) -> torch.Tensor:
    """The RGB colour of ``hue`` and ``saturation`` in [0, 1] (HSV with value 1), scaled to luma 1:
    multiplying a pixel's luma by it gives that hue at the pixel's own brightness."""
    h6 = 6.0 * (hue % 1.0)
    sector, frac = int(h6) % 6, h6 - int(h6)
    p, q, t = 1.0 - saturation, 1.0 - saturation * frac, 1.0 - saturation * (1.0 - frac)
    rgb = [(1.0, t, p), (q, 1.0, p), (p, 1.0, t), (p, q, 1.0), (t, p, 1.0), (1.0, p, q)][sector]
    c = torch.tensor(rgb)
    return c / float(torch.dot(c, torch.tensor(LUMA)))


def object_tint(image: torch.Tensor, instance: torch.Tensor, generator: torch.Generator, p: float = 0.5) -> torch.Tensor:
    """Each object of a ``(3, h, w)`` image in [0, 1] (one id > 0 of the ``(h, w)`` ``instance``
    mask), with probability ``p`` on its own, is tinted: with ``Y`` each pixel's luma
    (:data:`LUMA`), ``c`` :func:`tint_color` of hue U(0, 1) and saturation U(0, 1), strength
    ``a`` ~ U(:data:`TINT_STRENGTH`) and brightness ``b`` ~ log-U(:data:`OBJECT_BRIGHTNESS`),

        x' = clamp(b · (a · Y · c + (1 − a) · x), 0, 1).

    :func:`object_color`'s linear map keeps a grey pixel grey (a hue rotation about the grey
    axis and a saturation change do not move it), so a silver spoon or knife, the only colour of
    the seen spoons' bowls and knives' blades, only gets darker or lighter; the tint gives it a
    hue, as the held-out wooden, red and teal instances have, while the luma keeps its shading
    and the contrast between its parts. Draws are made for every id 1…255 in order, as in
    :func:`object_color`."""
    luma = torch.tensor(LUMA, dtype=image.dtype)

    def change(x: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        c = tint_color(float(u[0]), float(u[1])).to(image.dtype)
        a = TINT_STRENGTH[0] + (TINT_STRENGTH[1] - TINT_STRENGTH[0]) * float(u[2])
        return _brightness(float(u[3])) * (a * c[:, None] * (luma @ x)[None] + (1.0 - a) * x)

    return _per_object(image, instance, generator, p, 4, change)


#: Factors of :func:`scale_jitter`, drawn log-uniformly: an object seen 20 % smaller to 25 % larger.
SCALE_RANGE = (0.8, 1.25)


def scale_jitter(image: torch.Tensor, target: dict[str, torch.Tensor], width: int, height: int,
                 generator: torch.Generator, p: float = 0.5) -> tuple[torch.Tensor, dict[str, torch.Tensor], int, int]:
    """With probability ``p``, resize an item by a factor ``f`` drawn log-uniformly from
    :data:`SCALE_RANGE`: the ``(3, h, w)`` image (bilinear, antialiased) to ``(round(f·h),
    round(f·w))``, a ``parts`` mask with it (nearest), and the boxes, given in inclusive pixel
    corners of the ``width × height`` frame, by the realised factors ``f_x = w′/w``, ``f_y =
    h′/h`` about pixel centres (``x′ = (x + ½)·f_x − ½``). Returns ``(image, target, width′,
    height′)`` with the frame scaled by the same factors, so the model's coordinates stay those
    of the input at its scale. A whole-frame change of apparent size, as a camera nearer or
    farther: the held-out (intra) instances are 10–15 % outside the training sizes."""
    u = torch.rand(2, generator=generator)
    if float(u[0]) >= p:
        return image, target, width, height
    lo, hi = math.log(SCALE_RANGE[0]), math.log(SCALE_RANGE[1])
    f = math.exp(lo + (hi - lo) * float(u[1]))
    h, w = image.shape[-2:]
    h2, w2 = max(1, round(h * f)), max(1, round(w * f))
    fx, fy = w2 / w, h2 / h
    out = F.interpolate(image[None], size=(h2, w2), mode="bilinear", align_corners=False, antialias=True)[0]
    b = target["boxes"].clone().double()
    b[:, 0::2] = (b[:, 0::2] + 0.5) * fx - 0.5
    b[:, 1::2] = (b[:, 1::2] + 0.5) * fy - 0.5
    scaled = {**target, "boxes": b.to(target["boxes"].dtype)}
    if "parts" in target:
        scaled["parts"] = F.interpolate(target["parts"][None, None].float(), size=(h2, w2), mode="nearest")[0, 0].to(
            target["parts"].dtype)
    return out.clamp_(0.0, 1.0), scaled, round(width * fx), round(height * fy)


def log_path(out: Path) -> Path:
    out = Path(out)
    return out.with_name(out.with_suffix("").name + ".log.jsonl")


def start_or_resume(out: Path, run_id: dict[str, Any], net: torch.nn.Module, opt: torch.optim.Optimizer,
                    restart: bool, kind: str, identity: str) -> tuple[int, int, int]:
    """``(epoch, position in the epoch, step)`` a training run writing ``out`` starts from.

    With ``restart`` the resume state and the log beside ``out`` are removed and the run starts
    at 0. Otherwise a resume state of the same run (``run_id``: model and training settings and
    the data's hash, named ``identity`` in the error) is loaded into ``net`` and ``opt`` and the
    log is cut back to its step; the state of another run is a one-line error."""
    logp = log_path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if restart:
        for p in (*ckpt.resume_paths(out), logp):
            p.unlink(missing_ok=True)
        return 0, 0, 0
    info = ckpt.read_state_info(out)
    if info is None:
        return 0, 0, 0
    if info.get("run") != json.loads(json.dumps(run_id)):
        raise MrgError(f"{ckpt.resume_paths(out)[1]} is the state of another training run (other {identity}); "
                       "pass --restart to start over or choose another --out")
    info = ckpt.load_state(out, net, opt, kind=kind)
    _truncate_log(logp, info["step"])
    return info["epoch"], info["position"], info["step"]


def train(data_dir: str | Path, out: str | Path, variant: str = "att+ct", config: TrainConfig = TrainConfig(),
          model_config: ARNetConfig | None = None, restart: bool = False, progress: bool = True,
          device: torch.device | None = None) -> dict[str, Any]:
    """Train (or resume training) and write the checkpoint; returns its metadata."""
    from tqdm import tqdm

    check_variant(variant)
    out = Path(out)
    if out.suffix != ".safetensors":
        raise MrgError(f"--out must name a .safetensors file, got {out}")
    device = device or default_device()
    data = load_dataset(data_dir, limit=(config.skip_images + config.max_images) if config.max_images else None)
    data = dataclasses.replace(data, records=data.records[config.skip_images:])
    if not data.records:
        after = f" after the first {config.skip_images}" if config.skip_images else ""
        raise MrgError(f"{data_dir} holds no images{after}")
    mcfg = dataclasses.replace(model_config or ARNetConfig(), variant=variant,
                               part_evidence=config.evidence_stats if config.part_evidence else "")
    torch.manual_seed(config.seed)
    net = ARNet(mcfg).to(device)
    evidence = None
    if config.part_evidence:
        from mrg_pipeline.models.part_evidence import PartEvidence, dataset_evidence

        net.evidence = PartEvidence(config.part_evidence, config.evidence_stats)
        evidence = dataset_evidence(data.records, net.evidence, progress)
    opt = torch.optim.Adam(net.parameters(), lr=config.lr, betas=(0.9, 0.999), weight_decay=config.weight_decay)
    identity = {k: v for k, v in config.to_dict().items() if k not in RUN_INDEPENDENT}
    run_id = {"variant": variant, "model_config": mcfg.to_dict(), "train_config": identity, "data_hash": data.data_hash,
              "images": len(data.records)}
    logp = log_path(out)
    start_epoch, start_pos, step = start_or_resume(out, run_id, net, opt, restart, "arnet", "data, variant or settings")
    ds = ARNetDataset(data.records, mcfg.input_scale, parts=mcfg.part_weight > 0,
                      instances=config.object_color > 0 or config.object_tint > 0, evidence=evidence)
    n = len(ds)
    total_steps = config.epochs * n if not config.max_steps else min(config.max_steps, config.epochs * n)
    t_start = time.perf_counter()
    sums: dict[str, float] = {}
    count = 0
    t_log = time.perf_counter()
    bar = tqdm(total=total_steps, initial=min(step, total_steps), desc=f"mrg-train arnet {variant}", unit="step",
               disable=not progress)
    logf = logp.open("a")

    def save(epoch: int, position: int) -> None:
        ckpt.save_state(out, net, opt, {"run": run_id, "epoch": epoch, "position": position, "step": step})

    net.train()
    done = step >= total_steps
    epoch_losses: list[float] = []
    for epoch in range(start_epoch, config.epochs):
        if done:
            break
        for g in opt.param_groups:
            g["lr"] = lr_at(config, epoch)
        gen = torch.Generator().manual_seed(config.seed * 1000 + epoch)
        perm = torch.randperm(n, generator=gen).tolist()
        flips = (torch.rand(n, generator=gen) < 0.5).tolist()
        rpn_only = epoch < config.rpn_only_epochs
        for pos in range(start_pos if epoch == start_epoch else 0, n):
            i = perm[pos]
            image, target, rec = ds[i]
            if config.flip and flips[pos]:
                image, target = flip_horizontal(image, target, rec.width)
            instance = target.pop("instance", None)
            if config.object_color:
                ogen = torch.Generator().manual_seed(config.seed * 1_000_000 + step + 700_000_000)
                image = object_color(image, instance, ogen, config.object_color)
            if config.object_tint:
                tgen = torch.Generator().manual_seed(config.seed * 1_000_000 + step + 800_000_000)
                image = object_tint(image, instance, tgen, config.object_tint)
            if config.color_jitter:
                cgen = torch.Generator().manual_seed(config.seed * 1_000_000 + step + 500_000_000)
                image = color_jitter(image, cgen, config.color_jitter)
            width, height = rec.width, rec.height
            if config.scale_jitter:
                zgen = torch.Generator().manual_seed(config.seed * 1_000_000 + step + 900_000_000)
                image, target, width, height = scale_jitter(image, target, width, height, zgen, config.scale_jitter)
            sgen = torch.Generator().manual_seed(config.seed * 1_000_000 + step)
            losses = net.forward_train(image.unsqueeze(0).to(device), [target], width, height, sgen, rpn_only)
            opt.zero_grad(set_to_none=True)
            losses["total"].backward()
            if config.grad_clip:
                torch.nn.utils.clip_grad_norm_(net.parameters(), config.grad_clip)
            opt.step()
            step += 1
            count += 1
            for k, v in losses.items():
                sums[k] = sums.get(k, 0.0) + float(v.detach())
            epoch_losses.append(float(losses["total"].detach()))
            bar.update(1)
            if step % config.log_every == 0 or step == total_steps:
                now = time.perf_counter()
                entry = {"step": step, "epoch": epoch, "lr": opt.param_groups[0]["lr"],
                         "s_per_step": (now - t_log) / count, **{k: v / count for k, v in sums.items()}}
                logf.write(json.dumps(entry) + "\n")
                logf.flush()
                bar.set_postfix(loss=f"{entry['total']:.3f}", rel=f"{entry['relation']:.3f}")
                sums, count, t_log = {}, 0, now
            if step % config.save_every == 0:
                save(epoch, pos + 1)
            if step >= total_steps:
                done = True
                break
        completed = not done or pos + 1 == n  # stopped by max_steps in the middle of the epoch: no summary
        if epoch_losses and completed:
            logf.write(json.dumps({"step": step, "epoch_end": epoch,
                                   "mean_total": sum(epoch_losses) / len(epoch_losses)}) + "\n")
            logf.flush()
        epoch_losses = []
        save(epoch + 1 if not done else epoch, 0 if not done else pos + 1)
    bar.close()
    logf.close()
    train_s = time.perf_counter() - t_start

    meta = finish(net, data, out, variant, config, {"train_seconds_this_run": train_s, "steps": step}, device, progress)
    if done and step >= config.epochs * n:
        for p in ckpt.resume_paths(out):
            p.unlink(missing_ok=True)
    return meta


@torch.no_grad()
def recalibrate_batchnorm(net: ARNet, dataset: ARNetDataset, device: torch.device | None = None,
                          progress: bool = False) -> int:
    """Replace the backbone's BatchNorm running statistics by their plain average over every
    image of ``dataset`` as it is seen at inference (no flip, no colour change), with the
    current weights; returns the number of images. Training runs one image per step, so each
    step normalises by that image's own statistics and the running averages follow the
    augmented images (colour jitter moves every image's channel statistics); inference uses
    the running averages, which this makes those of the un-augmented training images."""
    from tqdm import tqdm

    bns = [m for m in net.backbone.modules() if isinstance(m, torch.nn.BatchNorm2d) and m.track_running_stats]
    if not bns:
        return 0
    was = net.training
    net.eval()
    saved = [m.momentum for m in bns]
    for m in bns:
        m.reset_running_stats()
        m.momentum = None  # cumulative average
        m.train()
    dev = device or net.device
    for i in tqdm(range(len(dataset)), desc="batchnorm statistics", unit="img", disable=not progress):
        net.backbone(dataset.image(i).unsqueeze(0).to(dev))
    for m, mom in zip(bns, saved):
        m.momentum = mom
    net.train(was)
    return len(dataset)


def finish(net: ARNet, data, out: Path, variant: str, config: TrainConfig, metrics: dict[str, Any],
           device: torch.device, progress: bool = True) -> dict[str, Any]:
    """The end of a training run: weights rounded to the shipped float16, the BatchNorm
    statistics re-estimated on the clean training images (``bn_recalibrate``), the MRG
    threshold τ fitted on ``threshold_images`` training images, and the checkpoint written
    with its sidecar; returns the metadata."""
    from mrg_pipeline.models.eval import predict_images, table_metrics

    net.load_state_dict({k: (v.half().float() if v.is_floating_point() else v) for k, v in net.state_dict().items()})
    metrics = dict(metrics)
    if config.bn_recalibrate and net.cfg.bn_stats == "running":
        ds = ARNetDataset(data.records, net.cfg.input_scale, cache=False)
        metrics["bn_recalibration_images"] = recalibrate_batchnorm(net, ds, device, progress)
    net.eval()
    sub = data.records[: config.threshold_images]
    images, times = predict_images(net, sub, progress, desc="threshold")
    tau, prf = choose_threshold(images, beta=config.threshold_beta)
    metrics.update({"train_subset": table_metrics(images), "threshold_fit": prf,
                    "cpu_ms_per_image_median": 1000.0 * sorted(times)[len(times) // 2] if times else None})
    meta = {"variant": variant, "config": net.cfg.to_dict(), "training": config.to_dict(), "data_hash": data.data_hash,
            "data": str(data.root), "images": len(data.records), "threshold": tau, "metrics": metrics,
            "device": str(device)}
    if net.evidence is not None:  # named relative to the checkpoint's folder, so that the two can ship together
        rel = os.path.relpath(net.evidence.path.resolve(), Path(out).resolve().parent)
        meta["part_evidence"] = {"path": rel, "sha256": net.evidence.checkpoint}
    meta["sha256"] = ckpt.save_checkpoint(out, net.state_dict(), meta, dtype=torch.float16)
    return meta
