"""generate as a script calls it wrongly (audit A8): a loaded object or a trimesh mesh in
place of its file failed with "TypeError: 'Trimesh' object is not iterable", naming no
parameter; a list holding one failed in os.fspath."""

import pytest
import trimesh

from meshgrasp import generate, load_object


@pytest.mark.parametrize("objects", [
    trimesh.creation.box(extents=(0.05, 0.04, 0.1)),
    [trimesh.creation.box(extents=(0.05, 0.04, 0.1))],
], ids=["trimesh", "list of trimesh"])
def test_a_mesh_instead_of_its_file_is_refused_by_name(tmp_path, objects):
    with pytest.raises(ValueError, match=r"objects must be mesh files, folders, globs or "
                                         r"manifests \(paths\), or a list of them, got Trimesh"):
        generate(objects, tmp_path / "out", executor="serial", progress=False)
    assert not (tmp_path / "out").exists()


def test_a_loaded_object_is_refused_by_name(tmp_path, box_file):
    with pytest.raises(ValueError, match="got GraspObject"):
        generate(load_object(box_file), tmp_path / "out", executor="serial", progress=False)
