"""Gripper description files: one JSON file says everything meshgrasp needs of a hand.

A description (``docs/grippers.md`` documents the format) gives, in the gripper's BASE
frame (:mod:`meshgrasp.frames`: ``+z`` approaches, ``x`` closes, poses are
object-from-base):

- ``frame``: the TCP offset (base origin to grasp centre along ``+z``), the approach and
  closing axes (meshgrasp's convention, ``"+z"`` and ``"x"``: a hand described in another
  frame is rotated into this one first);
- ``opening``: the largest and smallest distance between the pads;
- ``fingers``: the finger box whose inner face is the pad (thickness along ``x``, width
  along ``y``, length along ``z``, and how far the fingertips reach beyond the TCP);
- ``palm``: the palm box and its gap behind the finger bases;
- ``links``: the rest of the open hand's collision geometry, boxes of the ``+x`` side at
  full opening (mirrored in ``x`` for the other side), each fixed to the palm or moving
  with its finger;
- ``force_limit``: the grasp force, newtons per finger;
- ``mujoco``: the hand's MuJoCo model for physics (an MJCF file, its two finger slide
  joints and its two pad geoms).

:func:`description_fields` reads one (the fields of a
:class:`~meshgrasp.gripper.ParallelJawGripper`);
:func:`meshgrasp.gripper.parallel_jaw.load_description` builds the gripper and
:func:`meshgrasp.gripper.parallel_jaw.preset` the bundled hands
(``meshgrasp/data/grippers/*.json``); :mod:`meshgrasp.gripper.identity` tells hands apart.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import pathlib
from typing import Any

import numpy as np

from meshgrasp._checks import check_positive

__all__ = ["DESCRIPTION_FORMAT", "GRASPGEN_NAMES", "PRESET_FILES", "Link", "MujocoModel",
           "data_dir", "description_fields", "parse_links", "parse_mujoco"]

#: The ``format`` a description file names (the version of this module's reader).
DESCRIPTION_FORMAT = "meshgrasp-gripper/1"

#: Bundled presets: name -> description file in :func:`data_dir`.
PRESET_FILES = {"panda": "panda.json", "robotiq-2f85": "robotiq_2f85.json",
                "robotiq-2f140": "robotiq_2f140.json"}

#: How GraspGen names each preset (its ``config/grippers/<name>.yaml``), for exports.
GRASPGEN_NAMES = {"panda": "franka_panda", "robotiq-2f85": "robotiq_2f_85",
                  "robotiq-2f140": "robotiq_2f_140"}

_TOP_KEYS = ("format", "name", "description", "sources", "frame", "opening", "fingers",
             "palm", "links", "force_limit", "mujoco")
_SECTION_KEYS = {
    "frame": ("tcp_offset", "approach", "closing"),
    "opening": ("max_width", "min_width"),
    "fingers": ("thickness", "width", "length", "contact_depth"),
    "palm": ("length", "width", "depth", "gap"),
    "mujoco": ("mjcf", "joints", "pads"),
}
_LINK_KEYS = ("name", "size", "center", "ry_deg", "moves")


def data_dir() -> pathlib.Path:
    """The folder of the bundled description files and MJCF models."""
    return pathlib.Path(__file__).resolve().parent.parent / "data" / "grippers"


@dataclasses.dataclass(frozen=True)
class Link:
    """A box of the open hand beyond the pads and the palm (a knuckle, a linkage bar).

    Given for the ``+x`` side of the fully open hand in the base frame; the ``-x`` side
    is its mirror image in ``x``.

    Attributes
    ----------
    name : str
    size : (3,) float, metres
        Full side lengths along the box's own axes.
    center : (3,) float, metres
        Box centre in the base frame; for a link that ``moves``, its ``x`` is measured from
        its pad's inner face (which lies at ``x = w/2`` at opening ``w``), so that it rides
        with the pad at any opening (a ``--max-width`` too).
    ry_deg : float, degrees
        Rotation of the box about the base frame's ``y`` axis (a planar linkage bar leans
        in the ``x z`` plane); its ``z`` axis is ``(sin, 0, cos)`` of the angle.
    moves : bool
        Moves with its finger (a distal link: shifted along ``x`` as the pad closes) or
        stays with the palm (a proximal link on a fixed pivot).
    """

    name: str
    size: tuple[float, float, float]
    center: tuple[float, float, float]
    ry_deg: float = 0.0
    moves: bool = False

    def transform(self, offset: float = 0.0, mirror: bool = False) -> np.ndarray:
        """Base-from-box transform: ``(4, 4)``, the ``+x`` box moved ``offset`` metres
        along ``+x`` (a moving link: by half the opening), or its mirror image in ``x``."""
        a = np.radians(self.ry_deg)
        t = np.eye(4)
        t[:3, :3] = [[np.cos(a), 0.0, np.sin(a)], [0.0, 1.0, 0.0],
                     [-np.sin(a), 0.0, np.cos(a)]]
        t[:3, 3] = (self.center[0] + offset, self.center[1], self.center[2])
        if mirror:
            m = np.diag([-1.0, 1.0, 1.0])
            # M R M keeps a rotation about y (with the angle negated), M t mirrors x
            t[:3, :3] = m @ t[:3, :3] @ m
            t[0, 3] = -t[0, 3]
        return t

    def to_dict(self) -> dict[str, Any]:
        """The link as a description file writes it."""
        return {"name": self.name, "size": list(self.size), "center": list(self.center),
                "ry_deg": self.ry_deg, "moves": self.moves}


@dataclasses.dataclass(frozen=True)
class MujocoModel:
    """Where a gripper's MuJoCo model is and which of its elements close it.

    Attributes
    ----------
    mjcf : str
        The MJCF file: absolute, or a file name in ``meshgrasp/data/grippers``
        (:func:`data_dir`).
    joints : (str, str)
        The slide joints of the ``-x`` and ``+x`` fingers (positive = closing).
    pads : (str, str)
        The geoms of the two pads (``-x`` finger's, then ``+x`` finger's).
    """

    mjcf: str
    joints: tuple[str, str] = ("slide_left", "slide_right")
    pads: tuple[str, str] = ("finger_left", "finger_right")

    def path(self) -> pathlib.Path:
        """The MJCF file (a bare name is looked up in the bundled models)."""
        p = pathlib.Path(self.mjcf)
        return p if p.is_absolute() else data_dir() / p

    def to_dict(self) -> dict[str, Any]:
        """The model as a description file writes it."""
        return {"mjcf": self.mjcf, "joints": list(self.joints), "pads": list(self.pads)}



def _keys(where: str, d: Any, known: tuple[str, ...], required: tuple[str, ...] = ()
          ) -> dict[str, Any]:
    if not isinstance(d, dict):
        raise ValueError(f"{where} must be a JSON object, got {type(d).__name__}")
    unknown = sorted(set(d) - set(known))
    if unknown:
        hints = []
        for key in unknown:
            near = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
            hints.append(f"{key!r} (did you mean {near[0]!r}?)" if near else repr(key))
        raise ValueError(f"{where}: unknown keys {', '.join(hints)}; known: "
                         f"{', '.join(known)}")
    missing = [k for k in required if k not in d]
    if missing:
        raise ValueError(f"{where}: missing {', '.join(repr(k) for k in missing)}")
    return d


def _vector3(where: str, value: Any) -> tuple[float, float, float]:
    n = 3
    if (not isinstance(value, list) or len(value) != n
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       and math.isfinite(v) for v in value)):
        raise ValueError(f"{where} must be a list of {n} finite numbers (metres), got "
                         f"{value!r}")
    return float(value[0]), float(value[1]), float(value[2])


def parse_links(where: str, value: Any) -> tuple[Link, ...]:
    """The ``links`` of a description (a list of boxes), validated."""
    if not isinstance(value, list):
        raise ValueError(f"{where} must be a list of boxes, got {type(value).__name__}")
    out = []
    for i, item in enumerate(value):
        at = f"{where}[{i}]"
        d = _keys(at, item, _LINK_KEYS, ("size", "center"))
        size = _vector3(f"{at}.size", d["size"])
        if min(size) <= 0:
            raise ValueError(f"{at}.size must be > 0 (full side lengths, metres), got "
                             f"{list(size)}")
        moves = d.get("moves", False)
        if not isinstance(moves, bool):
            raise ValueError(f"{at}.moves must be true or false, got {moves!r}")
        ry = d.get("ry_deg", 0.0)
        if isinstance(ry, bool) or not isinstance(ry, (int, float)) or not math.isfinite(ry):
            raise ValueError(f"{at}.ry_deg must be a finite number (degrees), got {ry!r}")
        name = d.get("name", f"link{i}")
        if not isinstance(name, str):
            raise ValueError(f"{at}.name must be a string, got {name!r}")
        out.append(Link(name=name, size=size, center=_vector3(f"{at}.center", d["center"]),
                        ry_deg=float(ry), moves=moves))
    return tuple(out)


def parse_mujoco(where: str, value: Any, base: pathlib.Path | None) -> MujocoModel | None:
    """The ``mujoco`` section of a description, validated; a relative ``mjcf`` found in
    ``base`` becomes absolute (a bundled model keeps its bare name)."""
    if value is None:
        return None
    d = _keys(where, value, _SECTION_KEYS["mujoco"], ("mjcf",))
    mjcf = d["mjcf"]
    if not isinstance(mjcf, str) or not mjcf:
        raise ValueError(f"{where}.mjcf must be a file name, got {mjcf!r}")
    names = {}
    for key, default in (("joints", ("slide_left", "slide_right")),
                         ("pads", ("finger_left", "finger_right"))):
        v = d.get(key, list(default))
        if (not isinstance(v, list) or len(v) != 2
                or not all(isinstance(s, str) and s for s in v)):
            raise ValueError(f"{where}.{key} must name two MJCF elements (the -x finger's, "
                             f"then the +x finger's), got {v!r}")
        names[key] = (v[0], v[1])
    path = pathlib.Path(mjcf)
    if (not path.is_absolute() and base is not None and (base / path).is_file()
            and (base / path).resolve() != (data_dir() / path).resolve()):
        mjcf = str((base / path).resolve())  # a bundled model keeps its bare name
    return MujocoModel(mjcf=mjcf, joints=names["joints"], pads=names["pads"])


def description_fields(source: str | pathlib.Path | dict[str, Any], *,
                       base: str | pathlib.Path | None = None,
                       where: str | None = None) -> tuple[dict[str, Any], str]:
    """The :class:`~meshgrasp.gripper.ParallelJawGripper` fields a description file (or
    its parsed JSON object) gives, validated
    (:func:`meshgrasp.gripper.parallel_jaw.load_description` builds the gripper).

    Parameters
    ----------
    source : path-like or dict
        A description file (JSON, ``format`` ``"meshgrasp-gripper/1"``) or its content.
    base : path-like, optional
        Folder a relative ``mujoco.mjcf`` is found in (default: the file's folder; for a
        dict, relative names are kept, then looked up in :func:`data_dir`).
    where : str, optional
        What the messages call the description (default: the file, or "gripper
        description" for a dict).

    Returns
    -------
    fields : dict
        Keyword arguments of ``ParallelJawGripper``.
    where : str
        What messages call the description.

    Raises
    ------
    ValueError
        Naming the key that is missing, unknown or wrong, and the file.

    Examples
    --------
    >>> from meshgrasp.gripper.description import data_dir, description_fields
    >>> fields, _ = description_fields(data_dir() / "robotiq_2f85.json")
    >>> fields["name"], fields["max_width"], fields["tcp_offset"], fields["force_limit"]
    ('robotiq-2f85', 0.085, 0.1303, 235.0)
    """
    if isinstance(source, dict):
        d, where = source, where or "gripper description"
        folder = None if base is None else pathlib.Path(base)
    else:
        path = pathlib.Path(source)
        where = where or f"gripper description {path}"
        try:
            d = json.loads(path.read_text(encoding="utf-8-sig"))
        except (OSError, UnicodeDecodeError) as exc:
            raise ValueError(f"{where} cannot be read ({exc})") from None
        except json.JSONDecodeError as exc:
            raise ValueError(f"{where} is not valid JSON ({exc})") from None
        folder = path.resolve().parent if base is None else pathlib.Path(base)
    d = _keys(where, d, _TOP_KEYS, ("format", "frame", "opening", "fingers", "palm"))
    if d["format"] != DESCRIPTION_FORMAT:
        raise ValueError(f"{where}: format must be {DESCRIPTION_FORMAT!r}, got "
                         f"{d['format']!r}")
    sec = {k: _keys(f"{where}: {k}", d[k], _SECTION_KEYS[k])
           for k in ("frame", "opening", "fingers", "palm")}
    frame = sec["frame"]
    if frame.get("approach", "+z") != "+z" or frame.get("closing", "x") != "x":
        raise ValueError(f"{where}: frame: meshgrasp's gripper frame approaches along "
                         "'+z' and closes along 'x'; got approach "
                         f"{frame.get('approach')!r}, closing {frame.get('closing')!r} "
                         "(rotate the geometry into that frame)")
    name = d.get("name")
    if name is not None and (not isinstance(name, str) or not name):
        raise ValueError(f"{where}: name must be a non-empty string, got {name!r}")
    force = d.get("force_limit")
    if force is not None:
        force = check_positive(f"{where}: force_limit", force, unit="N")
    fields = {"tcp_offset": frame.get("tcp_offset", 0.0),
              "max_width": sec["opening"].get("max_width"),
              "min_width": sec["opening"].get("min_width", 0.0)}
    for key, field in (("thickness", "finger_thickness"), ("width", "finger_width"),
                       ("length", "finger_length"), ("contact_depth", "contact_depth")):
        fields[field] = sec["fingers"].get(key)
    for key, field in (("length", "palm_length"), ("width", "palm_width"),
                       ("depth", "palm_depth"), ("gap", "palm_gap")):
        fields[field] = sec["palm"].get(key, 0.0 if key == "gap" else None)
    missing = [k for k, v in fields.items() if v is None]
    if missing:
        raise ValueError(f"{where}: missing {', '.join(missing)}")
    fields.update(links=parse_links(f"{where}: links", d.get("links", [])), name=name,
                  force_limit=force,
                  mujoco=parse_mujoco(f"{where}: mujoco", d.get("mujoco"), folder))
    return fields, where
