"""RR@k and PR@k (Lu et al. 2016) on hand-worked images."""

from __future__ import annotations

import math

import pytest

from mrg_pipeline.boxes import iou
from mrg_pipeline.scoring.matching import (
    GtRelation,
    ImageRelations,
    PredRelation,
    Recall,
    image_averaged_recall,
    image_from_graphs,
    image_recall,
    match_image,
    phrase_recall,
    recall_ceiling,
    relationship_recall,
    top_k,
)
from mrg_pipeline.types import Box, Graph, GraphEdge, GraphNode, Relation

POUR, CONTAIN, SCOOP = int(Relation.POUR), int(Relation.CONTAIN), int(Relation.SCOOP)
A = Box(0, 0, 9, 9)  # 10 x 10 = 100 pixels (inclusive corners)
B = Box(50, 50, 69, 69)  # 20 x 20
C = Box(100, 0, 119, 19)
HALF_A = Box(0, 0, 9, 19)  # contains A, 200 pixels: IoU(A, HALF_A) = 100/200 = 0.5 exactly
LESS_A = Box(0, 0, 9, 20)  # 210 pixels: IoU = 100/210 < 0.5


def pred(s, r, o, score, sid=-1, oid=-1):
    return PredRelation(s, r, o, score, sid, oid)


def rr(gt, preds, k, **kw):
    return image_recall(ImageRelations(tuple(gt), tuple(preds)), k, **kw)


def test_iou_convention_is_lus_inclusive_plus_one():
    assert iou(Box(3, 3, 3, 3), Box(3, 3, 3, 3)) == 1.0  # a one-pixel box has area 1, not 0
    assert iou(A, HALF_A) == 0.5  # without +1 it would be 81/171 = 0.474 and fail the 0.5 test
    assert iou(A, LESS_A) == pytest.approx(100 / 210)


def test_iou_exactly_at_the_threshold_matches_inclusive():
    gt = [GtRelation(A, POUR, B)]
    assert rr(gt, [pred(HALF_A, POUR, B, 0.9)], 1) == Recall(1, 1)
    assert rr(gt, [pred(LESS_A, POUR, B, 0.9)], 1) == Recall(0, 1)
    # the threshold is a parameter
    assert rr(gt, [pred(HALF_A, POUR, B, 0.9)], 1, iou_threshold=0.6) == Recall(0, 1)


def test_relation_and_both_boxes_must_agree():
    gt = [GtRelation(A, POUR, B)]
    assert rr(gt, [pred(A, CONTAIN, B, 0.9)], 1) == Recall(0, 1)
    assert rr(gt, [pred(A, POUR, C, 0.9)], 1) == Recall(0, 1)
    assert rr(gt, [pred(B, POUR, A, 0.9)], 1) == Recall(0, 1)  # direction matters


def test_a_prediction_overlapping_two_gts_counts_once():
    # two GTs whose subject boxes both overlap the prediction's by >= 0.5
    gt = [GtRelation(HALF_A, POUR, B), GtRelation(A, POUR, B)]
    p = pred(A, POUR, B, 0.9)
    assert rr(gt, [p], 1) == Recall(1, 2)
    # it takes the GT it overlaps most (A, IoU 1), leaving HALF_A for a second prediction
    assert match_image(gt, [p, pred(HALF_A, POUR, B, 0.8)]) == (1, 0)
    assert rr(gt, [p, pred(HALF_A, POUR, B, 0.8)], 2) == Recall(2, 2)
    # a duplicate of the same prediction cannot match the same GT twice
    assert rr([GtRelation(A, POUR, B)], [p, pred(A, POUR, B, 0.8)], 2) == Recall(1, 1)


def test_greedy_in_score_order_is_not_optimal_matching():
    # p1 (0.9) overlaps g0 (IoU 0.5) and g1 (IoU 1); it takes g1, its best. p2 (0.8) overlaps
    # only g1, already used: 1 of 2 matched, although a one-to-one assignment of 2 exists.
    gt = [GtRelation(HALF_A, POUR, B), GtRelation(A, POUR, B)]
    p1, p2 = pred(A, POUR, B, 0.9), pred(Box(0, 0, 9, 8), POUR, B, 0.8)  # IoU(p2, HALF_A) = 90/200
    assert match_image(gt, top_k([p2, p1], 2)) == (1, None)
    assert rr(gt, [p2, p1], 2) == Recall(1, 2)


def test_ties_keep_the_recorded_order():
    gt = [GtRelation(A, POUR, B)]
    right, wrong = pred(A, POUR, B, 0.5), pred(A, CONTAIN, B, 0.5)
    assert top_k([wrong, right], 1) == (wrong,)
    assert rr(gt, [wrong, right], 1) == Recall(0, 1)
    assert rr(gt, [right, wrong], 1) == Recall(1, 1)
    assert rr(gt, [wrong, right], 2) == Recall(1, 1)


def test_top_k_is_by_score_and_nan_ranks_last():
    ps = [pred(A, POUR, B, 0.2), pred(A, POUR, B, math.nan), pred(A, POUR, B, 0.7), pred(A, POUR, B, 0.5)]
    assert [p.score for p in top_k(ps, 3)] == [0.7, 0.5, 0.2]
    assert math.isnan(top_k(ps, 4)[-1].score)
    with pytest.raises(ValueError):
        top_k(ps, 0)
    with pytest.raises(ValueError):
        top_k(ps, 1, per_pair=0)


def test_an_image_without_gt_adds_nothing():
    with_gt = ImageRelations((GtRelation(A, POUR, B), GtRelation(A, CONTAIN, B)), (pred(A, POUR, B, 0.9),))
    no_gt = ImageRelations((), (pred(A, POUR, B, 0.9), pred(C, SCOOP, B, 0.8)))
    assert relationship_recall([with_gt, no_gt], 5) == Recall(1, 2)
    assert relationship_recall([with_gt, no_gt], 5).value == 0.5
    assert relationship_recall([no_gt], 5) == Recall(0, 0)
    assert relationship_recall([no_gt], 5).value is None
    assert relationship_recall([], 1).value is None


def test_micro_average_over_images():
    # image 1: 1 of 1; image 2: 1 of 3 -> micro 2/4 = 0.5 (the macro mean would be 2/3)
    img1 = ImageRelations((GtRelation(A, POUR, B),), (pred(A, POUR, B, 0.9),))
    img2 = ImageRelations((GtRelation(A, POUR, B), GtRelation(A, CONTAIN, B), GtRelation(C, SCOOP, B)),
                          (pred(C, SCOOP, B, 0.9),))
    assert relationship_recall([img1, img2], 1) == Recall(2, 4)


def test_the_per_pair_constraint_changes_the_result():
    # pair (0,1) = (A, B) has pour 0.9 and contain 0.8; pair (0,2) = (A, C) has scoop 0.7.
    gt = [GtRelation(A, POUR, B), GtRelation(A, SCOOP, C)]
    ps = [pred(A, POUR, B, 0.9, 0, 1), pred(A, CONTAIN, B, 0.8, 0, 1), pred(A, SCOOP, C, 0.7, 0, 2)]
    # unconstrained top-2: pour(A,B) ✓, contain(A,B) ✗ -> 1/2
    assert rr(gt, ps, 2) == Recall(1, 2)
    # one relation per pair: pour(A,B) ✓, scoop(A,C) ✓ -> 2/2
    assert rr(gt, ps, 2, per_pair=1) == Recall(2, 2)
    assert rr(gt, ps, 2, per_pair=2) == Recall(1, 2)
    # without node ids the pair is the pair of boxes
    anon = [pred(p.subject_box, p.relation, p.object_box, p.score) for p in ps]
    assert rr(gt, anon, 2, per_pair=1) == Recall(2, 2)


def test_phrase_detection_uses_union_boxes():
    gt = [GtRelation(A, POUR, B)]
    swapped = pred(B, POUR, A, 0.9)  # subject and object boxes swapped: same union box
    img = [ImageRelations(tuple(gt), (swapped,))]
    assert relationship_recall(img, 1) == Recall(0, 1)
    assert phrase_recall(img, 1) == Recall(1, 1)
    # a loose subject box fails RR but the union still overlaps: union(A,B) = (0,0,69,69) 4900 px
    loose = pred(Box(0, 0, 29, 29), POUR, B, 0.9)  # IoU(loose, A) = 100/900
    img = [ImageRelations(tuple(gt), (loose,))]
    assert relationship_recall(img, 1) == Recall(0, 1)
    assert phrase_recall(img, 1) == Recall(1, 1)
    # PR still needs the relation
    assert phrase_recall([ImageRelations(tuple(gt), (pred(B, CONTAIN, A, 0.9),))], 1) == Recall(0, 1)


def test_image_from_graphs_uses_every_edge_and_the_node_ids():
    gt = Graph((GraphNode(A, 1.0, 0), GraphNode(B, 1.0, 1)), (GraphEdge(0, 1, Relation.POUR),))
    mrg = Graph((GraphNode(B, 0.9), GraphNode(A, 0.8)),
                (GraphEdge(1, 0, Relation.POUR, 0.2), GraphEdge(0, 1, Relation.POUR, 0.1)), threshold=0.5)
    image = image_from_graphs(gt, mrg)
    assert image.gt == (GtRelation(A, POUR, B),)
    assert image.predictions == (pred(A, POUR, B, 0.2, 1, 0), pred(B, POUR, A, 0.1, 0, 1))
    # below the recognition threshold still counts for recall: RR uses the scores, not τ
    assert relationship_recall([image], 1) == Recall(1, 1)
    assert image_from_graphs(gt, None).predictions == ()


def test_recall_ceiling_and_image_average_by_hand():
    # image 1: three GT, its best prediction right; image 2: one GT, found; image 3: no GT
    one = ImageRelations((GtRelation(A, POUR, B), GtRelation(B, CONTAIN, C), GtRelation(A, SCOOP, C)),
                         (pred(A, POUR, B, 0.9), pred(B, CONTAIN, C, 0.8)))
    two = ImageRelations((GtRelation(C, POUR, A),), (pred(C, POUR, A, 0.5),))
    none = ImageRelations((), (pred(A, POUR, B, 0.9),))
    images = [one, two, none]
    # micro: at k = 1 at most one GT per image can match: (1 + 1) / 4
    assert recall_ceiling(images, 1) == pytest.approx(2 / 4)
    assert relationship_recall(images, 1) == Recall(2, 4)  # at the ceiling
    assert recall_ceiling(images, 5) == 1.0 and relationship_recall(images, 5) == Recall(3, 4)
    # averaged over the images with GT: (1/3 + 1) / 2 at k = 1, (2/3 + 1) / 2 at k = 5
    assert recall_ceiling(images, 1, image_averaged=True) == pytest.approx((1 / 3 + 1) / 2)
    assert image_averaged_recall(images, 1) == pytest.approx((1 / 3 + 1) / 2)
    assert image_averaged_recall(images, 5) == pytest.approx((2 / 3 + 1) / 2)
    assert recall_ceiling([none], 1) is None and image_averaged_recall([none], 1) is None
    with pytest.raises(ValueError):
        recall_ceiling(images, 0)
