"""Outputs on the command line: an output that cannot be written is refused in one line
before any work (tests run as root too, where a read-only mode does not stop writes: the
unwritable place used is a path below a regular file, which fails for everyone), missing
folders are created, and `view` prints a path a shell reads back and never replaces an
earlier recording it chose the name of."""

from __future__ import annotations

import os
import shlex
import stat

import pytest

from meshgrasp.cli import main

pytestmark = pytest.mark.usefixtures("one_parser")  # one parser for every main() call


@pytest.fixture(scope="module")
def grasp_file(box_file, tmp_path_factory):
    path = tmp_path_factory.mktemp("grasps") / "box.h5"
    assert main(["sample", str(box_file), "--count", "5", "--out", str(path)]) == 0
    return path


@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "a_file"
    path.write_text("not a folder")
    return path


def _one_line(capsys):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("option", ["--out", "--rrd"])
def test_sample_refuses_an_unwritable_output_before_sampling(box_file, a_file, capsys,
                                                             no_sampling, option):
    target = a_file / "sub" / ("x.h5" if option == "--out" else "x.rrd")
    assert main(["sample", str(box_file), option, str(target)]) == 2
    assert _one_line(capsys) == (f"meshgrasp sample: error: {option}: cannot write {target}: "
                                 f"{a_file} is a file, not a folder\n")


def test_sample_creates_missing_folders_for_its_outputs(box_file, tmp_path, capsys):
    out, npz, rrd = (tmp_path / "new" / "deeper" / name for name in ("x.h5", "x.npz", "x.rrd"))
    for option, path in (("--out", out), ("--out", npz), ("--rrd", rrd)):
        assert main(["sample", str(box_file), "--count", "3", option, str(path)]) == 0
        assert path.is_file()
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no temporaries
    capsys.readouterr()


def test_generate_refuses_an_unwritable_out_before_any_work(box_file, a_file, capsys):
    out = a_file / "data"
    assert main(["generate", str(box_file), "--out", str(out), "--executor", "serial",
                 "--no-progress"]) == 2
    assert _one_line(capsys) == (f"meshgrasp generate: error: --out: cannot write in {out}: "
                                 f"{a_file} is a file, not a folder\n")


def test_export_refuses_an_unwritable_parquet_before_reading(box_file, tmp_path, a_file,
                                                            capsys):
    target = a_file / "g.parquet"
    # The dataset need not even exist: the output is checked first.
    assert main(["export", str(tmp_path / "nothing"), "--parquet", str(target)]) == 2
    assert _one_line(capsys) == (f"meshgrasp export: error: --parquet: cannot write {target}: "
                                 f"{a_file} is a file, not a folder\n")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes in a read-only folder")
def test_a_read_only_folder_is_refused_too(box_file, tmp_path, capsys, no_sampling):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        assert main(["sample", str(box_file), "--out", str(ro / "x.h5")]) == 2
        assert "is not writable" in _one_line(capsys)
    finally:
        ro.chmod(stat.S_IRWXU)


def test_a_grasp_file_in_a_missing_folder_names_the_folder_not_a_temporary(tmp_path,
                                                                           grasp_file):
    from meshgrasp.formats.graspfile import atomic_path

    target = tmp_path / "missing" / "x.h5"
    with pytest.raises(FileNotFoundError) as info, atomic_path(target):
        pass
    assert str(info.value) == f"cannot write {target}: the folder {target.parent} does not exist"


# ----------------------------------------------------------------------------- view
@pytest.fixture
def headless(monkeypatch):
    from meshgrasp import viz

    monkeypatch.setattr(viz, "has_display", lambda: False)


def test_view_prints_a_path_the_shell_reads_back_whole(grasp_file, tmp_path, capsys,
                                                       headless):
    target = tmp_path / "with spaces" / "it's here.rrd"
    assert main(["view", str(grasp_file), "--save", str(target)]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines()
                if ln.startswith("open it with: "))
    assert shlex.split(line.removeprefix("open it with: ")) == ["rerun", str(target)]
    assert target.is_file()


def test_view_without_a_flag_never_replaces_an_earlier_recording(grasp_file, tmp_path,
                                                                 monkeypatch, capsys, headless):
    monkeypatch.chdir(tmp_path)
    assert main(["view", str(grasp_file)]) == 0
    first = (tmp_path / "box.rrd").read_bytes()
    assert main(["view", str(grasp_file), "--max-grasps", "1"]) == 0
    out = capsys.readouterr().out
    assert "box-2.rrd (box.rrd exists and was kept)\n" in out
    assert f"open it with: rerun {tmp_path / 'box-2.rrd'}\n" in out
    assert (tmp_path / "box.rrd").read_bytes() == first
    assert (tmp_path / "box-2.rrd").is_file()


def test_view_refuses_an_unwritable_save_before_loading(grasp_file, a_file, capsys):
    target = a_file / "x.rrd"
    assert main(["view", str(grasp_file), "--rrd", str(target)]) == 2
    assert _one_line(capsys) == (f"meshgrasp view: error: --rrd: cannot write {target}: "
                                 f"{a_file} is a file, not a folder\n")
