"""Checkpoints without pickle: weights in safetensors, everything else in JSON beside them.

A model checkpoint ``NAME.safetensors`` (header metadata ``{"schema": "mrg-arnet/1", "model":
"arnet"}``) has its sidecar ``NAME.json``::

    {"schema": "mrg-arnet/1", "model": "arnet", "variant": "att+ct", "config": {...ARNetConfig...},
     "data_hash": "...", "threshold": τ, "metrics": {...}, "training": {...}, "dtype": "float16"}

A training *resume state* (``NAME.resume.safetensors`` + ``NAME.resume.json``) holds the model,
the optimiser's tensors (``optim/<param index>/<key>``) and the torch RNG state as tensors, and
epoch, iteration, optimiser hyper-parameters and the numpy RNG state as JSON.

Loading a missing file, a file that is not safetensors, or one of another schema or model is a
one-line :class:`~mrg_pipeline.errors.MrgError` (``torch.load`` is never used).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any, Callable, Mapping

import torch

from mrg_pipeline.errors import MrgError

SCHEMA = "mrg-arnet/1"
STATE_SCHEMA = "mrg-arnet-train-state/1"


class CheckpointError(MrgError):
    """A checkpoint that is missing, unreadable or of another schema."""


def sidecar(path: Path) -> Path:
    return Path(path).with_suffix(".json")


def resume_paths(path: Path) -> tuple[Path, Path]:
    p = Path(path)
    base = p.with_suffix("")
    return base.with_name(base.name + ".resume.safetensors"), base.with_name(base.name + ".resume.json")


def file_hash(path: Path) -> str:
    """``sha256:<hex>`` of a safetensors file's content (what an episode records as the checkpoint's
    identity): its header with sorted keys, then its tensor bytes. (The header's metadata map is
    written in no fixed order, so hashing the raw file would differ between equal checkpoints.)"""
    raw = Path(path).read_bytes()
    n = int.from_bytes(raw[:8], "little")
    try:
        header = json.loads(raw[8:8 + n])
    except (json.JSONDecodeError, UnicodeDecodeError):
        return "sha256:" + hashlib.sha256(raw).hexdigest()
    h = hashlib.sha256(json.dumps(header, sort_keys=True).encode())
    h.update(raw[8 + n:])
    return "sha256:" + h.hexdigest()


def _atomic_json(path: Path, data: Mapping[str, Any]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, path)


def _save_tensors(path: Path, tensors: Mapping[str, torch.Tensor], metadata: Mapping[str, str]) -> None:
    from safetensors.torch import save_file

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    save_file({k: v.detach().cpu().contiguous() for k, v in tensors.items()}, str(tmp), metadata=dict(metadata))
    os.replace(tmp, path)


def _load_tensors(path: Path, schema: str, model: str | None) -> dict[str, torch.Tensor]:
    from safetensors import safe_open

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} not found (train one with mrg-train arnet --data DIR --out {path})")
    try:
        with safe_open(str(path), framework="pt") as f:
            meta = f.metadata() or {}
            if meta.get("schema") != schema:
                raise CheckpointError(f"checkpoint {path} has schema {meta.get('schema')!r}, expected {schema!r}")
            if model is not None and meta.get("model") != model:
                raise CheckpointError(f"checkpoint {path} is a {meta.get('model')!r} model, expected {model!r}")
            return {k: f.get_tensor(k) for k in f.keys()}
    except CheckpointError:
        raise
    except Exception as err:  # safetensors raises its own error types for foreign files
        raise CheckpointError(f"checkpoint {path} is not a readable safetensors file ({type(err).__name__})") from None


def _load_json(path: Path, schema: str) -> dict[str, Any]:
    if not path.is_file():
        raise CheckpointError(f"checkpoint metadata {path} not found (it belongs beside the .safetensors file)")
    try:
        meta = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise CheckpointError(f"checkpoint metadata {path} is not valid JSON ({err.msg})") from None
    if meta.get("schema") != schema:
        raise CheckpointError(f"checkpoint metadata {path} has schema {meta.get('schema')!r}, expected {schema!r}")
    return meta


def save_checkpoint(path: str | Path, state: Mapping[str, torch.Tensor], meta: Mapping[str, Any],
                    dtype: torch.dtype | None = None, model: str = "arnet") -> str:
    """Write weights (floating tensors cast to ``dtype`` when given) and the JSON sidecar; returns the file hash."""
    path = Path(path)
    tensors = {k: (v.to(dtype) if dtype is not None and v.is_floating_point() else v) for k, v in state.items()}
    _save_tensors(path, tensors, {"schema": SCHEMA, "model": model})
    full = dict(meta)
    full.update({"schema": SCHEMA, "model": model, "dtype": str(dtype or "as trained").replace("torch.", "")})
    full["sha256"] = file_hash(path)
    _atomic_json(sidecar(path), full)
    return full["sha256"]


def load_checkpoint(path: str | Path, model: str = "arnet") -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Weights (floating tensors as float32) and metadata of a checkpoint."""
    path = Path(path)
    tensors = _load_tensors(path, SCHEMA, model)
    meta = _load_json(sidecar(path), SCHEMA)
    if meta.get("model") != model:
        raise CheckpointError(f"checkpoint metadata {sidecar(path)} is for a {meta.get('model')!r} model, expected {model!r}")
    return {k: (v.float() if v.is_floating_point() else v) for k, v in tensors.items()}, meta


def load_model(path: str | Path, kind: str, config_type: Any, model_type: Any, label: Callable[[Any], str]):
    """``(model, metadata)`` of a ``kind`` checkpoint: its config from the sidecar
    (``config_type.from_dict``), the model built from it (``model_type(cfg)``) and the weights
    loaded strictly; each mismatch is a one-line :class:`CheckpointError` naming ``label(cfg)``."""
    path = Path(path)
    state, meta = load_checkpoint(path, kind)
    try:
        cfg = config_type.from_dict(meta["config"])
    except (KeyError, TypeError) as err:
        raise CheckpointError(f"checkpoint metadata {sidecar(path)} has no valid {label(None)} config ({err})") from None
    net = model_type(cfg)
    missing, unexpected = net.load_state_dict(state, strict=False)
    if missing or unexpected:
        what = f"missing {missing[0]!r}" if missing else f"unexpected {unexpected[0]!r}"
        raise CheckpointError(f"checkpoint {path} does not fit the {label(cfg)} model ({what})")
    meta = dict(meta)
    meta["hash"] = meta.get("sha256") or file_hash(path)
    return net, meta


def load_arnet(path: str | Path, device: str | torch.device = "cpu"):
    """``(ARNet in eval mode, metadata)`` of a checkpoint."""
    from mrg_pipeline.models.arnet import ARNet, ARNetConfig
    from mrg_pipeline.models.part_evidence import attach

    net, meta = load_model(path, "arnet", ARNetConfig, ARNet,
                           lambda cfg: "AR-Net" if cfg is None else f"AR-Net {cfg.variant}")
    attach(net, meta, Path(path))
    return net.to(device).eval(), meta


# ----------------------------------------------------------------------------- training state


def save_state(path: str | Path, model: torch.nn.Module, optimizer: torch.optim.Optimizer, info: Mapping[str, Any],
               kind: str = "arnet") -> None:
    """The resume state of a training run of a ``kind`` model beside its checkpoint ``path``."""
    tpath, jpath = resume_paths(Path(path))
    tensors: dict[str, torch.Tensor] = {f"model/{k}": v for k, v in model.state_dict().items()}
    opt = optimizer.state_dict()
    scalars: dict[str, dict[str, Any]] = {}
    for idx, st in opt["state"].items():
        for key, val in st.items():
            if torch.is_tensor(val):
                tensors[f"optim/{idx}/{key}"] = val
            else:
                scalars.setdefault(str(idx), {})[key] = val
    tensors["rng/torch"] = torch.get_rng_state()
    _save_tensors(tpath, tensors, {"schema": STATE_SCHEMA, "model": kind})
    data = dict(info)
    data.update({"schema": STATE_SCHEMA, "param_groups": opt["param_groups"], "optim_scalars": scalars})
    _atomic_json(jpath, data)


def read_state_info(path: str | Path) -> dict[str, Any] | None:
    """The JSON half of a resume state beside ``path`` (None when there is no complete state)."""
    tpath, jpath = resume_paths(Path(path))
    if not tpath.is_file() or not jpath.is_file():
        return None
    return _load_json(jpath, STATE_SCHEMA)


def load_state(path: str | Path, model: torch.nn.Module, optimizer: torch.optim.Optimizer,
               kind: str = "arnet") -> dict[str, Any] | None:
    """Restore a resume state into ``model`` and ``optimizer``; its JSON info, or None when there is none."""
    tpath, jpath = resume_paths(Path(path))
    if not tpath.is_file() or not jpath.is_file():
        return None
    tensors = _load_tensors(tpath, STATE_SCHEMA, kind)
    info = _load_json(jpath, STATE_SCHEMA)
    model.load_state_dict({k[len("model/"):]: v for k, v in tensors.items() if k.startswith("model/")})
    state: dict[int, dict[str, Any]] = {}
    for k, v in tensors.items():
        if k.startswith("optim/"):
            _, idx, key = k.split("/", 2)
            state.setdefault(int(idx), {})[key] = v
    for idx, d in info.get("optim_scalars", {}).items():
        state.setdefault(int(idx), {}).update(d)
    optimizer.load_state_dict({"state": state, "param_groups": info["param_groups"]})
    torch.set_rng_state(tensors["rng/torch"])
    return info
