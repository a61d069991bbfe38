"""Hand-checked properties of the mesh primitives."""

from __future__ import annotations

import numpy as np
import pytest

from mrg_pipeline.scene.library import mesh as M


def test_cylinder_counts_closed_and_volume():
    seg = 64
    m = M.cylinder(0.05, 0.1, seg)
    # two poles + two rings of `seg` vertices; fans (2·seg) + side quads (2·seg)
    assert m[0].shape == (2 + 2 * seg, 3) and m[0].dtype == np.float32
    assert m[1].shape == (4 * seg, 3) and m[1].dtype == np.uint32
    assert M.is_closed(m)
    # exact for the inscribed polygon: (n/2) r² sin(2π/n) · h, and close to π r² h
    poly = seg / 2 * 0.05 ** 2 * np.sin(2 * np.pi / seg) * 0.1
    assert M.signed_volume(m) == pytest.approx(poly, rel=1e-5)
    assert M.signed_volume(m) == pytest.approx(np.pi * 0.05 ** 2 * 0.1, rel=2e-3)


def test_box_volume_area_and_outward_normals():
    m = M.box((1.0, 2.0, 3.0), (1.0, 1.0, 1.0))
    assert M.is_closed(m) and len(m[0]) == 8 and len(m[1]) == 12
    assert M.signed_volume(m) == pytest.approx(6.0)
    assert M.surface_area(m) == pytest.approx(2 * (2 + 3 + 6))
    centre = m[0].mean(axis=0)
    faces = m[0][m[1]].mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", M.face_normals(m), faces - centre) > 0)


def test_open_lathe_is_not_closed_and_reflection_keeps_orientation():
    cup = M.lathe([(0, 0), (0.03, 0), (0.03, 0.08)], 32)  # no top: open
    assert not M.is_closed(cup)
    m = M.transform(M.cylinder(0.02, 0.05), scale=(-1, 1, 1))
    assert M.is_closed(m) and M.signed_volume(m) > 0


def test_ellipsoid_and_superellipsoid_volumes():
    e = M.ellipsoid((0.03, 0.02, 0.01), 32, 64)
    assert M.is_closed(e)
    assert M.signed_volume(e) == pytest.approx(4 / 3 * np.pi * 0.03 * 0.02 * 0.01, rel=0.01)
    cube = M.superellipsoid((1, 1, 1), 40.0, 32, 64)
    assert 7.5 < M.signed_volume(cube) < 8.0  # → the 2×2×2 cube


def test_rounded_bar_sweep_and_extrusion():
    bar = M.rounded_bar(0.1, 0.02, 0.012)
    assert M.is_closed(bar)
    lo, hi = bar[0].min(axis=0), bar[0].max(axis=0)
    assert np.allclose(hi - lo, (0.1, 0.02, 0.012), atol=1e-6)
    assert 0.8 * 0.1 * 0.02 * 0.012 < M.signed_volume(bar) < 0.1 * 0.02 * 0.012
    tri = M.extrude_convex([(0, 0), (1, 0), (0, 1)], 0.0, 2.0)
    assert M.is_closed(tri) and M.signed_volume(tri) == pytest.approx(1.0)
    with pytest.raises(ValueError):
        M.extrude_convex([(0, 0), (1, 0), (0.2, 0.2), (0, 1)], 0, 1)
    tube = M.sweep([(0, 0, 0), (0.05, 0, 0.01), (0.1, 0, 0)], M.superellipse(0.01, 0.01, 2.0, 12))
    assert M.is_closed(tube) and M.signed_volume(tube) > 0


def test_bend_preserves_closedness_and_roughly_volume():
    m = M.ellipsoid((0.06, 0.015, 0.015), 16, 32)
    b = M.bend(m, 0.1)
    assert M.is_closed(b)
    assert M.signed_volume(b) == pytest.approx(M.signed_volume(m), rel=0.05)


def test_normals():
    m = M.cylinder(0.05, 0.1, 32)
    n = M.vertex_normals(m)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-5)
    v, t, cn = M.crease_shading(m, 35.0)
    assert v.shape == cn.shape == (3 * len(m[1]), 3) and t.shape == m[1].shape
    # bottom cap corners keep the flat normal (crease); side corners are horizontal (smooth)
    bottom = np.isclose(v[:, 2], 0.0)
    tri_bottom = np.all(bottom[t], axis=1)
    assert np.allclose(cn[t[tri_bottom]].reshape(-1, 3), (0, 0, -1), atol=1e-6)
    side = ~tri_bottom & ~np.all(np.isclose(v[:, 2], 0.1)[t], axis=1)
    assert np.allclose(cn[t[side]].reshape(-1, 3)[:, 2], 0.0, atol=1e-6)


def test_edge_points_sample_every_edge_at_most_spacing_apart():
    # one triangle with edges 0.1, 0.1 and 0.1·√2 m; 0.03 m spacing gives 3, 3 and 4 points
    v = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]])
    pts = M.edge_points(v, np.array([[0, 1, 2]]), 0.03)
    assert len(pts) == 3 + 3 + 4
    on_x = np.sort(pts[(np.abs(pts[:, 1]) < 1e-12), 0])
    np.testing.assert_allclose(on_x, [0.025, 0.05, 0.075])  # strictly between the ends, evenly
    assert len(M.edge_points(v, np.array([[0, 1, 2]]), 0.2)) == 0  # edges shorter than the spacing
