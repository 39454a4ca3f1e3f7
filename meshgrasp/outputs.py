"""Output paths checked before the work that fills them starts.

A command that samples for minutes and then cannot write its result has lost the
minutes: :func:`check_output_file` and :func:`check_output_folder` refuse, up front and
in one line, a destination that cannot be written (below a file, in a folder that is not
writable, a folder where a file is wanted). They create nothing: a missing folder is
fine when the nearest folder that exists is writable (the writer creates the rest).
Writing can still fail later (a full disk, permissions changed meanwhile): this is the
early, common answer, not a guarantee.

No numpy here: the command line and the dataset's parent process use it before any
sampling starts.
"""

from __future__ import annotations

import os
import pathlib

__all__ = ["check_output_file", "check_output_folder"]


def _why_not_writable(folder: pathlib.Path) -> str | None:
    """Why no file can be created in ``folder`` (which may not exist yet), or None."""
    existing = folder
    while not existing.exists():
        if existing.parent == existing:  # pragma: no cover - a root that does not exist
            return f"{existing} does not exist"
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is a file, not a folder"
    # os.access answers for this process's user and for read-only file systems (EROFS),
    # also for root, without creating anything.
    if not os.access(existing, os.W_OK | os.X_OK):
        return f"the folder {existing} is not writable"
    return None


def check_output_file(name: str, path: str | os.PathLike) -> pathlib.Path:
    """``path`` as a Path, or ``ValueError`` naming ``name`` when it cannot be written.

    Parameters
    ----------
    name : str
        The parameter (or option) that gave ``path``, for the message.
    path : path-like
        A file to be written (replaced if it exists); its folder may be missing.

    Returns
    -------
    pathlib.Path
    """
    path = pathlib.Path(path)
    if path.is_dir():
        raise ValueError(f"{name}: cannot write {path}: it is a folder; give a file name")
    why = _why_not_writable(path.parent if str(path.parent) else pathlib.Path("."))
    if why is not None:
        raise ValueError(f"{name}: cannot write {path}: {why}")
    return path


def check_output_folder(name: str, path: str | os.PathLike) -> pathlib.Path:
    """``path`` as a Path, or ``ValueError`` naming ``name`` when files cannot be written
    in it (it may not exist yet: then its nearest existing folder must be writable)."""
    path = pathlib.Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{name}: cannot write in {path}: it is a file, not a folder")
    why = _why_not_writable(path)
    if why is not None:
        raise ValueError(f"{name}: cannot write in {path}: {why}")
    return path
