"""meshgrasp.scene.settling: placed objects stay at rest in MuJoCo (the physics extra)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from meshgrasp import load_object
from meshgrasp.scene.layout import SceneObject, arrange_scene
from meshgrasp.scene.placement import Placements, stable_placements
from meshgrasp.scene.settling import MAX_SETTLE_SHIFT, MAX_SETTLE_TURN, settle

pytestmark = pytest.mark.slow  # MuJoCo


def test_every_placement_of_the_bundled_and_pybullet_like_objects_stays_at_rest(
        bundled_objects, blobs):
    checked = 0
    for name, obj in {**bundled_objects, **blobs}.items():
        transforms = stable_placements(obj).transforms
        for tf in transforms:
            shift, turn = settle([obj], tf[None])
            assert shift[0] < MAX_SETTLE_SHIFT, (name, shift)
            assert turn[0] < MAX_SETTLE_TURN, (name, turn)
            checked += 1
    assert checked > 20


def test_a_box_let_go_on_one_edge_falls_over():
    # the control: the check sees motion (a 4 x 6 x 10 cm box turned 30 degrees about
    # x, resting on one edge with its centre of mass beside it)
    box = load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))
    tilted = trimesh.transformations.rotation_matrix(np.radians(30.0), [1, 0, 0])
    tilted[2, 3] = -trimesh.transform_points(box.mesh.vertices, tilted)[:, 2].min()
    shift, turn = settle([box], tilted[None])
    assert shift[0] > MAX_SETTLE_SHIFT and turn[0] > 10.0


def test_a_whole_scene_settles_on_the_table(bundled_objects, blobs):
    items = [SceneObject.prepare(k, o) for k, o in {**bundled_objects, **blobs}.items()]
    scene = arrange_scene(items, 6, rng=3)
    objects = [items[i].obj for i in scene.objects]
    shifts, turns = settle(objects, scene.transforms, support_top=scene.support.top)
    assert np.all(shifts < MAX_SETTLE_SHIFT) and np.all(turns < MAX_SETTLE_TURN)


def test_bad_arguments_are_refused_by_name():
    box = load_object(trimesh.creation.box(extents=(0.05, 0.05, 0.05)))
    with pytest.raises(ValueError, match="transforms"):
        settle([box], np.eye(4)[None].repeat(2, axis=0))
    with pytest.raises(ValueError, match="duration"):
        settle([box], np.eye(4)[None], duration=0.0)


def test_prepare_with_settle_keeps_only_what_stays(monkeypatch, scene_objects):
    mug = scene_objects["mug"]
    checked = SceneObject.prepare("mug", mug.obj, settle=True)
    assert np.array_equal(checked.placements.transforms, mug.placements.transforms)
    # a pose that falls is dropped: the box let go on one edge among its placements
    box = load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))
    tilted = trimesh.transformations.rotation_matrix(np.radians(30.0), [1, 0, 0])
    tilted[2, 3] = -trimesh.transform_points(box.mesh.vertices, tilted)[:, 2].min()
    import meshgrasp.scene.layout as layout

    real = layout.stable_placements

    def with_a_bad_pose(obj, **kwargs):
        p = real(obj, **kwargs)
        return Placements(np.concatenate([p.transforms, tilted[None]]),
                          np.append(p.probabilities, 0.01), np.append(p.tipping_angles, 5.0))

    monkeypatch.setattr(layout, "stable_placements", with_a_bad_pose)
    kept = SceneObject.prepare("box", box, settle=True)
    assert len(kept.placements) == 6
    assert np.array_equal(kept.placements.transforms, real(box).transforms)
