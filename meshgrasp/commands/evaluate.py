"""``meshgrasp evaluate``: score one grasp given as contact points and normals."""

from __future__ import annotations

import argparse
import json
from importlib import resources
from pathlib import Path
from typing import Any

HELP = "score one grasp (contacts and normals in a JSON file): verdict and epsilon"

DESCRIPTION = """\
Score one grasp: build its wrench matrix, decide force closure (linearized cones, and
the true Coulomb cones), and measure its Ferrari-Canny epsilon.

The grasp is a JSON file with:
  points                 (n, 3) contact points, metres (or (n, 2) for a planar grasp)
  normals                (n, 3) unit normals pointing INTO the object
  friction               Coulomb coefficient mu (0: frictionless contacts)
  torsion                soft-finger torsional coefficient gamma, metres (0: point contact)
  num_edges              edges of each linearized friction cone
  center                 reference point for torques (the centre of mass), metres
  characteristic_length  torques are divided by it, metres
Options given on the command line override the file. Without FILE, the bundled example
(three fingertips on a 10 cm cube) is scored.

Example:
  meshgrasp evaluate
  meshgrasp evaluate my_grasp.json --friction 0.3 --num-edges 16
"""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``evaluate`` and its options."""
    p = subparsers.add_parser("evaluate", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", nargs="?", type=Path, default=None,
                   help="grasp JSON file (default: the bundled example)")
    p.add_argument("--friction", type=float, default=None, metavar="MU",
                   help="override mu (>= 0)")
    p.add_argument("--torsion", type=float, default=None, metavar="GAMMA",
                   help="override gamma, metres (>= 0)")
    p.add_argument("--num-edges", type=int, default=None, metavar="EDGES",
                   help="override cone edges (>= 3)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    return p


def _read_grasp(path: Path | None) -> dict[str, Any]:
    if path is None:
        text = resources.files("meshgrasp.data").joinpath("example_grasp.json").read_text()
        return json.loads(text)
    if not path.is_file():
        raise FileNotFoundError(f"file: no such grasp file: {path}")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"file: {path} is not valid JSON ({exc})") from exc


def run(args: argparse.Namespace) -> int:
    """Score the grasp and print the verdict; returns the exit status."""
    import numpy as np

    from meshgrasp import (
        epsilon_quality,
        is_force_closure,
        is_force_closure_exact,
        volume_quality,
        wrench_matrix,
    )

    grasp = _read_grasp(args.file)
    for key in ("points", "normals"):
        if key not in grasp:
            raise ValueError(f"file: the grasp needs a {key!r} entry")
    options = {
        "friction": grasp.get("friction", 0.0) if args.friction is None else args.friction,
        "torsion": grasp.get("torsion", 0.0) if args.torsion is None else args.torsion,
        "num_edges": grasp.get("num_edges", 8) if args.num_edges is None else args.num_edges,
    }
    frame = {"center": grasp.get("center"),
             "characteristic_length": grasp.get("characteristic_length", 1.0)}
    points, normals = np.asarray(grasp["points"], float), np.asarray(grasp["normals"], float)
    W = wrench_matrix(points, normals, **options, **frame)
    closure = bool(is_force_closure(W))
    result = {
        "contacts": len(points),
        "wrench_matrix_shape": list(W.shape),
        "force_closure": closure,
        "epsilon": float(epsilon_quality(W)),
        "signed_epsilon": float(epsilon_quality(W, signed=True)),
        "volume": float(volume_quality(W)),
        **options,
    }
    if points.shape[-1] == 3 and options["friction"] > 0:
        result["force_closure_exact_cones"] = bool(is_force_closure_exact(
            points, normals, friction=options["friction"], torsion=options["torsion"], **frame))
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    if "description" in grasp:
        print(grasp["description"])
    print(f"contacts:              {result['contacts']} "
          f"(mu={options['friction']}, gamma={options['torsion']}, "
          f"{options['num_edges']} cone edges)")
    print(f"wrench matrix:         {W.shape[0]} x {W.shape[1]}")
    print(f"force closure:         {'yes' if closure else 'no'}")
    if "force_closure_exact_cones" in result:
        print(f"  with true cones:     {'yes' if result['force_closure_exact_cones'] else 'no'}")
    print(f"epsilon (Ferrari-Canny L1): {result['epsilon']:.6g}")
    if not closure:
        print(f"signed epsilon:        {result['signed_epsilon']:.6g} "
              "(minus the distance from the origin to the wrench hull)")
    print(f"hull volume:           {result['volume']:.6g}")
    return 0
