"""The bad-input harness: every row of a table of bad command lines, over every command,
fails cleanly.

For each row (``tests/_bad_inputs_cases.py``: bad files, truncated and non-grasp HDF5,
NaN/inf/scaled/reflected poses, out-of-range numbers, outputs that are inputs, device
files, unwritable places, a full disk by a patched writer) the command, run in-process
through :func:`meshgrasp.cli.main`, must

- exit non-zero,
- print one error line naming the input and what was wrong (log warnings aside), and no
  traceback,
- change no file in the fixture folders (sha256 before and after; links stay links), and
- leave no new file behind there (no partial output, no temporary; a new empty folder
  is allowed), and replace no device (a rename onto ``/dev`` fails the row instead of
  happening: the tests may run as root).

A row that changed the fixtures is undone after it, so rows do not depend on each other.
The quick run (``-m "not slow"``) takes one row of each option and input (:func:`_rows`:
another bad value of the same option, or another spoilt copy of a pose file, runs only in
the slow run).
A few rows also run as a real ``meshgrasp`` process (slow-marked): the whole path from
the console script to the exit status, warnings included, with a closed stdout too, and
sizes that must be refused before any work run only that way, under a time and a memory
limit.

A new row is one line in the table (a fixture it needs goes in ``build_fixtures``).
Rows that do not pass yet can be tried without touching the table:
``MESHGRASP_BAD_INPUTS_EXTRA=/tmp/rows.py pytest tests/test_bad_inputs.py`` with
``EXTRA_CASES = [row(...), ...]`` in ``/tmp/rows.py`` (``from _bad_inputs_cases import
row``).
"""

from __future__ import annotations

import builtins
import errno
import hashlib
import importlib.util
import io
import os
import pathlib
import re
import shutil
import subprocess
import sys
import time

import pytest
from _bad_inputs_cases import CASES, PROCESS_ONLY_CASES, Case, build_fixtures, fill

from meshgrasp.cli import COMMANDS, main

EXTRA_ROWS = os.environ.get("MESHGRASP_BAD_INPUTS_EXTRA")
"""A Python file of rows not yet in the table (work in progress): ``EXTRA_CASES``, and
optionally ``EXTRA_PROCESS_CASES`` and ``EXTRA_CLOSED_STDOUT_IDS``."""


def _extra(name: str) -> list:
    if not EXTRA_ROWS:
        return []
    spec = importlib.util.spec_from_file_location("_bad_inputs_extra", EXTRA_ROWS)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return list(getattr(module, name, []))


ALL_CASES = CASES + _extra("EXTRA_CASES")


def _shape(case: Case) -> tuple:
    """A row with its bad values blanked (``--count 0``, ``-5`` and ``2.5`` alike) and its
    spoilt pose files made one (``{poses_nan}``, ``{poses_inf}``, ... ; ``{npy_*}``)."""
    words = [re.sub(r"\{(poses|npy)_\w+\}", r"{\1_*}", w)
             if w.startswith(("--", "{", "/")) else "VALUE" for w in case.argv[1:]]
    return case.full_disk, case.argv[0], tuple(words)


def _rows() -> list:
    """The table as parameters: the first row of each :func:`_shape` runs in the quick run,
    the others (another bad value of the same option, another spoilt copy of the same pose
    file: 33 of 198) in the slow run only. The readers' faults one by one are
    tests/test_pose_validation.py's; rows not yet in the table always run."""
    first: dict[tuple, str] = {}
    for case in CASES:
        first.setdefault(_shape(case), case.id)
    quick = set(first.values()) | {c.id for c in ALL_CASES[len(CASES):]}
    return [pytest.param(c, id=c.id, marks=() if c.id in quick else pytest.mark.slow)
            for c in ALL_CASES]


def test_the_quick_run_takes_one_row_of_each_option_and_input():
    rows = {p.id: bool(p.marks) for p in _rows()}
    assert sum(rows.values()) < len(rows) / 4
    assert not rows["sample-count-0"] and rows["sample-count-negative"]
    nan = next(c for c in CASES if c.id == "view-nan")  # view's spoilt copies: one quick
    spoilt = [c.id for c in CASES if _shape(c) == _shape(nan)]
    assert len(spoilt) > 5 and [i for i in spoilt if not rows[i]] == spoilt[:1]
    assert not rows["sample-out-proc"] and not rows["sample-out-sys"]  # other places
    assert not rows["sample-gripper-unknown"] and not rows["sample-gripper-not-grasp-h5"]
    assert not any(rows[c.id] for c in CASES if c.full_disk)


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    """The fixtures (built once), a copy of them kept aside, and the copy's snapshot."""
    import logging

    root = tmp_path_factory.mktemp("bad_inputs")
    previous = logging.getLogger().level
    try:
        paths = build_fixtures(root, main)
    finally:
        logging.getLogger().setLevel(previous)
    copy = tmp_path_factory.mktemp("bad_inputs_pristine") / "copy"
    shutil.copytree(root, copy, symlinks=True)
    return paths, copy, _snapshot(root)


@pytest.fixture
def paths(pristine):
    """The fixtures' paths; a row that changed them (a failure) is undone after it, so
    that every row starts from the same files."""
    paths, copy, snapshot = pristine
    _LAST.pop(os.fspath(paths["root"]), None)
    yield paths
    after = _LAST.pop(os.fspath(paths["root"]), None) or _snapshot(paths["root"])
    if after != snapshot:
        shutil.rmtree(paths["root"])
        shutil.copytree(copy, paths["root"], symlinks=True)


def _snapshot(root: pathlib.Path) -> dict[str, str]:
    """Every entry below ``root`` (hidden ones too): its kind and, for a file, its sha256."""
    found = {}
    folders = [os.fspath(root)]
    while folders:  # os.scandir: the kinds come with the names, half os.walk's time
        with os.scandir(folders.pop()) as entries:
            for entry in entries:
                if entry.is_symlink():
                    found[entry.path] = "link -> " + os.readlink(entry.path)
                elif entry.is_dir(follow_symlinks=False):
                    found[entry.path] = "folder"
                    folders.append(entry.path)
                else:
                    found[entry.path] = _sha256(entry.path, entry.stat(follow_symlinks=False))
    return found


_LAST: dict[str, dict[str, str]] = {}
"""The snapshot :func:`check_failure` took of a row's files, by root: the ``paths``
fixture compares it with the pristine one after the row instead of taking another (nothing
writes there in between); a row that failed before its check leaves none."""


_HASHED: dict[tuple, str] = {}
"""sha256 of the files :func:`_snapshot` read, by path, inode, size, mtime and ctime."""


def _sha256(path: str, status: os.stat_result) -> str:
    """The file's sha256, read again only if it may have changed since it was last read.

    Every change of a file's bytes sets its ctime to the time of the change, and no call
    sets a ctime back: a file with the inode, size, mtime and ctime it had when it was
    read holds the same bytes, provided its ctime was already in the past then (a change
    within the file system clock's tick of the read could keep the ctime). So only hashes
    of files last changed over 0.1 s before the read are kept.
    """
    key = (path, status.st_ino, status.st_size, status.st_mtime_ns, status.st_ctime_ns)
    if key in _HASHED:
        return _HASHED[key]
    with open(path, "rb") as file:
        digest = hashlib.sha256(file.read()).hexdigest()
    if status.st_ctime_ns < time.time_ns() - 100_000_000:
        _HASHED[key] = digest
    return digest


def _devices() -> dict[str, object]:
    """The device files the table names and the hidden files in ``/dev`` (a temporary
    beside ``/dev/null``): neither may change."""
    found: dict[str, object] = {name: (os.lstat(name).st_mode, os.lstat(name).st_rdev)
                                for name in ("/dev/full", "/dev/null")}
    found["/dev/.*"] = sorted(name for name in os.listdir("/dev") if name.startswith("."))
    return found


def _no_device_replaced(monkeypatch):
    """Fail, instead of doing it, a rename onto anything in ``/dev`` (tests run as root,
    and a command that renamed a temporary onto ``/dev/null`` would replace the device)."""
    real_replace, real_rename = os.replace, os.rename

    def guard(real):
        def guarded(src, dst, *args, **kwargs):
            if os.path.abspath(os.fspath(dst)).startswith("/dev/"):
                raise AssertionError(f"renamed a file onto {dst}")
            return real(src, dst, *args, **kwargs)
        return guarded

    monkeypatch.setattr(os, "replace", guard(real_replace))
    monkeypatch.setattr(os, "rename", guard(real_rename))


class _FullDisk:
    """A file opened for writing on a full disk: the first write stores half of its bytes
    (a partial file) and then fails with ``ENOSPC``, as a disk that fills up does."""

    def __init__(self, file):
        self._file = file

    def write(self, data):
        self._file.write(data[: len(data) // 2])
        self._file.flush()
        raise _enospc()

    def writelines(self, lines):
        self.write("".join(lines) if isinstance(self._file, io.TextIOBase)
                   else b"".join(lines))

    def __enter__(self):
        return self

    def __exit__(self, *exc_info):
        self._file.close()

    def __iter__(self):
        return iter(self._file)

    def __getattr__(self, name):
        return getattr(self._file, name)


def _enospc() -> OSError:
    return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def _full_disk(monkeypatch, root: pathlib.Path) -> None:
    """Put ``root`` (the fixtures and the outputs) on a full disk: a file opened there for
    writing fails with ``ENOSPC`` after a partial write, by each of the writers the
    library uses: Python file objects (:class:`_FullDisk`; what ``_files.write_bytes``
    writes with: HDF5 images, ``.npz``, JSON, rerun recordings), ``h5py.File`` on a path
    (the file is created, then nothing more fits) and pyarrow's ``write_table``."""
    import h5py
    import pyarrow.parquet as pq

    real_open = io.open
    below = str(root) + os.sep

    def on_full_disk(file: object) -> bool:
        return (isinstance(file, str | bytes | os.PathLike)
                and os.path.abspath(os.fsdecode(file)).startswith(below))

    def full_open(file, mode="r", *args, **kwargs):
        handle = real_open(file, mode, *args, **kwargs)
        if set(mode) & set("wax+") and on_full_disk(file):
            return _FullDisk(handle)
        return handle

    class FullH5File(h5py.File):
        def __init__(self, name, mode="r", *args, **kwargs):
            super().__init__(name, mode, *args, **kwargs)
            if mode != "r" and on_full_disk(name):
                self.close()
                raise _enospc()

    def full_write_table(table, where, *args, **kwargs):
        if on_full_disk(where):
            with real_open(where, "wb") as fh:
                fh.write(b"PAR1")
            raise _enospc()
        return real_write_table(table, where, *args, **kwargs)

    real_write_table = pq.write_table
    monkeypatch.setattr(io, "open", full_open)
    monkeypatch.setattr(builtins, "open", full_open)
    monkeypatch.setattr(h5py, "File", FullH5File)
    monkeypatch.setattr(pq, "write_table", full_write_table)


def _error_lines(err: str) -> list[str]:
    """stderr less log records (``WARNING name: ...``) and argparse's usage block."""
    lines, usage = [], False
    for line in err.splitlines():
        if line.startswith("usage: "):
            usage = True
            continue
        if usage and line.startswith(" "):
            continue
        usage = False
        if line.split(" ", 1)[0] in ("WARNING", "INFO", "DEBUG"):
            continue
        lines.append(line)
    return lines


def check_failure(case: Case, paths: dict, code: object, out: str, err: str,
                  before: dict, devices: dict) -> None:
    """The assertions of every row (the exit status, the one line, no change on disk)."""
    assert code not in (0, None), f"exit status {code}; stdout: {out[-500:]!r}"
    assert "Traceback" not in err + out, err
    lines = _error_lines(err)
    assert len(lines) == 1, f"want one error line, got {len(lines)}: {err!r}"
    for word in case.words:
        assert fill(word, paths) in lines[0], f"{fill(word, paths)!r} not in {lines[0]!r}"
    after = _LAST[os.fspath(paths["root"])] = _snapshot(paths["root"])
    changed = sorted(k for k in before.keys() & after.keys() if before[k] != after[k])
    assert not changed, f"changed: {changed}"
    left = sorted(k for k in after.keys() - before.keys() if after[k] != "folder")
    assert not left, f"left behind: {left}"
    removed = sorted(before.keys() - after.keys())
    assert not removed, f"removed: {removed}"
    assert _devices() == devices


def test_the_table_covers_every_command_with_unique_ids_and_a_full_disk():
    rows = CASES + PROCESS_ONLY_CASES
    assert {c.argv[0] for c in rows} == set(COMMANDS)
    assert {c.argv[0] for c in rows if c.full_disk} == set(COMMANDS)
    ids = [c.id for c in rows]
    assert len(ids) == len(set(ids)), sorted(i for i in ids if ids.count(i) > 1)
    assert all(c.words for c in rows), "a row must say what its message names"


@pytest.mark.parametrize("case", _rows())
def test_a_bad_command_line_fails_in_one_line_and_changes_nothing(case, paths, pristine,
                                                                  one_parser, capfd,
                                                                  monkeypatch):
    from meshgrasp import viz

    monkeypatch.setattr(viz, "has_display", lambda: False)  # view never opens a window
    monkeypatch.chdir(paths["out"])  # a default output lands where it is checked
    _no_device_replaced(monkeypatch)
    if case.full_disk:
        _full_disk(monkeypatch, paths["root"])
    # every row starts from the pristine files (``paths`` puts back what a row changed)
    before, devices = pristine[2], _devices()
    capfd.readouterr()
    try:
        code: object = main([fill(a, paths) for a in case.argv])
    except SystemExit as exc:  # argparse's refusals
        code = exc.code
    out, err = capfd.readouterr()  # the file descriptors: C libraries' output too
    check_failure(case, paths, code, out, err, before, devices)


# ----------------------------------------------------------------------- as a process
#: Rows of the table run again as a real ``meshgrasp`` process (one or two per command):
#: the console script's whole path to the exit status, warnings and all.
PROCESS_IDS = ("sample-out-link-dev-null", "sample-count-not-int", "evaluate-poses-scaled",
               "generate-out-proc", "view-truncated-h5", "export-parquet-folder",
               "simulate-nan-width")
#: Of those, the rows also run with a closed stdout (the reader of a pipe went away).
CLOSED_STDOUT_IDS = ("evaluate-poses-scaled", "view-truncated-h5", "simulate-nan-width")
PROCESS_SECONDS = 60
"""A process row still running after this long has failed (sizes must be refused up
front, not worked on)."""
PROCESS_MEMORY = 4 << 30
"""Address-space limit of a process row, bytes: a size beyond what the machine can do
must be refused, not allocated."""


PROCESS_CASES = [(c, "pipe") for c in ALL_CASES if c.id in PROCESS_IDS] + [
    (c, "closed") for c in ALL_CASES
    if c.id in CLOSED_STDOUT_IDS + tuple(_extra("EXTRA_CLOSED_STDOUT_IDS"))] + [
    (c, "pipe") for c in PROCESS_ONLY_CASES + _extra("EXTRA_PROCESS_CASES")]


def _limit_memory() -> None:  # runs in the child, before meshgrasp starts
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (PROCESS_MEMORY, PROCESS_MEMORY))


@pytest.mark.slow
@pytest.mark.parametrize("case, stdout", PROCESS_CASES,
                         ids=[f"{c.id}-{s}-stdout" for c, s in PROCESS_CASES])
def test_a_bad_command_line_fails_the_same_way_as_a_process(case, stdout, paths):
    assert not case.full_disk, "a full disk is a patch: in-process rows only"
    argv = [sys.executable, "-m", "meshgrasp", *(fill(a, paths) for a in case.argv)]
    before, devices = _snapshot(paths["root"]), _devices()
    closed = None
    if stdout == "closed":
        read_end, closed = os.pipe()
        os.close(read_end)  # every write to stdout fails (EPIPE)
    try:
        proc = subprocess.run(argv, cwd=paths["out"], stdin=subprocess.DEVNULL,
                              stdout=closed if closed is not None else subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, timeout=PROCESS_SECONDS,
                              preexec_fn=_limit_memory)
    except subprocess.TimeoutExpired:
        pytest.fail(f"still running after {PROCESS_SECONDS} s: {' '.join(argv[3:])}",
                    pytrace=False)
    finally:
        if closed is not None:
            os.close(closed)
    check_failure(case, paths, proc.returncode, proc.stdout or "", proc.stderr, before,
                  devices)
