"""Render a labelled contact sheet of the object library with SAPIEN.

``python -m mrg_pipeline.scene.library.contact_sheet --out docs/objects.png`` renders one
instance of every category (its first split, seed 0), then rows of variations: the same
categories drawn from ``seen`` and ``intra`` with several seeds. Each tile is framed by a
camera looking down at 50° from a distance proportional to the object's size.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from mrg_pipeline.scene.library.categories import CATEGORIES, make_instance

VARIATION_CATEGORIES: tuple[str, ...] = ("cup", "mug", "bowl", "pot", "knife", "spoon", "apple", "banana")


def look_at(eye: Sequence[float], target: Sequence[float]) -> np.ndarray:
    """4×4 pose of a SAPIEN camera (x forward, y left, z up) at ``eye`` looking at ``target``."""
    e, t = np.asarray(eye, dtype=np.float64), np.asarray(target, dtype=np.float64)
    fwd = (t - e) / np.linalg.norm(t - e)
    left = np.cross([0.0, 0.0, 1.0], fwd)
    left /= np.linalg.norm(left)
    up = np.cross(fwd, left)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = fwd, left, up, e
    return m


def render_sheet(out: Path, tile: int = 224, cols: int = 8, seeds: Sequence[int] = (0, 1)) -> Path:
    import cv2
    import sapien

    from mrg_pipeline.sim.objects import build_object
    from mrg_pipeline.types import Pose

    scene = sapien.Scene()
    scene.set_ambient_light([0.45, 0.45, 0.45])
    scene.add_directional_light([0.4, 0.3, -1.0], [0.9, 0.9, 0.85])
    scene.add_point_light([0.0, 0.0, 3.0], [2.0, 2.0, 2.0])
    ground_mat = sapien.render.RenderMaterial(base_color=[0.72, 0.72, 0.7, 1.0], roughness=0.9)
    scene.add_ground(0.0, render_material=ground_mat)
    entries: list[tuple[str, str, int]] = [(n, c.splits[0], 0) for n, c in CATEGORIES.items()]
    for n in VARIATION_CATEGORIES:
        for split in CATEGORIES[n].splits:
            for s in seeds:
                entries.append((n, split, s + 1))
    spacing = 0.6
    placed = []
    for i, (name, split, seed) in enumerate(entries):
        model = make_instance(name, split, np.random.default_rng(seed))
        xy = ((i % 10) * spacing, (i // 10) * spacing)
        build_object(scene, model, Pose((xy[0], xy[1], 0.0)), f"{name}_{split}_{seed}")
        placed.append((name, split, seed, model, xy))
    cam = scene.add_camera("sheet", tile, tile, np.radians(40), 0.01, 10.0)
    tiles = []
    for name, split, seed, model, (x, y) in placed:
        lo, hi = model.bounds()
        size = float(max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]))
        dist = 1.35 * size / (2 * np.tan(np.radians(20))) + 0.02
        target = np.array([x, y, 0.4 * float(hi[2])])
        ang = np.radians(50)
        eye = target + dist * np.array([np.cos(ang) * 0.35, -np.cos(ang) * 0.94, np.sin(ang)])
        cam.entity.set_pose(sapien.Pose(look_at(eye, target)))
        scene.update_render()
        cam.take_picture()
        rgba = cam.get_picture("Color")
        img = (np.clip(rgba[..., :3], 0, 1) * 255).astype(np.uint8)
        img = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
        label = f"{name} ({split}{'' if seed == 0 else f' #{seed}'})"
        cv2.rectangle(img, (0, 0), (tile, 20), (40, 40, 40), -1)
        cv2.putText(img, label, (4, 15), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
        cm = f"{100 * size:.0f} cm"
        cv2.putText(img, cm, (4, tile - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (30, 30, 30), 1, cv2.LINE_AA)
        tiles.append(img)
    rows = (len(tiles) + cols - 1) // cols
    sheet = np.full((rows * tile, cols * tile, 3), 255, dtype=np.uint8)
    for k, img in enumerate(tiles):
        r, c = divmod(k, cols)
        sheet[r * tile:(r + 1) * tile, c * tile:(c + 1) * tile] = img
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), sheet, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Render a labelled contact sheet of every object category.")
    ap.add_argument("--out", type=Path, default=Path("docs/objects.png"), help="output PNG path")
    ap.add_argument("--tile", type=int, default=224, help="tile size in pixels")
    ap.add_argument("--cols", type=int, default=8, help="tiles per row")
    args = ap.parse_args(argv)
    path = render_sheet(args.out, args.tile, args.cols)
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
