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

:func:`load_description` builds the :class:`~meshgrasp.gripper.ParallelJawGripper`;
:func:`preset` the bundled hands (``meshgrasp/data/grippers/*.json``).
"""

from __future__ import annotations

import difflib
import json
import math
import pathlib
from typing import Any

from meshgrasp._checks import check_positive

__all__ = ["DESCRIPTION_FORMAT", "GRASPGEN_NAMES", "PRESET_FILES", "data_dir",
           "check_same_gripper", "graspgen_name", "gripper_label", "load_description",
           "parse_links", "parse_mujoco", "preset",
           "same_geometry"]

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


def parse_links(where: str, value: Any) -> tuple[Any, ...]:
    from meshgrasp.gripper.parallel_jaw import Link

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


def parse_mujoco(where: str, value: Any, base: pathlib.Path | None) -> Any:
    from meshgrasp.gripper.parallel_jaw import MujocoModel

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


def load_description(source: str | pathlib.Path | dict[str, Any], *,
                     base: str | pathlib.Path | None = None,
                     where: str | None = None) -> Any:
    """The gripper a description file (or its parsed JSON object) describes.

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
    ParallelJawGripper

    Raises
    ------
    ValueError
        Naming the key that is missing, unknown or wrong, and the file.

    Examples
    --------
    >>> from meshgrasp.gripper.description import data_dir, load_description
    >>> g = load_description(data_dir() / "robotiq_2f85.json")
    >>> g.name, g.max_width, g.tcp_offset, g.force_limit
    ('robotiq-2f85', 0.085, 0.1303, 235.0)
    """
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

    if isinstance(source, dict):
        d, where = source, where or "gripper description"
        folder = None if base is None else pathlib.Path(base)
    else:
        path = pathlib.Path(source)
        where = where or f"gripper description {path}"
        try:
            d = json.loads(path.read_text(encoding="utf-8"))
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
    try:
        return ParallelJawGripper(**fields, links=parse_links(f"{where}: links",
                                                         d.get("links", [])),
                                  name=name, force_limit=force,
                                  mujoco=parse_mujoco(f"{where}: mujoco", d.get("mujoco"),
                                                 folder))
    except (TypeError, ValueError) as exc:
        if str(exc).startswith(where):
            raise
        raise ValueError(f"{where}: {exc}") from None


def preset(name: str) -> Any:
    """The bundled gripper ``name`` (a key of :data:`PRESET_FILES`).

    Examples
    --------
    >>> from meshgrasp.gripper.description import preset
    >>> preset("robotiq-2f140").max_width
    0.1286
    """
    if name not in PRESET_FILES:
        near = difflib.get_close_matches(str(name), list(PRESET_FILES), n=1, cutoff=0.6)
        raise ValueError(f"gripper preset must be one of {', '.join(PRESET_FILES)}, got "
                         f"{name!r}" + (f" (did you mean {near[0]!r}?)" if near else ""))
    return load_description(data_dir() / PRESET_FILES[name])


def same_geometry(a: Any, b: Any) -> bool:
    """Whether two grippers have the same hand: every size, link and the opening (their
    names, force limits and MuJoCo models aside)."""
    strip = ("name", "force_limit", "mujoco")
    da = {k: v for k, v in a.to_dict().items() if k not in strip}
    db = {k: v for k, v in b.to_dict().items() if k not in strip}
    return da == db


def _preset_of(gripper: Any) -> str | None:
    """The preset with the hand of ``gripper`` (its name first), None when none has it."""
    name = getattr(gripper, "name", None)
    if name in PRESET_FILES:
        return str(name)
    return next((key for key in PRESET_FILES if same_geometry(gripper, preset(key))), None)


def gripper_label(gripper: Any) -> str:
    """What messages call a gripper: its name, else the preset with its hand, else
    ``"a custom hand (max_width W m)"``.

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.gripper.description import gripper_label
    >>> gripper_label(ParallelJawGripper()), gripper_label(ParallelJawGripper(max_width=0.05))
    ('panda', 'a custom hand (max_width 0.05 m)')
    """
    name = getattr(gripper, "name", None)
    if name:
        return str(name)
    return _preset_of(gripper) or f"a custom hand (max_width {gripper.max_width:g} m)"


def graspgen_name(gripper: Any) -> str:
    """The name GraspGen gives ``gripper`` (``franka_panda``, ``robotiq_2f_85``,
    ``robotiq_2f_140``): a preset's, or the preset with the same hand; otherwise the
    gripper's own name, else ``"custom"``.

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.gripper.description import graspgen_name, preset
    >>> graspgen_name(ParallelJawGripper()), graspgen_name(preset("robotiq-2f85"))
    ('franka_panda', 'robotiq_2f_85')
    """
    key = _preset_of(gripper)
    if key is not None:
        return GRASPGEN_NAMES[key]
    return getattr(gripper, "name", None) or "custom"


def check_same_gripper(recorded: Any, given: Any, *, where: str,
                       allow: bool = False) -> None:
    """Refuse to evaluate grasps made for one hand with another.

    Parameters
    ----------
    recorded : ParallelJawGripper or None
        The gripper a file records (None: it records none, nothing to check).
    given : ParallelJawGripper
        The gripper asked for.
    where : str
        The file, for the message.
    allow : bool
        Accept a different hand (the command's ``--other-gripper``).

    Raises
    ------
    ValueError
        The two hands differ and ``allow`` is False.
    """
    if recorded is None or allow or same_geometry(recorded, given):
        return
    raise ValueError(f"gripper: {where} was made for {gripper_label(recorded)}, not for "
                     f"{gripper_label(given)}; its poses are the other hand's (TCP offset "
                     f"{recorded.tcp_offset:g} m vs {given.tcp_offset:g} m); pass "
                     "--other-gripper to evaluate them with this gripper anyway")
