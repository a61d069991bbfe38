"""The faceted bead shapes of sim.contents (measured, not the default: its module docstring):
geometry, inertia, and that one rests on a gently tilted surface where a sphere rolls away."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

sapien = pytest.importorskip("sapien")

from mrg_pipeline.sim.contents import (  # noqa: E402
    BEAD, bead_mesh, build_particle, geodesic, icosahedron, icosahedron_inertia, solid_inertia)
from mrg_pipeline.sim.world import PhysicsConfig  # noqa: E402


def test_icosahedron_geometry():
    v, f = icosahedron(0.003)
    assert v.shape == (12, 3) and f.shape == (20, 3)
    assert np.allclose(np.linalg.norm(v, axis=1), 0.003)
    a, b, c = (v[f[:, i]] for i in range(3))
    n = np.cross(b - a, c - a)
    assert np.all(np.einsum("ij,ij->i", n, a + b + c) > 0)  # outward
    centre = (a + b + c) / 3
    inradius = np.linalg.norm(centre, axis=1)
    assert np.allclose(inradius, 0.003 * 0.7947, rtol=1e-3)
    edge_mid = (a + b) / 2
    tip = np.degrees(np.arccos(np.einsum("ij,ij->i", centre, edge_mid)
                               / (inradius * np.linalg.norm(edge_mid, axis=1))))
    assert np.allclose(tip, 20.905, atol=0.01)  # tips over an edge only beyond this tilt


def test_icosahedron_inertia_is_the_solids():
    """Closed form φ²/10·m·a² against the integral over the 20 tetrahedra from the centre."""
    v, f = icosahedron(0.003)
    inertia = solid_inertia(v, f, BEAD.mass)
    assert np.allclose(inertia, np.eye(3) * icosahedron_inertia(BEAD.mass, 0.003), rtol=1e-9, atol=1e-18)


def test_geodesic_bead():
    v, f = geodesic(0.003, 1)
    assert v.shape == (42, 3) and f.shape == (80, 3)
    assert np.allclose(np.linalg.norm(v, axis=1), 0.003)
    a, b, c = (v[f[:, i]] for i in range(3))
    assert np.all(np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) > 0)
    inertia = solid_inertia(v, f, 1.0)
    assert np.allclose(inertia, inertia[0, 0] * np.eye(3), atol=1e-15)  # icosahedral symmetry
    assert 0.289 * 0.003**2 < inertia[0, 0] < 0.4 * 0.003**2  # between the icosahedron's and the sphere's
    assert bead_mesh(dataclasses.replace(BEAD, shape="geodesic"))[0].shape == (42, 3)


def _slide_on_tilted_plane(particle, tilt_deg: float) -> float:
    """How far (m) ``particle``, dropped on a plane tilted ``tilt_deg`` and settled 0.5 s,
    moves over the next 1 s (the scoop predicate's hold)."""
    phys = PhysicsConfig()
    sapien.physx.set_shape_config(contact_offset=phys.contact_offset, rest_offset=0.0)
    scene = sapien.Scene()
    scene.set_timestep(phys.timestep)
    mat = scene.create_physical_material(particle.friction, particle.friction, 0.0)
    b = scene.create_actor_builder()
    b.add_box_collision(half_size=[0.2, 0.2, 0.01], material=mat)
    th = math.radians(tilt_deg)
    tilt = sapien.Pose(q=[math.cos(th / 2), math.sin(th / 2), 0.0, 0.0])  # about x: downhill is -y
    b.build_static(name="plane").set_pose(tilt)
    bead = build_particle(scene, particle, "bead")
    up = tilt.to_transformation_matrix()[:3, 2]
    bead.set_pose(sapien.Pose(p=up * (0.01 + particle.half_size + 0.0005)))
    for _ in range(250):
        scene.step()
    p0 = np.array(bead.pose.p)
    for _ in range(500):
        scene.step()
    return float(np.linalg.norm(np.array(bead.pose.p) - p0))


@pytest.mark.parametrize("shape", ["icosahedron", "geodesic"])
def test_faceted_bead_rests_on_a_tilted_plane_where_a_sphere_rolls(shape):
    assert _slide_on_tilted_plane(dataclasses.replace(BEAD, shape=shape), 10.0) < 0.001
    assert _slide_on_tilted_plane(dataclasses.replace(BEAD, shape="sphere"), 10.0) > 0.01
