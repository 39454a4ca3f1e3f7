"""A mesh file whose name does not say its format (trimesh picks the reader by the suffix
alone): load_object's error names the format its bytes are and the name to give it."""

from __future__ import annotations

import pytest
import trimesh

from meshgrasp.mesh.objects import load_object


@pytest.mark.parametrize("written, named, said", [
    ("stl", "part.obj", "its bytes are a binary STL file: name it part.stl"),
    ("ply", "part.stl", "its bytes are a PLY file: name it part.ply"),
    ("glb", "part.obj", "its bytes are a GLB (binary glTF) file: name it part.glb"),
    ("obj", "part", "its bytes are an OBJ file: name it part.obj"),
    ("obj", "part.ply", "its bytes are an OBJ file: name it part.obj"),
])
def test_a_file_named_for_another_format_is_told_its_format(tmp_path, written, named, said):
    box = trimesh.creation.box(extents=(0.04, 0.03, 0.05))
    path = tmp_path / named
    data = box.export(file_type=written)
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    with pytest.raises(ValueError, match="could not read") as info:
        load_object(path)
    assert str(info.value).endswith(said)


def test_a_file_that_is_no_mesh_at_all_gets_no_format_guess(tmp_path):
    path = tmp_path / "notes.obj"
    path.write_text("hello\nthis is not a mesh\n")
    with pytest.raises(ValueError) as info:
        load_object(path)
    assert str(info.value).endswith("no OBJ vertices or faces in it")
