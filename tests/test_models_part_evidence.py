"""Part evidence: the mean (and max) of an RGB-only AffNet's part probabilities over boxes, the dataset's GT-box
evidence, and a checkpoint that names its segmenter (found, refused when it reads depth or is
another file)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from mrg_pipeline.errors import MrgError
from mrg_pipeline.models.affnet import AffNet, AffNetConfig
from mrg_pipeline.models.arnet import ARNet, ARNetConfig
from mrg_pipeline.models.checkpoint import load_arnet, save_checkpoint
from mrg_pipeline.models.part_evidence import NUM_PART_CLASSES, PartEvidence, dataset_evidence
from mrg_pipeline.types import AFFORDANCES


def _affnet(path, use_depth: bool = False, seed: int = 0):
    torch.manual_seed(seed)
    cfg = AffNetConfig(size=32, widths=(8, 8, 16, 16), use_depth=use_depth)
    save_checkpoint(path, AffNet(cfg).state_dict(), {"config": cfg.to_dict()}, model="affnet")
    return path


def test_evidence_is_the_mean_and_max_of_the_part_probabilities_over_each_box(tmp_path):
    from mrg_pipeline.models.affnet import predict_probabilities
    from mrg_pipeline.types import Box

    path = _affnet(tmp_path / "rgb.safetensors")
    rgb = (np.random.default_rng(0).random((120, 160, 3)) * 255).astype(np.uint8)
    boxes = torch.tensor([[10.0, 5.0, 49.0, 44.0], [60.0, 20.0, 149.0, 109.0]])
    src = torch.from_numpy(rgb).permute(2, 0, 1)[None].float() / 255.0
    q = predict_probabilities(PartEvidence(path).net, src, None, [Box(10, 5, 49, 44)])[0].reshape(NUM_PART_CLASSES, -1)
    mean = PartEvidence(path, "mean")(rgb, boxes)
    assert mean.shape == (2, NUM_PART_CLASSES) == (2, len(AFFORDANCES))
    assert torch.all(mean >= 0) and torch.allclose(mean.sum(dim=1), torch.ones(2), atol=1e-5)
    assert torch.allclose(mean[0], torch.from_numpy(q.mean(axis=1)).float(), atol=1e-6)
    both = PartEvidence(path)(rgb, boxes)  # mean+max, the default
    assert both.shape == (2, 2 * NUM_PART_CLASSES) and torch.allclose(both[:, :NUM_PART_CLASSES], mean)
    assert torch.allclose(both[0, NUM_PART_CLASSES:], torch.from_numpy(q.max(axis=1)).float(), atol=1e-6)
    assert PartEvidence(path)(rgb, []).shape == (0, 2 * NUM_PART_CLASSES)
    with pytest.raises(MrgError, match="statistics"):
        PartEvidence(path, "median")


def test_a_segmenter_that_reads_depth_is_refused(tmp_path):
    with pytest.raises(MrgError, match="without depth"):
        PartEvidence(_affnet(tmp_path / "rgbd.safetensors", use_depth=True))


def test_dataset_evidence_has_one_row_per_gt_box(tmp_path):
    from types import SimpleNamespace

    import cv2

    img = tmp_path / "a.png"
    cv2.imwrite(str(img), np.full((60, 80, 3), 90, np.uint8))
    rec = SimpleNamespace(id="a", image_path=img, boxes=np.array([[1, 2, 30, 40], [40, 10, 70, 50]], np.float32))
    out = dataset_evidence([rec], PartEvidence(_affnet(tmp_path / "rgb.safetensors"), "mean"))
    assert set(out) == {"a"} and out["a"].shape == (2, NUM_PART_CLASSES) and out["a"].dtype == np.float32


def _arnet_with_evidence(tmp_path, seg, sha):
    torch.manual_seed(0)
    cfg = ARNetConfig(part_evidence="mean+max")
    path = tmp_path / "arnet.safetensors"
    meta = {"variant": cfg.variant, "config": cfg.to_dict(), "threshold": 0.5,
            "part_evidence": {"path": seg.name, "sha256": sha}}
    save_checkpoint(path, ARNet(cfg).state_dict(), meta)
    return path


def test_a_checkpoint_loads_the_segmenter_it_names_and_refuses_another(tmp_path):
    seg = _affnet(tmp_path / "rgb.safetensors")
    sha = PartEvidence(seg).checkpoint
    path = _arnet_with_evidence(tmp_path, seg, sha)
    net, meta = load_arnet(path)  # the segmenter's path is relative to the checkpoint's folder
    assert isinstance(net.evidence, PartEvidence) and net.evidence.checkpoint == sha
    rgb = (np.random.default_rng(1).random((480, 640, 3)) * 255).astype(np.uint8)
    assert net.build_graph(rgb).edges
    _affnet(seg, seed=1)  # another segmenter under the same name
    with pytest.raises(MrgError, match="another checkpoint"):
        load_arnet(path)
    seg.unlink()
    with pytest.raises(MrgError, match="is missing"):
        load_arnet(path)
    side = path.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta.pop("part_evidence")
    side.write_text(json.dumps(meta))
    with pytest.raises(MrgError, match="names no segmenter"):
        load_arnet(path)
