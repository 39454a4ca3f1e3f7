"""meshgrasp.dataset.example_dataset: the tiny box dataset the docstring examples use."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import trimesh

from meshgrasp.dataset import example_dataset, list_grasp_files, resolve_mesh
from meshgrasp.formats.graspfile import read_grasp_file


def test_example_dataset_holds_each_box_with_count_grasps(tmp_path):
    data = example_dataset(tmp_path / "data", count=3,
                           boxes={"a": (0.05, 0.04, 0.1), "b": (0.04, 0.04, 0.04)})
    assert data == tmp_path / "data"
    files = dict(list_grasp_files(data))
    assert sorted(files) == ["a", "b"]
    for key, extents in (("a", [0.05, 0.04, 0.1]), ("b", [0.04, 0.04, 0.04])):
        gf = read_grasp_file(files[key])
        assert len(gf.grasps) == 3
        mesh = trimesh.load(data / "meshes" / f"{key}.obj", force="mesh")
        np.testing.assert_allclose(mesh.extents, extents)
        assert gf.object_info["file"] == f"{key}.obj"
    manifest = json.loads((data / "manifest.json").read_text())
    assert manifest["params"]["grasps_per_object"] == 3


def test_example_dataset_is_self_contained_when_moved(tmp_path):
    """The meshes lie inside the folder: a moved copy's grasp files still find them."""
    example_dataset(tmp_path / "data", count=2)
    moved = shutil.move(tmp_path / "data", tmp_path / "elsewhere")
    (key, path), = list_grasp_files(moved)
    stored = read_grasp_file(path).object_info["file"]
    assert resolve_mesh(stored, path) == tmp_path / "elsewhere" / "meshes" / "box.obj"


def test_example_dataset_follows_its_seed(tmp_path):
    def poses(name, seed):
        (_, path), = list_grasp_files(example_dataset(tmp_path / name, count=4, seed=seed))
        return read_grasp_file(path).grasps.poses

    same, again, other = poses("a", 0), poses("b", 0), poses("c", 1)
    np.testing.assert_array_equal(same, again)
    assert not np.array_equal(same, other)


def test_example_dataset_passes_generate_options_on(tmp_path):
    data = example_dataset(tmp_path / "data", count=2, sampler="contacts", contacts=3)
    manifest = json.loads((data / "manifest.json").read_text())
    assert (manifest["params"]["sampler"], manifest["params"]["contacts"]) == ("contacts", 3)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"count": 0}, "count"),
    ({"boxes": {}}, "boxes: expected a non-empty mapping"),
    ({"boxes": {"a/b": (0.1, 0.1, 0.1)}}, "boxes: key 'a/b' is not a file name"),
    ({"boxes": {"box": (0.1, 0.1)}}, "boxes: 'box': extents must be three positive"),
    ({"boxes": {"box": (0.1, -0.1, 0.1)}}, "boxes: 'box': extents must be three positive"),
    ({"boxes": {"box": (0.1, float("nan"), 0.1)}}, "extents must be three positive"),
])
def test_example_dataset_refuses_bad_arguments_by_name(tmp_path, kwargs, message):
    with pytest.raises(ValueError, match=message):
        example_dataset(tmp_path / "data", **kwargs)
    assert not (tmp_path / "data").exists()


def test_example_dataset_takes_the_count_under_one_name(tmp_path):
    with pytest.raises(TypeError, match="count, not grasps_per_object"):
        example_dataset(tmp_path / "data", grasps_per_object=3)
