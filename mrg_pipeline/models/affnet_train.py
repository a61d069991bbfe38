"""Training AffNet (:mod:`mrg_pipeline.models.affnet`) on a ``mrg-dataset`` folder: resumable, deterministic.

**Data.** Every visible object of every image is one sample. :func:`build_crop_cache` reads each
image's RGB, depth, instance and part PNGs once and keeps, per object, a *context patch*: the
object's GT box widened by :data:`CACHE_MARGIN` on each side, resampled to ``cache_size``²
(RGB bilinear as uint8, depth nearest as float16 metres, the object's own part labels nearest
as uint8; other objects' pixels are background). A training crop is then taken from that patch
(so the 640×480 images are not kept in memory: about 250 MB for 988 images at 96²).

**Augmentation** (all drawn from ``torch.Generator(seed·10⁶ + step)``): box jitter (each edge
moved by up to ±``jitter`` × the box's width or height, standing in for detector boxes), then
the crop window of :func:`~mrg_pipeline.models.affnet.crop_window`; horizontal flip with
probability 0.5 (parts do not depend on left/right); colour: brightness ×U(0.7, 1.3), per-channel
gain ×U(0.85, 1.15) and, with probability ``channel_permute``, a random permutation of the RGB
channels (the intra split has other colours and materials).

**Schedule.** Adam (β = 0.9, 0.999), weight decay ``weight_decay``, learning rate ``lr`` with a
cosine decay over all steps to ``lr · lr_floor``; ``batch_size`` crops per step; epoch *e* visits
the samples in the permutation of ``torch.Generator(seed·1000 + e)``. A resumed run continues
exactly as if it had not stopped (same machine and device).

Files beside ``--out NAME.safetensors`` (as :mod:`mrg_pipeline.models.train`): ``NAME.resume.*``
(state every ``save_every`` steps and at each epoch's end; removed when training finishes),
``NAME.log.jsonl`` (losses, lr, s/step every ``log_every`` steps; one line per epoch), and the
final ``NAME.safetensors`` (float16) + ``NAME.json`` (model config with class weights, training
config, data hash, metrics on a training subset).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch

from mrg_pipeline.errors import MrgError
from mrg_pipeline.models import checkpoint as ckpt
from mrg_pipeline.models.affnet import (MODEL_NAME, NUM_CLASSES, AffNet, AffNetConfig, class_weights, crop_window,
                                        make_input, sample_windows, segmentation_loss)
from mrg_pipeline.models.data import ImageRecord, load_dataset, read_rgb

CACHE_MARGIN = 0.35


@dataclass(frozen=True)
class AffTrainConfig:
    epochs: int = 20
    batch_size: int = 32
    lr: float = 2e-3
    lr_floor: float = 0.02
    weight_decay: float = 1e-4
    jitter: float = 0.1
    flip: bool = True
    color: bool = True
    channel_permute: float = 0.25
    cache_size: int = 96
    seed: int = 0
    max_images: int = 0  # 0: all
    max_steps: int = 0  # 0: no limit
    save_every: int = 100
    log_every: int = 10
    metric_images: int = 100
    grad_clip: float = 10.0

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


RUN_INDEPENDENT = ("max_steps", "save_every", "log_every", "metric_images")


# ----------------------------------------------------------------------------- reading


def read_depth_m(path: Path) -> np.ndarray:
    import cv2

    d = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if d is None:
        raise MrgError(f"cannot read depth image {path}")
    return d.astype(np.float32) / 1000.0


def read_label_png(path: Path) -> np.ndarray:
    import cv2

    m = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if m is None:
        raise MrgError(f"cannot read mask {path}")
    return m


def record_arrays(r: ImageRecord) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """RGB (H, W, 3) uint8, depth (H, W) metres, instance (H, W) uint8 (k + 1 = object k), parts (H, W)."""
    root = r.image_path.parents[1]
    files = r.annotation["files"]
    return (read_rgb(r.image_path), read_depth_m(root / files["depth"]), read_label_png(root / files["instance_mask"]),
            read_label_png(root / files["part_mask"]))


def object_labels(instance: np.ndarray, parts: np.ndarray, object_index: int) -> np.ndarray:
    """The part labels of one object's own pixels (0 elsewhere), full image."""
    return np.where(instance == object_index + 1, parts, 0).astype(np.uint8)


@dataclass
class CropCache:
    """Context patches of every object (see the module docstring)."""

    rgb: torch.Tensor  # (N, 3, C, C) uint8
    depth: torch.Tensor  # (N, 1, C, C) float16 metres
    labels: torch.Tensor  # (N, C, C) uint8
    boxes: torch.Tensor  # (N, 4) float32: the GT box in patch pixels, inclusive-corner convention
    image_ids: list[str]

    def __len__(self) -> int:
        return int(self.rgb.shape[0])

    def counts(self) -> np.ndarray:
        return np.bincount(self.labels.reshape(-1).numpy(), minlength=NUM_CLASSES)[:NUM_CLASSES]


def build_crop_cache(records: Sequence[ImageRecord], cache_size: int = 96, progress: bool = True) -> CropCache:
    from tqdm import tqdm

    rgbs, depths, labels, boxes, ids = [], [], [], [], []
    c = cache_size
    for r in tqdm(records, desc="affnet crops", unit="img", disable=not progress):
        rgb, depth, inst, parts = record_arrays(r)
        rgb_t = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1)[None].float()
        dep_t = torch.from_numpy(depth)[None, None]
        for box, obj in zip(r.boxes.tolist(), r.object_indices):
            win = torch.tensor([crop_window(box, CACHE_MARGIN)], dtype=torch.float32)
            lab = torch.from_numpy(object_labels(inst, parts, obj)).float()[None, None]
            rgbs.append(sample_windows(rgb_t, win, c, "bilinear").round().clamp(0, 255).to(torch.uint8))
            depths.append(sample_windows(dep_t, win, c, "nearest").to(torch.float16))
            labels.append(sample_windows(lab, win, c, "nearest")[:, 0].to(torch.uint8))
            wx0, wy0, wx1, wy1 = win[0].tolist()
            sx, sy = c / (wx1 - wx0), c / (wy1 - wy0)
            x0, y0, x1, y1 = box
            boxes.append([(x0 - wx0) * sx, (y0 - wy0) * sy, (x1 + 1 - wx0) * sx - 1, (y1 + 1 - wy0) * sy - 1])
            ids.append(r.id)
    if not rgbs:
        raise MrgError("the dataset has no visible objects to train the segmenter on")
    return CropCache(torch.cat(rgbs), torch.cat(depths), torch.cat(labels), torch.tensor(boxes, dtype=torch.float32), ids)


def make_batch(cache: CropCache, idx: Sequence[int], cfg: AffNetConfig, tcfg: AffTrainConfig,
               gen: torch.Generator | None) -> tuple[torch.Tensor, torch.Tensor]:
    """Network input and target labels ``(B, S, S)`` of cache samples ``idx``; augmented when ``gen``."""
    ii = torch.as_tensor(list(idx), dtype=torch.long)
    n = len(ii)
    rgb = cache.rgb[ii].float() / 255.0
    depth = cache.depth[ii].float()
    lab = cache.labels[ii].float()[:, None]
    boxes = cache.boxes[ii].clone()
    if gen is not None and tcfg.jitter > 0:
        w = boxes[:, 2] + 1 - boxes[:, 0]
        h = boxes[:, 3] + 1 - boxes[:, 1]
        d = (torch.rand(n, 4, generator=gen) * 2 - 1) * tcfg.jitter
        boxes = boxes + d * torch.stack([w, h, w, h], dim=1)
        boxes[:, 2] = torch.maximum(boxes[:, 2], boxes[:, 0] + 2)
        boxes[:, 3] = torch.maximum(boxes[:, 3], boxes[:, 1] + 2)
    wins = torch.tensor([crop_window(b, cfg.margin) for b in boxes.tolist()], dtype=torch.float32)
    x = make_input(rgb, depth if cfg.use_depth else None, wins, boxes, cfg)
    y = sample_windows(lab, wins, cfg.size, "nearest")[:, 0].round().long()
    if gen is not None:
        if tcfg.color:
            gain = torch.empty(n, 1, 1, 1).uniform_(0.7, 1.3, generator=gen) * \
                torch.empty(n, 3, 1, 1).uniform_(0.85, 1.15, generator=gen)
            rgbx = x[:, :3] * gain
            perm = torch.rand(n, generator=gen) < tcfg.channel_permute
            orders = torch.argsort(torch.rand(n, 3, generator=gen), dim=1)
            for i in torch.nonzero(perm).flatten().tolist():
                rgbx[i] = rgbx[i, orders[i]]
            x = torch.cat([rgbx.clamp(0, 1), x[:, 3:]], dim=1)
        if tcfg.flip:
            flip = torch.rand(n, generator=gen) < 0.5
            x = torch.where(flip[:, None, None, None], x.flip(-1), x)
            y = torch.where(flip[:, None, None], y.flip(-1), y)
    return x, y


def lr_at(tcfg: AffTrainConfig, step: int, total: int) -> float:
    frac = min(1.0, step / max(1, total))
    return tcfg.lr * (tcfg.lr_floor + (1 - tcfg.lr_floor) * 0.5 * (1 + math.cos(math.pi * frac)))


def train_affnet(data_dir: str | Path, out: str | Path, config: AffTrainConfig = AffTrainConfig(),
                 model_config: AffNetConfig | None = None, restart: bool = False, progress: bool = True,
                 device: torch.device | None = None) -> dict[str, Any]:
    """Train (or resume) AffNet and write its checkpoint; returns the checkpoint's metadata."""
    from tqdm import tqdm

    from mrg_pipeline.models.train import log_path, start_or_resume

    out = Path(out)
    if out.suffix != ".safetensors":
        raise MrgError(f"--out must name a .safetensors file, got {out}")
    device = device or torch.device("cpu")
    data = load_dataset(data_dir, limit=config.max_images or None)
    if not data.records:
        raise MrgError(f"{data_dir} holds no images")
    t_cache = time.perf_counter()
    cache = build_crop_cache(data.records, config.cache_size, progress)
    cache_s = time.perf_counter() - t_cache
    base = model_config or AffNetConfig()
    mcfg = dataclasses.replace(base, class_weights=tuple(float(w) for w in class_weights(cache.counts())))
    torch.manual_seed(config.seed)
    net = AffNet(mcfg).to(device)
    opt = torch.optim.Adam(net.parameters(), lr=config.lr, betas=(0.9, 0.999), weight_decay=config.weight_decay)
    identity = {k: v for k, v in config.to_dict().items() if k not in RUN_INDEPENDENT}
    run_id = json.loads(json.dumps({"model": MODEL_NAME, "model_config": mcfg.to_dict(), "train_config": identity,
                                    "data_hash": data.data_hash, "images": len(data.records)}))
    logp = log_path(out)
    start_epoch, start_pos, step = start_or_resume(out, run_id, net, opt, restart, MODEL_NAME, "data or settings")
    n = len(cache)
    bs = config.batch_size
    per_epoch = math.ceil(n / bs)
    full_steps = config.epochs * per_epoch
    total_steps = min(config.max_steps, full_steps) if config.max_steps else full_steps
    weights = torch.tensor(mcfg.class_weights, dtype=torch.float32, device=device)
    bar = tqdm(total=total_steps, initial=min(step, total_steps), desc="mrg-train affnet", unit="step", disable=not progress)
    logf = logp.open("a")
    t_start = time.perf_counter()
    sums, count, t_log = 0.0, 0, time.perf_counter()
    epoch_losses: list[float] = []
    done = step >= total_steps
    net.train()
    pos = start_pos
    for epoch in range(start_epoch, config.epochs):
        if done:
            break
        perm = torch.randperm(n, generator=torch.Generator().manual_seed(config.seed * 1000 + epoch)).tolist()
        first = start_pos if epoch == start_epoch else 0
        for pos in range(first, per_epoch):
            idx = perm[pos * bs:(pos + 1) * bs]
            gen = torch.Generator().manual_seed(config.seed * 1_000_000 + step)
            x, y = make_batch(cache, idx, mcfg, config, gen)
            for g in opt.param_groups:
                g["lr"] = lr_at(config, step, full_steps)
            loss = segmentation_loss(net(x.to(device)), y.to(device), weights)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            if config.grad_clip:
                torch.nn.utils.clip_grad_norm_(net.parameters(), config.grad_clip)
            opt.step()
            step += 1
            count += 1
            lv = float(loss.detach())
            sums += lv
            epoch_losses.append(lv)
            bar.update(1)
            if step % config.log_every == 0 or step == total_steps:
                now = time.perf_counter()
                entry = {"step": step, "epoch": epoch, "lr": opt.param_groups[0]["lr"],
                         "s_per_step": (now - t_log) / count, "loss": sums / count}
                logf.write(json.dumps(entry) + "\n")
                logf.flush()
                bar.set_postfix(loss=f"{entry['loss']:.3f}")
                sums, count, t_log = 0.0, 0, now
            if step % config.save_every == 0:
                ckpt.save_state(out, net, opt, {"run": run_id, "epoch": epoch, "position": pos + 1, "step": step}, kind=MODEL_NAME)
            if step >= total_steps:
                done = True
                break
        completed = not done or pos + 1 == per_epoch
        if epoch_losses and completed:
            logf.write(json.dumps({"step": step, "epoch_end": epoch, "mean_loss": sum(epoch_losses) / len(epoch_losses)}) + "\n")
            logf.flush()
        epoch_losses = []
        if completed:
            ckpt.save_state(out, net, opt, {"run": run_id, "epoch": epoch + 1, "position": 0, "step": step}, kind=MODEL_NAME)
        else:
            ckpt.save_state(out, net, opt, {"run": run_id, "epoch": epoch, "position": pos + 1, "step": step}, kind=MODEL_NAME)
    bar.close()
    logf.close()
    train_s = time.perf_counter() - t_start

    from mrg_pipeline.models.affnet_eval import evaluate_segmentation

    net.eval()
    sub = data.records[: config.metric_images]
    seg = evaluate_segmentation(net.cpu(), sub, progress=progress, desc="train subset")
    metrics = {"train_subset": seg, "train_seconds_this_run": train_s, "cache_seconds": cache_s, "steps": step,
               "samples": n}
    last = [json.loads(line) for line in logp.read_text().splitlines() if line.strip()]
    losses = [e["loss"] for e in last if "loss" in e]
    metrics["final_loss"] = losses[-1] if losses else None
    meta = {"config": mcfg.to_dict(), "training": config.to_dict(), "data_hash": data.data_hash, "data": str(data_dir),
            "images": len(data.records), "metrics": metrics, "device": str(device)}
    meta["sha256"] = ckpt.save_checkpoint(out, net.state_dict(), meta, dtype=torch.float16, model=MODEL_NAME)
    if done and step >= full_steps:
        for p in ckpt.resume_paths(out):
            p.unlink(missing_ok=True)
    return meta
