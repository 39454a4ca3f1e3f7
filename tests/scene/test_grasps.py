"""meshgrasp.scene.grasps: a kept grasp's open gripper touches neither the table nor
another object, checked with python-fcl directly (not through meshgrasp's collision)."""

from __future__ import annotations

import fcl
import numpy as np
import pytest
import trimesh

from meshgrasp import ParallelJawGripper, load_object, sample_antipodal_grasps
from meshgrasp.formats.graspfile import write_grasp_file
from meshgrasp.scene.grasps import REASONS, ObjectGrasps, filter_scene_grasps
from meshgrasp.scene.layout import SceneObject, Support, arrange_scene

GRIPPER = ParallelJawGripper()


@pytest.fixture(scope="module")
def setup(scene_objects):
    keys = ["mug", "box", "l_bracket", "t_shape", "cylinder", "blob0"]
    items = [scene_objects[k] for k in keys]
    grasps = [ObjectGrasps.sample(it.obj, GRIPPER, 30, rng=i) for i, it in enumerate(items)]
    scene = arrange_scene(items, 6, support=Support.box((0.4, 0.4, 0.6)), rng=5)
    return items, grasps, scene


def _box_objects(pose: np.ndarray) -> list[fcl.CollisionObject]:
    extents, transforms = GRIPPER.boxes()
    return [fcl.CollisionObject(fcl.Box(*e), fcl.Transform((pose @ t)[:3, :3],
                                                          (pose @ t)[:3, 3]))
            for e, t in zip(extents, transforms, strict=True)]


def _mesh_object(mesh: trimesh.Trimesh, tf: np.ndarray) -> fcl.CollisionObject:
    model = fcl.BVHModel()
    model.beginModel(len(mesh.vertices), len(mesh.faces))
    model.addSubModel(np.asarray(mesh.vertices), np.asarray(mesh.faces, dtype=np.int32))
    model.endModel()
    return fcl.CollisionObject(model, fcl.Transform(tf[:3, :3], tf[:3, 3]))


def _hits(boxes: list[fcl.CollisionObject], other: fcl.CollisionObject) -> bool:
    request = fcl.CollisionRequest()
    return any(fcl.collide(b, other, request) > 0 for b in boxes)


def _inside(pose: np.ndarray, mesh: trimesh.Trimesh, tf: np.ndarray) -> bool:
    """A finger or palm centre inside the posed object (fcl's BVH sees only surfaces)."""
    _, transforms = GRIPPER.boxes()
    centres = np.array([(pose @ t)[:3, 3] for t in transforms])
    local = (centres - tf[:3, 3]) @ tf[:3, :3]
    return bool(mesh.contains(local).any())


def _world(items, grasps, scene):
    """Every grasp of every placed object in the world frame, with its scene object."""
    out = []
    for i, (index, tf) in enumerate(zip(scene.objects, scene.transforms, strict=True)):
        out += [(i, p) for p in tf @ grasps[index].poses]
    return out


def test_kept_grasps_touch_nothing_and_every_removal_is_a_real_collision(setup):
    items, grasps, scene = setup
    kept = filter_scene_grasps(scene, items, grasps, GRIPPER)
    table = fcl.CollisionObject(fcl.Box(0.4, 0.4, 0.6), fcl.Transform())
    others = [_mesh_object(items[index].obj.mesh, tf)
              for index, tf in zip(scene.objects, scene.transforms, strict=True)]
    # recount the removals from scratch, in the library's order of reasons
    support_hits = np.zeros(len(scene), dtype=int)
    object_hits = np.zeros(len(scene), dtype=int)
    free = []
    for i, pose in _world(items, grasps, scene):
        boxes = _box_objects(pose)
        if _hits(boxes, table):
            support_hits[i] += 1
        elif any(_hits(boxes, others[j]) or _inside(pose, items[scene.objects[j]].obj.mesh,
                                                      scene.transforms[j])
                 for j in range(len(scene)) if j != i):
            object_hits[i] += 1
        else:
            free.append(pose)
    assert kept.removed["support"].tolist() == support_hits.tolist()
    assert kept.removed["objects"].tolist() == object_hits.tolist()
    assert support_hits.sum() > 0 and object_hits.sum() > 0  # both checks were put to use
    assert len(kept) == len(free)
    assert np.allclose(np.array(free).reshape(-1, 4, 4), kept.poses)


def test_kept_and_removed_add_up_and_are_grouped_by_object(setup):
    items, grasps, scene = setup
    kept = filter_scene_grasps(scene, items, grasps, GRIPPER)
    total = sum(len(grasps[i]) for i in scene.objects)
    assert len(kept) + sum(int(kept.removed[r].sum()) for r in REASONS) == total
    assert np.all(np.diff(kept.object_index) >= 0)
    assert kept.ends[-1] == len(kept)
    # contacts moved with their object
    for g in range(0, len(kept), 7):
        i = kept.object_index[g]
        source = grasps[scene.objects[i]]
        tf = scene.transforms[i]
        expected = source.contacts[kept.source_index[g]] @ tf[:3, :3].T + tf[:3, 3]
        assert kept.contacts[g] == pytest.approx(expected)


def test_an_approach_limit_keeps_only_grasps_from_above(setup):
    items, grasps, scene = setup
    kept = filter_scene_grasps(scene, items, grasps, GRIPPER, max_approach_angle=45.0)
    angles = np.degrees(np.arccos(np.clip(-kept.poses[:, 2, 2], -1, 1)))
    assert len(kept) > 0 and np.all(angles <= 45.0 + 1e-9)
    assert kept.removed["approach"].sum() > 0
    with pytest.raises(ValueError, match="max_approach_angle"):
        filter_scene_grasps(scene, items, grasps, GRIPPER, max_approach_angle=200.0)


def test_grasps_from_our_grasp_file_and_from_acronym_poses(tmp_path, bundled_objects):
    box = bundled_objects["box"]
    sampled = sample_antipodal_grasps(box, GRIPPER, 20, friction=0.5, rng=0)
    ours = tmp_path / "box.h5"
    write_grasp_file(ours, sampled, obj=box, gripper=GRIPPER)
    read = ObjectGrasps.from_file(ours, box, GRIPPER)
    assert np.array_equal(read.poses, sampled.poses)
    assert np.array_equal(read.contacts, sampled.contacts)
    assert read.source == "analytic:force_closure"
    # ACRONYM's layout: transforms and a FleX label, no contacts
    import h5py

    acronym = tmp_path / "acronym.h5"
    with h5py.File(acronym, "w") as f:
        f["grasps/transforms"] = sampled.poses
        f["grasps/qualities/flex/object_in_gripper"] = np.ones(len(sampled), dtype=np.int64)
        f["object/file"] = "box.obj"
        f["object/scale"] = 1.0
    closed = ObjectGrasps.from_file(acronym, box, GRIPPER)
    assert len(closed) == len(sampled)
    # the jaws closed from each pose meet the box where the sampler's contacts were
    assert np.abs(closed.contacts - sampled.contacts).max() < 1e-3
    assert closed.success.all() and np.isnan(closed.epsilon).all()
    assert closed.source == "file:grasps/qualities/flex/object_in_gripper"


def test_one_entry_of_grasps_per_object_is_required(setup):
    items, grasps, scene = setup
    with pytest.raises(ValueError, match="one entry per object"):
        filter_scene_grasps(scene, items, grasps[:2], GRIPPER)


def test_an_empty_scene_keeps_no_grasps():
    obj = load_object(trimesh.creation.box(extents=(0.5, 0.05, 0.02)))
    item = SceneObject.prepare("plank", obj)
    from meshgrasp.scene.layout import place_objects

    scene = place_objects([item], support=Support.box((0.3, 0.3, 0.1)), rng=0)
    kept = filter_scene_grasps(scene, [item], [ObjectGrasps.empty()], GRIPPER)
    assert len(kept) == 0 and kept.poses.shape == (0, 4, 4) and kept.ends.shape == (0,)
