"""Grasp files: ACRONYM's HDF5 layout, round trips, atomic writes."""

from __future__ import annotations

import os
import pathlib
import stat
import types

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from meshgrasp.formats import graspfile
from meshgrasp.formats.graspfile import read_grasp_file, write_grasp_file
from meshgrasp.grasps import ContactSets, Grasps


def _obj(source="/data/mug.obj"):
    # Only the attributes write_grasp_file reads: a stand-in for a GraspObject.
    return types.SimpleNamespace(source=source, scale=0.015, center_of_mass=np.array([0.1, 0, 0]),
                                 characteristic_length=0.05, name="mug", watertight=True)


class _Gripper:
    max_width = 0.08
    tcp_offset = 0.1

    def to_dict(self):
        return {"max_width": 0.08, "finger_length": 0.05, "tcp_offset": 0.1}


def _grasps(n, seed=0):
    rng = np.random.default_rng(seed)
    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, :3, 3] = rng.normal(size=(n, 3))
    return Grasps(poses=poses, widths=rng.uniform(0, 0.08, n), contacts=rng.normal(size=(n, 2, 3)),
                  normals=rng.normal(size=(n, 2, 3)), force_closure=rng.uniform(size=n) > 0.5,
                  epsilon=rng.uniform(size=n), tcp_offsets=np.full(n, 0.1))


def test_jaw_grasps_round_trip_exactly(tmp_path):
    g = _grasps(7)
    path = write_grasp_file(tmp_path / "a.h5", g, obj=_obj(), gripper=_Gripper(),
                            params={"friction": 0.4, "seed": 3})
    back = read_grasp_file(path)
    assert back.grasps == g
    assert back.object_info["file"] == "/data/mug.obj"
    assert back.object_info["scale"] == 0.015
    np.testing.assert_array_equal(back.object_info["center_of_mass"], [0.1, 0, 0])
    assert back.object_info["friction"] == 0.4
    assert back.gripper == {"type": "_Gripper", "max_width": 0.08, "tcp_offset": 0.1,
                            "geometry": {"max_width": 0.08, "finger_length": 0.05,
                                         "tcp_offset": 0.1}}
    assert back.params["seed"] == 3 and back.params["meshgrasp_version"]


def test_file_has_acronyms_layout_for_plain_h5py_readers(tmp_path):
    g = _grasps(5)
    path = write_grasp_file(tmp_path / "a.h5", g, obj=_obj(), gripper=_Gripper(),
                            params={"friction": 0.5})
    with h5py.File(path, "r") as f:
        # The reads ACRONYM's load_grasps / load_mesh do.
        assert f["grasps/transforms"].shape == (5, 4, 4)
        assert f["object/file"][()].decode() == "/data/mug.obj"
        assert f["object/scale"][()] == 0.015
        np.testing.assert_array_equal(f["object/com"][()], [0.1, 0, 0])
        assert f["object/friction"][()] == 0.5
        np.testing.assert_array_equal(f["grasps/qualities/epsilon"][()], g.epsilon)
        assert f["grasps/qualities/force_closure"].dtype == bool
        assert f["grasps/contacts"].shape == (5, 2, 3)
        assert f["grasps/widths"].shape == (5,)
        assert f["gripper/type"][()].decode() == "_Gripper"
        assert f["gripper/max_width"][()] == 0.08


def test_contact_sets_round_trip_without_transforms(tmp_path):
    rng = np.random.default_rng(1)
    sets = ContactSets(contacts=rng.normal(size=(4, 3, 3)), normals=rng.normal(size=(4, 3, 3)),
                       force_closure=np.array([True, False, True, True]),
                       epsilon=rng.uniform(size=4))
    path = write_grasp_file(tmp_path / "c.h5", sets, obj=_obj(None), gripper=None)
    back = read_grasp_file(path)
    assert isinstance(back.grasps, ContactSets) and back.grasps == sets
    assert back.gripper["type"] == "none" and back.object_info["file"] == ""
    with h5py.File(path, "r") as f:
        assert "transforms" not in f["grasps"]


def test_empty_grasps_round_trip(tmp_path):
    back = read_grasp_file(write_grasp_file(tmp_path / "e.h5", Grasps.empty(), obj=_obj()))
    assert len(back.grasps) == 0 and back.grasps.poses.shape == (0, 4, 4)


def test_same_inputs_give_byte_identical_files(tmp_path):
    a = write_grasp_file(tmp_path / "a.h5", _grasps(3), obj=_obj(), params={"seed": 1})
    b = write_grasp_file(tmp_path / "b.h5", _grasps(3), obj=_obj(), params={"seed": 1})
    assert a.read_bytes() == b.read_bytes()


def test_failed_write_leaves_old_file_whole_and_no_temporary(tmp_path, monkeypatch):
    path = write_grasp_file(tmp_path / "a.h5", _grasps(3), obj=_obj())
    before = path.read_bytes()

    def broken(f, *args):
        f.create_group("grasps")
        raise RuntimeError("disk full")

    monkeypatch.setattr(graspfile, "_write", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        write_grasp_file(path, _grasps(9), obj=_obj())
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.h5"]


def test_bad_inputs_raise_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="grasps must be"):
        write_grasp_file(tmp_path / "x.h5", {"poses": []}, obj=_obj())
    with pytest.raises(TypeError, match="not JSON-able"):
        write_grasp_file(tmp_path / "x.h5", _grasps(1), obj=_obj(), params={"f": object()})
    assert not list(tmp_path.iterdir())
    with pytest.raises(FileNotFoundError):
        read_grasp_file(tmp_path / "missing.h5")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(ValueError, match="not a meshgrasp grasp file"):
        read_grasp_file(tmp_path / "other.h5")


@pytest.mark.slow  # 15 HDF5 files; the examples above round-trip each kind in the quick run
@settings(max_examples=15, deadline=None)
@given(n=st.integers(0, 12), k=st.integers(2, 5), seed=st.integers(0, 2**32 - 1),
       jaw=st.booleans())
def test_any_grasps_round_trip_bit_for_bit(tmp_path_factory, n, k, seed, jaw):
    rng = np.random.default_rng(seed)
    if jaw:
        g = _grasps(n, seed)
    else:
        g = ContactSets(contacts=rng.normal(size=(n, k, 3)) * 1e3,
                        normals=rng.normal(size=(n, k, 3)),
                        force_closure=rng.uniform(size=n) > 0.5,
                        epsilon=rng.uniform(size=n) * 1e-12)
    path = tmp_path_factory.mktemp("h") / "g.h5"
    assert read_grasp_file(write_grasp_file(path, g, obj=_obj())).grasps == g


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o077])
def test_written_file_has_the_mode_of_a_new_file_under_the_umask(tmp_path, umask):
    # mkstemp's 0600 would survive the rename; a new file gets 0o666 less the umask.
    old = os.umask(umask)
    try:
        path = write_grasp_file(tmp_path / "a.h5", _grasps(2), obj=_obj())
        with graspfile.atomic_path(tmp_path / "b.txt") as tmp:
            pathlib.Path(tmp).write_text("x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask
    assert stat.S_IMODE((tmp_path / "b.txt").stat().st_mode) == 0o666 & ~umask
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.h5", "b.txt"]  # no temporaries


def test_atomic_path_removes_its_temporary_when_the_block_fails(tmp_path):
    with pytest.raises(RuntimeError, match="boom"), graspfile.atomic_path(tmp_path / "x") as tmp:
        pathlib.Path(tmp).write_text("half")
        raise RuntimeError("boom")
    assert not list(tmp_path.iterdir())


def test_an_acronym_file_is_refused_naming_what_it_lacks_and_where_its_poses_are_scored(
        tmp_path):
    path = tmp_path / "acronym.h5"  # ACRONYM's layout: poses and FleX labels, no scores
    with h5py.File(path, "w") as f:
        f["grasps/transforms"] = np.tile(np.eye(4), (2, 1, 1))
        f["grasps/qualities/flex/object_in_gripper"] = np.ones(2)
    for reader in (read_grasp_file, graspfile.read_qualities):
        with pytest.raises(ValueError) as info:
            reader(path)
        message = str(info.value)
        assert "no grasps/qualities/epsilon" in message
        assert "meshgrasp evaluate --poses" in message
