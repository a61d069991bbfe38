"""The MRG threshold τ of :mod:`mrg_pipeline.models.threshold`: choose_threshold on a hand-worked image; refit on rendered images."""

from __future__ import annotations

import json

import pytest

from mrg_pipeline.models.threshold import THRESHOLD_BETA, choose_threshold
from mrg_pipeline.scoring.matching import GtRelation, ImageRelations, PredRelation
from mrg_pipeline.types import Box, Relation

POUR, CUT = int(Relation.POUR), int(Relation.CUT)
A, B, C, D = Box(0, 0, 9, 9), Box(50, 50, 69, 69), Box(100, 0, 119, 19), Box(200, 0, 219, 19)


def _far(k: int) -> Box:
    """A box overlapping no other box of the image."""
    return Box(300 + 30 * k, 300, 319 + 30 * k, 319)


def _image() -> ImageRelations:
    """Two GT triplets; six predictions ranked 0.9 T, 0.6 F, 0.5 F, 0.4 F, 0.3 T, 0.1 F (T: matches a GT).

    Prefix n:      1     2     3     4     5     6
    P(n):          1    1/2   1/3   1/4   2/5   1/3
    R(n):         1/2   1/2   1/2   1/2    1     1
    F1(n):        2/3   1/2   2/5   1/3   4/7   1/2     → n* = 1, τ = (0.9 + 0.6) / 2
    F2(n):        5/9   1/2   5/11  5/13  10/13 5/7     → n* = 5, τ = (0.3 + 0.1) / 2
    """
    gt = (GtRelation(A, POUR, B), GtRelation(C, CUT, D))
    preds = (PredRelation(A, POUR, B, 0.9),
             PredRelation(_far(0), POUR, _far(1), 0.6),
             PredRelation(_far(2), CUT, _far(3), 0.5),
             PredRelation(_far(4), CUT, _far(5), 0.4),
             PredRelation(C, CUT, D, 0.3),
             PredRelation(_far(6), POUR, _far(7), 0.1))
    return ImageRelations(gt, preds)


def test_f1_keeps_the_best_prefix_of_equal_weight():
    tau, fit = choose_threshold([_image()], beta=1.0)
    assert tau == pytest.approx(0.75)
    assert fit == pytest.approx({"precision": 1.0, "recall": 0.5, "f": 2 / 3, "beta": 1.0})


def test_f2_weighs_recall_and_keeps_the_prefix_that_recalls_both():
    tau, fit = choose_threshold([_image()], beta=2.0)
    assert tau == pytest.approx(0.2)
    assert fit == pytest.approx({"precision": 0.4, "recall": 1.0, "f": 10 / 13, "beta": 2.0})


def test_default_is_f2():
    assert THRESHOLD_BETA == 2.0 and choose_threshold([_image()])[0] == pytest.approx(0.2)


def test_last_prediction_best_keeps_everything_and_no_predictions_give_the_neutral_half():
    one = ImageRelations((GtRelation(A, POUR, B),), (PredRelation(_far(0), POUR, _far(1), 0.8),
                                                    PredRelation(A, POUR, B, 0.2)))
    assert choose_threshold([one], beta=1.0)[0] == pytest.approx(0.2)
    assert choose_threshold([ImageRelations((GtRelation(A, POUR, B),), ())]) == (
        0.5, {"precision": 0.0, "recall": 0.0, "f": 0.0, "beta": 2.0})


def test_beta_must_be_positive():
    with pytest.raises(ValueError, match="beta must be positive"):
        choose_threshold([_image()], beta=0.0)


def _tiny_arnet(dataset, path, beta):
    """Two training steps of AR-Net on the three rendered images, τ fitted with F_β on all three."""
    import torch

    from mrg_pipeline.models.train import TrainConfig, train

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return train(dataset[0], path, "att+ct", TrainConfig(epochs=1, max_steps=2, threshold_images=3, threshold_beta=beta),
                     progress=False, device=torch.device("cpu"))
    finally:
        torch.set_num_threads(before)


def test_refit_gives_the_runs_threshold_back_and_rewrites_only_the_threshold(dataset, tmp_path):
    from mrg_pipeline.models.checkpoint import load_arnet
    from mrg_pipeline.models.threshold import refit

    ckpt = tmp_path / "a.safetensors"
    meta = _tiny_arnet(dataset, ckpt, beta=1.0)
    assert meta["training"]["threshold_beta"] == 1.0 and meta["metrics"]["threshold_fit"]["beta"] == 1.0
    weights, sidecar = ckpt.read_bytes(), json.loads(ckpt.with_suffix(".json").read_text())
    before, same = refit(ckpt, dataset[0], beta=1.0)
    assert before == meta["threshold"] and same["threshold"] == pytest.approx(meta["threshold"], abs=1e-2)
    _, new = refit(ckpt, dataset[0], beta=2.0)
    assert new["training"]["threshold_beta"] == 2.0 and new["metrics"]["threshold_fit"]["beta"] == 2.0
    assert new["threshold"] <= same["threshold"] + 1e-9  # recall weighted more never raises τ here
    assert ckpt.read_bytes() == weights
    _, loaded = load_arnet(ckpt)
    assert loaded["threshold"] == new["threshold"] and loaded["sha256"] == meta["sha256"]
    after = json.loads(ckpt.with_suffix(".json").read_text())
    assert {k for k in sidecar if sidecar[k] != after[k]} <= {"threshold", "training", "metrics"}
    assert {k for k in sidecar["training"] if sidecar["training"][k] != after["training"][k]} == {"threshold_beta"}
    assert "threshold_data" not in after["metrics"]


def test_refit_on_other_data_records_what_it_was_fitted_on(dataset, tmp_path):
    import shutil

    from mrg_pipeline.models.threshold import refit

    ckpt = tmp_path / "a.safetensors"
    _tiny_arnet(dataset, ckpt, beta=1.0)
    copy = tmp_path / "rerendered"
    shutil.copytree(dataset[0], copy)
    index = json.loads((copy / "index.json").read_text())
    index["data_hash"] = "f" * 64  # as another machine's pixels would give
    (copy / "index.json").write_text(json.dumps(index))
    _, meta = refit(ckpt, copy, beta=1.0, other_data=True)
    assert meta["metrics"]["threshold_data"] == {"data": str(copy), "data_hash": "f" * 64, "images": 3}
    _, meta = refit(ckpt, dataset[0], beta=1.0)
    assert "threshold_data" not in meta["metrics"]


def test_refit_refuses_other_data_and_checkpoints_without_a_threshold_in_one_line(dataset, tmp_path):
    from mrg_pipeline.errors import MrgError
    from mrg_pipeline.models.affnet import AffNet, AffNetConfig
    from mrg_pipeline.models.checkpoint import save_checkpoint
    from mrg_pipeline.models.threshold import refit

    ckpt = tmp_path / "a.safetensors"
    _tiny_arnet(dataset, ckpt, beta=2.0)
    other = tmp_path / "other"
    other.mkdir()
    (other / "index.json").write_text(json.dumps({"schema": "mrg-dataset-index/1", "split": "train", "ids": [],
                                                  "data_hash": "0" * 64}))
    with pytest.raises(MrgError, match="data hash 000000000000") as e:
        refit(ckpt, other, beta=2.0)
    assert "\n" not in str(e.value) and "--other-data" in str(e.value)
    seg = tmp_path / "seg.safetensors"
    cfg = AffNetConfig(size=32, widths=(8, 8, 16, 16))
    save_checkpoint(seg, AffNet(cfg).state_dict(), {"config": cfg.to_dict()}, model="affnet")
    with pytest.raises(MrgError, match="'affnet' checkpoint, which has no MRG threshold"):
        refit(seg, dataset[0], beta=2.0)
