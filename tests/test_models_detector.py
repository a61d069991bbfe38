"""The DKG detector (AR-Net's detection path + a category head) and its knowledge graph: head
shapes, the frozen detection path copied from AR-Net, the KG of a hand-made record set, the
DKG score product and the checkpoint round trip (no training, no dataset)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from mrg_pipeline.models.arnet import ARNet, ARNetConfig
from mrg_pipeline.models.detector import (CategoryDetector, DetectorConfig, dkg_graph, dkg_triplets, load_detector,
                                          MODEL_NAME)
from mrg_pipeline.models.kg import KnowledgeGraph, build_kg
from mrg_pipeline.types import Relation

CATS = ("apple", "bowl", "knife", "spoon")


@pytest.fixture(scope="module")
def detector():
    torch.manual_seed(0)
    return CategoryDetector(DetectorConfig(categories=CATS, arnet=ARNetConfig())).eval()


def test_category_head_shapes(detector):
    assert detector.in_dim == 256 + 128 * 2 * 2
    x = torch.randn(5, detector.in_dim)
    assert detector.cls_head(x).shape == (5, len(CATS))
    rgb = np.random.default_rng(0).integers(0, 255, (240, 320, 3), dtype=np.uint8)
    det = detector.predict(rgb)
    n = len(det.boxes)
    assert n >= 2 and det.boxes.shape == (n, 4) and det.scores.shape == (n,)
    assert det.probs.shape == (n, len(CATS)) and torch.allclose(det.probs.sum(1), torch.ones(n), atol=1e-5)


def test_detection_path_is_arnets_and_frozen():
    torch.manual_seed(1)
    arnet = ARNet(ARNetConfig())
    det = CategoryDetector(DetectorConfig(categories=CATS, arnet=arnet.cfg))
    det.load_detection_path(arnet.state_dict())
    det.freeze_detection()
    own = det.state_dict()
    for k, v in arnet.state_dict().items():
        if k.startswith(("backbone.", "rpn.", "obj_fc.", "objectness.", "box_reg.")):
            assert torch.equal(own[k], v), k
    trainable = {n for n, p in det.named_parameters() if p.requires_grad}
    assert trainable and all(n.startswith("cls_head.") for n in trainable)
    # the same proposals and objectness as AR-Net's own detect()
    rgb = np.random.default_rng(2).integers(0, 255, (240, 320, 3), dtype=np.uint8)
    a, _ = arnet.eval().predict(rgb)
    d = det.eval().predict(rgb)
    assert torch.allclose(a.boxes, d.boxes) and torch.allclose(a.scores, d.scores)


def _hand_made():
    # image 1: spoon scoops bowl, bowl contains apple; image 2: knife cuts apple, spoon beside bowl (no relation)
    return [(["spoon", "bowl", "apple"], [(0, 1, 1), (1, 4, 2)]),
            (["knife", "apple", "spoon", "bowl"], [(0, 3, 1)])]


def test_kg_of_hand_made_records_gives_the_expected_triples_and_scores():
    kg = build_kg(_hand_made())
    assert kg.categories == ("apple", "bowl", "knife", "spoon")
    assert set(kg.scores) == {("spoon", 1, "bowl"), ("bowl", 4, "apple"), ("knife", 3, "apple")}
    assert kg.scores[("spoon", 1, "bowl")] == pytest.approx(0.5)  # 2 spoon→bowl pairs, 1 related
    assert kg.scores[("bowl", 4, "apple")] == pytest.approx(0.5)
    assert kg.scores[("knife", 3, "apple")] == pytest.approx(1.0)
    assert kg.counts[("spoon", 1, "bowl")] == 1 and kg.pairs[("spoon", "bowl")] == 2
    assert kg.lookup("spoon", "bowl") == [(Relation.SCOOP, 0.5)]
    assert kg.lookup("bowl", "spoon") == []
    again = KnowledgeGraph.from_dict(json.loads(json.dumps(kg.to_dict())))
    assert again.scores == kg.scores and again.categories == kg.categories
    assert build_kg(_hand_made(), min_count=2).scores == {}


def test_dkg_score_is_the_product_of_subject_object_and_relation_confidences():
    kg = build_kg(_hand_made(), categories=CATS)
    # detections: a spoon (0.9 objectness, p 0.8), a bowl (0.5, p 0.6), an apple (1.0, p 1.0)
    probs = torch.tensor([[0.1, 0.05, 0.05, 0.8], [0.2, 0.6, 0.1, 0.1], [1.0, 0.0, 0.0, 0.0]])
    scores = torch.tensor([0.9, 0.5, 1.0])
    subs, objs, rels, sc = dkg_triplets(scores, probs, CATS, kg)
    got = {(s, o, r): v for s, o, r, v in zip(subs, objs, rels, sc)}
    assert set(got) == {(0, 1, 1), (1, 2, 4)}
    assert got[(0, 1, 1)] == pytest.approx(0.9 * 0.8 * 0.5 * 0.6 * 0.5)
    assert got[(1, 2, 4)] == pytest.approx(0.5 * 0.6 * 1.0 * 1.0 * 0.5)
    boxes = torch.tensor([[0, 0, 10, 10], [20, 20, 60, 60], [30, 30, 40, 40]], dtype=torch.float32)
    g = dkg_graph(boxes, scores, probs, CATS, kg, threshold=0.05)
    assert g.method == "dkg" and len(g.nodes) == 3 and g.threshold == 0.05
    assert [(e.subject, e.relation, e.object) for e in g.edges] == [(1, Relation.CONTAIN, 2), (0, Relation.SCOOP, 1)]


def test_checkpoint_round_trip_without_pickle(tmp_path, detector):
    from mrg_pipeline.models.checkpoint import CheckpointError, save_checkpoint

    kg = build_kg(_hand_made(), categories=CATS)
    path = tmp_path / "det.safetensors"
    save_checkpoint(path, detector.state_dict(), {"config": detector.cfg.to_dict(), "kg": kg.to_dict(), "threshold": 0.1},
                    dtype=torch.float16, model=MODEL_NAME)
    net, meta = load_detector(path)
    assert net.categories == CATS and net.kg.scores == kg.scores and net.threshold == 0.1
    assert net.checkpoint == meta["hash"] and net.checkpoint.startswith("sha256:")
    x = torch.randn(3, detector.in_dim)
    assert torch.allclose(net.cls_head(x), detector.cls_head(x), atol=1e-2)
    with pytest.raises(CheckpointError, match="mrg-train detector"):
        load_detector(tmp_path / "missing.safetensors")
