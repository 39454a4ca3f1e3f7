"""What load_object does for a clean mesh, and when: each expensive step once, the convex
hull and the fcl geometry only when first used, a fast path through repair that changes
nothing (behaviour, not timing: calls are counted with monkeypatched wrappers)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import meshgrasp.collision as collision
from meshgrasp.collision import ObjectCollision
from meshgrasp.grippers import ParallelJawGripper
from meshgrasp.objects import load_object


def _counting(monkeypatch, owner, name):
    """Replace ``owner.name`` by a wrapper that counts its calls; returns the counter."""
    calls = []
    original = getattr(owner, name)

    def wrapper(*args, **kwargs):
        calls.append(1)
        return original(*args, **kwargs)

    monkeypatch.setattr(owner, name, wrapper)
    return calls


def _torus():
    return trimesh.creation.torus(0.05, 0.02, major_sections=32, minor_sections=16)


def test_fcl_bvh_is_built_on_the_first_collision_query_only(monkeypatch):
    bvh = _counting(monkeypatch, collision, "_bvh")
    mesh = _torus()
    geometry = ObjectCollision(mesh, (), solid="contains")
    assert bvh == []
    body = ParallelJawGripper().body()
    far = np.eye(4)
    far[:3, 3] = (1.0, 0.0, 0.0)
    geometry.in_collision(body, np.stack([np.eye(4), far]))
    geometry.in_collision(body, np.eye(4))
    assert len(bvh) == 1


def test_pickled_collision_builds_its_bvh_on_first_use(monkeypatch):
    import pickle

    geometry = ObjectCollision(_torus(), (), solid="contains")
    bvh = _counting(monkeypatch, collision, "_bvh")
    again = pickle.loads(pickle.dumps(geometry))
    assert bvh == []
    assert again.in_collision(ParallelJawGripper().body(), np.eye(4)).tolist() == [True]
    assert len(bvh) == 1


@pytest.fixture
def clean_obj():
    return load_object(_torus())


def test_convex_hull_is_computed_when_parts_are_first_asked_for(monkeypatch):
    hull = _counting(monkeypatch, trimesh.convex, "convex_hull")
    obj = load_object(_torus())
    assert hull == []
    obj.collision.in_collision(ParallelJawGripper().body(), np.eye(4))
    assert hull == []  # a watertight mesh's collision check needs no hull
    parts = obj.parts
    assert len(hull) == 1 and len(parts) == 1
    assert obj.parts is parts and len(hull) == 1
    assert parts[0].volume == pytest.approx(obj.mesh.convex_hull.volume)


def test_open_mesh_collision_uses_the_hull_computed_once(monkeypatch):
    box = trimesh.creation.box((0.05, 0.05, 0.05))
    open_box = trimesh.Trimesh(box.vertices, box.faces[2:], process=False)
    hull = _counting(monkeypatch, trimesh.convex, "convex_hull")
    obj = load_object(open_box)
    assert not obj.watertight and obj.collision.solid == "parts"
    assert obj.collision.parts == obj.parts and len(obj.parts) == 1
    assert len(hull) == 1
