"""A command that needs an optional package which is not installed (an extra) says so in
one line naming the extra to install, with status 2 and no traceback."""

import sys

import pytest

import meshgrasp.commands.evaluate
from meshgrasp import cli
from meshgrasp.cli import main

pytestmark = pytest.mark.usefixtures("one_parser")  # one parser for every main() call


@pytest.mark.parametrize("argv, missing, extra", [
    (["generate", "{box}", "--out", "{tmp}/data", "--physics"], "mujoco", "physics"),
    (["simulate", "{tmp}"], "mujoco", "physics"),
    (["scene", "{box}", "--out", "{tmp}/scenes", "--settle", "--no-progress"], "mujoco",
     "physics"),
    (["generate", "{box}", "--out", "{tmp}/data", "--executor", "dask", "--no-progress"],
     "distributed", "dask"),
    (["scene", "{box}", "--out", "{tmp}/scenes", "--executor", "dask", "--no-progress"],
     "distributed", "dask"),
], ids=["generate-physics", "simulate", "scene-settle", "generate-dask", "scene-dask"])
def test_a_missing_extra_is_one_line_naming_it(argv, missing, extra, box_file, tmp_path,
                                               monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, missing, None)  # `import NAME` fails, as when absent
    argv = [a.format(box=box_file, tmp=tmp_path) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"meshgrasp {argv[0]}: error: ")
    assert f"pip install 'meshgrasp[{extra}]'" in err
    assert err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("argv, missing", [
    (["scene", "{box}", "--out", "{out}", "--settle", "--no-progress"], "mujoco"),
    (["generate", "{box}", "--out", "{out}", "--executor", "dask"], "distributed"),
    (["scene", "{box}", "--out", "{out}", "--executor", "dask", "--no-progress"],
     "distributed"),
], ids=["scene-settle", "generate-dask", "scene-dask"])
def test_a_missing_extra_is_found_before_any_output(argv, missing, box_file, tmp_path,
                                                    monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, missing, None)
    out = tmp_path / "out"
    assert main([a.format(box=box_file, out=out) for a in argv]) == 2
    assert not out.exists()


def test_a_missing_extra_is_said_in_the_command_line_words(box_file, tmp_path, monkeypatch,
                                                           capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)
    assert main(["generate", str(box_file), "--out", str(tmp_path), "--executor", "dask"]) == 2
    assert capsys.readouterr().err == ("meshgrasp generate: error: --executor dask needs Dask "
                                       "distributed: pip install 'meshgrasp[dask]'\n")


def test_another_import_error_keeps_its_traceback(one_parser, monkeypatch):
    # a broken install or a bug is not a missing extra: it is not turned into one line
    def broken(args):
        raise ImportError("cannot import name 'nothing' from 'meshgrasp'")

    monkeypatch.setattr(meshgrasp.commands.evaluate, "run", broken)
    monkeypatch.setattr(cli, "build_parser", one_parser)  # the real one, which sees it
    with pytest.raises(ImportError, match="cannot import name"):
        main(["evaluate"])
