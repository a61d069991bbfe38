"""Affordance points: region middles by hand, and the oracle's points on a real capture."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from mrg_pipeline.methods import make_method
from mrg_pipeline.stages.affordance import (CONTENTS_MIN_PIXELS, EFFECT_KEEP_FRACTION, FUNCTIONAL_PART, HANDLE_PARTS,
                                            HEAD_TABLE_FRACTION, TOOL_ENDS, AffordanceError, PartMask, affordance_points,
                                            depth_connected, functional_region, needed_parts, region_point,
                                            working_part)
from mrg_pipeline.types import AFFORDANCES, Box, CameraIntrinsics, Capture, Pose, Relation


def test_region_middles_by_hand():
    rect = np.zeros((11, 21), bool)
    rect[2:9, 3:18] = True  # rows 2..8, cols 3..17: centre (5, 10)
    for choice in ("centroid", "medoid"):
        assert region_point(rect, choice) == (5, 10)
    square = np.zeros((11, 11), bool)
    square[2:9, 2:9] = True
    assert region_point(square, "peak") == (5, 5)
    ring = np.zeros((21, 21), bool)
    yy, xx = np.mgrid[:21, :21]
    r = np.hypot(yy - 10, xx - 10)
    ring[(r >= 6) & (r <= 8)] = True
    p = region_point(ring, "centroid")  # the mean (10, 10) is not in the ring: nearest ring pixel
    assert ring[p] and abs(np.hypot(p[0] - 10, p[1] - 10) - 6) < 0.5
    with pytest.raises(AffordanceError):
        region_point(np.zeros((3, 3), bool), "peak")
    with pytest.raises(AffordanceError, match="unknown point choice"):
        region_point(rect, "mode")


def _world_vertices(world, index, part):
    pose = world.objects[index].entity.get_pose().to_transformation_matrix()
    v = world.objects[index].model.part(part).vertices
    return v @ pose[:3, :3].T + pose[:3, 3]


@pytest.mark.parametrize("choice", ["centroid", "medoid", "peak"])
def test_oracle_scoop_points_lie_on_the_right_parts(demo, choice):
    world, cap, gt = demo
    oracle = make_method("oracle", ground_truth=gt)
    sub, obj = oracle.segment(cap, gt.boxes[0]), oracle.segment(cap, gt.boxes[1])
    pts = affordance_points(Relation.SCOOP, sub, obj, cap, choice)
    handle = _world_vertices(world, 0, "handle")
    assert np.min(np.linalg.norm(handle - np.array(pts.grasp_point), axis=1)) < 0.006
    # the grasp axis runs along the spoon, toward its head
    head = _world_vertices(world, 0, "head").mean(axis=0)
    along = head - np.array(pts.grasp_point)
    assert np.dot(pts.grasp_axis, along / np.linalg.norm(along)) > 0.9
    # the effect point is in the bowl's contain region, near its middle
    bowl = world.objects[1].entity.get_pose().p
    assert np.linalg.norm(np.array(pts.effect_point[:2]) - bowl[:2]) < 0.2 * world.objects[1].model.opening_radius
    assert pts.effect_part == "contain" and pts.grasped == "subject"
    assert pts.target_top_z == pytest.approx(world.objects[1].model.height, abs=0.01)


def test_contents_point_is_where_the_beads_lie(demo):
    # the bowl's mask holes over its opening, lifted with depth, centre on the seen beads:
    # kitchen-demo's bowl holds a 3-layer bed, of which the camera sees the top and the far
    # side (the near wall hides the rest), so the point lies on the bed's top layer, inside its
    # footprint, not at the mean of every bead
    world, cap, gt = demo
    oracle = make_method("oracle", ground_truth=gt)
    sub, obj = oracle.segment(cap, gt.boxes[0]), oracle.segment(cap, gt.boxes[1])
    pts = affordance_points(Relation.SCOOP, sub, obj, cap)
    assert pts.contents_point is not None
    beads = world.bead_positions()
    c = np.array(pts.contents_point)
    assert np.all(c[:2] > beads[:, :2].min(axis=0)) and np.all(c[:2] < beads[:, :2].max(axis=0))
    assert np.linalg.norm(beads - c, axis=1).min() < 0.0068  # within the bed's grid pitch of a bead (4.8 mm here)
    assert c[2] > np.percentile(beads[:, 2], 50)  # on the bed's upper half
    assert pts.target_floor_z < pts.contents_point[2] < pts.target_top_z


def test_scoop_rim_is_the_seen_top_over_the_opening(demo):
    # a bowl has no handle: its rim seen over the opening is its top; other relations leave it
    # to the target's top (None)
    world, cap, gt = demo
    oracle = make_method("oracle", ground_truth=gt)
    sub, obj = oracle.segment(cap, gt.boxes[0]), oracle.segment(cap, gt.boxes[1])
    pts = affordance_points(Relation.SCOOP, sub, obj, cap)
    assert pts.target_rim_z is not None and pts.target_rim_z <= pts.target_top_z
    assert pts.target_rim_z == pytest.approx(world.objects[1].model.height, abs=0.005)
    pour = affordance_points(Relation.POUR, oracle.segment(cap, gt.boxes[2]), obj, cap)
    assert pour.target_rim_z is None


def test_contain_grasps_the_item_and_targets_the_container(demo):
    world, cap, gt = demo
    oracle = make_method("oracle", ground_truth=gt)
    # bowl (1) contains apple (4): the apple is grasped, the bowl's interior is the target
    pts = affordance_points(Relation.CONTAIN, oracle.segment(cap, gt.boxes[1]), oracle.segment(cap, gt.boxes[4]), cap)
    apple = world.objects[4].entity.get_pose().p
    assert np.linalg.norm(np.array(pts.grasp_point[:2]) - apple[:2]) < 0.04
    assert pts.grasped == "object" and pts.effect_part == "contain"


def _down_capture(depth: np.ndarray) -> Capture:
    """A camera 1 m above the table looking straight down (optical z = −world z), f = 500 px."""
    h, w = depth.shape
    return Capture(np.zeros((h, w, 3), np.uint8), depth.astype(np.float32), CameraIntrinsics(w, h, 500.0, 500.0, w / 2, h / 2),
                   Pose((0.0, 0.0, 1.0), (0.0, 1.0, 0.0, 0.0)), 0)


def test_depth_connected_drops_pieces_past_a_depth_edge():
    depth = np.full((40, 60), 1.0)
    region = np.zeros((40, 60), bool)
    region[10:30, 10:30] = True  # 400 px on the table
    region[10:25, 30] = True  # a 1-px strip of 15 px (3.75 % of the block) 9 cm behind it
    depth[:, 30] = 1.09
    region[2:5, 40:43] = True  # a 9-px blob apart from the block (2.25 %): a blob of its own, kept
    region[10:30, 45:47] = True  # a 40-px blob: kept
    region[5:10, 46] = True  # 5 px on top of it, 9 cm behind (12.5 % of that blob): kept
    depth[5:10, 46] = 1.09
    depth[10:30, 12] = 1.015  # a 15 mm step inside the block: still one piece
    mask = PartMask(Box(0, 0, 59, 39), np.zeros((40, 60), np.uint8))
    assert 0.0375 < EFFECT_KEEP_FRACTION < 0.1
    kept = depth_connected(mask, region, _down_capture(depth))
    expected = region.copy()
    expected[10:25, 30] = False  # only the strip goes
    assert np.array_equal(kept, expected)
    # with a 10 cm step the strip joins the block; a pixel without depth is never kept
    assert depth_connected(mask, region, _down_capture(depth), step=0.1)[10:25, 30].all()
    depth[15, 15] = 0.0
    assert not depth_connected(mask, region, _down_capture(depth))[15, 15]


def test_pixels_past_a_learned_masks_silhouette_do_not_move_the_effect_point():
    # a tool (grasp handle, scoop head) and a flat "bowl" whose contain region is 24×24 px on
    # the table; a learned mask adds a 1-px strip at the bowl's right edge whose depth is the
    # floor 9 cm behind: lifted, it lies 3 cm beyond the bowl and would stretch its bounding box
    a = {name: i for i, name in enumerate(AFFORDANCES)}
    depth = np.full((240, 400), 1.0)
    tool = np.zeros((20, 60), np.uint8)
    tool[8:12, 2:40] = a["grasp"]
    tool[5:15, 40:58] = a["scoop"]
    sub = PartMask(Box(20, 20, 79, 39), tool)
    bowl = np.zeros((30, 30), np.uint8)
    bowl[3:27, 3:27] = a["contain"]
    clean = PartMask(Box(300, 100, 329, 129), bowl)
    stray = bowl.copy()
    stray[3:27, 27] = a["contain"]
    depth[100:130, 327] = 1.09
    cap = _down_capture(depth)
    ref = affordance_points(Relation.SCOOP, sub, clean, cap)
    got = affordance_points(Relation.SCOOP, sub, PartMask(clean.box, stray), cap)
    assert got.effect_point == pytest.approx(ref.effect_point, abs=1e-9)
    assert got.target_radius == pytest.approx(ref.target_radius, abs=1e-9)
    # the region's pixels u = 303..326 lift to |x| = (u − 200) / 500 m: centre 0.229 m, radius 23 mm
    assert abs(ref.effect_point[0]) == pytest.approx(0.229, abs=1e-6)
    assert ref.target_radius == pytest.approx(0.023, abs=1e-6)


def _tool_scene():
    """A down-looking capture (1 m, f = 500 px: 2 mm a pixel) of a handle (``grasp``) with a
    head, and a flat bowl as the target."""
    a = {name: i for i, name in enumerate(AFFORDANCES)}
    depth = np.full((240, 400), 1.0)
    tool = np.zeros((40, 120), np.uint8)
    tool[18:22, 2:60] = a["grasp"]
    tool[14:26, 60:90] = a["scoop"]
    bowl = np.zeros((30, 30), np.uint8)
    bowl[3:27, 3:27] = a["contain"]
    return a, depth, tool, PartMask(Box(300, 100, 329, 129), bowl)


def test_a_stray_grasp_label_far_from_the_handle_moves_neither_grasp_point_nor_axis():
    # a learned mask also labels a patch 15 cm off the handle "grasp" (a teapot's spout): the
    # union's principal axis and middle would run between them
    a, depth, tool, bowl = _tool_scene()
    sub = PartMask(Box(20, 20, 139, 59), tool)
    ref = affordance_points(Relation.SCOOP, sub, bowl, _down_capture(depth))
    stray = np.zeros((140, 120), np.uint8)
    stray[:40] = tool
    stray[110:120, 20:35] = a["grasp"]  # 150 px, 90 px (18 cm) below the handle's 232
    got = affordance_points(Relation.SCOOP, PartMask(Box(20, 20, 139, 159), stray), bowl, _down_capture(depth))
    assert got.grasp_point == pytest.approx(ref.grasp_point, abs=1e-9)
    assert got.grasp_axis == pytest.approx(ref.grasp_axis, abs=1e-9)


def test_a_handle_split_in_two_is_grasped_on_a_piece_not_in_the_gap():
    a, depth, tool, bowl = _tool_scene()
    tool[18:22, 25:35] = a["support"]  # the handle's middle (2 cm) labelled otherwise
    pts = affordance_points(Relation.SCOOP, PartMask(Box(20, 20, 139, 59), tool), bowl, _down_capture(depth))
    u = pts.grasp_px[0] - 20
    assert tool[int(pts.grasp_px[1]) - 20, int(u)] == a["grasp"] and not 25 <= u < 35
    assert abs(pts.grasp_axis[0]) == pytest.approx(1.0, abs=1e-6)  # the axis still runs along the whole handle


def test_a_mostly_support_mask_is_grasped_as_a_food():
    a, depth, tool, bowl = _tool_scene()
    food = np.zeros((40, 120), np.uint8)
    food[10:30, 10:100] = a["support"]
    food[10:30, 10:30] = a["grasp"]  # a learned mask's "grasp" on a cucumber's end
    pts = affordance_points(Relation.CONTAIN, bowl, PartMask(Box(20, 20, 139, 59), food), _down_capture(depth))
    assert pts.grasp_part == "body"


def test_a_neighbour_in_a_foods_box_is_not_the_food():
    # paper-val-intra-28: a box wider than its banana takes in a utensil beside it, labelled
    # grasp and scoop, apart from the banana's support pixels
    a, depth, tool, bowl = _tool_scene()
    food = np.zeros((40, 120), np.uint8)
    food[14:26, 50:110] = a["support"]
    alone = affordance_points(Relation.CONTAIN, bowl, PartMask(Box(20, 20, 139, 59), food.copy()), _down_capture(depth))
    food[2:38, 10:16] = a["grasp"]  # 216 px, 34 px from the banana, across it
    food[2:12, 16:22] = a["scoop"]
    got = affordance_points(Relation.CONTAIN, bowl, PartMask(Box(20, 20, 139, 59), food), _down_capture(depth))
    assert got.grasp_part == "body"
    for field in ("grasp_point", "grasp_axis", "held_center", "functional_offset"):
        assert getattr(got, field) == pytest.approx(getattr(alone, field), abs=1e-9), field
    assert got.functional_half_width == pytest.approx(alone.functional_half_width, abs=1e-9)
    assert got.functional_half_length == pytest.approx(alone.functional_half_length, abs=1e-9)


def test_a_knife_whose_blade_was_segmented_otherwise_keeps_its_working_end():
    # a knife whose blade was segmented "scoop": cut's functional part is what is not the handle
    a, depth, tool, bowl = _tool_scene()
    pts = affordance_points(Relation.CUT, PartMask(Box(20, 20, 139, 59), tool), bowl, _down_capture(depth))
    assert pts.functional_half_length == pytest.approx(0.029, abs=1e-6)  # the 30-px head: 29 px × 2 mm / 2
    assert pts.functional_offset[0] != 0.0


def test_a_tools_working_end_under_other_tool_end_labels_is_all_of_them():
    # paper-val-intra-07's held-out knife: its blade labelled cut near the handle, then wipe and
    # scoop; paper-val-intra-11's: a support fringe around the handle
    a, depth, tool, bowl = _tool_scene()
    tool[14:26, 60:90] = a["cut"]
    whole = affordance_points(Relation.CUT, PartMask(Box(20, 20, 139, 59), tool), bowl, _down_capture(depth))
    tool[14:26, 66:80] = a["wipe"]
    tool[14:26, 80:90] = a["scoop"]
    tool[16:18, 2:60] = a["support"]
    got = affordance_points(Relation.CUT, PartMask(Box(20, 20, 139, 59), tool), bowl, _down_capture(depth))
    assert got.functional_half_length == pytest.approx(whole.functional_half_length, abs=1e-9)
    assert got.functional_offset == pytest.approx(whole.functional_offset, abs=1e-9)
    assert got.functional_tip == pytest.approx(whole.functional_tip, abs=1e-9)
    assert working_part(Relation.SCOOP) == working_part(Relation.CUT) == working_part(Relation.WIPE) == TOOL_ENDS
    assert working_part(Relation.POUR) == FUNCTIONAL_PART[Relation.POUR]  # a container's, unwidened


def test_stray_tool_end_labels_beside_a_tools_own_are_left_out():
    # paper-intra-03's knife: 275 px of its handle's side labelled wipe, 1,161 of its blade cut
    a, depth, tool, bowl = _tool_scene()
    tool[14:26, 60:90] = a["cut"]
    whole = affordance_points(Relation.CUT, PartMask(Box(20, 20, 139, 59), tool), bowl, _down_capture(depth))
    tool[16:18, 2:60] = a["wipe"]  # 116 px against 360
    region = functional_region(PartMask(Box(20, 20, 139, 59), tool), Relation.CUT)
    assert region.sum() == 360 and not region[16:18, 2:60].any()
    got = affordance_points(Relation.CUT, PartMask(Box(20, 20, 139, 59), tool), bowl, _down_capture(depth))
    assert got.functional_half_length == pytest.approx(whole.functional_half_length, abs=1e-9)


def _container_from_above(a, inner: int, outer: int) -> np.ndarray:
    """A 120-px crop of a held container seen from above: ``contain`` inside radius ``inner``
    (px), its ``pour`` rim out to ``outer``."""
    yy, xx = np.mgrid[:120, :120]
    r = np.hypot(yy - 60, xx - 60)
    out = np.zeros((120, 120), np.uint8)
    out[r < inner] = a["contain"]
    out[(r >= inner) & (r < outer)] = a["pour"]
    return out


def test_stray_rim_pixels_off_a_held_containers_opening_circle_leave_its_opening_radius():
    # a held mug seen from above (2 mm a pixel): its rim a ring of radius 15 px (3 cm), a learned
    # mask's stray "pour" patch beside it toward the handle stretches the rim's extent to 3.9 cm
    a, depth, _, bowl = _tool_scene()
    mug = _container_from_above(a, 14, 16)
    mug[57:64, 88:104] = a["grasp"]
    clean = affordance_points(Relation.POUR, PartMask(Box(20, 20, 139, 139), mug.copy()), bowl, _down_capture(depth))
    mug[57:64, 80:85] = a["pour"]
    got = affordance_points(Relation.POUR, PartMask(Box(20, 20, 139, 139), mug), bowl, _down_capture(depth))
    assert clean.held_opening_radius == pytest.approx(0.031, abs=0.0015)  # extent: 31 px × 2 mm / 2
    assert got.held_opening_radius == pytest.approx(0.030, abs=0.0015)  # the circle, not the 3.9 cm extent
    assert np.hypot(got.held_center[0] - clean.held_center[0], got.held_center[1] - clean.held_center[1]) < 0.002


def test_a_learned_blades_spill_onto_the_table_does_not_widen_it():
    # a knife lying flat (2 mm a pixel): handle and blade seen 2.5 mm up, a learned mask's
    # "cut" label spilling 3 px past the blade's edge onto the table (z = 0)
    a, depth, tool, bowl = _tool_scene()
    tool[14:26, 60:90] = a["cut"]
    depth[20 + 14:20 + 26, 20 + 2:20 + 90] = 0.9975
    depth[20 + 18:20 + 22, 20 + 2:20 + 60] = 0.9975
    sub = PartMask(Box(20, 20, 139, 59), tool.copy())
    ref = affordance_points(Relation.CUT, sub, bowl, _down_capture(depth))
    tool[26:29, 60:90] = a["cut"]
    got = affordance_points(Relation.CUT, PartMask(Box(20, 20, 139, 59), tool), bowl, _down_capture(depth))
    assert ref.functional_half_width == pytest.approx(0.011, abs=0.0005)  # 11 px × 2 mm / 2
    assert got.functional_half_width == pytest.approx(ref.functional_half_width, abs=1e-6)
    assert got.functional_offset == pytest.approx(ref.functional_offset, abs=1e-6)


def test_a_handles_axis_is_taken_outside_the_held_containers_body():
    # a held pot seen from above (2 mm a pixel): rim radius 30 px (6 cm), a handle bar sticking
    # out along +x beyond the body, and a learned mask's longer "grasp" strip running across
    # the body along y next to it (4 cm away: one cluster): the union's principal axis is the
    # strip's (y), the handle's is x
    a, depth, _, bowl = _tool_scene()
    pot = _container_from_above(a, 29, 31)
    pot[58:63, 95:111] = a["grasp"]
    pot[35:86, 70:77] = a["grasp"]
    pts = affordance_points(Relation.POUR, PartMask(Box(20, 20, 139, 139), pot), bowl, _down_capture(depth))
    assert pts.held_body_radius > 0
    assert abs(pts.grasp_axis[0]) > 0.99


def _bowl_with_beads(a):
    """A down-looking capture (2 mm a pixel) of a target bowl, a 60-px disc: its ``contain``
    interior seen 10 mm up (the floor), its ``pour`` rim ring 50 mm up, a 16×16-px bed of beads
    in the middle 20 mm up. Returns the depth, the GT-like mask (the beads are holes) and the box."""
    depth = np.full((240, 400), 1.0)
    yy, xx = np.mgrid[:60, :60]
    r = np.hypot(yy - 30, xx - 30)
    mask = np.zeros((60, 60), np.uint8)
    mask[r < 26] = a["contain"]
    mask[(r >= 26) & (r < 30)] = a["pour"]
    box = Box(300, 100, 359, 159)
    crop = depth[100:160, 300:360]
    crop[r < 26] = 0.99
    crop[(r >= 26) & (r < 30)] = 0.95
    crop[22:38, 22:38] = 0.98  # the beads
    mask[22:38, 22:38] = 0
    return depth, mask, box, r


def test_contents_are_one_patch_not_a_learned_masks_stray_rim_pixels():
    # GT-like: the bed of beads is one 256-px hole over the bowl's floor: the contents, 20 mm up
    a, _, tool, _ = _tool_scene()
    depth, gt, box, r = _bowl_with_beads(a)
    sub = PartMask(Box(20, 20, 139, 59), tool)
    ref = affordance_points(Relation.SCOOP, sub, PartMask(box, gt), _down_capture(depth))
    assert ref.contents_point is not None and ref.contents_point[2] == pytest.approx(0.02, abs=1e-6)
    # a learned mask labels the beads "contain" and leaves isolated single pixels unlabelled
    # over the floor, seen 40 mm up (as a wok's strays are seen at its rim), as many as
    # CONTENTS_MIN_PIXELS: no patch is a body, so none is seen (their centroid would put the
    # bed's surface 40 mm up)
    learned = gt.copy()
    learned[22:38, 22:38] = a["contain"]
    lattice = (np.indices(r.shape) % 2 == 0).all(axis=0)  # no two 8-connected
    strays = np.argwhere(lattice & (r >= 14) & (r < 25.5))[:CONTENTS_MIN_PIXELS]
    crop = depth[100:160, 300:360]
    for y, x in strays:
        learned[y, x] = 0
        crop[y, x] = 0.96
    seen = np.zeros_like(learned, bool)
    seen[strays[:, 0], strays[:, 1]] = True
    assert cv2.connectedComponentsWithStats(seen.astype(np.uint8), connectivity=8)[2][1:, 4].max() < CONTENTS_MIN_PIXELS
    assert len(strays) >= CONTENTS_MIN_PIXELS
    got = affordance_points(Relation.SCOOP, sub, PartMask(box, learned), _down_capture(depth))
    assert got.contents_point is None
    # one patch of CONTENTS_MIN_PIXELS hole pixels beside those strays is seen, and the
    # centroid is of all of them (as before: a GT bed with crumbs beside it keeps its point)
    learned[23:37, 23:38] = 0  # 210 px
    crop[23:37, 23:38] = 0.98
    both = affordance_points(Relation.SCOOP, sub, PartMask(box, learned), _down_capture(depth))
    assert both.contents_point is not None
    assert 0.02 < both.contents_point[2] < 0.04


def test_a_learned_flat_heads_spill_onto_the_table_is_left_out_and_a_dishs_kept_but_for_its_reach():
    # a fork lying on the table (2 mm a pixel): handle and 12×30-px head seen 3 mm up; a learned
    # mask's "scoop" label spills 2 px past the head all round, onto the table (z = 0)
    a, depth, tool, bowl = _tool_scene()
    depth[20 + 14:20 + 26, 20 + 2:20 + 90] = 0.997
    box = Box(20, 20, 139, 59)
    spill = tool.copy()
    spill[12:28, 60:92][spill[12:28, 60:92] == 0] = a["scoop"]
    ref = affordance_points(Relation.SCOOP, PartMask(box, tool.copy()), bowl, _down_capture(depth))
    got = affordance_points(Relation.SCOOP, PartMask(box, spill), bowl, _down_capture(depth))
    assert ref.functional_half_width == pytest.approx(0.011, abs=0.0005)  # 11 px × 2 mm / 2
    for f in ("functional_half_width", "functional_half_length", "functional_tip"):
        assert getattr(got, f) == pytest.approx(getattr(ref, f), abs=1e-9), f
    assert got.functional_offset == pytest.approx(ref.functional_offset, abs=1e-9)
    # a flat head whose tips touch the table (2 of its 360 points, under HEAD_TABLE_FRACTION,
    # seen at the table's height) keeps them: its tip is still its end
    tips_depth = depth.copy()
    tips_depth[20 + 19:20 + 21, 20 + 89] = 1.0
    tips = affordance_points(Relation.SCOOP, PartMask(box, tool.copy()), bowl, _down_capture(tips_depth))
    assert 2 / 360 < HEAD_TABLE_FRACTION
    assert tips.functional_tip == pytest.approx(ref.functional_tip, abs=2e-4)
    assert tips.functional_offset[2] < ref.functional_offset[2]  # the low tips counted in the centroid
    # a dish (the head seen 10 mm up: a spoon's bowl, whose outer wall comes down to the table)
    # keeps every point, the spill included: its width is measured on all of them
    depth[20 + 14:20 + 26, 20 + 60:20 + 90] = 0.990
    dish = affordance_points(Relation.SCOOP, PartMask(box, spill), bowl, _down_capture(depth))
    assert dish.functional_half_width == pytest.approx(0.015, abs=0.0005)  # 15 px × 2 mm / 2
    # ... but its length and tip on its points above the table: the spill past its tip (2 px,
    # 4 mm) does not move the tip (kitchen-demo's learned spoon tip was 38 mm out, the GT's 20)
    clean = affordance_points(Relation.SCOOP, PartMask(box, tool.copy()), bowl, _down_capture(depth))
    assert dish.functional_half_length == pytest.approx(clean.functional_half_length, abs=1e-9)

    def far_end(pts):  # how far along the grasp axis the head's end lies from the grasp point
        along = np.array([*pts.grasp_axis[:2], 0.0]) / np.linalg.norm(pts.grasp_axis[:2])
        return float(np.dot(pts.functional_offset, along)) + pts.functional_tip

    assert far_end(dish) == pytest.approx(far_end(clean), abs=1e-9)


def test_a_learned_label_spilt_past_a_scoop_targets_rim_leaves_its_opening():
    # a bowl right under the camera (1.9–2 mm a pixel): floor (contain) 10 mm up inside 24 px,
    # its wall 30 mm up to 26 px, rim (pour) 50 mm up out to 30 px; a learned mask also labels
    # a band of its near outer wall, 40 mm up and out to 38 px, "contain": the region's extent
    # grows, the rim's circle does not
    a, _, tool, _ = _tool_scene()
    depth = np.full((240, 400), 1.0)
    yy, xx = np.mgrid[:80, :80]
    r = np.hypot(yy - 40, xx - 40)
    bowl = np.zeros((80, 80), np.uint8)
    bowl[r < 26] = a["contain"]
    bowl[(r >= 26) & (r < 30)] = a["pour"]
    crop = depth[80:160, 160:240]  # the crop's centre (40, 40) is the image's (200, 120)
    crop[r < 24] = 0.99
    crop[(r >= 24) & (r < 26)] = 0.97
    crop[(r >= 26) & (r < 30)] = 0.95
    box = Box(160, 80, 239, 159)
    sub = PartMask(Box(20, 20, 139, 59), tool)
    ref = affordance_points(Relation.SCOOP, sub, PartMask(box, bowl.copy()), _down_capture(depth))
    assert ref.target_radius == pytest.approx(0.056, abs=0.0015)  # the extent: ~59 px × 1.9 mm / 2
    wall = (r >= 30) & (r < 38) & (yy > 52)
    bowl[wall] = a["contain"]
    crop[wall] = 0.96
    got = affordance_points(Relation.SCOOP, sub, PartMask(box, bowl), _down_capture(depth))
    assert got.target_radius == pytest.approx(0.053, abs=0.0015)  # the rim's circle (26–30 px at 1.9 mm)
    assert np.hypot(got.effect_point[0] - ref.effect_point[0], got.effect_point[1] - ref.effect_point[1]) < 0.001
    # other relations keep the region's extent
    pour = affordance_points(Relation.POUR, sub, PartMask(box, bowl), _down_capture(depth))
    assert pour.target_radius > ref.target_radius + 0.005


def test_a_tool_mostly_labelled_support_is_still_grasped_at_its_handle():
    # paper-intra-11: a knife's grown crop took in a neighbour labelled support
    a, depth, tool, bowl = _tool_scene()
    tool[14:26, 60:90] = a["cut"]
    ref = affordance_points(Relation.CUT, PartMask(Box(20, 20, 139, 59), tool.copy()), bowl, _down_capture(depth))
    tool[27:40, 0:120] = a["support"]  # 1,560 px against the knife's 592
    got = affordance_points(Relation.CUT, PartMask(Box(20, 20, 139, 59), tool), bowl, _down_capture(depth))
    assert got.grasp_part == "grasp" and got.grasp_point == pytest.approx(ref.grasp_point, abs=1e-9)
    food = affordance_points(Relation.CONTAIN, bowl, PartMask(Box(20, 20, 139, 59), tool), _down_capture(depth))
    assert food.grasp_part == "body"  # the item of a contain may be a food


def test_the_parts_a_grasped_subjects_crop_must_show():
    # a tool: its working end (any tool-end label) and its handle; a container: its working
    # part; contain's subject is the container, not grasped: nothing
    assert needed_parts(Relation.CUT) == needed_parts(Relation.SCOOP) == (TOOL_ENDS, HANDLE_PARTS)
    assert needed_parts(Relation.POUR) == (FUNCTIONAL_PART[Relation.POUR],)
    assert needed_parts(Relation.CONTAIN) == ()
