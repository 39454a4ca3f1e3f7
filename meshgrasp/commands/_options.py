"""The command line's shared options, each declared once (docs/glossary.md).

An option that two or more commands take is declared here, in :data:`SHARED`, and added
to a command's parser with :func:`add` (several at once, e.g. the :data:`SAMPLING` group
that ``sample`` and ``generate`` share): the same spelling means the same thing, with the
same type, default and help, in every command. Choices come from the library's own
constants (:data:`~meshgrasp.dataset.options.SAMPLERS`,
:data:`~meshgrasp.dataset.executors.EXECUTORS`, :data:`~meshgrasp.physics.protocols.PROTOCOLS`).

Where an input records a value of its own (a grasp or pose file's friction or object
scale, a manifest's per-object scale), the shared default is ``None``: "the input's value,
else the fallback in :data:`FALLBACKS`". A command whose input records none fills the
fallback in with :func:`fill_fallbacks`, so ``None`` never reaches the library.

Old spellings stay as hidden aliases (:data:`ALIASES`): they parse to the same
destination and are left out of ``--help``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from meshgrasp.dataset.executors import EXECUTORS
from meshgrasp.dataset.options import SAMPLERS
from meshgrasp.physics.protocols import PROTOCOLS

__all__ = ["ALIASES", "DEFAULT_COUNT", "FALLBACKS", "NOT_SHARED", "OWN_MEANING", "SAMPLING",
           "SHARED", "add", "fill_fallbacks"]

#: grasps per object when --count is not given (sample, view, generate)
DEFAULT_COUNT = 200

#: destination -> the value a ``None`` default stands for where the input records none
FALLBACKS: dict[str, Any] = {"friction": 0.5, "num_edges": 8, "approach_angles": 8,
                             "scale": 1.0}

#: option -> its argparse keywords (all but ``dest``): the one declaration
SHARED: dict[str, dict[str, Any]] = {
    "--count": dict(
        type=int, default=DEFAULT_COUNT, metavar="N",
        help=f"grasps wanted per object, 1 to 100,000 (default {DEFAULT_COUNT}): collision-free "
             "parallel-jaw grasps (fewer when an object has fewer; sampling stops when "
             "found or after max(2000, 200*N) surface points), or contact sets with "
             "generate --sampler contacts"),
    "--rrd": dict(
        type=Path, default=None, metavar="FILE.rrd",
        help="write a rerun recording of the object and its grasps to this file"),
    "--gripper": dict(
        default=None, metavar="SPEC",
        help="gripper: a preset (panda [default], robotiq-2f85, robotiq-2f140), a "
             "gripper description file (docs/grippers.md), or a JSON object or file of "
             "ParallelJawGripper fields (metres); a grasp or pose file's own gripper when "
             "it records one"),
    "--max-width": dict(
        type=float, default=None, metavar="METRES",
        help="override the gripper's largest opening, metres (parallel-jaw grasps; "
             "default: the gripper's own)"),
    "--friction": dict(
        type=float, default=None, metavar="MU",
        help="Coulomb friction coefficient mu (default 0.5, or the input file's); "
             "> 0, except 0 for generate --sampler contacts with --contacts 7 or more "
             "and for evaluate's single grasp"),
    "--torsion": dict(
        type=float, default=None, metavar="GAMMA",
        help="soft-finger torsional coefficient gamma, metres (default: the input file's, "
             "else (2/3)*MU*finger_width/4 for parallel-jaw grasps, 1.75 mm for the panda "
             "at MU 0.5, and 0 for contact sets)"),
    "--num-edges": dict(
        type=int, default=None, metavar="EDGES",
        help="edges of each linearized friction cone, 3 to 256 (default: the input "
             "file's, else 8)"),
    "--approach-angles": dict(
        type=int, default=None, metavar="ANGLES",
        help="gripper orientations tried about each contact axis, 1 to 360 "
             "(parallel-jaw grasps; default 8)"),
    "--negatives": dict(
        type=float, default=0.0, metavar="FRACTION",
        help="at least this fraction of each object's grasps are negatives: "
             "collision-free poses that fail (approach along the surface normal, random "
             "roll and standoff, jaws closed on the mesh), drawn ACRONYM-style and "
             "labelled like the rest (parallel-jaw grasps; default 0)"),
    "--seed": dict(
        type=int, default=0, metavar="SEED",
        help="random seed: the same seed gives the same grasps, pose noise and labels "
             "(default 0)"),
    "--scale": dict(
        type=float, default=None, metavar="FACTOR",
        help="factor from the mesh's units to metres, e.g. 0.001 for millimetres "
             "(default: the scale the input records, a pose file's object scale or a "
             "manifest's per-object scale, else 1)"),
    "--mesh": dict(
        type=Path, default=None, metavar="MESH",
        help="the object's mesh, when the path stored in the file does not resolve here"),
    "--mesh-root": dict(
        default=None, metavar="ROOT",
        help="folder the relative object paths of grasp files, pose files and manifests "
             "are under (ACRONYM's mesh_root_dir; default: searched beside the file, in "
             "the dataset's mesh roots and the working directory; generate: the folder "
             "the objects were found under)"),
    "--workers": dict(
        type=int, default=1, metavar="WORKERS",
        help="worker processes, 1 to 256 (default 1)"),
    "--protocol": dict(
        choices=PROTOCOLS, default="shake",
        help="physics protocol: what happens after the fingers close (default shake)"),
    "--hull": dict(
        action="store_true",
        help="physics (simulate, generate --physics, view --replay): a non-convex object "
             "collides as its convex hull (warns with how much of it the mesh fills) "
             "instead of its convex parts (CoACD, cached; the default)"),
    "--json": dict(action="store_true", help="print the result as JSON"),
    "--no-progress": dict(action="store_true", help="no progress bar"),
    "--sampler": dict(
        choices=SAMPLERS, default=SAMPLERS[0],
        help="antipodal: parallel-jaw grasps; contacts: n-finger contact sets "
             f"(default {SAMPLERS[0]})"),
    "--executor": dict(
        choices=EXECUTORS, default=EXECUTORS[0],
        help="process: a local process pool; dask: a Dask cluster (pip install "
             "'meshgrasp[dask]'); serial: in this process (default process)"),
}

#: The options of a grasp-sampling run (the parameters its grasp files record), in
#: ``--help`` order: ``sample`` and ``generate`` take all of them, after ``--count``.
SAMPLING: tuple[str, ...] = ("--gripper", "--max-width", "--friction", "--torsion",
                             "--num-edges", "--approach-angles", "--negatives", "--seed",
                             "--scale")

#: option -> old spellings that still parse (hidden from --help); glossary says why
ALIASES: dict[str, tuple[str, ...]] = {"--count": ("--grasps-per-object",),
                                       "--rrd": ("--save",)}

#: options several commands take with a meaning of their own per command, and why
NOT_SHARED: dict[str, str] = {
    "--out": "where the command writes its own output: a grasp file (sample), a dataset "
             "folder (generate), per-pose results (evaluate --poses)",
    "--overwrite": "replace what is there: a whole dataset made with other parameters "
                   "(generate), labels made with the same settings (simulate)",
    "--decompose": "CoACD at load for the solid checks (sample, generate); the physics "
                   "collision as convex parts, the default, against --hull (simulate)",
}


#: (command, option) -> why that command's shared-name option means something else
OWN_MEANING: dict[tuple[str, str], str] = {
    ("scene", "--count"): "scenes to make (the issue's `scene --count N`), not grasps per "
                          "object; scene's --grasps-per-object is that",
}


class _OldSpelling(argparse.Action):
    """Store the value, and note in ``namespace.spelled`` (destination -> option) that
    the old spelling was used, so that an error names the option as it was typed."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        setattr(namespace, self.dest, values)
        namespace.spelled = {**getattr(namespace, "spelled", {}), self.dest: option_string}


def add(parser: argparse.ArgumentParser | argparse._ArgumentGroup, *options: str,
        dest: str | None = None) -> list[argparse.Action]:
    """Add the shared ``options`` (and their hidden old spellings) to ``parser``, in order.

    Parameters
    ----------
    parser : argparse.ArgumentParser or argument group
        Where the options go (a group keeps ``--help``'s sections and exclusions).
    *options : str
        Keys of :data:`SHARED`, e.g. ``"--friction"``, or a group such as
        ``*SAMPLING``; at least one.
    dest : str, optional
        The attribute a single option parses to, where a command's code names it
        otherwise (``generate``'s ``--count`` is ``grasps_per_object``); default
        argparse's. Only with one option.

    Returns
    -------
    list of argparse.Action
        The options' actions, in the order given.

    Raises
    ------
    ValueError
        No option, an option that is not in :data:`SHARED`, or ``dest`` with several.
    """
    if not options:
        raise ValueError("options: name at least one shared option")
    if dest is not None and len(options) != 1:
        raise ValueError(f"dest: {dest!r} names one option's attribute, got "
                         f"{len(options)} options")
    for option in options:
        if option not in SHARED:
            raise ValueError(f"option: {option!r} is not a shared option "
                             f"(one of {', '.join(sorted(SHARED))})")
    return [_add_one(parser, option, dest) for option in options]


def _add_one(parser: argparse.ArgumentParser | argparse._ArgumentGroup, option: str,
             dest: str | None) -> argparse.Action:
    """Add one checked shared ``option`` and its hidden old spellings."""
    keywords: dict[str, Any] = dict(SHARED[option])
    if dest is not None:
        keywords["dest"] = dest
    action = parser.add_argument(option, **keywords)
    for alias in ALIASES.get(option, ()):
        # same destination and type; SUPPRESS keeps it out of --help and leaves the
        # default to the option itself
        hidden: dict[str, Any] = {**SHARED[option], "dest": action.dest,
                                  "default": argparse.SUPPRESS, "help": argparse.SUPPRESS,
                                  "action": _OldSpelling}
        parser.add_argument(alias, **hidden)
    return action


def fill_fallbacks(args: argparse.Namespace, *names: str) -> argparse.Namespace:
    """``args`` with each of ``names`` left at ``None`` set to its :data:`FALLBACKS` value.

    For a command whose input records none of these values (a bare mesh).
    """
    for name in names:
        if getattr(args, name) is None:
            setattr(args, name, FALLBACKS[name])
    return args
