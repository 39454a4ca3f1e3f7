"""meshgrasp.scene.layout: objects at rest on the support, none interpenetrating."""

from __future__ import annotations

import itertools

import fcl
import numpy as np
import pytest
import trimesh

from meshgrasp import load_object
from meshgrasp.scene.layout import (
    TABLE_EXTENTS,
    SceneObject,
    Support,
    arrange_scene,
    draw_objects,
    place_objects,
)
from meshgrasp.scene.placement import Placements


@pytest.fixture(scope="module")
def items(scene_objects):
    return list(scene_objects.values())


_MODELS: dict[int, fcl.BVHModel] = {}  # by id(mesh): the scene objects live all session


def _fcl_object(mesh: trimesh.Trimesh, tf: np.ndarray) -> fcl.CollisionObject:
    model = _MODELS.get(id(mesh))
    if model is None:
        model = fcl.BVHModel()
        model.beginModel(len(mesh.vertices), len(mesh.faces))
        model.addSubModel(np.asarray(mesh.vertices), np.asarray(mesh.faces, dtype=np.int32))
        model.endModel()
        _MODELS[id(mesh)] = model
    return fcl.CollisionObject(model, fcl.Transform(tf[:3, :3], tf[:3, 3]))


def _contains(mesh: trimesh.Trimesh, tf: np.ndarray, point: np.ndarray) -> bool:
    """Whether the mesh posed by ``tf`` holds the world ``point`` (ray parity in the
    mesh's own frame, where its ray structure is cached)."""
    local = (point - tf[:3, 3]) @ tf[:3, :3]
    return bool(mesh.contains(local[None]).any())


def _interpenetrate(a: trimesh.Trimesh, ta: np.ndarray, b: trimesh.Trimesh,
                    tb: np.ndarray) -> bool:
    """Surfaces touch (fcl directly), or one lies inside the other (ray parity)."""
    if fcl.collide(_fcl_object(a, ta), _fcl_object(b, tb), fcl.CollisionRequest()) > 0:
        return True
    va = ta[:3, :3] @ a.vertices[0] + ta[:3, 3]
    vb = tb[:3, :3] @ b.vertices[0] + tb[:3, 3]
    return _contains(a, ta, vb) or _contains(b, tb, va)


def test_no_two_objects_of_a_scene_interpenetrate(items):
    # a crowded 30 x 30 cm table: many draws collide and are drawn again
    support = Support.box((0.3, 0.3, 0.6))
    pairs = 0
    for seed in range(3):
        scene = arrange_scene(items, 6, support=support, rng=seed)
        assert len(scene) >= 4
        for (i, ti), (j, tj) in itertools.combinations(
                zip(scene.objects, scene.transforms, strict=True), 2):
            assert not _interpenetrate(items[i].obj.mesh, ti, items[j].obj.mesh, tj)
            pairs += 1
    assert pairs > 15
    # the check itself sees an overlap: two objects of the scene moved onto one spot
    (i, ti), (j, tj) = list(zip(scene.objects, scene.transforms, strict=True))[:2]
    tj = tj.copy()
    tj[:2, 3] = ti[:2, 3]
    assert _interpenetrate(items[i].obj.mesh, ti, items[j].obj.mesh, tj)


def test_objects_rest_on_the_table_top_with_their_centre_of_mass_over_it(items):
    scene = arrange_scene(items, 8, rng=1)
    top = TABLE_EXTENTS[2] / 2
    for i, tf in zip(scene.objects, scene.transforms, strict=True):
        obj = items[i].obj
        v = trimesh.transform_points(obj.mesh.vertices, tf)
        com = trimesh.transform_points(obj.center_of_mass[None], tf)[0]
        assert v[:, 2].min() == pytest.approx(top, abs=1e-9)
        assert np.all(np.abs(com[:2]) < np.asarray(TABLE_EXTENTS[:2]) / 2)
        assert np.all(np.abs(v[:, :2]) <= np.asarray(TABLE_EXTENTS[:2]) / 2 + 1e-9)


def test_the_same_seed_gives_the_same_scene(items):
    a, b = arrange_scene(items, 5, rng=11), arrange_scene(items, 5, rng=11)
    c = arrange_scene(items, 5, rng=12)
    assert a.keys == b.keys and np.array_equal(a.transforms, b.transforms)
    assert not (a.keys == c.keys and np.allclose(a.transforms, c.transforms))


def test_an_object_without_placements_is_never_drawn_and_a_crowded_table_leaves_objects_out(
        items):
    rolls = SceneObject("rolls", items[0].obj, Placements(np.zeros((0, 4, 4)), np.zeros(0),
                                                        np.zeros(0)))
    scene = arrange_scene([rolls, *items], 10, rng=0)
    assert "rolls" not in scene.keys
    small = Support.box((0.25, 0.25, 0.1))
    crowded = arrange_scene(items, 12, support=small, rng=0, max_tries=5)
    assert crowded.skipped > 0
    assert len(crowded) + crowded.skipped == 12


def test_an_object_larger_than_the_table_is_left_out():
    plank = SceneObject.prepare("plank", load_object(
        trimesh.creation.box(extents=(0.5, 0.05, 0.02))))
    scene = place_objects([plank], support=Support.box((0.3, 0.3, 0.1)), rng=0)
    assert len(scene) == 0 and scene.skipped == 1


def test_a_plane_support_puts_objects_on_z_zero(items):
    scene = arrange_scene(items, 3, support=Support.plane((0.5, 0.5)), rng=2)
    lows = [trimesh.transform_points(items[i].obj.mesh.vertices, tf)[:, 2].min()
            for i, tf in zip(scene.objects, scene.transforms, strict=True)]
    assert lows == pytest.approx([0.0] * len(scene), abs=1e-9)
    assert Support.plane().mesh().bounds[1, 2] == pytest.approx(0.0)


def test_draws_are_without_replacement_while_the_set_has_enough():
    rng = np.random.default_rng(0)
    assert len(set(draw_objects(5, 5, rng))) == 5
    assert len(draw_objects(2, 5, rng)) == 5


@pytest.mark.parametrize(("build", "match"), [
    (lambda: Support("shelf"), "support kind"),
    (lambda: Support.box((1.0, 0.0, 0.5)), "extents"),
    (lambda: Support.plane((1.0,)), "size"),
])
def test_bad_supports_are_refused_by_name(build, match):
    with pytest.raises(ValueError, match=match):
        build()


def test_a_set_where_nothing_rests_is_refused(items):
    rolls = SceneObject("rolls", items[0].obj, Placements(np.zeros((0, 4, 4)), np.zeros(0),
                                                        np.zeros(0)))
    with pytest.raises(ValueError, match="stable placement"):
        arrange_scene([rolls], 2, rng=0)
    assert place_objects([rolls], rng=0).skipped == 1
