"""``meshgrasp evaluate``: score one grasp given as contact points and normals, or a file of
gripper poses closed on a mesh (:func:`meshgrasp.evaluate.poses.evaluate_poses`)."""

from __future__ import annotations

import argparse
import json
from importlib import resources
from pathlib import Path
from typing import Any

from meshgrasp.commands import _options

HELP = ("score one grasp (contacts and normals in a JSON file), or a file of gripper poses "
        "on a mesh (--poses FILE --mesh MESH): closure, epsilon, GraspNet's friction metric")

DESCRIPTION = """\
Score one grasp: build its wrench matrix, decide force closure (linearized cones, and
the true Coulomb cones), and measure its Ferrari-Canny epsilon.

The grasp is a JSON file with:
  points                 (n, 3) contact points, metres (or (n, 2) for a planar grasp)
  normals                (n, 3) unit normals pointing INTO the object
  friction               Coulomb coefficient mu (0: frictionless contacts), or a list
                         of one per contact
  torsion                soft-finger torsional coefficient gamma, metres (0: point contact)
  num_edges              edges of each linearized friction cone
  center                 reference point for torques (the centre of mass), metres
  characteristic_length  torques are divided by it, metres
Options given on the command line override the file. Without FILE, the bundled example
(three fingertips on a 10 cm cube) is scored.

Poses (--poses FILE --mesh MESH): each gripper pose (object-from-gripper, the gripper's
base frame: +z approaches, x closes, metres) is closed on the mesh: the fully open gripper
is checked for collision (flagged, not scored), each finger's pad closes along x until it
touches, the pad points within 4 mm of the first touch (the pad settled) form its contact
patch, and the patches are scored: force closure and epsilon at --friction (default 0.5),
and the smallest friction coefficient of GraspNet's grid 0.2, 0.4, ..., 1.2 at which the
grasp is force closure. Prints the success rate at each grid coefficient (of all poses:
collisions and misses fail), GraspNet-style average precision when the file carries
scores, and the agreement with the file's labels when it carries labels.
FILE: an ACRONYM or meshgrasp .h5 (grasps/transforms), a GraspGen .json
(grasps.transforms), a GraspNet (n, 17) .npy array (object frame), or an .npz with
poses/transforms. The mesh's scale defaults to the one the file records (ACRONYM and
GraspGen store object/scale), the gripper to the one the file stores, else the default.
See docs/evaluate.md.

Examples:
  meshgrasp evaluate
  meshgrasp evaluate my_grasp.json --friction 0.3 --num-edges 16
  meshgrasp evaluate --poses mug.h5 --mesh assets/mug.obj
  meshgrasp evaluate --poses predictions.npy --mesh mug.obj --pad point --json
"""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``evaluate`` and its options."""
    p = subparsers.add_parser("evaluate", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", nargs="?", type=Path, default=None,
                   help="grasp JSON file (default: the bundled example)")
    _options.add(p, "--friction", "--torsion", "--num-edges", "--json")
    g = p.add_argument_group("poses on a mesh")
    g.add_argument("--poses", type=Path, default=None, metavar="FILE",
                   help="a file of gripper poses (.h5, .json, .npy, .npz; see above)")
    _options.add(g, "--mesh", "--mesh-root", "--scale", "--gripper")
    g.add_argument("--other-gripper", action="store_true",
                   help="evaluate a file's poses with --gripper even where the file records "
                        "another hand (refused otherwise: the poses place that hand's TCP)")
    g.add_argument("--pad", choices=("finger", "point"), default="finger",
                   help="finger: each finger's whole inner face closes (default); point: "
                        "one closing line through the grasp centre (Dex-Net, GraspNet and "
                        "the antipodal sampler's contact model)")
    g.add_argument("--object-id", type=int, default=None, metavar="ID",
                   help="GraspNet arrays: evaluate the rows of this object id only (default: "
                        "every row)")
    g.add_argument("--top-k", type=int, default=50, metavar="K",
                   help="ranks averaged by the average precision (default 50, GraspNet's)")
    g.add_argument("--no-epsilon", action="store_true",
                   help="skip epsilon (one convex hull per closure grasp, the slow part)")
    g.add_argument("--out", type=Path, default=None, metavar="FILE.npz",
                   help="write the per-pose results (collides, contact, widths, "
                        "force_closure, epsilon, min_friction, ...) to an .npz file")
    return p


def _read_grasp(path: Path | None) -> dict[str, Any]:
    if path is None:
        text = resources.files("meshgrasp.data").joinpath("example_grasp.json").read_text()
        return json.loads(text)
    if not path.is_file():
        raise FileNotFoundError(f"file: no such grasp file: {path}")
    from meshgrasp.dataset.objectsets import MESH_SUFFIXES

    hint = ("; a file of gripper poses goes with --poses FILE --mesh MESH"
            if path.suffix.lower() in POSE_SUFFIXES else
            "; a mesh goes with --mesh MESH beside --poses FILE, or sample grasps on it: "
            f"meshgrasp sample {path}" if path.suffix.lower() in MESH_SUFFIXES else "")
    try:
        grasp = json.loads(path.read_text(encoding="utf-8-sig"))
    except UnicodeDecodeError:
        raise ValueError(f"file: {path} is not a JSON grasp file (it is not UTF-8 text)"
                         f"{hint}") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"file: {path} is not valid JSON ({exc}){hint}") from None
    if not isinstance(grasp, dict):
        raise ValueError(f"file: {path} must hold a JSON object with points and normals, got "
                         f"a {type(grasp).__name__}{hint}")
    return grasp


#: Suffixes of the pose files `--poses` reads (an error reading one as FILE points there).
POSE_SUFFIXES = (".h5", ".hdf5", ".npy", ".npz")


def _is_number(value: Any, integer: bool = False) -> bool:
    return (isinstance(value, int | float) and not isinstance(value, bool)
            and (not integer or float(value).is_integer()))


def _file_value(grasp: dict[str, Any], key: str, default: Any, *, per_contact: bool = False,
                integer: bool = False, vector: bool = False) -> Any:
    """The grasp file's entry ``key`` (``default`` when absent), refused by name unless it
    is a number (``integer``: a whole one), or with ``per_contact`` a list of one number
    per contact, or with ``vector`` null or a list of numbers; the statics check ranges
    and lengths."""
    value = grasp.get(key, default)
    numbers = isinstance(value, list) and len(value) > 0 and all(map(_is_number, value))
    if vector:
        if value is None or numbers:
            return value
        want = "null or a list of coordinates (metres)"
    elif _is_number(value, integer) or (per_contact and numbers):
        return int(value) if integer else value
    else:
        want = ("a whole number" if integer else "a number") + (
            " or a list of one number per contact" if per_contact else "")
    raise ValueError(f"file: the grasp's {key} must be {want}, got {value!r}")


def run(args: argparse.Namespace) -> int:
    """Score the grasp and print the verdict; returns the exit status."""
    if args.poses is not None:
        if args.file is not None:
            raise ValueError("give either FILE (one contact grasp) or --poses FILE, not both")
        from meshgrasp.commands._evaluate_poses import run_poses

        return run_poses(args)
    for name in ("mesh", "mesh_root", "scale", "gripper", "object_id", "out"):
        if getattr(args, name) is not None:
            raise ValueError(f"--{name.replace('_', '-')} needs --poses")
    from meshgrasp.evaluate.contacts import contact_report

    grasp = _read_grasp(args.file)
    for key in ("points", "normals"):
        if key not in grasp:
            raise ValueError(f"file: the grasp needs a {key!r} entry")
    options = {
        "friction": _file_value(grasp, "friction", 0.0, per_contact=True)
        if args.friction is None else args.friction,
        "torsion": _file_value(grasp, "torsion", 0.0) if args.torsion is None else args.torsion,
        "num_edges": _file_value(grasp, "num_edges", 8, integer=True)
        if args.num_edges is None else args.num_edges,
    }
    result = contact_report(grasp["points"], grasp["normals"], **options,
                            center=_file_value(grasp, "center", None, vector=True),
                            characteristic_length=_file_value(
                                grasp, "characteristic_length", 1.0))
    closure = result["force_closure"]
    if args.json:
        from meshgrasp._strict_json import dumps as json_dumps

        print(json_dumps(result, indent=2))
        return 0
    if "description" in grasp:
        print(grasp["description"])
    print(f"contacts:              {result['contacts']} "
          f"(mu={options['friction']}, gamma={options['torsion']}, "
          f"{options['num_edges']} cone edges)")
    rows, columns = result["wrench_matrix_shape"]
    print(f"wrench matrix:         {rows} x {columns}")
    print(f"force closure:         {'yes' if closure else 'no'}")
    if "force_closure_exact_cones" in result:
        print(f"  with true cones:     {'yes' if result['force_closure_exact_cones'] else 'no'}")
    print(f"epsilon (Ferrari-Canny L1): {result['epsilon']:.6g}")
    if not closure:
        print(f"signed epsilon:        {result['signed_epsilon']:.6g} "
              "(minus the distance from the origin to the wrench hull)")
    print(f"hull volume:           {result['volume']:.6g}")
    return 0
