"""Generate ``episodes/suites/paper.yaml``: the paper's physical protocol, 3 splits × 15 scenes.

Each scene has 3–7 objects and 3–7 GT relationships, and an explicit task triplet; the task
relations cycle through scoop, pour, cut, contain, so every one of them appears in every split
(4, 4, 4, 3 times). A scene is built around its task pair (a subject category with the task
relation among its attributes, an object category with it among its roles), then filled with
other categories of the split; a candidate is kept only when it instantiates (placement
succeeds) and its GT MRG holds the task and 3–7 triplets. Containers that the task pours from
hold 20 beads; a container the task scoops from holds a bed of :data:`SCOOP_LAYERS` layers of
beads (its count computed from the container's interior; the candidate is checked with 24 beads,
the count the suite was first drawn with, so the drawn scenes did not change with the bed).

    python -m mrg_pipeline.scene.paper_suite            # rewrites episodes/suites/paper.yaml
    python -m mrg_pipeline.scene.paper_suite --name paper-val --seed 7 --scenes-per-split 30 \
        --scene-seed-base 100000                         # episodes/suites/paper-val.yaml

``paper-val`` is drawn the same way from another generator seed, with scene seeds (instance
parameters and placement) from ``--scene-seed-base`` on, so no scene of it repeats one of
``paper``: it is the suite to choose models and settings on, and ``paper`` the one to report.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

import numpy as np
import yaml

from mrg_pipeline.errors import MrgError
from mrg_pipeline.scene.instantiate import instantiate
from mrg_pipeline.scene.library import CATEGORIES
from mrg_pipeline.scene.relations import category_relations
from mrg_pipeline.scene.spec import parse_scene
from mrg_pipeline.scene.suite import suites_dir
from mrg_pipeline.sim.contents import layers_count
from mrg_pipeline.types import SPLITS, Relation, Triplet

TASK_CYCLE = (Relation.SCOOP, Relation.POUR, Relation.CUT, Relation.CONTAIN)
SCENES_PER_SPLIT = 15
#: Layers of beads in a scoop target (``sim.contents.layers_count``): a bed deep enough for the
#: scoop's dip (``motion.primitives.scoop``) to submerge a tipped head's front.
SCOOP_LAYERS = 3


def split_pools(split: str) -> tuple[list[str], list[str]]:
    """(tool categories, food categories) a split's scenes are drawn from."""
    novel = split == "inter"
    tools = sorted(n for n, c in CATEGORIES.items() if c.kind == "tool" and c.novel == novel)
    foods = sorted(n for n, c in CATEGORIES.items() if c.kind == "food" and (novel or not c.novel))
    return tools, foods


def _attrs(name: str) -> frozenset[Relation]:
    return category_relations(name, CATEGORIES[name].kind).attributes


def _roles(name: str) -> frozenset[Relation]:
    return category_relations(name, CATEGORIES[name].kind).roles


def _candidate(rng: np.random.Generator, split: str, relation: Relation, name: str, seed: int) -> dict | None:
    tools, foods = split_pools(split)
    pool = tools + foods
    subjects = [c for c in tools if relation in _attrs(c)]
    objects = [c for c in pool if relation in _roles(c)]
    s = str(rng.choice(subjects))
    o = str(rng.choice([c for c in objects if c != s] or objects))
    n_extra = int(rng.integers(1, 4))
    others = [c for c in pool if c not in (s, o)]
    extra = [str(c) for c in rng.choice(others, size=min(n_extra, len(others)), replace=False)]
    cats = [s, o] + extra
    order = rng.permutation(len(cats))
    cats = [cats[i] for i in order]
    si, oi = int(np.flatnonzero(order == 0)[0]), int(np.flatnonzero(order == 1)[0])
    objs = [{"category": c} for c in cats]
    if relation is Relation.SCOOP:
        objs[oi]["contents"] = {"beads": 24}
    if relation is Relation.POUR:
        objs[si]["contents"] = {"beads": 20}
    data = {"name": name, "split": split, "seed": seed, "objects": objs,
            "task": {"relation": relation.label, "subject": si, "object": oi}}
    try:
        scene = instantiate(parse_scene(data, source="paper_suite"))
    except MrgError:
        return None
    if not 3 <= len(scene.triplets) <= 7 or Triplet(si, relation, oi) not in scene.triplets:
        return None
    if relation is Relation.SCOOP:
        # the bed the scoop dips into: SCOOP_LAYERS layers of the contents' grid (which always
        # fit); the candidate is checked with 24 beads, as the suite's scenes were chosen
        objs[oi]["contents"] = {"beads": layers_count(scene.objects[oi].model, SCOOP_LAYERS)}
    return data


#: Candidates tried per scene before giving up.
MAX_ATTEMPTS = 500


def generate(seed: int = 2026, per_split: int = SCENES_PER_SPLIT, name: str = "paper",
             scene_seed_base: int = 0) -> list[dict]:
    """The suite's ``3 · per_split`` scene specs, named ``{name}-{split}-{k:02d}`` (deterministic
    in ``seed``). Candidate ``a`` of scene ``k`` of split ``i`` gets the scene seed
    ``scene_seed_base + 1000 i + 10 k + a``: suites with bases at least 1000 · 3 apart share none."""
    if not 1 <= per_split <= 50:
        raise MrgError(f"--scenes-per-split must be in [1, 50], got {per_split}")
    scenes = []
    for s_idx, split in enumerate(SPLITS):
        rng = np.random.default_rng([seed, s_idx])
        for k in range(per_split):
            relation = TASK_CYCLE[k % len(TASK_CYCLE)]
            scene_name = f"{name}-{split}-{k + 1:02d}"
            for attempt in range(MAX_ATTEMPTS):
                data = _candidate(rng, split, relation, scene_name,
                                  seed=scene_seed_base + 1000 * s_idx + 10 * k + attempt)
                if data is not None:
                    scenes.append(data)
                    break
            else:
                raise MrgError(f"could not build {scene_name} ({relation.label}) in {MAX_ATTEMPTS} attempts")
    return scenes


def main(argv: list[str] | None = None) -> int:
    from mrg_pipeline.cli._common import run_main

    return run_main("paper_suite", _body, argv)


def _body(argv: list[str] | None) -> int:
    p = argparse.ArgumentParser(prog="python -m mrg_pipeline.scene.paper_suite", description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, default=None, help="default: episodes/suites/NAME.yaml")
    p.add_argument("--name", default="paper", help="suite name and scene-name prefix (default paper)")
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument("--scenes-per-split", type=int, default=SCENES_PER_SPLIT)
    p.add_argument("--scene-seed-base", type=int, default=0,
                   help="first scene seed (default 0, as paper.yaml; 100000 for paper-val.yaml)")
    p.add_argument("--check", action="store_true", help="print the suite's statistics without rewriting it")
    args = p.parse_args(argv)
    out = args.out or suites_dir() / f"{args.name}.yaml"
    if args.check:
        from mrg_pipeline.scene.suite import load_suite

        print_stats([s.to_dict() for s in load_suite(out).scenes])
        return 0
    scenes = generate(args.seed, args.scenes_per_split, args.name, args.scene_seed_base)
    flags = f"--seed {args.seed}"
    if args.name != "paper":
        flags = f"--name {args.name} {flags} --scenes-per-split {args.scenes_per_split} --scene-seed-base {args.scene_seed_base}"
    doc = {
        "name": args.name,
        "description": f"The paper's physical protocol: 3 splits x {args.scenes_per_split} scenes, 3-7 GT relationships "
        "each, tasks cycling scoop, pour, cut, contain. Generated by python -m mrg_pipeline.scene.paper_suite "
        f"{flags}.",
        "scenes": scenes,
    }
    tmp = out.with_name(out.name + ".part")
    tmp.write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=120))
    tmp.replace(out)
    print_stats(scenes)
    print(f"wrote {out}")
    return 0


def print_stats(scenes: list[dict]) -> None:
    """Per split: scene count, GT relationships per scene (mean, min, max), task relations."""
    for split in SPLITS:
        specs = [parse_scene(s) for s in scenes if s["split"] == split]
        counts = [len(instantiate(s).triplets) for s in specs]
        rels = sorted({s.task.relation.label for s in specs})
        print(f"{split:<6} {len(counts)} scenes, GT relationships per scene: mean {statistics.mean(counts):.2f}, "
              f"min {min(counts)}, max {max(counts)}; task relations {', '.join(rels)}")


if __name__ == "__main__":
    raise SystemExit(main())
