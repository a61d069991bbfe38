"""AR-Net: the Context module, subgraph clustering, triplet NMS, forward passes, training steps, the part loss
and the part evidence."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from mrg_pipeline.models.arnet import (PART_BACKGROUND_WEIGHT, VARIANTS, ARNet, ARNetConfig, ContextModule, all_pairs,
                                       cluster_subgraphs, triplet_nms)
from mrg_pipeline.errors import MrgError
from mrg_pipeline.types import AFFORDANCES, Graph, Relation


@pytest.fixture(autouse=True, scope="module")
def one_thread():
    """One torch thread: on a shared 2-core machine two threads are many times slower."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def _context(seed=0):
    torch.manual_seed(seed)
    return ContextModule(obj_dim=6, sub_channels=8, key_dim=4, alpha_init=0.5)


def test_context_module_shapes_and_attention_sums_to_one():
    ctx = _context()
    s = torch.randn(3, 8, 5, 5)
    o = torch.randn(4, 6)
    inside = torch.tensor([[True, True, False, False], [False, True, True, True], [True, False, False, False]])
    s_hat, attn = ctx(s, o, inside)
    assert s_hat.shape == (3, 8)
    assert attn.shape == (3, 25, 4)
    assert torch.allclose(attn.sum(dim=-1), torch.ones(3, 25))  # eq. 2: a softmax at every location
    assert (attn[~inside[:, None, :].expand(3, 25, 4)] == 0).all()  # only the objects within the subgraph
    assert (attn[inside[:, None, :].expand(3, 25, 4)] > 0).all()


def test_context_module_is_equation_3():
    ctx = _context(1)
    s = torch.randn(1, 8, 5, 5)
    o = torch.randn(2, 6)
    inside = torch.tensor([[False, True]])  # one object: its attention is 1 everywhere
    s_hat, _ = ctx(s, o, inside)
    want = s.mean(dim=(2, 3))[0] + ctx.alpha * ctx.value(o[1])
    assert torch.allclose(s_hat[0], want, atol=1e-6)
    with torch.no_grad():
        ctx.alpha.zero_()
    assert torch.allclose(ctx(s, o, inside)[0], s.mean(dim=(2, 3)), atol=1e-6)


def test_context_module_gradients_reach_alpha_and_features():
    ctx = _context(2)
    s = torch.randn(2, 8, 5, 5, requires_grad=True)
    o = torch.randn(3, 6, requires_grad=True)
    inside = torch.tensor([[True, True, False], [False, True, True]])
    s_hat, _ = ctx(s, o, inside)
    (s_hat ** 2).sum().backward()
    assert ctx.alpha.grad is not None and ctx.alpha.grad.abs() > 0
    assert s.grad.abs().sum() > 0 and o.grad.abs().sum() > 0
    for p in (ctx.key.weight, ctx.query.weight, ctx.value.weight):
        assert p.grad is not None and p.grad.abs().sum() > 0


def test_subgraph_clustering_by_hand():
    boxes = torch.tensor([
        [0.0, 0.0, 99.0, 99.0],  # 0: score .5
        [0.0, 0.0, 89.0, 99.0],  # 1: score .9 -> first centre; IoU(0, 1) = 0.9
        [200.0, 0.0, 299.0, 99.0],  # 2: score .8 -> second centre (disjoint)
        [40.0, 0.0, 139.0, 99.0],  # 3: score .7: IoU with 1 = 50/150 < .5, with 2 = 0 -> third centre
        [45.0, 0.0, 144.0, 99.0],  # 4: score .6: IoU with 1 = 45/155, with 3 = 95/105 -> cluster of 3
        [10.0, 0.0, 109.0, 99.0],  # 5: score .4: IoU with 1 = .8 (>= .5, first) and with 3 = .54 -> cluster of 1
    ])
    scores = torch.tensor([0.5, 0.9, 0.8, 0.7, 0.6, 0.4])
    assign, centres = cluster_subgraphs(boxes, scores, 0.5)
    assert centres.tolist() == [1, 2, 3]
    assert assign.tolist() == [0, 0, 1, 2, 2, 0]
    # a higher threshold splits: at 0.95 nothing merges
    _, c = cluster_subgraphs(boxes, scores, 0.95)
    assert len(c) == 6


def test_triplet_nms_by_hand():
    a = [0.0, 0.0, 99.0, 99.0]
    a_shift = [10.0, 0.0, 109.0, 99.0]  # IoU with a = 90/110 = .82
    b = [200.0, 0.0, 299.0, 99.0]
    b_far = [260.0, 0.0, 359.0, 99.0]  # IoU with b = 40/160 = .25
    subj = torch.tensor([a, a_shift, a_shift, a, b])
    obj = torch.tensor([b, b, b, b_far, a])
    rel = torch.tensor([1, 1, 2, 1, 1])
    score = torch.tensor([0.9, 0.8, 0.7, 0.6, 0.5])
    keep = triplet_nms(subj, obj, rel, score, 0.4)
    # 1 duplicates 0 (same relation, both boxes overlap > .4); 2 has another relation;
    # 3's object overlaps only .25; 4 is the reverse pair
    assert keep.tolist() == [0, 2, 3, 4]
    assert triplet_nms(subj, obj, rel, torch.tensor([0.1, 0.8, 0.7, 0.6, 0.5]), 0.4).tolist() == [1, 2, 3, 4]


def test_all_pairs_is_the_directed_fc_graph():
    p = all_pairs(4)
    assert p.shape == (12, 2)
    assert {tuple(x) for x in p.tolist()} == {(i, j) for i in range(4) for j in range(4) if i != j}


def _tiny(variant):
    torch.manual_seed(0)
    return ARNet(ARNetConfig(variant=variant))


@pytest.mark.parametrize("variant", VARIANTS)
def test_forward_pass_of_each_variant_gives_a_graph(variant):
    net = _tiny(variant)
    assert (net.attribute is not None) == ("att" in variant.split("+"))
    assert (net.context is not None) == ("ct" in variant.split("+"))
    rgb = (np.random.default_rng(0).random((480, 640, 3)) * 255).astype(np.uint8)
    g = net.build_graph(rgb, checkpoint="sha256:x", threshold=0.25)
    assert isinstance(g, Graph) and g.method == "arnet" and g.threshold == 0.25 and g.checkpoint == "sha256:x"
    assert 2 <= len(g.nodes) <= net.cfg.max_objects
    assert g.edges
    scores = [e.score for e in g.edges]
    assert scores == sorted(scores, reverse=True)
    for e in g.edges:
        assert 0 <= e.subject < len(g.nodes) and 0 <= e.object < len(g.nodes) and e.subject != e.object
        assert isinstance(e.relation, Relation) and 0.0 <= e.score <= 1.0
    for n in g.nodes:
        assert 0 <= n.box.x0 <= n.box.x1 <= 639 and 0 <= n.box.y0 <= n.box.y1 <= 479


def _synthetic():
    """A grey image with three coloured rectangles, their boxes, attributes and relations."""
    img = np.full((480, 640, 3), 120, np.uint8)
    boxes = [[100, 100, 219, 179], [320, 200, 439, 319], [80, 300, 159, 419]]
    for (x0, y0, x1, y1), col in zip(boxes, [(220, 40, 40), (40, 200, 40), (40, 40, 220)]):
        img[y0:y1 + 1, x0:x1 + 1] = col
    rel = torch.zeros(3, 3, 6)
    rel[0, 1, int(Relation.SCOOP) - 1] = 1
    rel[1, 2, int(Relation.CONTAIN) - 1] = 1
    attrs = torch.tensor([[1.0, 0, 0, 0, 0, 0], [0, 1, 0, 1, 0, 0], [0, 0, 0, 0, 0, 0]])
    target = {"boxes": torch.tensor(boxes, dtype=torch.float32), "attributes": attrs,
              "attribute_valid": torch.tensor([True, True, False]), "relations": rel}
    return img, target


def test_a_few_training_steps_lower_the_loss():
    net = _tiny("att+ct")
    img, target = _synthetic()
    x = net.preprocess(img)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    losses = []
    for step in range(8):
        out = net.forward_train(x, [target], 640, 480, torch.Generator().manual_seed(step))
        assert set(out) >= {"rpn_cls", "rpn_box", "obj_cls", "obj_box", "attribute", "relation", "total"}
        opt.zero_grad()
        out["total"].backward()
        opt.step()
        losses.append(float(out["total"].detach()))
    assert np.mean(losses[-3:]) < 0.8 * np.mean(losses[:2])
    assert net.context.alpha.grad is not None


def test_image_batchnorm_normalises_each_frame_by_its_own_statistics_at_inference():
    from mrg_pipeline.models.backbone import Backbone

    torch.manual_seed(0)
    net = Backbone((4, 4, 8, 8), image_stats=True)
    assert not any(k.endswith(("running_mean", "running_var")) for k in net.state_dict())
    x = torch.rand(1, 3, 32, 32)
    with torch.no_grad():
        net.train()
        a = net(x)
        net.eval()
        b = net(x)
        net(torch.rand(1, 3, 32, 32))  # another frame leaves no state behind
        c = net(x)
    assert torch.allclose(a, b) and torch.equal(b, c)


def test_config_without_bn_stats_is_a_checkpoint_with_running_averages():
    old = ARNetConfig().to_dict()
    old.pop("bn_stats")
    assert ARNetConfig.from_dict(old).bn_stats == "running" and ARNetConfig().bn_stats == "image"
    net = ARNet(ARNetConfig.from_dict(old))
    assert any(k.endswith("running_mean") for k in net.state_dict())
    with pytest.raises(Exception, match="bn_stats"):
        ARNetConfig.from_dict({**old, "bn_stats": "batch"})


def test_color_jitter_is_deterministic_keeps_range_and_grey_hue():
    from mrg_pipeline.models.train import color_jitter

    x = torch.rand(3, 6, 7)
    a = color_jitter(x, torch.Generator().manual_seed(5), 1.0)
    b = color_jitter(x, torch.Generator().manual_seed(5), 1.0)
    assert torch.equal(a, b) and a.shape == x.shape and 0.0 <= float(a.min()) and float(a.max()) <= 1.0
    assert torch.equal(color_jitter(x, torch.Generator().manual_seed(5), 0.0), x)
    grey = color_jitter(torch.full((3, 2, 2), 0.4), torch.Generator().manual_seed(1), 1.0)
    assert torch.allclose(grey[0], grey[1], atol=1e-5) and torch.allclose(grey[1], grey[2], atol=1e-5)


def _two_objects() -> torch.Tensor:
    """A 6 × 8 instance mask with objects 1 and 2 on a background of 0."""
    inst = torch.zeros(6, 8, dtype=torch.uint8)
    inst[1:3, 1:4] = 1
    inst[3:5, 4:7] = 2
    return inst


def test_object_color_changes_each_object_on_its_own_and_leaves_the_rest():
    from mrg_pipeline.models.train import OBJECT_BRIGHTNESS, color_matrix, object_color

    x = 0.3 + 0.05 * torch.rand(3, 6, 8)  # near grey, so no channel is clamped
    inst = _two_objects()
    a = object_color(x, inst, torch.Generator().manual_seed(3), 1.0)
    assert torch.equal(a, object_color(x, inst, torch.Generator().manual_seed(3), 1.0))
    assert torch.equal(a[:, inst == 0], x[:, inst == 0])  # the table and background untouched
    for k in (1, 2):  # every pixel of one object goes through the same colour matrix
        sel = inst == k
        m = torch.linalg.lstsq(x[:, sel].T, a[:, sel].T).solution.T
        assert torch.allclose(m @ x[:, sel], a[:, sel], atol=1e-4) and not torch.allclose(m, torch.eye(3), atol=1e-3)
    assert torch.equal(object_color(x, inst, torch.Generator().manual_seed(3), 0.0), x)
    # the draws are per id, so an object's change does not depend on which others are present
    only2 = torch.where(inst == 2, inst, torch.zeros_like(inst))
    assert torch.equal(object_color(x, only2, torch.Generator().manual_seed(3), 1.0)[:, inst == 2], a[:, inst == 2])
    # the map keeps grey grey under any hue rotation and scales it by the brightness
    g = color_matrix(1.0, 1.3, OBJECT_BRIGHTNESS[0]) @ torch.full((3,), 0.5)
    assert torch.allclose(g, torch.full((3,), 0.5 * OBJECT_BRIGHTNESS[0]), atol=1e-5)


def test_tint_color_has_its_hue_and_luma_one():
    from mrg_pipeline.models.train import LUMA, tint_color

    luma = torch.tensor(LUMA)
    for hue, sat in ((0.0, 1.0), (1 / 3, 0.5), (0.55, 0.8), (0.9, 0.0)):
        c = tint_color(hue, sat)
        assert float(luma @ c) == pytest.approx(1.0, abs=1e-6)
        assert float(c.max() - c.min()) / float(c.max()) == pytest.approx(sat, abs=1e-6)  # HSV saturation
    red, green = tint_color(0.0, 1.0), tint_color(1 / 3, 1.0)
    assert int(red.argmax()) == 0 and float(red[1]) == float(red[2]) == 0.0
    assert int(green.argmax()) == 1


def test_object_tint_colours_a_grey_object_and_keeps_its_shading():
    from mrg_pipeline.models.train import LUMA, object_tint

    x = torch.full((3, 6, 8), 0.3)
    x[:, 1:3, 1:4] = torch.linspace(0.2, 0.4, 3)  # a grey (silver) object with shading along x
    inst = _two_objects()
    a = object_tint(x, inst, torch.Generator().manual_seed(4), 1.0)
    assert torch.equal(a, object_tint(x, inst, torch.Generator().manual_seed(4), 1.0))
    assert torch.equal(a[:, inst == 0], x[:, inst == 0])  # the table and background untouched
    obj = a[:, 1:3, 1:4].reshape(3, -1)
    assert float((obj.max(0).values - obj.min(0).values).max()) > 0.01  # no longer grey
    y = torch.tensor(LUMA) @ obj
    assert bool((y[1:3] > y[0:2]).all())  # the luma still rises along the shading
    assert torch.equal(object_tint(x, inst, torch.Generator().manual_seed(4), 0.0), x)
    only1 = torch.where(inst == 1, inst, torch.zeros_like(inst))  # per-id draws, as object_color's
    assert torch.equal(object_tint(x, only1, torch.Generator().manual_seed(4), 1.0)[:, inst == 1], a[:, inst == 1])


def test_scale_jitter_resizes_the_image_its_parts_and_boxes_together():
    from mrg_pipeline.models.train import SCALE_RANGE, scale_jitter

    img = torch.zeros(3, 60, 80)  # an item at input scale 0.5 of a 160 × 120 frame
    img[:, 10:30, 20:60] = 1.0  # the object: pixels 20..59 × 10..29 of the image, 40..119 × 20..59 of the frame
    parts = torch.zeros(60, 80, dtype=torch.uint8)
    parts[10:30, 20:60] = 3
    target = {"boxes": torch.tensor([[40.0, 20.0, 119.0, 59.0]]), "parts": parts}
    same = scale_jitter(img, target, 160, 120, torch.Generator().manual_seed(0), 0.0)
    assert same[0] is img and same[2:] == (160, 120)
    sizes = set()
    for seed in range(6):
        out, t, w, h = scale_jitter(img, target, 160, 120, torch.Generator().manual_seed(seed), 1.0)
        h2, w2 = out.shape[-2:]
        fx, fy = w2 / 80, h2 / 60
        assert SCALE_RANGE[0] - 0.02 <= fx <= SCALE_RANGE[1] + 0.02 and abs(fx - fy) < 0.03
        assert (w, h) == (round(160 * fx), round(120 * fy))  # the frame keeps the input's scale
        assert t["parts"].shape == (h2, w2) and set(t["parts"].unique().tolist()) == {0, 3}
        ys, xs = torch.nonzero(out[0] > 0.5, as_tuple=True)  # the object's pixels, in frame pixels
        frame = torch.tensor([xs.min(), ys.min(), xs.max(), ys.max()]).double() * 2 + torch.tensor([0, 0, 1, 1])
        assert torch.allclose(t["boxes"][0].double(), frame, atol=2.5)
        assert torch.equal(scale_jitter(img, target, 160, 120, torch.Generator().manual_seed(seed), 1.0)[0], out)
        sizes.add((h2, w2))
    assert len(sizes) > 1


def test_batchnorm_recalibration_is_the_mean_of_the_images_statistics():
    from mrg_pipeline.models.train import recalibrate_batchnorm

    torch.manual_seed(0)
    net = ARNet(ARNetConfig(bn_stats="running", widths=(4, 4, 8, 8)))
    images = [torch.rand(3, 32, 32) for _ in range(3)]

    class Images:
        def __len__(self):
            return len(images)

        def image(self, i):
            return images[i]

    net.eval()
    assert recalibrate_batchnorm(net, Images()) == 3
    bn = net.backbone.body[0][1]
    with torch.no_grad():
        pre = [net.backbone.body[0][0]((im[None] - 0.5) / 0.25) for im in images]
    mean = torch.stack([p.mean(dim=(0, 2, 3)) for p in pre]).mean(0)
    assert torch.allclose(bn.running_mean, mean, atol=1e-5) and not net.training


def test_part_loss_is_off_by_default_and_trains_the_backbone_when_on():
    img, target = _synthetic()
    paper = _tiny("att+ct")
    assert paper.part_head is None
    assert "parts" not in paper.forward_train(paper.preprocess(img), [target], 640, 480, torch.Generator().manual_seed(0))
    torch.manual_seed(0)
    net = ARNet(ARNetConfig(part_weight=2.0))
    x = net.preprocess(img)
    parts = torch.zeros(240, 320, dtype=torch.uint8)
    parts[50:90, 50:110] = AFFORDANCES.index("scoop")  # the first rectangle at the input scale 0.5
    out = net.forward_train(x, [{**target, "parts": parts}], 640, 480, torch.Generator().manual_seed(0))
    # the loss is the weighted pixel-wise cross-entropy of the head's upsampled logits
    feat = net.features(x)
    logits = F.interpolate(net.part_head(feat), size=(240, 320), mode="bilinear", align_corners=False)
    w = torch.ones(len(AFFORDANCES))
    w[0] = PART_BACKGROUND_WEIGHT
    assert torch.allclose(out["parts"], 2.0 * F.cross_entropy(logits, parts[None].long(), weight=w))
    out["parts"].backward()
    assert net.backbone.body[0][0].weight.grad.abs().sum() > 0 and net.part_head.weight.grad is not None
    # a checkpoint config without the field is the paper's model (no head)
    old = ARNetConfig().to_dict()
    old.pop("part_weight")
    assert ARNet(ARNetConfig.from_dict(old)).part_head is None


def test_flip_mirrors_the_part_and_instance_masks_with_the_boxes():
    from mrg_pipeline.models.data import flip_horizontal

    parts = torch.zeros(4, 6, dtype=torch.uint8)
    parts[1, 0] = 3
    image = torch.zeros(3, 4, 6)
    _, t = flip_horizontal(image, {"boxes": torch.tensor([[0.0, 0.0, 1.0, 1.0]]), "parts": parts,
                                   "instance": parts.clone()}, 6)
    assert t["parts"][1, 5] == 3 and int(t["parts"].sum()) == 3
    assert torch.equal(t["instance"], t["parts"])
    assert t["boxes"].tolist() == [[4.0, 0.0, 5.0, 1.0]]


def test_part_evidence_is_off_by_default_and_speaks_to_the_relation_head_when_on():
    img, target = _synthetic()
    assert not hasattr(_tiny("att+ct"), "rel_subject_parts")
    torch.manual_seed(0)
    net = ARNet(ARNetConfig(part_evidence="mean"))
    x = net.preprocess(img)
    with pytest.raises(MrgError, match="part evidence"):
        net.forward_train(x, [target], 640, 480, torch.Generator().manual_seed(0))
    evidence = torch.softmax(torch.randn(3, len(AFFORDANCES)), dim=1)
    out = net.forward_train(x, [{**target, "evidence": evidence}], 640, 480, torch.Generator().manual_seed(0))
    out["relation"].backward()
    assert net.rel_subject_parts.weight.grad.abs().sum() > 0 and net.rel_object_parts.weight.grad.abs().sum() > 0
    # at inference the evidence of the detections comes from the attached segmenter
    with pytest.raises(MrgError, match="no segmenter"):
        net.build_graph(img)
    seen = []

    def segmenter(rgb, boxes):
        seen.append(len(boxes))
        return torch.full((len(boxes), len(AFFORDANCES)), 1.0 / len(AFFORDANCES))

    net.evidence = segmenter
    g = net.build_graph(img)
    assert seen == [len(g.nodes)] and g.edges
    # other evidence, other relation scores of the same detections
    net.evidence = lambda rgb, boxes: torch.eye(len(AFFORDANCES))[[AFFORDANCES.index("scoop")] * len(boxes)]
    assert [e.score for e in net.build_graph(img).edges] != [e.score for e in g.edges]
    # mean+max reads twice as many numbers; a config of the first experiments (a bool) is "mean"
    assert ARNet(ARNetConfig(part_evidence="mean+max")).rel_subject_parts.in_features == 2 * len(AFFORDANCES)
    assert ARNetConfig.from_dict({**ARNetConfig().to_dict(), "part_evidence": True}).part_evidence == "mean"
    with pytest.raises(MrgError, match="part_evidence"):
        ARNetConfig.from_dict({**ARNetConfig().to_dict(), "part_evidence": "median"})


def test_look_dropout_leaves_a_pair_to_its_part_evidence_alone():
    torch.manual_seed(0)
    net = ARNet(ARNetConfig(part_evidence="mean", look_dropout=0.5)).eval()
    img, _ = _synthetic()
    feat, reduced, dets = net.detect(net.preprocess(img), 640, 480)
    d = dets[0]
    pairs = all_pairs(len(d.scores), d.scores.device)
    evidence = torch.softmax(torch.randn(len(d.scores), len(AFFORDANCES)), dim=1)
    look = torch.zeros(len(pairs))
    look[0] = 1.0
    with torch.no_grad():
        full, _ = net.relation_logits(reduced, d.rois, d.features, d.scores, pairs, 0, evidence)
        dropped, _ = net.relation_logits(reduced, d.rois, d.features, d.scores, pairs, 0, evidence, look)
        # another look (other RoI features and subgraph maps) leaves the dropped pairs as they were
        other, _ = net.relation_logits(reduced * 2.0 + 1.0, d.rois, d.features.flip(0), d.scores, pairs, 0, evidence,
                                       look)
    parts = net.rel_subject_parts(evidence)[pairs[:, 0]] + net.rel_object_parts(evidence)[pairs[:, 1]]
    assert torch.allclose(dropped[1:], net.rel_cls(F.relu(parts))[1:].detach(), atol=1e-6)
    assert torch.allclose(dropped[1:], other[1:]) and torch.allclose(dropped[0], full[0])
    # in training each sampled pair keeps its look with probability 1 - look_dropout
    net.train()
    img, target = _synthetic()
    out = net.forward_train(net.preprocess(img), [{**target, "evidence": torch.softmax(torch.randn(3, len(AFFORDANCES)), 1)}],
                            640, 480, torch.Generator().manual_seed(0))
    assert torch.isfinite(out["relation"])
    # look dropout is only for a head that reads part evidence, and a probability
    for bad in ({"look_dropout": 0.3}, {"part_evidence": "mean", "look_dropout": 1.0}):
        with pytest.raises(MrgError, match="look_dropout"):
            ARNetConfig.from_dict({**ARNetConfig().to_dict(), **bad})
    assert ARNetConfig.from_dict({k: v for k, v in ARNetConfig().to_dict().items() if k != "look_dropout"}).look_dropout == 0.0
