"""The one mesh resolver and the one grasp-file lister (meshgrasp.dataset.resolve_mesh,
list_grasp_files), and that every command goes through them."""

from __future__ import annotations

import json
import pathlib
import shutil

import pytest

from meshgrasp import dataset
from meshgrasp.cli import main
from meshgrasp.dataset.folder import FORMAT

ASSETS = pathlib.Path(__file__).resolve().parents[2] / "assets"


def _touch(path: pathlib.Path) -> pathlib.Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.touch()
    return path


def _manifest(folder: pathlib.Path, objects=(), **fields) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "manifest.json").write_text(json.dumps(
        {"format": FORMAT, "objects": list(objects), **fields}))


# ------------------------------------------------------------------------ resolve_mesh
def test_resolve_mesh_takes_the_candidates_in_the_documented_order(tmp_path, monkeypatch):
    """mesh_root, the dataset's mesh roots, beside the file, the working directory, the
    stored name beside the file: each is taken while the ones before it are missing."""
    data = tmp_path / "data"
    _manifest(data, mesh_root=str(tmp_path / "stored_root"))
    grasp_file = data / "grasps" / "mug.h5"
    _touch(grasp_file)
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    order = [tmp_path / "given_root" / "m" / "mug.obj", tmp_path / "stored_root" / "m" / "mug.obj",
             data / "grasps" / "m" / "mug.obj", cwd / "m" / "mug.obj",
             data / "grasps" / "mug.obj"]
    for path in order:
        _touch(path)
    for expected in order:
        found = dataset.resolve_mesh("m/mug.obj", grasp_file, mesh_root=tmp_path / "given_root")
        assert found.resolve() == expected.resolve()
        expected.unlink()
    with pytest.raises(FileNotFoundError):
        dataset.resolve_mesh("m/mug.obj", grasp_file, mesh_root=tmp_path / "given_root")


def test_resolve_mesh_finds_the_dataset_of_a_file_in_a_nested_folder(tmp_path):
    meshes = tmp_path / "meshes"
    mesh = _touch(meshes / "mug.obj")
    data = tmp_path / "data"
    _manifest(data, mesh_root=str(meshes))
    assert dataset.resolve_mesh("mug.obj", data / "grasps" / "deep" / "mug.h5") == mesh


def test_resolve_mesh_takes_an_absolute_path_before_mesh_root(tmp_path):
    mesh = _touch(tmp_path / "a" / "mug.obj")
    _touch(tmp_path / "root" / "mug.obj")
    assert dataset.resolve_mesh(str(mesh), tmp_path / "x.h5", mesh_root=tmp_path / "root") \
        == mesh


def test_resolve_mesh_error_names_the_file_the_stored_path_and_what_was_tried(tmp_path):
    grasp_file = tmp_path / "grasps" / "mug.h5"
    with pytest.raises(FileNotFoundError) as info:
        dataset.resolve_mesh("m/mug.obj", grasp_file, mesh_root=tmp_path / "root")
    message = str(info.value)
    assert f"the object mesh of {grasp_file} (m/mug.obj) is not found" in message
    for tried in (tmp_path / "root" / "m" / "mug.obj", grasp_file.parent / "m" / "mug.obj",
                  pathlib.Path("m/mug.obj"), grasp_file.parent / "mug.obj"):
        assert str(tried) in message
    assert "--mesh-root DIR" in message


def test_resolve_mesh_refuses_a_file_that_stores_no_mesh(tmp_path):
    with pytest.raises(FileNotFoundError, match="is not stored in it"):
        dataset.resolve_mesh("", tmp_path / "g.h5")


# -------------------------------------------------------------------- list_grasp_files
def test_list_grasp_files_of_a_file_is_that_file_by_its_stem(tmp_path):
    path = _touch(tmp_path / "mug_grasps.h5")
    assert dataset.list_grasp_files(path) == [("mug_grasps", path)]


def test_list_grasp_files_of_a_dataset_is_its_finished_objects_sorted_by_key(tmp_path):
    data = tmp_path / "data"
    _manifest(data, objects=[{"key": "z/b", "output": "grasps/z__b.h5"},
                             {"key": "a", "output": "grasps/a.h5"},
                             {"key": "pending", "output": "grasps/pending.h5"}])
    _touch(data / "grasps" / "z__b.h5")
    _touch(data / "grasps" / "a.h5")
    _touch(data / "grasps" / "stray.h5")  # not in the manifest: not the dataset's
    assert dataset.list_grasp_files(data) == [("a", data / "grasps" / "a.h5"),
                                              ("z/b", data / "grasps" / "z__b.h5")]
    assert dataset.list_grasp_files(data) == sorted(dataset.grasp_files(data))


def test_list_grasp_files_of_a_plain_folder_keys_by_the_path_below_grasps(tmp_path):
    for name in ("grasps/b.h5", "grasps/a/c.HDF5", "grasps/.staging.h5", "grasps/n.txt",
                 "outside.h5"):
        _touch(tmp_path / name)
    assert dataset.list_grasp_files(tmp_path) == [
        ("a/c", tmp_path / "grasps" / "a" / "c.HDF5"), ("b", tmp_path / "grasps" / "b.h5")]
    assert dataset.list_grasp_files(tmp_path / "grasps" / "a") == [
        ("c", tmp_path / "grasps" / "a" / "c.HDF5")]


def test_list_grasp_files_refuses_a_missing_path_and_is_empty_for_an_empty_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="no dataset folder or grasp file at"):
        dataset.list_grasp_files(tmp_path / "nope")
    assert dataset.list_grasp_files(tmp_path) == []


# ------------------------------------------------------- every command uses the shared one
class _Spy:
    """Records its calls and raises: the command's error then carries its words."""

    def __init__(self) -> None:
        self.calls: list[tuple] = []

    def __call__(self, *args, **kwargs):
        self.calls.append(args)
        raise ValueError("the shared one was called")


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """A dataset of one box (5 grasps) whose meshes are beside it."""
    root = tmp_path_factory.mktemp("files")
    shutil.copy(ASSETS / "box.obj", root / "box.obj")
    dataset.generate(root / "box.obj", root / "data", grasps_per_object=5, seed=0,
                     executor="serial", progress=False)
    return root / "data"


@pytest.mark.parametrize("command, module", [
    (["evaluate", "--poses", "{file}"], "meshgrasp.dataset"),
    (["view", "{file}", "--save", "{out}"], "meshgrasp.dataset"),
    (["view", "{data}", "--object", "box", "--save", "{out}"], "meshgrasp.dataset"),
    (["view", "{data}", "--save", "{out}"], "meshgrasp.viz.datasets"),
    (["simulate", "{file}"], "meshgrasp.dataset.physics_labels"),
])
def test_every_command_resolves_meshes_with_resolve_mesh(command, module, data, tmp_path,
                                                        monkeypatch, capsys):
    import importlib

    spy = _Spy()
    monkeypatch.setattr(importlib.import_module(module), "resolve_mesh", spy)
    words = {"file": str(data / "grasps" / "box.h5"), "data": str(data),
             "out": str(tmp_path / "v.rrd")}
    main([w.format(**words) for w in command])
    assert spy.calls and spy.calls[0][0] == "box.obj"
    assert "the shared one was called" in capsys.readouterr().err


@pytest.mark.parametrize("command, module", [
    (["view", "{data}", "--object", "box", "--save", "{out}"], "meshgrasp.dataset"),
    (["view", "{data}", "--save", "{out}"], "meshgrasp.viz.datasets"),
    (["simulate", "{data}"], "meshgrasp.dataset.simulate"),
])
def test_every_command_lists_grasp_files_with_list_grasp_files(command, module, data,
                                                              tmp_path, monkeypatch, capsys):
    import importlib

    spy = _Spy()
    monkeypatch.setattr(importlib.import_module(module), "list_grasp_files", spy)
    words = {"data": str(data), "out": str(tmp_path / "v.rrd")}
    assert main([w.format(**words) for w in command]) == 2
    assert [str(c[0]) for c in spy.calls] == [str(data)]
    assert "the shared one was called" in capsys.readouterr().err


def test_the_manifest_versions_are_looked_up_once_per_process(monkeypatch):
    from importlib import metadata

    from meshgrasp.dataset import folder

    real = metadata.version
    looked_up: list[str] = []

    def counting(dist: str) -> str:
        looked_up.append(dist)
        return real(dist)

    monkeypatch.setattr(metadata, "version", counting)
    folder._installed_versions.cache_clear()
    try:
        first = folder._versions()
        first["numpy"] = "changed by a caller"
        second = folder._versions()
    finally:
        folder._installed_versions.cache_clear()
    assert second["numpy"] == real("numpy") and second["meshgrasp"]
    assert len(looked_up) == len(set(looked_up)) == 11  # each distribution once
