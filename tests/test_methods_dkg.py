"""DKG as the MRG method: the shipped detector checkpoint (small, described by its sidecar with
categories, knowledge graph and evaluation) builds an MRG on a frame; a missing checkpoint makes
the method unavailable in one line."""

from __future__ import annotations

import numpy as np
import pytest

from mrg_pipeline.methods import MethodUnavailable, make_method
from mrg_pipeline.models.checkpoint import file_hash, load_checkpoint
from mrg_pipeline.models.detector import MODEL_NAME, default_checkpoint
from mrg_pipeline.types import CameraIntrinsics, Capture, Pose

SHIPPED = default_checkpoint()
needs_shipped = pytest.mark.skipif(not SHIPPED.is_file(), reason="no shipped dkg-detector checkpoint")


@needs_shipped
def test_shipped_detector_is_small_and_described_by_its_sidecar():
    assert SHIPPED.stat().st_size < 8 * 1024 * 1024
    _, meta = load_checkpoint(SHIPPED, MODEL_NAME)
    assert meta["sha256"] == file_hash(SHIPPED)
    assert len(meta["data_hash"]) == 64 and meta["images"] >= 988
    cats = meta["categories"]
    assert "spoon" in cats and "apple" in cats and "ladle" not in cats  # seen categories only
    assert meta["kg"]["schema"] == "mrg-dkg-kg/1" and meta["kg"]["triples"]
    assert {t["subject"] for t in meta["kg"]["triples"]} <= set(cats)
    assert 0.0 < meta["threshold"] < 1.0
    for split in ("test", "intra", "inter"):  # mrg-dataset's split names (test = seen categories)
        assert set(meta["evaluation"][split]) >= {"PR@1", "PR@5", "RR@1", "RR@5", "gt_box_accuracy"}


@needs_shipped
def test_dkg_method_builds_an_mrg_from_a_frame():
    method = make_method("dkg")
    assert method.name == "dkg" and method.checkpoint.startswith("sha256:")
    assert method.affordance_method.startswith("affnet@sha256:")
    rgb = np.random.default_rng(0).integers(0, 255, (480, 640, 3), dtype=np.uint8)
    cap = Capture(rgb, np.full((480, 640), 0.8, np.float32), CameraIntrinsics(640, 480, 600.0, 600.0, 320.0, 240.0),
                  Pose(), 0)
    g = method.build_mrg(cap)
    assert g.method == "dkg" and g.checkpoint == method.checkpoint and g.threshold == method.threshold
    assert len(g.nodes) >= 2
    assert all(0 <= e.subject < len(g.nodes) and 0 <= e.object < len(g.nodes) and e.subject != e.object for e in g.edges)
    assert [e.score for e in g.edges] == sorted((e.score for e in g.edges), reverse=True)


def test_missing_detector_checkpoint_makes_dkg_unavailable_in_one_line(tmp_path, monkeypatch):
    monkeypatch.setenv("MRG_DKG_CHECKPOINT", str(tmp_path / "none.safetensors"))
    with pytest.raises(MethodUnavailable, match="mrg-train detector") as err:
        make_method("dkg")
    assert "\n" not in str(err.value)
    with pytest.raises(MethodUnavailable, match="none2.safetensors"):
        make_method("dkg", checkpoint=str(tmp_path / "none2.safetensors"))
