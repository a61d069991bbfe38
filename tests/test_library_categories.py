"""The category registry: every category builds deterministically within its split's ranges."""

from __future__ import annotations

import numpy as np
import pytest

from mrg_pipeline.errors import SpecError, UnknownNameError
from mrg_pipeline.scene.library import mesh as M
from mrg_pipeline.scene.library.categories import CATEGORIES, PAPER_TOOLS, categories_for_split, make_instance
from mrg_pipeline.scene.library.model import PART_AFFORDANCES, Interior
from mrg_pipeline.scene.library.params import C, F, FloatParam

CASES = [(n, s) for n, c in CATEGORIES.items() for s in c.splits]
CONTAINERS = ("cup", "mug", "bowl", "pot", "pan", "plate", "can", "teapot", "basket", "wok")


def test_registry_covers_the_brief():
    assert set(PAPER_TOOLS) <= set(CATEGORIES)
    foods = [n for n, c in CATEGORIES.items() if c.kind == "food" and not c.novel]
    novel_tools = [n for n, c in CATEGORIES.items() if c.kind == "tool" and c.novel]
    novel_foods = [n for n, c in CATEGORIES.items() if c.kind == "food" and c.novel]
    assert len(foods) >= 5 and len(novel_tools) >= 6 and len(novel_foods) >= 2
    assert all(not CATEGORIES[n].novel for n in PAPER_TOOLS)
    assert set(categories_for_split("inter")) == set(novel_tools + novel_foods)


@pytest.mark.parametrize("name,split", CASES)
def test_builds_valid_deterministic_in_range(name, split):
    cat = CATEGORIES[name]
    for seed in range(5):
        a = make_instance(name, split, np.random.default_rng(seed))
        b = make_instance(name, split, np.random.default_rng(seed))
        assert dict(a.params) == dict(b.params)
        for pa, pb in zip(a.parts, b.parts):
            assert np.array_equal(pa.vertices, pb.vertices) and np.array_equal(pa.triangles, pb.triangles)
        for k, v in a.params.items():
            assert cat.param(k).in_split(v, split), (k, v)
        assert a.category == name and a.split == split and a.kind == cat.kind
        assert all(p.affordance in PART_AFFORDANCES for p in a.parts)
        if a.kind == "food":
            assert {p.affordance for p in a.parts} == {"support"}
        lo, hi = a.bounds()
        assert abs(lo[2]) < 1e-6 and a.height == pytest.approx(hi[2], abs=1e-6)
        assert abs(lo[0] + hi[0]) < 1e-6 and abs(lo[1] + hi[1]) < 1e-6  # footprint centred
        assert 0.008 < a.height < 0.13 and a.footprint_radius < 0.18  # pans: 20 cm + handle
        assert 0.005 < a.physical.mass < 0.6
        assert len(a.collisions) >= 1
        cpts = np.concatenate([c.world_points() for c in a.collisions])
        assert cpts[:, 2].min() > -1e-4  # collisions rest on the plane, not below it
    assert make_instance(name, split, np.random.default_rng(0)).params != make_instance(
        name, split, np.random.default_rng(1)).params


@pytest.mark.parametrize("name", [n for n, c in CATEGORIES.items() if not c.novel])
def test_intra_ranges_differ_from_seen(name):
    cat = CATEGORIES[name]
    differs = [p.name for p in cat.params
               if (p.ranges["seen"] != p.ranges["intra"] if isinstance(p, FloatParam)
                   else not set(p.options["intra"]) <= set(p.options["seen"]))]
    assert len(differs) >= 2
    # a held-out size range does not overlap the seen one
    sized = [p for p in cat.params if isinstance(p, FloatParam) and p.name in ("diameter", "length", "head_length",
                                                                                "blade_length", "width")]
    for p in sized[:1]:
        (a, b), = p.ranges["seen"]
        assert all(hi < a or lo > b for lo, hi in p.ranges["intra"])


@pytest.mark.parametrize("name", CONTAINERS)
def test_containers_have_an_interior(name):
    split = CATEGORIES[name].splits[0]
    for seed in range(3):
        m = make_instance(name, split, np.random.default_rng(seed))
        it = m.interior
        assert isinstance(it, Interior) and it.volume > 0 and m.opening_radius > 0
        bottom = np.array([[it.center[0], it.center[1], it.z_bottom + 1e-3]])
        assert it.contains(bottom).all()
        assert not it.contains(bottom + [0, 0, it.z_top - it.z_bottom + 0.01]).any()
        assert not it.contains(np.array([[0.0, 0.0, -0.001]])).any()
        assert it.z_top <= m.height + 1e-6 and m.opening_radius <= m.footprint_radius


def test_container_labels():
    for name in ("cup", "mug", "bowl", "pot"):
        m = make_instance(name, "seen", np.random.default_rng(0))
        assert m.part("interior").affordance == "contain" and m.part("rim").affordance == "pour"
    assert make_instance("mug", "seen", np.random.default_rng(0)).part("handle").affordance == "grasp"
    assert make_instance("spoon", "seen", np.random.default_rng(0)).part("head").affordance == "scoop"
    assert make_instance("knife", "seen", np.random.default_rng(0)).part("blade").affordance == "cut"
    for n in ("cloth", "brush", "sponge"):
        m = make_instance(n, CATEGORIES[n].splits[0], np.random.default_rng(0))
        assert "wipe" in m.affordances


def test_interior_maths():
    cyl = Interior.cylinder(0.03, 0.005, 0.085)
    assert cyl.volume == pytest.approx(np.pi * 0.03 ** 2 * 0.08)
    fr = Interior.frustum(0.02, 0.04, 0.0, 0.1)
    assert fr.volume == pytest.approx(np.pi * 0.1 / 3 * (0.02 ** 2 + 0.02 * 0.04 + 0.04 ** 2))
    assert fr.contains(np.array([[0.035, 0, 0.09], [0.035, 0, 0.01]])).tolist() == [True, False]
    bx = Interior.box(0.05, 0.03, 0.01, 0.06, center=(0.1, 0))
    assert bx.volume == pytest.approx(0.1 * 0.06 * 0.05)
    assert bx.contains(np.array([[0.14, 0.02, 0.03], [0.0, 0.0, 0.03]])).tolist() == [True, False]


def test_cup_shell_is_watertight_and_mass_consistent():
    m = make_instance("cup", "seen", np.random.default_rng(3))
    from mrg_pipeline.scene.library.parts import shell
    s = shell([(0.03, 0.0), (0.035, 0.09)], 0.004, 0.006, 0.01)
    assert M.is_closed(s.solid) and M.signed_volume(s.solid) > 0
    assert m.physical.dynamic_friction <= m.physical.static_friction


def test_overrides_validated():
    m = make_instance("cup", "seen", np.random.default_rng(0), {"diameter": 0.07, "color": "green"})
    assert m.params["diameter"] == 0.07 and m.params["color"] == "green"
    with pytest.raises(SpecError) as e:
        make_instance("cup", "seen", np.random.default_rng(0), {"radius": 0.03})
    assert e.value.field == "cup.radius" and e.value.source == "library"
    with pytest.raises(SpecError) as e:
        make_instance("cup", "seen", np.random.default_rng(0), {"diameter": 0.5})
    assert e.value.field == "cup.diameter"
    with pytest.raises(SpecError):
        make_instance("cup", "seen", np.random.default_rng(0), {"color": "plaid"})
    with pytest.raises(SpecError):
        make_instance("cup", "seen", np.random.default_rng(0), {"diameter": "big"})
    with pytest.raises(UnknownNameError, match="known: .*cup"):
        make_instance("toaster", "seen", np.random.default_rng(0))
    with pytest.raises(SpecError) as e:
        make_instance("ladle", "seen", np.random.default_rng(0))
    assert e.value.field == "ladle.split"
    with pytest.raises(UnknownNameError):
        make_instance("cup", "test", np.random.default_rng(0))


def test_param_sampling_is_uniform_over_union():
    p = F("x", seen=[(0.0, 1.0), (3.0, 4.0)])
    rng = np.random.default_rng(0)
    xs = np.array([p.sample(rng, "seen") for _ in range(2000)])
    assert np.all((xs <= 1.0) | (xs >= 3.0))
    assert 0.45 < np.mean(xs < 2) < 0.55
    c = C("c", seen=("a", "b"))
    assert c.allowed("a") and not c.allowed("z") and not p.allowed(2.0) and p.allowed(3.5)
