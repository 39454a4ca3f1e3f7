"""Type checks: the whole package is clean under mypy, and the statics under
``mypy --disallow-untyped-defs``."""

import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_mypy_disallow_untyped_defs_is_clean_on_the_statics():
    from mypy import api
    out, err, status = api.run(["--disallow-untyped-defs", "--no-incremental",
                                "--cache-dir", "/dev/null", str(ROOT / "meshgrasp" / "statics")])
    assert status == 0, out + err


@pytest.mark.slow
def test_mypy_is_clean_on_the_whole_package():
    from mypy import api
    out, err, status = api.run(["--no-incremental", "--cache-dir", "/dev/null",
                                str(ROOT / "meshgrasp")])
    assert status == 0, out + err


def test_no_stub_declares_an_all_without_its_names():
    """``__all__: list[str]`` in a stub is an ``__all__`` mypy reads as empty: under it
    ``from meshgrasp import *`` type-checked as importing nothing (``Name "load_object" is
    not defined``) while at runtime it imports every public name (audit A8). A stub
    without ``__all__`` star-exports its ``import NAME as NAME`` re-exports."""
    import ast

    for stub in sorted((ROOT / "meshgrasp").rglob("*.pyi")):
        for node in ast.parse(stub.read_text()).body:
            assert not (isinstance(node, ast.AnnAssign) and node.value is None
                        and ast.unparse(node.target) == "__all__"), stub


@pytest.mark.slow
def test_a_star_import_of_a_public_package_gives_mypy_its_names(tmp_path):
    from mypy import api
    script = tmp_path / "star.py"
    script.write_text("from meshgrasp import *\nfrom meshgrasp.gripper import *\n"
                      "obj = load_object('mug.obj')\ngrid = pad_grid(ParallelJawGripper())\n"
                      "reveal_type(obj)\n")
    out, err, status = api.run(["--no-incremental", "--cache-dir", "/dev/null",
                                "--follow-imports", "silent", str(script)])
    assert status == 0, out + err
    assert 'Revealed type is "meshgrasp.mesh.objects.GraspObject"' in out
