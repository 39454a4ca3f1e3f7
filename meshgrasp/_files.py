"""Atomic writes: a file that exists under its name is whole, and a failed write leaves
nothing behind.

Every file the library writes goes through :func:`atomic_path` (a writer that needs a
file name: rerun, pyarrow) or :func:`write_bytes` (bytes built in memory: HDF5 images,
``.npz`` and ``.npy`` archives, JSON). Both write a hidden temporary file beside the
destination (``.NAME.XXXXXXXX.tmp``, the same file system, so the rename is atomic),
flush it to disk when asked, rename it over the destination (``os.replace``) and delete
it on any error, a full disk included. Errors are :class:`OSError` of the original class
and errno whose message names the destination, not the temporary name.

HDF5 files are built in memory (:func:`hdf5_image`, :func:`edit_hdf5`) and then written
as bytes: h5py writing to disk reports a full disk with a cascade of "Exception ignored
... Can't decrement id ref count" tracebacks (and has crashed the interpreter); in memory
nothing can fail but the one write of the bytes.

No numpy here: the dataset's parent process and the command line import it early.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import pathlib
import secrets
import stat
from collections.abc import Iterator
from typing import Any

__all__ = ["atomic_path", "write_bytes", "hdf5_image", "edit_hdf5", "open_hdf5", "hdf5_reason",
           "cannot_write"]

#: errnos of a write that failed for want of room or of a working device
_WRITE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO,
                           errno.EROFS})


def cannot_write(path: pathlib.Path, exc: OSError) -> OSError:
    """``exc`` (same class and errno) with a message about ``path`` itself.

    Parameters
    ----------
    path : pathlib.Path
        The destination the caller asked for.
    exc : OSError
        The error raised while writing it (or its temporary file).

    Returns
    -------
    OSError
        One line: ``cannot write PATH: WHY``.
    """
    folder = path.parent if str(path.parent) else pathlib.Path(".")
    if isinstance(exc, FileNotFoundError):
        why = f"the folder {folder} does not exist"
    elif isinstance(exc, NotADirectoryError):
        why = f"{folder} is not a folder"
    elif isinstance(exc, PermissionError):
        why = f"no permission to write in the folder {folder}"
    elif isinstance(exc, IsADirectoryError):
        why = "it is a folder"
    else:
        why = exc.strerror or str(exc)
    error = type(exc)(f"cannot write {path}: {why}")
    error.errno = exc.errno
    return error


def _refuse_special(path: pathlib.Path) -> None:
    """Refuse a destination that exists and is not a regular file (a folder, a device such
    as ``/dev/full``, a FIFO, a socket): a rename would replace it with a file."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return
    except OSError as exc:
        raise cannot_write(path, exc) from None
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, f"cannot write {path}: it is a folder")
    if not stat.S_ISREG(mode):
        raise OSError(errno.EEXIST, f"cannot write {path}: it exists and is not a regular "
                                    "file (a device, FIFO or socket)")


def _new_temp_file(path: pathlib.Path) -> str:
    """Create an empty, uniquely named hidden file ``.NAME.XXXXXXXX.tmp`` beside ``path``.

    It is created with mode ``0o666`` so that the kernel applies the umask (or the folder's
    default ACL) as for any new file: ``tempfile.mkstemp`` makes 0600 files, which the
    rename would keep, and reading the umask means setting it (``os.umask``), which races
    other threads of the process.
    """
    for _ in range(100):
        tmp = path.parent / f".{path.name}.{secrets.token_hex(4)}.tmp"
        try:
            os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
        except FileExistsError:
            continue
        except OSError as exc:  # the error names the destination, not our temporary name
            raise cannot_write(path, exc) from None
        return str(tmp)
    raise FileExistsError(f"could not create a temporary file beside {path}")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, fsync: bool = False) -> Iterator[str]:
    """A temporary file name beside ``path`` (an existing empty file), renamed to ``path``
    when the block ends without an error and deleted when it fails, so a file that exists
    is whole. The file has the normal mode of a new file (``0o666`` less the umask).

    Parameters
    ----------
    path : path-like
        The destination: a new path or a regular file; its folder must exist.
    fsync : bool
        Flush the file to disk before the rename makes it visible.

    Raises
    ------
    OSError
        The folder is missing or cannot be written, ``path`` is a folder, a device or
        another file that is not regular, or the disk is full (the message names
        ``path``, not the temporary name).
    """
    path = pathlib.Path(path)
    _refuse_special(path)
    tmp = _new_temp_file(path)
    try:
        try:
            yield tmp
            if fsync:
                with open(tmp, "rb+") as fh:
                    os.fsync(fh.fileno())
        except OSError as exc:
            if exc.errno in _WRITE_ERRNOS:  # a full disk: say so about the destination
                raise cannot_write(path, exc) from None
            raise
        _refuse_special(path)  # it may have appeared meanwhile
        try:
            os.replace(tmp, path)
        except OSError as exc:  # e.g. path is a folder
            raise cannot_write(path, exc) from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_bytes(path: str | os.PathLike, data: bytes, *, fsync: bool = True
                ) -> pathlib.Path:
    """Write ``data`` to ``path`` atomically (:func:`atomic_path`).

    Parameters
    ----------
    path : path-like
        The destination: a new path or a regular file; its folder must exist.
    data : bytes
        The whole file.
    fsync : bool
        Flush it to disk before the rename (default True).

    Returns
    -------
    pathlib.Path
        ``path``, which holds ``data`` (or is untouched when an ``OSError`` was raised).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp._files import write_bytes
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = write_bytes(pathlib.Path(folder) / "x.bin", b"abc")
    ...     path.read_bytes(), sorted(p.name for p in path.parent.iterdir())
    (b'abc', ['x.bin'])
    """
    path = pathlib.Path(path)
    with atomic_path(path, fsync=fsync) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
    return path


@contextlib.contextmanager
def hdf5_image() -> Iterator[tuple[Any, io.BytesIO]]:
    """A new HDF5 file in memory: ``with hdf5_image() as (f, buffer):`` fill the
    ``h5py.File`` ``f``; once the block ends, ``buffer.getvalue()`` is the whole file (for
    :func:`write_bytes`)."""
    import h5py

    buffer = io.BytesIO()
    with h5py.File(buffer, "w") as f:
        yield f, buffer


def open_hdf5(path: str | os.PathLike, *, kind: str = "file", prefix: str = "") -> Any:
    """``path`` opened read-only by h5py; a file h5py cannot open (truncated, foreign)
    raises ``ValueError("PREFIX PATH is not a readable HDF5 KIND (h5py's reason)")``, e.g.
    ``kind="grasp file"``, ``prefix="poses: "``: the one wording of every reader."""
    import h5py

    try:
        return h5py.File(path, "r")
    except OSError as exc:  # h5py's "Unable to synchronously open file (...)"
        raise ValueError(f"{prefix}{path} is not a readable HDF5 {kind} "
                         f"({hdf5_reason(exc)})") from None


def hdf5_reason(exc: BaseException) -> str:
    """h5py's message without its ``Unable to synchronously ...`` preamble."""
    text = str(exc)
    start, end = text.rfind("("), text.rfind(")")
    return text[start + 1:end] if 0 <= start < end else text


@contextlib.contextmanager
def edit_hdf5(path: str | os.PathLike) -> Iterator[Any]:
    """The HDF5 file ``path``, read into memory and open for changes (``h5py.File``);
    written back atomically when the block ends without an error (untouched otherwise)."""
    import h5py

    path = pathlib.Path(path)
    buffer = io.BytesIO(path.read_bytes())
    with h5py.File(buffer, "r+") as f:
        yield f
    write_bytes(path, buffer.getvalue())
