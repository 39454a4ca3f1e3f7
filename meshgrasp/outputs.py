"""Output paths checked before the work that fills them starts.

A command that samples for minutes and then cannot write its result has lost the
minutes: :func:`check_output_file` and :func:`check_output_folder` refuse, up front and
in one line, a destination that cannot be written (below a file, in a folder that is not
writable, a folder where a file is wanted, a device, FIFO or socket) and one that must not
be (one of the command's inputs, a dataset's own files); :func:`check_distinct_outputs`
refuses two outputs that name one file. Writability is probed: a hidden file is created
and deleted in the nearest existing folder (``os.access`` says yes to root for ``/proc``
and ``/sys``), and nothing stays; a missing folder is fine when the nearest folder that
exists is writable (the writer creates the rest). Writing can still fail later (a full
disk, permissions changed meanwhile): the writers of :mod:`meshgrasp._files` then leave
no partial file.

No numpy here: the command line and the dataset's parent process use it before any
sampling starts.
"""

from __future__ import annotations

import contextlib
import errno
import os
import pathlib
import secrets
import stat
from collections.abc import Iterable, Mapping

__all__ = ["check_output_file", "check_output_folder", "check_distinct_outputs",
           "is_dataset_file", "spec_file"]

#: A dataset folder's own files (besides everything under ``grasps/``): nothing is
#: ever written over them but by ``generate`` and ``simulate``.
DATASET_FILES = ("manifest.json", "failures.jsonl", ".lock")

Inputs = Mapping[str, "str | os.PathLike | None"]


def _probe(folder: pathlib.Path) -> str | None:
    """Why no file can be created in the existing folder ``folder``, or None.

    ``os.access`` is not enough: for root it says yes to ``/proc`` and ``/sys``, where
    creating a file fails (``ENOENT``, ``EACCES``). So a uniquely named hidden file is
    created and deleted at once: a real answer, and nothing stays.
    """
    if not os.access(folder, os.W_OK | os.X_OK):  # the common answer, creating nothing
        return f"the folder {folder} is not writable"
    probe = folder / f".meshgrasp-probe-{secrets.token_hex(4)}.tmp"
    try:
        os.close(os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
    except FileExistsError:  # pragma: no cover - a clash of 32 random bits
        return None
    except OSError as exc:
        if exc.errno in (errno.ENOSPC, errno.EDQUOT):
            return f"no space left in the folder {folder}"
        return (f"the folder {folder} is not writable (creating a file in it fails: "
                f"{exc.strerror or exc})")
    with contextlib.suppress(OSError):
        os.unlink(probe)
    return None


def _why_not_writable(folder: pathlib.Path) -> str | None:
    """Why no file can be created in ``folder`` (which may not exist yet), or None."""
    existing = folder
    while not existing.exists():
        if existing.parent == existing:  # pragma: no cover - a root that does not exist
            return f"{existing} does not exist"
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is a file, not a folder"
    return _probe(existing)


def _same_file(a: pathlib.Path, b: pathlib.Path) -> bool:
    """Whether ``a`` and ``b`` name one file (links followed; either may not exist)."""
    with contextlib.suppress(OSError):
        return os.path.samefile(a, b)
    return os.path.realpath(a) == os.path.realpath(b)


def is_dataset_file(folder: str | os.PathLike, path: str | os.PathLike) -> bool:
    """Whether ``path`` is one of the dataset folder ``folder``'s own files (its
    ``manifest.json``, ``failures.jsonl``, lock, or anything under ``grasps/``), also
    through another spelling or a link.

    Examples
    --------
    >>> from meshgrasp.outputs import is_dataset_file
    >>> is_dataset_file("data", "data/manifest.json"), is_dataset_file("data", "data/x.parquet")
    (True, False)
    >>> is_dataset_file("data", "data/./grasps/mug.h5")
    True"""
    base = pathlib.Path(os.path.realpath(folder))
    where = pathlib.Path(os.path.realpath(path))
    try:
        rel = where.relative_to(base)
    except ValueError:
        return False
    return bool(rel.parts) and (rel.parts[0] == "grasps" or str(rel) in DATASET_FILES)


def _enclosing_datasets(path: pathlib.Path) -> list[pathlib.Path]:
    """The dataset folders (a ``manifest.json`` beside a ``grasps/`` folder) that
    ``path`` would be one of the own files of: its folder or the one above."""
    found = []
    for folder in pathlib.Path(os.path.realpath(path)).parents[:2]:
        if (folder / "manifest.json").is_file() and (folder / "grasps").is_dir():
            found.append(folder)
    return found


def _check_not_input(name: str, path: pathlib.Path, inputs: Inputs | None,
                     datasets: Iterable[str | os.PathLike] = ()) -> None:
    datasets = [*datasets, *_enclosing_datasets(path)]  # also those no option named
    for input_name, given in (inputs or {}).items():
        if given is not None and _same_file(path, pathlib.Path(given)):
            raise ValueError(f"{name}: cannot write {path}: it is the input {input_name} "
                             "(no command writes over its inputs)")
    for folder in datasets:
        if is_dataset_file(folder, path):
            raise ValueError(f"{name}: cannot write {path}: it is one of the dataset "
                             f"{folder}'s own files")


def check_output_file(name: str, path: str | os.PathLike, *, inputs: Inputs | None = None,
                      datasets: Iterable[str | os.PathLike] = ()) -> pathlib.Path:
    """``path`` as a Path, or ``ValueError`` naming ``name`` when it cannot be written.

    Parameters
    ----------
    name : str
        The parameter (or option) that gave ``path``, for the message.
    path : path-like
        A file to be written: a new path or a regular file (replaced); its folder may be
        missing.
    inputs : mapping of str to path-like, optional
        The inputs of the work, by parameter name (None values are skipped): ``path``
        must be none of them.
    datasets : iterable of path-like
        Dataset folders read by the work: ``path`` must be none of their own files
        (:func:`is_dataset_file`).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        ``path`` is a folder, a device, FIFO or socket, an input or a dataset's file, or
        its folder cannot be created or written (probed by creating and deleting a file).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp.outputs import check_output_file
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     mesh = pathlib.Path(folder) / "mug.obj"
    ...     _ = mesh.write_text("v 0 0 0")
    ...     ok = check_output_file("out", pathlib.Path(folder) / "new" / "mug.h5")
    ...     check_output_file("out", mesh, inputs={"MESH": mesh})
    Traceback (most recent call last):
    ...
    ValueError: out: cannot write .../mug.obj: it is the input MESH (no command ...)
    """
    path = pathlib.Path(path)
    if path.is_dir():
        raise ValueError(f"{name}: cannot write {path}: it is a folder; give a file name")
    if path.exists() and not stat.S_ISREG(os.stat(path).st_mode):
        raise ValueError(f"{name}: cannot write {path}: it exists and is not a regular "
                         "file (a device, FIFO or socket)")
    _check_not_input(name, path, inputs, datasets)
    why = _why_not_writable(path.parent if str(path.parent) else pathlib.Path("."))
    if why is not None:
        raise ValueError(f"{name}: cannot write {path}: {why}")
    return path


def check_output_folder(name: str, path: str | os.PathLike, *,
                        datasets: Iterable[str | os.PathLike] = ()) -> pathlib.Path:
    """``path`` as a Path, or ``ValueError`` naming ``name`` when files cannot be written
    in it (it may not exist yet: then its nearest existing folder must be writable).

    Parameters
    ----------
    name : str
        The parameter (or option) that gave ``path``, for the message.
    path : path-like
        The folder.
    datasets : iterable of path-like
        Dataset folders read by the work: ``path`` must not be their ``grasps/`` folder
        or below it.
    """
    path = pathlib.Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{name}: cannot write in {path}: it is a file, not a folder")
    for folder in datasets:
        if is_dataset_file(folder, path):
            raise ValueError(f"{name}: cannot write in {path}: it is the dataset "
                             f"{folder}'s own grasps folder")
    why = _why_not_writable(path)
    if why is not None:
        raise ValueError(f"{name}: cannot write in {path}: {why}")
    return path


def check_distinct_outputs(outputs: Mapping[str, str | os.PathLike | None]) -> None:
    """Refuse two outputs that name one file (the second would replace the first).

    Parameters
    ----------
    outputs : mapping of str to path-like
        The output files by parameter name (None values are skipped).

    Raises
    ------
    ValueError
        Naming the second of two parameters that give one file.

    Examples
    --------
    >>> from meshgrasp.outputs import check_distinct_outputs
    >>> check_distinct_outputs({"out": "o/a.h5", "rrd": "o/b.rrd", "json": None})
    >>> check_distinct_outputs({"out": "o/a.h5", "rrd": "o/./a.h5"})
    Traceback (most recent call last):
    ...
    ValueError: rrd: cannot write o/a.h5; out is the same file (give each output its own file)
    """
    seen: list[tuple[str, pathlib.Path]] = []
    for name, given in outputs.items():
        if given is None:
            continue
        path = pathlib.Path(given)
        for other, earlier in seen:
            if _same_file(path, earlier):
                raise ValueError(f"{name}: cannot write {path}; {other} is the same file "
                                 "(give each output its own file)")
        seen.append((name, path))


def spec_file(spec: str | os.PathLike | None) -> pathlib.Path | None:
    """The file an option such as ``--gripper SPEC`` names, when SPEC is an existing file
    (not a preset name or inline JSON), else None: an input no output may replace.

    Examples
    --------
    >>> from meshgrasp.outputs import spec_file
    >>> spec_file("panda"), spec_file('{"max_width": 0.05}'), spec_file(None)
    (None, None, None)"""
    if spec is None:
        return None
    with contextlib.suppress(OSError, ValueError):  # a long inline JSON: ENAMETOOLONG
        path = pathlib.Path(spec)
        if path.is_file():
            return path
    return None
