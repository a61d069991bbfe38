"""AffNet, the affordance segmenter: shapes, crops, training, checkpoints, metrics by hand, points."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import torch

from mrg_pipeline.methods.base import MethodUnavailable
from mrg_pipeline.models.affnet import (NUM_CLASSES, AffNet, AffNetConfig, AffordanceSegmenter, class_weights,
                                        crop_window, load_affnet, sample_windows, segmentation_loss)
from mrg_pipeline.models.affnet_eval import confusion_update, iou_table, weighted_f_measure
from mrg_pipeline.models.affnet_train import AffTrainConfig, CropCache, make_batch, train_affnet
from mrg_pipeline.models.checkpoint import CheckpointError, save_checkpoint, sidecar
from mrg_pipeline.models.dataset_gen import INDEX_SCHEMA, SCHEMA, data_hash
from mrg_pipeline.stages.affordance import affordance_points, region_point, subject_affords, PartMask
from mrg_pipeline.types import AFFORDANCES, Box, CameraIntrinsics, Capture, Pose, Relation

A = {name: i for i, name in enumerate(AFFORDANCES)}


def _cfg(**kw) -> AffNetConfig:
    return AffNetConfig(size=32, widths=(8, 8, 16, 16), **kw)


# ----------------------------------------------------------------------------- model and crops


@pytest.mark.parametrize("size", [32, 48, 64])
def test_forward_shapes(size):
    cfg = AffNetConfig(size=size)
    net = AffNet(cfg).eval()
    assert cfg.in_channels == 6 and AffNetConfig(use_depth=False).in_channels == 4
    out = net(torch.rand(2, cfg.in_channels, size, size))
    assert out.shape == (2, NUM_CLASSES, size, size) and NUM_CLASSES == 9


def test_crop_window_and_sampling_by_hand():
    # box (10, 20)-(29, 29): 20 × 10 pixels; 10 % margin → 2 px left/right, 1 px top/bottom
    assert crop_window((10, 20, 29, 29), 0.1) == pytest.approx((8.0, 19.0, 32.0, 31.0))
    img = torch.arange(16.0).view(1, 1, 4, 4)
    # the whole image at its own size is the identity, in both modes
    whole = torch.tensor([[0.0, 0.0, 4.0, 4.0]])
    assert torch.equal(sample_windows(img, whole, 4, "nearest"), img)
    assert torch.allclose(sample_windows(img, whole, 4, "bilinear"), img)
    # the window of pixel (u=2, v=1) alone, at 1×1, is that pixel's value; outside the image is 0
    assert float(sample_windows(img, torch.tensor([[2.0, 1.0, 3.0, 2.0]]), 1, "nearest")) == 6.0
    assert float(sample_windows(img, torch.tensor([[5.0, 5.0, 6.0, 6.0]]), 1, "nearest")) == 0.0


def test_class_weights_are_sqrt_median_frequency():
    w = class_weights(np.array([900, 100, 25, 0]))
    # frequencies 0.878, 0.0976, 0.0244 → median 0.0976: weights 1/3, 1, 2; the unseen class gets 10
    assert w == pytest.approx([1 / 3, 1.0, 2.0, 10.0], rel=1e-6)


def _synthetic_cache(n: int = 8, c: int = 48) -> CropCache:
    """Objects whose left half is a dark 'grasp' handle and right half a bright 'scoop' head."""
    rng = np.random.default_rng(0)
    rgb = np.zeros((n, 3, c, c), np.uint8)
    labels = np.zeros((n, c, c), np.uint8)
    boxes = []
    for i in range(n):
        x0, y0 = int(rng.integers(8, 14)), int(rng.integers(8, 14))
        x1, y1 = x0 + 24, y0 + 20
        rgb[i, :, y0:y1 + 1, x0:(x0 + x1) // 2] = 60
        rgb[i, :, y0:y1 + 1, (x0 + x1) // 2:x1 + 1] = 220
        labels[i, y0:y1 + 1, x0:(x0 + x1) // 2] = A["grasp"]
        labels[i, y0:y1 + 1, (x0 + x1) // 2:x1 + 1] = A["scoop"]
        boxes.append([x0, y0, x1, y1])
    depth = np.full((n, 1, c, c), 0.8, np.float16)
    return CropCache(torch.from_numpy(rgb), torch.from_numpy(depth), torch.from_numpy(labels),
                     torch.tensor(boxes, dtype=torch.float32), [str(i) for i in range(n)])


def test_training_steps_lower_the_loss_on_a_tiny_batch():
    torch.manual_seed(0)
    cfg = _cfg()
    net = AffNet(cfg)
    cache = _synthetic_cache()
    x, y = make_batch(cache, range(len(cache)), cfg, AffTrainConfig(), None)
    assert x.shape == (8, cfg.in_channels, 32, 32) and y.shape == (8, 32, 32)
    assert set(torch.unique(y).tolist()) == {0, A["grasp"], A["scoop"]}
    opt = torch.optim.Adam(net.parameters(), lr=1e-2)
    losses = []
    for _ in range(8):
        loss = segmentation_loss(net(x), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert losses[-1] < 0.7 * losses[0]


def test_augmented_batches_are_deterministic_per_generator():
    cfg = _cfg()
    cache = _synthetic_cache()
    a = make_batch(cache, [0, 1, 2], cfg, AffTrainConfig(), torch.Generator().manual_seed(3))
    b = make_batch(cache, [0, 1, 2], cfg, AffTrainConfig(), torch.Generator().manual_seed(3))
    assert torch.equal(a[0], b[0]) and torch.equal(a[1], b[1])


# ----------------------------------------------------------------------------- checkpoints


def test_checkpoint_round_trip_without_pickle(tmp_path):
    torch.manual_seed(0)
    cfg = _cfg(class_weights=tuple(float(i + 1) for i in range(NUM_CLASSES)))
    net = AffNet(cfg)
    path = tmp_path / "affnet.safetensors"
    digest = save_checkpoint(path, net.state_dict(), {"config": cfg.to_dict(), "data_hash": "x"}, model="affnet")
    raw = path.read_bytes()
    assert not raw.startswith(b"\x80")
    header = json.loads(raw[8:8 + int.from_bytes(raw[:8], "little")])
    assert header["__metadata__"] == {"schema": "mrg-arnet/1", "model": "affnet"}
    loaded, meta = load_affnet(path)
    assert loaded.cfg == cfg and meta["hash"] == digest
    for k, v in net.state_dict().items():
        assert torch.equal(loaded.state_dict()[k], v)
    # a missing file and a checkpoint of another model are one-line errors
    with pytest.raises(CheckpointError, match="mrg-train affnet") as err:
        load_affnet(tmp_path / "none.safetensors")
    assert "\n" not in str(err.value)
    other = tmp_path / "other.safetensors"
    save_checkpoint(other, net.state_dict(), {"config": cfg.to_dict()}, model="arnet")
    with pytest.raises(CheckpointError, match="expected 'affnet'"):
        load_affnet(other)


def test_missing_segmenter_makes_arnet_unavailable_in_one_line(tmp_path):
    from mrg_pipeline.methods.arnet import load_segmenter

    with pytest.raises(MethodUnavailable, match="mrg-train affnet") as err:
        load_segmenter(tmp_path / "affnet.safetensors")
    assert "\n" not in str(err.value)


def test_segmenter_gives_a_mask_of_the_box(tmp_path):
    torch.manual_seed(0)
    cfg = _cfg()
    path = tmp_path / "affnet.safetensors"
    save_checkpoint(path, AffNet(cfg).state_dict(), {"config": cfg.to_dict()}, model="affnet")
    seg = AffordanceSegmenter.load(path)
    cap = _flat_capture(np.full((60, 80, 3), 128, np.uint8))
    m = seg.segment(cap, Box(10, 5, 39, 24))
    assert isinstance(m, PartMask) and m.labels.shape == (20, 30) and m.labels.dtype == np.uint8
    assert m.labels.max() < NUM_CLASSES and seg.checkpoint.startswith("sha256:")


# ----------------------------------------------------------------------------- metrics by hand


def test_weighted_f_measure_by_hand():
    gt = np.zeros((20, 20), bool)
    gt[8:11, 8:11] = True  # 9 pixels
    assert weighted_f_measure(gt.astype(float), gt) == pytest.approx(1.0)
    assert weighted_f_measure(np.zeros((20, 20)), gt) == pytest.approx(0.0, abs=1e-9)
    # 0.5 on the GT, 0 elsewhere: R^w = 0.5, P^w = 1 → F = 2·0.5/1.5
    assert weighted_f_measure(0.5 * gt, gt) == pytest.approx(2 / 3)
    # the GT exactly plus one false positive 5 px from the GT: its weight 2 − 0.5^(5/5) = 1.5,
    # R^w = 1, P^w = 9 / 10.5 = 6/7 → F = 12/13
    fg = gt.astype(float)
    fg[9, 15] = 1.0
    assert weighted_f_measure(fg, gt) == pytest.approx(12 / 13)
    assert np.isnan(weighted_f_measure(fg, np.zeros_like(gt)))


def test_iou_by_hand():
    gt = np.array([[0, 1, 1, 1], [0, 0, 3, 3]])
    pr = np.array([[0, 1, 1, 3], [0, 3, 3, 3]])
    conf = np.zeros((NUM_CLASSES, NUM_CLASSES), np.int64)
    confusion_update(conf, pr, gt)
    t = iou_table(conf)
    assert t["grasp"] == pytest.approx(100 * 2 / 3)  # ∩ 2, ∪ 3
    assert t["scoop"] == pytest.approx(100 * 2 / 4)  # ∩ 2, ∪ 4
    assert t["cut"] is None  # in neither
    assert t["mIoU"] == pytest.approx((100 * 2 / 3 + 50) / 2)


# ----------------------------------------------------------------------------- points


def _flat_capture(rgb: np.ndarray, depth_m: float = 1.0) -> Capture:
    """A camera 1 m above a flat table looking straight down (optical z = −world z)."""
    h, w = rgb.shape[:2]
    k = CameraIntrinsics(w, h, 500.0, 500.0, w / 2, h / 2)
    pose = Pose((0.0, 0.0, depth_m), (0.0, 1.0, 0.0, 0.0))  # 180° about x: camera z points down
    return Capture(rgb, np.full((h, w), depth_m, np.float32), k, pose, 0)


def test_three_point_choices_on_a_hand_made_mask():
    # a spatula-like grasp region: an 11×11 block with a 1-px-thin 30-px tail to its right (row 5)
    region = np.zeros((11, 45), bool)
    region[0:11, 0:11] = True
    region[5, 11:41] = True
    # centroid: mean pixel (5, (121·5 + 30·25.5)/151 = 9.07) → the region pixel (5, 9)
    assert region_point(region, "centroid") == (5, 9)
    # distance-transform peak: the block's centre
    assert region_point(region, "peak") == (5, 5)
    # medoid: on the axis, pulled toward the tail less than the mean is
    r, c = region_point(region, "medoid")
    assert r == 5 and 5 < c <= 9

    # through the affordance stage: handle (grasp) + head (scoop) of a tool along the image's u axis
    labels = np.zeros((20, 60), np.uint8)
    labels[8:12, 2:40] = A["grasp"]
    labels[5:15, 40:58] = A["scoop"]
    box = Box(100, 50, 159, 69)
    tool = PartMask(box, labels)
    bowl_labels = np.zeros((30, 30), np.uint8)
    bowl_labels[2:28, 2:28] = A["pour"]
    bowl_labels[6:24, 6:24] = A["contain"]
    bowl = PartMask(Box(20, 20, 49, 49), bowl_labels)
    cap = _flat_capture(np.zeros((200, 240, 3), np.uint8))
    pts = {c: affordance_points(Relation.SCOOP, tool, bowl, cap, c) for c in ("centroid", "medoid", "peak")}
    for c, p in pts.items():
        assert p.point_choice == c and p.grasp_part == "grasp"
        # the grasp axis is the handle's direction (world ±x for image u), signed toward the head
        assert abs(p.grasp_axis[0]) == pytest.approx(1.0, abs=1e-6)
        u, v = p.grasp_px
        assert 102 <= u <= 139 and 58 <= v <= 61  # on the handle
        assert p.grasp_point[2] == pytest.approx(0.0, abs=1e-9)  # lifted to the table plane
    # a symmetric handle: all three choices agree on its middle (u = 100 + 20.5 ± 0.5)
    assert all(abs(p.grasp_px[0] - 120.5) <= 0.5 for p in pts.values())
    # the effect point: the centre of the bowl's contain region in 3-D, independent of the choice
    assert len({p.effect_point for p in pts.values()}) == 1


def test_subject_affords_by_its_parts():
    labels = np.zeros((10, 10), np.uint8)
    labels[:5] = A["grasp"]
    labels[5:] = A["scoop"]
    assert subject_affords(PartMask(Box(0, 0, 9, 9), labels)) == {Relation.SCOOP}
    cup = np.full((10, 10), A["wrap-grasp"], np.uint8)
    cup[:3] = A["pour"]
    cup[3:6] = A["contain"]
    assert subject_affords(PartMask(Box(0, 0, 9, 9), cup)) == {Relation.POUR, Relation.CONTAIN, Relation.DUMP}
    assert subject_affords(PartMask(Box(0, 0, 9, 9), cup), min_pixels=40) == set()


# ----------------------------------------------------------------------------- training on a dataset folder


def _write_dataset(root, images: int = 3):
    """A tiny dataset in the mrg-dataset/1 format: one tool (grasp + scoop halves) per image."""
    rng = np.random.default_rng(1)
    for sub in ("images", "depth", "instance", "parts", "annotations"):
        (root / sub).mkdir(parents=True)
    anns = []
    for i in range(images):
        iid = f"{i:06d}"
        rgb = np.full((48, 64, 3), 30, np.uint8)
        inst = np.zeros((48, 64), np.uint8)
        parts = np.zeros((48, 64), np.uint8)
        x0, y0 = int(rng.integers(5, 20)), int(rng.integers(5, 15))
        x1, y1 = x0 + 30, y0 + 16
        inst[y0:y1 + 1, x0:x1 + 1] = 1
        parts[y0:y1 + 1, x0:x0 + 15] = A["grasp"]
        parts[y0:y1 + 1, x0 + 15:x1 + 1] = A["scoop"]
        rgb[parts == A["grasp"]] = (200, 40, 40)
        rgb[parts == A["scoop"]] = (40, 200, 40)
        depth = np.where(inst > 0, 780, 800).astype(np.uint16)
        cv2.imwrite(str(root / "images" / f"{iid}.png"), rgb[:, :, ::-1])
        cv2.imwrite(str(root / "depth" / f"{iid}.png"), depth)
        cv2.imwrite(str(root / "instance" / f"{iid}.png"), inst)
        cv2.imwrite(str(root / "parts" / f"{iid}.png"), parts)
        ann = {"schema": SCHEMA, "id": iid, "width": 64, "height": 48,
               "intrinsics": {"fx": 60.0, "fy": 60.0, "cx": 32.0, "cy": 24.0},
               "camera_pose": {"p": [0.0, 0.0, 0.8], "q": [0.0, 1.0, 0.0, 0.0]},
               "files": {"image": f"images/{iid}.png", "depth": f"depth/{iid}.png",
                         "instance_mask": f"instance/{iid}.png", "part_mask": f"parts/{iid}.png"},
               "objects": [{"index": 0, "name": "spoon_1", "category": "spoon", "kind": "tool",
                            "box": [x0, y0, x1, y1], "visible": True, "attributes": ["scoop"], "roles": []}],
               "relations": []}
        (root / "annotations" / f"{iid}.json").write_text(json.dumps(ann))
        anns.append(ann)
    index = {"schema": INDEX_SCHEMA, "split": "train", "count": images, "ids": [a["id"] for a in anns],
             "data_hash": data_hash(anns)}
    (root / "index.json").write_text(json.dumps(index))


def test_training_on_a_dataset_resumes_exactly(tmp_path):
    data = tmp_path / "data"
    _write_dataset(data)
    cfg = _cfg()
    tc = AffTrainConfig(epochs=3, batch_size=2, cache_size=48, metric_images=3, log_every=1)
    whole = tmp_path / "whole" / "affnet.safetensors"
    meta = train_affnet(data, whole, tc, cfg, progress=False)
    assert meta["metrics"]["steps"] == 6 and meta["metrics"]["samples"] == 3
    assert set(meta["metrics"]["train_subset"]["iou"]) >= {"grasp", "scoop", "mIoU"}
    assert json.loads(sidecar(whole).read_text())["model"] == "affnet"
    assert not (whole.parent / "affnet.resume.json").exists()  # removed when training finished
    # stopped after 3 steps (the first of epoch 2), then resumed: the same weights as the uninterrupted run
    part = tmp_path / "part" / "affnet.safetensors"
    import dataclasses

    train_affnet(data, part, dataclasses.replace(tc, max_steps=3), cfg, progress=False)
    assert (part.parent / "affnet.resume.json").exists()
    train_affnet(data, part, tc, cfg, progress=False)
    a, _ = load_affnet(whole)
    b, _ = load_affnet(part)
    for k, v in a.state_dict().items():
        assert torch.equal(b.state_dict()[k], v), k
    log = [json.loads(line) for line in (part.parent / "affnet.log.jsonl").read_text().splitlines()]
    assert [e["step"] for e in log if "loss" in e] == [1, 2, 3, 4, 5, 6]


def test_cli_trains_and_evaluates_the_segmenter(tmp_path, capsys):
    from mrg_pipeline.cli import eval_visual, train as train_cli

    data = tmp_path / "data"
    _write_dataset(data, images=2)
    out = tmp_path / "affnet.safetensors"
    assert train_cli.main(["affnet", "--data", str(data), "--epochs", "1", "--batch-size", "2", "--size", "32",
                           "--out", str(out), "--quiet"]) == 0
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["steps"] == 1 and line["checkpoint"] == str(out) and line["sha256"].startswith("sha256:")
    assert (tmp_path / "affnet.log.jsonl").exists()
    before = out.read_bytes()
    assert eval_visual.main(["--affordance", "--checkpoint", str(out), "--data", str(data), "--format", "json",
                             "--quiet", "--record"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res[0]["objects"] == 2 and set(res[0]["iou"]) >= {"grasp", "scoop", "mIoU"} and "points" in res[0]
    side = json.loads(sidecar(out).read_text())
    assert side["evaluation"]["train"]["iou"] == res[0]["iou"] and out.read_bytes() == before
    assert load_affnet(out)[1]["hash"] == line["sha256"]
    # a missing checkpoint is a one-line error naming the training command
    assert eval_visual.main(["--affordance", "--checkpoint", str(tmp_path / "no.safetensors"), "--data", str(data)]) != 0
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "mrg-train affnet" in err


# ----------------------------------------------------------------------------- the shipped segmenter


def _gt_masks(gt, indices):
    from mrg_pipeline.methods.oracle import OracleMethod

    oracle = OracleMethod(gt)
    return [oracle.segment(None, gt.boxes[i]) for i in indices]


def test_shipped_segmenter_finds_the_demo_spoons_handle(demo):
    from mrg_pipeline.methods.arnet import load_segmenter

    world, cap, gt = demo
    sub, obj = load_segmenter().segment_many(cap, [gt.boxes[0], gt.boxes[1]])  # the shipped checkpoint
    pts = affordance_points(Relation.SCOOP, sub, obj, cap)
    pose = world.objects[0].entity.get_pose().to_transformation_matrix()
    handle = world.objects[0].model.part("handle").vertices @ pose[:3, :3].T + pose[:3, 3]
    assert pts.grasp_part == "grasp" and pts.effect_part == "contain"
    # measured 2.3 mm from the handle's vertices (the oracle test allows 6 mm)
    assert np.min(np.linalg.norm(handle - np.array(pts.grasp_point), axis=1)) < 0.006


def test_shipped_segmenter_effect_point_is_the_bowls_middle(demo):
    # The predicted contain/pour region of the demo bowl reaches past its silhouette onto pixels
    # whose depth is the table 9 cm behind it; uncut, they put the effect point 0.70 opening radii
    # (45 mm) off the bowl's centre and the radius at 112 mm. Cut at depth edges: 1.0 mm, 67 mm.
    from mrg_pipeline.methods.arnet import load_segmenter

    world, cap, gt = demo
    sub, obj = load_segmenter().segment_many(cap, [gt.boxes[0], gt.boxes[1]])
    pts = affordance_points(Relation.SCOOP, sub, obj, cap)
    bowl = world.objects[1]
    assert np.linalg.norm(np.array(pts.effect_point[:2]) - bowl.entity.get_pose().p[:2]) < 0.2 * bowl.model.opening_radius
    oracle = affordance_points(Relation.SCOOP, *(_gt_masks(gt, [0, 1])), cap)
    assert pts.target_radius == pytest.approx(oracle.target_radius, abs=0.005)
