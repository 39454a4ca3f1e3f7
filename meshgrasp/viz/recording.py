"""Where a recording goes: a file, a spawned viewer or a running viewer, and the checks
that decide before anything slow whether a viewer can be reached."""

from __future__ import annotations

import os
import pathlib
import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr

__all__ = [
    "GRASP_TIMELINE", "ViewerUnavailableError", "rerun_sdk", "has_display", "open_recording",
    "stream",
]


#: The timeline along which grasps are stepped, best first.
GRASP_TIMELINE = "grasp"


class ViewerUnavailableError(RuntimeError):
    """No viewer can be spawned here (no display, or no ``rerun`` executable)."""


def rerun_sdk() -> Any:
    """The ``rerun`` module (imported on first use: it is heavy)."""
    try:
        import rerun
    except ImportError as exc:  # pragma: no cover - rerun-sdk is a dependency
        raise ImportError("meshgrasp.viz needs rerun-sdk: pip install rerun-sdk") from exc
    return rerun


def has_display() -> bool:
    """Whether a viewer window could open here (a display on Linux; always elsewhere)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def open_recording(*, save: str | os.PathLike[str] | None = None, spawn: bool = False,
                   connect: str | None = None, application_id: str = "meshgrasp",
                   recording_id: str | None = None) -> rr.RecordingStream:
    """A new recording stream sending to a file, a spawned viewer or a running viewer.

    Exactly one of ``save``, ``spawn`` and ``connect`` may be given; with none the stream
    buffers in memory (useful for tests or to call ``.save()`` yourself later).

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

    Raises
    ------
    ValueError
        More than one destination, or a malformed ``connect`` URL.
    ViewerUnavailableError
        ``spawn=True`` where no viewer window can open (no display) or no ``rerun``
        executable is found. Checked before spawning, so it never hangs.
    """
    chosen = [name for name, v in (("save", save), ("spawn", spawn), ("connect", connect))
              if v not in (None, False)]
    if len(chosen) > 1:
        raise ValueError(f"give at most one of save, spawn and connect, got {chosen}")
    if connect is not None:
        check_connect_url(connect)
    if spawn:
        check_can_spawn()
    rerun = rerun_sdk()
    rec = rerun.RecordingStream(application_id, recording_id=recording_id)
    if save is not None:
        path = pathlib.Path(save)
        if not path.parent.is_dir():
            raise ValueError(f"save: folder {str(path.parent)!r} does not exist")
        rec.save(path)
    elif spawn:
        rec.spawn()
    elif connect is not None:
        rec.connect_grpc(str(connect))
    return rec


def check_connect_url(connect: str) -> None:
    """Raise ``ValueError`` unless ``connect`` is a rerun URL (``rerun://``, ``rerun+http://``
    or ``rerun+https://``)."""
    if not str(connect).startswith(("rerun://", "rerun+http://", "rerun+https://")):
        raise ValueError("connect must be a rerun URL such as "
                         f"rerun+http://127.0.0.1:9876/proxy, got {connect!r}")


def check_can_spawn() -> None:
    """Raise :class:`ViewerUnavailableError` unless a viewer could be spawned here (a
    display, and a ``rerun`` executable on PATH)."""
    import shutil

    if not has_display():
        raise ViewerUnavailableError(
            "cannot spawn the rerun viewer: no display ($DISPLAY and $WAYLAND_DISPLAY are "
            "unset). Save to a file instead (--save FILE.rrd) and open it where there is a "
            "screen with `rerun FILE.rrd`, or stream to a viewer elsewhere (--connect URL).")
    if shutil.which("rerun") is None:
        # rerun-sdk's spawn looks on PATH only; a virtualenv's bin folder may not be on it.
        here = os.path.dirname(sys.executable)
        hint = (f" (there is one in {here}: activate the virtualenv or add it to PATH)"
                if shutil.which("rerun", path=here) else " (it comes with rerun-sdk)")
        raise ViewerUnavailableError("cannot spawn the rerun viewer: no `rerun` executable "
                                     f"on PATH{hint}")


def stream(recording: rr.RecordingStream | None) -> Any:
    """``recording``, or rerun's global recording when None (an error when there is none)."""
    if recording is not None:
        return recording
    rerun = rerun_sdk()
    rec = rerun.get_global_data_recording()
    if rec is None:
        raise ValueError("recording is None and there is no global rerun recording; pass "
                         "recording=meshgrasp.viz.open_recording(...) or call rr.init first")
    return rec


