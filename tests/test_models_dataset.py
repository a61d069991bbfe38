"""mrg-dataset: three rendered images of a split, their files and fields, masks vs boxes, training items, determinism."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from mrg_pipeline.models.data import load_dataset
from mrg_pipeline.models.dataset_gen import INDEX_SCHEMA, SCHEMA, generate, render_image
from mrg_pipeline.scene.relations import RELATION_TABLE, category_relations
from mrg_pipeline.types import AFFORDANCES


def test_files_and_fields(dataset):
    out, index = dataset
    idx = json.loads((out / "index.json").read_text())
    assert idx["schema"] == INDEX_SCHEMA and idx["count"] == 3 and idx["ids"] == ["000000", "000001", "000002"]
    assert idx["split"] == "train" and idx["library_split"] == "seen" and len(idx["data_hash"]) == 64
    total = 0
    for iid in idx["ids"]:
        ann = json.loads((out / "annotations" / f"{iid}.json").read_text())
        assert ann["schema"] == SCHEMA and ann["id"] == iid and ann["width"] == 640 and ann["height"] == 480
        for key in ("intrinsics", "camera_pose", "lighting", "scene", "rules_version", "files", "sha256", "objects", "relations"):
            assert key in ann
        for f in ann["files"].values():
            assert (out / f).is_file()
        assert 3 <= len(ann["objects"]) <= 7
        assert ann["relations"], "every image has at least one GT relationship"
        visible = {o["index"] for o in ann["objects"] if o["visible"]}
        for t in ann["relations"]:
            assert t["subject"] in visible and t["object"] in visible and t["subject"] != t["object"]
            subj = ann["objects"][t["subject"]]
            assert t["relation"] in subj["attributes"]
            assert t["relation"] in ann["objects"][t["object"]]["roles"]
        for o in ann["objects"]:
            cr = category_relations(o["category"], o["kind"])
            assert o["attributes"] == [r.label for r in sorted(cr.attributes)]
            assert o["roles"] == [r.label for r in sorted(cr.roles)]
            if o["kind"] == "tool":
                assert o["category"] in RELATION_TABLE
        total += len(ann["relations"])
    assert idx["relationships"] == total


def test_boxes_are_the_tight_boxes_of_the_masks(dataset):
    out, _ = dataset
    for p in sorted((out / "annotations").glob("*.json")):
        ann = json.loads(p.read_text())
        inst = cv2.imread(str(out / ann["files"]["instance_mask"]), cv2.IMREAD_UNCHANGED)
        parts = cv2.imread(str(out / ann["files"]["part_mask"]), cv2.IMREAD_UNCHANGED)
        depth = cv2.imread(str(out / ann["files"]["depth"]), cv2.IMREAD_UNCHANGED)
        rgb = cv2.imread(str(out / ann["files"]["image"]), cv2.IMREAD_COLOR)
        assert inst.shape == parts.shape == depth.shape == (480, 640) and rgb.shape == (480, 640, 3)
        assert depth.dtype == np.uint16 and parts.max() < len(AFFORDANCES)
        for o in ann["objects"]:
            mask = inst == o["index"] + 1
            assert int(mask.sum()) == o["pixels"]
            if o["box"] is None:
                assert not mask.any()
                continue
            ys, xs = np.nonzero(mask)
            assert o["box"] == [float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max())]
            assert (parts[mask] > 0).mean() > 0.5  # the object's pixels carry affordance parts
        assert (parts[inst == 0] == 0).all()


def test_reader_gives_visible_objects_and_relations(dataset):
    out, _ = dataset
    data = load_dataset(out)
    assert len(data.records) == 3 and data.data_hash
    for r in data.records:
        ann = r.annotation
        vis = [o for o in ann["objects"] if o["visible"]]
        assert r.boxes.shape == (len(vis), 4)
        assert len(r.relations) == len(ann["relations"])
        g = r.gt_graph()
        assert len(g.nodes) == len(vis) and len(g.edges) == len(r.relations)
        for k, o in enumerate(vis):
            assert bool(r.attribute_valid[k]) == bool(o["attributes"])


@pytest.mark.parametrize("key,file,flag", [("parts", "part_mask", "parts"), ("instance", "instance_mask", "instances")])
def test_training_items_carry_the_asked_mask_at_the_input_scale(dataset, key, file, flag):
    from mrg_pipeline.models.data import ARNetDataset

    out, _ = dataset
    data = load_dataset(out)
    r = data.records[0]
    full = cv2.imread(str(out / r.annotation["files"][file]), cv2.IMREAD_UNCHANGED)
    image, target, _ = ARNetDataset(data.records, 0.5, **{flag: True})[0]
    assert target[key].shape == image.shape[1:] == (r.height // 2, r.width // 2)
    want = cv2.resize(full, (r.width // 2, r.height // 2), interpolation=cv2.INTER_NEAREST)
    assert np.array_equal(target[key].numpy(), want) and set(np.unique(want)) > {0}
    if key == "instance":  # every visible object's id k + 1 is there
        assert {o + 1 for o in r.object_indices} <= set(np.unique(want).tolist())
    assert key not in ARNetDataset(data.records, 0.5)[0][1]


@pytest.mark.parametrize("average", ["micro", "image"])
def test_eval_visual_table_has_the_protocol_ceiling(dataset, capsys, average):
    from mrg_pipeline.cli import eval_visual
    from mrg_pipeline.models.data import load_dataset as load
    from mrg_pipeline.scoring.matching import image_from_graphs, recall_ceiling

    out, _ = dataset
    assert eval_visual.main(["--data", str(out), "--format", "json", "--quiet", "--average", average]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows and {r["variant"] for r in rows} >= {"att+ct"}
    gt = [image_from_graphs(r.gt_graph(), None) for r in load(out).records]
    for row in rows:
        for k in (1, 5):
            assert row[f"max@{k}"] == pytest.approx(100 * recall_ceiling(gt, k, image_averaged=average == "image"))
            assert row[f"PR@{k}"] <= row[f"max@{k}"] + 1e-9 and row[f"RR@{k}"] <= row[f"max@{k}"] + 1e-9
        assert row.get("average", "micro") == average


def test_deterministic_per_seed_and_resumable(dataset):
    out, _ = dataset
    again = render_image("train", 2, seed=5)
    saved = json.loads((out / "annotations" / "000002.json").read_text())
    saved.pop("sha256")
    assert json.loads(json.dumps(again.annotation)) == saved
    rgb = cv2.imread(str(out / saved["files"]["image"]), cv2.IMREAD_COLOR)[:, :, ::-1]
    assert np.array_equal(rgb, again.rgb)
    # re-running the same command renders nothing new
    index = generate(out, "train", 3, seed=5, progress=False)
    assert index["rendered_now"] == 0


def test_training_on_the_rendered_images_resumes_exactly(dataset, tmp_path):
    """mrg-train's loop on the 3 images, every augmentation on: 4 steps at once equal 2 steps,
    a stop, and 2 more."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        _train_and_resume(dataset, tmp_path)
    finally:
        torch.set_num_threads(before)


def _train_and_resume(dataset, tmp_path):
    import torch
    from safetensors.torch import load_file

    from mrg_pipeline.errors import MrgError
    from mrg_pipeline.models.checkpoint import load_arnet, resume_paths
    from mrg_pipeline.models.train import TrainConfig, log_path, train

    out, _ = dataset
    a, b = tmp_path / "a.safetensors", tmp_path / "b.safetensors"
    cfg = TrainConfig(epochs=2, max_steps=4, save_every=1, log_every=1, threshold_images=3, color_jitter=1.0,
                      object_color=0.5, scale_jitter=1.0)
    meta = train(out, a, "att+ct", cfg, progress=False, device=torch.device("cpu"))
    train(out, b, "att+ct", TrainConfig(**{**cfg.to_dict(), "max_steps": 2}), progress=False, device=torch.device("cpu"))
    assert all(p.exists() for p in resume_paths(b))
    train(out, b, "att+ct", cfg, progress=False, device=torch.device("cpu"))
    wa, wb = load_file(str(a)), load_file(str(b))
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    steps = [json.loads(line)["step"] for line in log_path(b).read_text().splitlines()]
    assert steps == sorted(steps) and steps[-1] == 4
    net, m = load_arnet(a)
    assert m["variant"] == "att+ct" and 0.0 <= m["threshold"] <= 1.0 and m["data_hash"] == meta["data_hash"]
    # a state of another run is refused, in one line
    with pytest.raises(MrgError) as e:
        train(out, b, "base", cfg, progress=False, device=torch.device("cpu"))
    assert "another training run" in str(e.value) and "\n" not in str(e.value)


def test_scoopable_containers_get_beds_from_their_own_stream():
    """``--bed-fraction``: a bed of 1–3 layers goes to a scoopable container that drew no beads;
    the plate (not scoopable) never gets one; the image's main random stream is drawn the same
    as without beds."""
    import mrg_pipeline.models.dataset_gen as gen
    from mrg_pipeline.scene.instantiate import instantiate
    from mrg_pipeline.scene.spec import parse_scene
    from mrg_pipeline.sim.contents import layers_count

    data = {"name": "beds", "split": "seen", "seed": 3, "objects": [{"category": "bowl"}, {"category": "plate"}],
            "task": {"relation": "auto", "allowed": ["wipe", "dump", "pour", "contain", "scoop", "cut"]}}
    scene = instantiate(parse_scene(data, source="test"))
    bowl = scene.objects[0].model
    beds = {layers_count(bowl, n) for n in (1, 2, 3)}
    for fraction in (0.0, 1.0):
        for seed in range(8):
            rng, bed_rng = np.random.default_rng(seed), np.random.default_rng([seed, 1])
            out = gen._add_contents(rng, bed_rng, data, scene, fraction)
            twin = np.random.default_rng(seed)
            for low, high in ((8, 30), (6, 16)):  # version 2's draws: bowl (beads), plate (crumbs)
                twin.random()
                twin.integers(low, high)
            assert rng.random() == twin.random()
            bowl_beads = out["objects"][0].get("contents", {}).get("beads", 0)
            assert "beads" not in out["objects"][1].get("contents", {})
            if fraction == 1.0:
                assert bowl_beads in beds or 8 <= bowl_beads < 30
            else:
                assert bowl_beads == 0 or 8 <= bowl_beads < 30


@pytest.mark.parametrize("name", ["bed_fraction", "look_fraction"])
def test_a_folder_of_another_variation_is_refused(dataset, name):
    from mrg_pipeline.errors import MrgError
    from mrg_pipeline.models.dataset_gen import Variations

    out, _ = dataset
    option = "--" + name.replace("_", "-")
    with pytest.raises(MrgError, match=option) as e:
        generate(out, "train", 3, seed=5, progress=False, variations=Variations(**{name: 0.5}))
    assert "\n" not in str(e.value)
    with pytest.raises(MrgError, match=f"{option} must be in"):
        Variations(**{name: 1.5})


def test_looks_change_the_surface_of_some_objects_and_nothing_else():
    """``--look-fraction``: all of one object's parts get one roughness and metallic from the
    ranges; colours, meshes and the other objects are untouched; the draws are the same per
    object whether it is changed or not."""
    from mrg_pipeline.models.dataset_gen import LOOK_METALLIC, LOOK_ROUGHNESS, _jitter_looks
    from mrg_pipeline.scene.instantiate import instantiate
    from mrg_pipeline.scene.spec import parse_scene

    data = {"name": "looks", "split": "seen", "seed": 4,
            "objects": [{"category": c} for c in ("spoon", "bowl", "knife", "apple")],
            "task": {"relation": "auto", "allowed": ["wipe", "dump", "pour", "contain", "scoop", "cut"]}}
    scene = instantiate(parse_scene(data, source="test"))
    assert all(a is b for a, b in zip(_jitter_looks(scene, np.random.default_rng(0), 0.0).objects, scene.objects))
    changed = _jitter_looks(scene, np.random.default_rng(0), 1.0)

    def looks(sc):
        return [[(p.roughness, p.metallic) for p in o.model.parts] for o in sc.objects]

    assert looks(changed) == looks(_jitter_looks(scene, np.random.default_rng(0), 1.0))
    metals = set()
    for a, b in zip(scene.objects, changed.objects):
        assert len({(p.roughness, p.metallic) for p in b.model.parts}) == 1
        r, m = b.model.parts[0].roughness, b.model.parts[0].metallic
        assert LOOK_ROUGHNESS[0] <= r <= LOOK_ROUGHNESS[1] and (m == 0.0 or LOOK_METALLIC[0] <= m <= LOOK_METALLIC[1])
        metals.add(m > 0)
        for pa, pb in zip(a.model.parts, b.model.parts):
            assert pa.color_rgba == pb.color_rgba and pa.affordance == pb.affordance
            assert np.array_equal(pa.vertices, pb.vertices) and np.array_equal(pa.triangles, pb.triangles)
        assert (a.pose, a.params, a.model.collisions) == (b.pose, b.params, b.model.collisions)
    assert metals == {True, False}
    assert changed.triplets == scene.triplets and changed.task == scene.task


def test_an_image_with_looks_has_the_same_annotation_and_another_image(dataset):
    from mrg_pipeline.models.dataset_gen import Variations

    out, _ = dataset
    saved = json.loads((out / "annotations" / "000001.json").read_text())
    looks = render_image("train", 1, seed=5, variations=Variations(look_fraction=1.0))
    ann = json.loads(json.dumps(looks.annotation))
    assert ann.pop("generator") == {**saved.pop("generator"), "look_fraction": 1.0}
    saved.pop("sha256")
    assert ann == saved  # the same scene, poses, boxes and relations
    rgb = cv2.imread(str(out / saved["files"]["image"]), cv2.IMREAD_COLOR)[:, :, ::-1]
    assert not np.array_equal(rgb, looks.rgb)
    instance = cv2.imread(str(out / saved["files"]["instance_mask"]), cv2.IMREAD_UNCHANGED)
    assert np.array_equal(instance, looks.instance)


def test_training_with_part_evidence_names_its_segmenter_relative_to_the_checkpoint(dataset, tmp_path):
    """``--part-evidence`` with the tint and look dropout on the 3 images: the checkpoint names its
    segmenter by a path relative to its own folder and its hash, and loads with it."""
    import torch

    from mrg_pipeline.models.affnet import AffNet, AffNetConfig
    from mrg_pipeline.models.arnet import ARNetConfig
    from mrg_pipeline.models.checkpoint import load_arnet, save_checkpoint
    from mrg_pipeline.models.train import TrainConfig, train

    out, _ = dataset
    seg = tmp_path / "segmenter" / "rgb.safetensors"
    seg.parent.mkdir()
    torch.manual_seed(0)
    seg_cfg = AffNetConfig(size=32, widths=(8, 8, 16, 16), use_depth=False)
    save_checkpoint(seg, AffNet(seg_cfg).state_dict(), {"config": seg_cfg.to_dict()}, model="affnet")
    ckpt = tmp_path / "models" / "a.safetensors"
    ckpt.parent.mkdir()
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        cfg = TrainConfig(epochs=1, max_steps=2, threshold_images=3, object_tint=1.0, part_evidence=str(seg))
        meta = train(out, ckpt, "att+ct", cfg, model_config=ARNetConfig(look_dropout=0.3), progress=False,
                     device=torch.device("cpu"))
    finally:
        torch.set_num_threads(before)
    assert meta["part_evidence"]["path"] == "../segmenter/rgb.safetensors"
    net, m = load_arnet(ckpt)
    assert net.evidence.checkpoint == m["part_evidence"]["sha256"]
    assert net.cfg.part_evidence == "mean+max" and net.cfg.look_dropout == 0.3
