"""Where a recording goes: a file, a spawned viewer or a running viewer, and the checks
that decide before anything slow whether a viewer can be reached."""

from __future__ import annotations

import logging
import os
import pathlib
import sys
from typing import TYPE_CHECKING, Any

from meshgrasp._checks import check_positive
from meshgrasp._files import write_bytes
from meshgrasp.outputs import check_output_file

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr

logger = logging.getLogger(__name__)

__all__ = [
    "OpenRecording",
    "GRASP_TIMELINE", "ViewerUnavailableError", "rerun_sdk", "has_display", "open_recording",
    "stream", "entity_paths",
]


#: The timeline along which grasps are stepped, best first.
GRASP_TIMELINE = "grasp"


class ViewerUnavailableError(RuntimeError):
    """No viewer can be spawned here (no display, or no ``rerun`` executable).

    Examples
    --------
    >>> from meshgrasp.viz import ViewerUnavailableError
    >>> issubclass(ViewerUnavailableError, RuntimeError)
    True
    """


def rerun_sdk() -> Any:
    """The ``rerun`` module (imported on first use: it is heavy).

    Examples
    --------
    >>> from meshgrasp.viz.recording import rerun_sdk
    >>> rerun_sdk().__name__
    'rerun'
    """
    try:
        import rerun
    except ImportError as exc:  # pragma: no cover - rerun-sdk is a dependency
        raise ImportError("meshgrasp.viz needs rerun-sdk: pip install rerun-sdk") from exc
    return rerun


def has_display() -> bool:
    """Whether a viewer window could open here (a display on Linux; always elsewhere).

    Examples
    --------
    >>> from meshgrasp.viz import has_display
    >>> isinstance(has_display(), bool)
    True
    """
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


class OpenRecording:
    """A recording stream from :func:`open_recording`, to use in a ``with`` block.

    ``with open_recording(save="x.rrd") as rec:`` gives the ``rerun.RecordingStream``;
    leaving the block flushes it (so that a viewer that cannot be reached raises there,
    ``RuntimeError``, instead of losing data silently) and disconnects it, also when the
    block raised (then a failing flush does not hide the first error). Outside a ``with``
    block it stands for its stream: the ``log_*`` writers take it as ``recording=`` and
    other attributes (``flush``, ``log``, ...) are the stream's.

    A recording saved to a file is held in memory and written, atomically, when it is
    disconnected (the end of a ``with`` block that did not raise, or :meth:`disconnect`):
    a full disk is one ``OSError`` naming the file, and no partial or temporary file is
    left. A block that raised writes no file at all (a failed command leaves nothing
    behind; what was logged is dropped); a spawned or connected viewer keeps what it was
    sent.

    Attributes
    ----------
    stream : rerun.RecordingStream
    flush_timeout : float, seconds
        How long leaving the ``with`` block waits for the data to go out.
    save : pathlib.Path or None
        The file written at :meth:`disconnect`.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp.viz import log_world, open_recording
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "x.rrd"
    ...     rec = open_recording(save=path)
    ...     log_world(recording=rec)  # outside a with block it stands for its stream
    ...     with rec:  # flushes and disconnects at the end
    ...         pass
    ...     written = path.stat().st_size > 0
    >>> written
    True
    """

    def __init__(self, stream: rr.RecordingStream, flush_timeout: float = 30.0, *,
                 save: pathlib.Path | None = None, memory: Any = None) -> None:
        self.stream = stream
        self.flush_timeout = flush_timeout
        self.save = save
        self._memory = memory  # rerun's MemoryRecording when saving to a file

    def __enter__(self) -> rr.RecordingStream:
        return self.stream

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        if exc_type is None:
            self.disconnect()
            return
        try:  # the viewer gets what was logged; a file is not written after an error
            self.disconnect(write=False)
        except (RuntimeError, OSError) as error:  # the block's own error is the one to see
            logger.warning("could not flush the recording after an error: %s", error)

    def disconnect(self, *, write: bool = True) -> None:
        """Flush, disconnect the stream and write the saved file (atomically).

        Parameters
        ----------
        write : bool
            Write the saved file (``save``); False drops what was logged to it (the end
            of a ``with`` block that raised).

        Raises
        ------
        RuntimeError
            rerun's: the data did not go out (a viewer that cannot be reached).
        OSError
            The file cannot be written (a full disk); nothing is left behind.
        """
        try:
            self.stream.flush(timeout_sec=self.flush_timeout)
            data = None if self._memory is None else self._memory.drain_as_bytes()
        finally:
            self._memory = None
            self.stream.disconnect()
        if write and data is not None and self.save is not None:
            write_bytes(self.save, data)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)


def open_recording(*, save: str | os.PathLike[str] | None = None, spawn: bool = False,
                   connect: str | None = None, application_id: str = "meshgrasp",
                   recording_id: str | None = None,
                   flush_timeout: float = 30.0) -> OpenRecording:
    """A new recording sending to a file, a spawned viewer or a running viewer.

    Use it as a context manager: ``with open_recording(save="x.rrd") as rec: ...`` logs
    to ``rec`` and flushes and disconnects at the end (:class:`OpenRecording`). Exactly
    one of ``save``, ``spawn`` and ``connect`` may be given; with none the stream buffers
    in memory (useful for tests or to call ``.save()`` yourself later). Errors about the
    destination are raised here, before anything is logged.

    Parameters
    ----------
    save : path, optional
        Write an ``.rrd`` file (open it with ``rerun FILE.rrd``).
    spawn : bool
        Start a viewer process and stream to it.
    connect : str, optional
        Stream to a running viewer, e.g. ``rerun+http://127.0.0.1:9876/proxy``.
    application_id : str
        rerun's application id (recordings with one id share blueprints in the viewer).
    recording_id : str, optional
        rerun's recording id (random when None).
    flush_timeout : float, seconds
        How long the end of the ``with`` block waits for the data to go out.

    Raises
    ------
    ValueError
        More than one destination, a malformed ``connect`` URL, or a ``save`` that cannot
        be written (its folder does not exist or is not writable, it is a folder or a
        device).
    ViewerUnavailableError
        ``spawn=True`` where no viewer window can open (no display) or no ``rerun``
        executable is found. Checked before spawning, so it never hangs.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import rerun as rr
    >>> from meshgrasp.viz import log_world, open_recording
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "x.rrd"
    ...     with open_recording(save=path, application_id="docs") as rec:
    ...         log_world(recording=rec)
    ...     (recording,) = rr.chunk.RrdReader(path).recordings()
    >>> open_recording(save="x.rrd", spawn=True)
    Traceback (most recent call last):
    ...
    ValueError: give at most one of save, spawn and connect, got ['save', 'spawn']
    """
    chosen = [name for name, v in (("save", save), ("spawn", spawn), ("connect", connect))
              if v not in (None, False)]
    if len(chosen) > 1:
        raise ValueError(f"give at most one of save, spawn and connect, got {chosen}")
    if connect is not None:
        check_connect_url(connect)
    if spawn:
        check_can_spawn()
    flush_timeout = check_positive("flush_timeout", flush_timeout, unit="seconds")
    path = None
    if save is not None:
        path = pathlib.Path(save)
        if not path.parent.is_dir():
            raise ValueError(f"save: folder {str(path.parent)!r} does not exist")
        check_output_file("save", path)  # a folder, a device, an unwritable folder
    rerun = rerun_sdk()
    rec = rerun.RecordingStream(application_id, recording_id=recording_id)
    if path is not None:  # in memory, written atomically at the end (OpenRecording)
        return OpenRecording(rec, flush_timeout, save=path, memory=rec.memory_recording())
    if spawn:
        rec.spawn()
    elif connect is not None:
        rec.connect_grpc(str(connect))
    return OpenRecording(rec, flush_timeout)


def check_connect_url(connect: str) -> None:
    """Raise ``ValueError`` unless ``connect`` is a rerun URL (``rerun://``, ``rerun+http://``
    or ``rerun+https://``).

    Examples
    --------
    >>> from meshgrasp.viz import check_connect_url
    >>> check_connect_url("rerun+http://127.0.0.1:9876/proxy")
    >>> check_connect_url("127.0.0.1:9876")
    Traceback (most recent call last):
    ...
    ValueError: connect must be a rerun URL such as ... got '127.0.0.1:9876'
    """
    if not str(connect).startswith(("rerun://", "rerun+http://", "rerun+https://")):
        raise ValueError("connect must be a rerun URL such as "
                         f"rerun+http://127.0.0.1:9876/proxy, got {connect!r}")


def check_can_spawn() -> None:
    """Raise :class:`ViewerUnavailableError` unless a viewer could be spawned here (a
    display, and a ``rerun`` executable on PATH).

    Examples
    --------
    Decide before spawning (here or on a machine without a display):

    >>> from meshgrasp.viz import ViewerUnavailableError, check_can_spawn
    >>> try:
    ...     check_can_spawn()
    ...     where = "spawn"
    ... except ViewerUnavailableError:
    ...     where = "save"  # no display or no rerun executable: save a file instead
    >>> where in ("spawn", "save")
    True
    """
    import shutil

    if not has_display():
        raise ViewerUnavailableError(
            "cannot spawn the rerun viewer: no display ($DISPLAY and $WAYLAND_DISPLAY are "
            "unset). Save to a file instead (--rrd FILE.rrd) and open it where there is a "
            "screen with `rerun FILE.rrd`, or stream to a viewer elsewhere (--connect URL).")
    if shutil.which("rerun") is None:
        # rerun-sdk's spawn looks on PATH only; a virtualenv's bin folder may not be on it.
        here = os.path.dirname(sys.executable)
        hint = (f" (there is one in {here}: activate the virtualenv or add it to PATH)"
                if shutil.which("rerun", path=here) else " (it comes with rerun-sdk)")
        raise ViewerUnavailableError("cannot spawn the rerun viewer: no `rerun` executable "
                                     f"on PATH{hint}")


def stream(recording: rr.RecordingStream | OpenRecording | None) -> Any:
    """The stream of ``recording`` (a stream or an :class:`OpenRecording`), or rerun's
    global recording when None (an error when there is none).

    Examples
    --------
    >>> from meshgrasp.viz import open_recording
    >>> from meshgrasp.viz.recording import stream
    >>> rec = open_recording()  # in memory
    >>> stream(rec) is rec.stream
    True
    >>> rec.disconnect()
    """
    if isinstance(recording, OpenRecording):
        return recording.stream
    if recording is not None:
        return recording
    rerun = rerun_sdk()
    rec = rerun.get_global_data_recording()
    if rec is None:
        raise ValueError("recording is None and there is no global rerun recording; pass "
                         "recording=meshgrasp.viz.open_recording(...) or call rr.init first")
    return rec


def entity_paths(path: str | os.PathLike, prefix: str = "/") -> list[str]:
    """The entity paths a recording file (``.rrd``) holds data at, sorted: what a
    ``save=`` recording got (blueprints left out).

    Parameters
    ----------
    path : path-like
        The recording file.
    prefix : str
        Only the paths equal to it or below it (``"/world/grasps"`` or
        ``"/world/grasps/"`` gives ``/world/grasps`` and ``/world/grasps/forks``, not
        ``/world/grasps2``); default every path.

    Returns
    -------
    list of str

    Raises
    ------
    FileNotFoundError
        ``path`` is no file.

    Examples
    --------
    A world frame and one contact, then the paths below ``/world/contacts``:

    >>> import pathlib, tempfile
    >>> from meshgrasp.viz import entity_paths, log_contacts, log_world, open_recording
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     saved = pathlib.Path(tmp) / "contact.rrd"
    ...     with open_recording(save=saved) as rec:
    ...         log_world(recording=rec)
    ...         log_contacts([[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]], recording=rec)
    ...     every, contacts = entity_paths(saved), entity_paths(saved, "/world/contacts")
    >>> "/world" in every, contacts
    (True, ['/world/contacts/normals', '/world/contacts/points'])
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"path: no such recording file: {path}")
    rerun = rerun_sdk()
    chunks = rerun.chunk.RrdReader(path).stream().collect().stream()
    found = {str(c.entity_path) for c in chunks}
    root = prefix.rstrip("/")
    return sorted(p for p in found if p == root or p.startswith(root + "/"))
