"""``meshgrasp sample``: sample and score parallel-jaw grasps on one mesh."""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

from meshgrasp.commands import _options

#: Grasps wanted by default, the same for every command's ``--count``
DEFAULT_COUNT = _options.DEFAULT_COUNT

# Library parameter names -> this command's option destinations, for error messages
# (meshgrasp.cli.cli_words).
CLI_NAMES = {"save": "rrd"}

HELP = "sample collision-free antipodal grasps on a mesh and score them (closure, epsilon)"

DESCRIPTION = """\
Sample parallel-jaw grasps on a mesh and score them.

For each random surface point, rays are cast inside its friction cone to find the
opposite contact; pairs that fit the gripper's opening and whose axis lies inside both
friction cones become grasp axes; the gripper is placed at --approach-angles orientations
about each axis; poses where the fully open gripper touches the object are dropped; the
rest are scored with two soft-finger contacts: force closure (linearized cones) and the
Ferrari-Canny epsilon quality (torques divided by the object's characteristic length).

Units are metres (use --scale for meshes in other units, e.g. --scale 0.001 for mm).

Gripper pose convention (as in the output file's grasps/transforms, ACRONYM's and
GraspGen's): object-from-gripper-BASE, +z approaches, x closes; the grasp centre is
gripper/tcp_offset along +z from the base origin (contact 0 at (-w/2, 0, tcp_offset),
contact 1 at (+w/2, 0, tcp_offset)). The default gripper is the Franka Panda hand as
ACRONYM models it (8 cm opening, tcp_offset 0.1034 m).

Prints a summary: the object (faces, characteristic length, bounding-box extents),
candidates tried (poses), collision-free, force closure, epsilon quantiles and seconds
per stage (load, the sampler's stages and its total, write, and the total of them all).
With --out the grasps are written best first to an HDF5 file in ACRONYM's layout
(grasps/transforms, grasps/qualities/..., object/, gripper/, meta/); read it with
meshgrasp.formats.graspfile.read_grasp_file. A name ending in .npz writes a plain numpy archive
instead (arrays named like the Grasps fields).

Exit status 0 when grasps were found, 3 when none were (the summary and any --out file
are still written: a file with no grasps), 2 for bad options or unwritable outputs.

Examples:
  meshgrasp sample assets/mug.obj
  meshgrasp sample assets/mug.obj --count 1000 --friction 0.3 --seed 1 --out mug.h5
  meshgrasp sample part.stl --scale 0.001 --gripper robotiq-2f85 --rrd part.rrd
  meshgrasp sample box.obj --gripper '{"max_width": 0.05, "finger_length": 0.03}'
"""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``sample`` and its options."""
    p = subparsers.add_parser("sample", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mesh", type=Path, metavar="MESH",
                   help="mesh file (OBJ, STL, PLY, OFF, GLB, ...), metres unless --scale")
    _options.add(p, "--count", *_options.SAMPLING)
    p.add_argument("--decompose", action="store_true",
                   help="convex decomposition with CoACD (cached on disk): tighter solid "
                        "checks for open meshes")
    p.add_argument("--out", type=Path, default=None, metavar="FILE",
                   help="write the grasps, best first (.h5 HDF5, or .npz)")
    _options.add(p, "--rrd", "--json")
    return p


def _quantiles(values: Any) -> dict[str, float]:
    import numpy as np

    values = np.asarray(values, dtype=np.float64)
    if len(values) == 0:
        return {}
    qs = np.nanquantile(values, [0.0, 0.25, 0.5, 0.75, 1.0])
    return dict(zip(("min", "q25", "median", "q75", "max"), map(float, qs), strict=True))


def _write(path: Path, grasps: Any, obj: Any, gripper: Any, params: dict[str, Any]) -> Path:
    from meshgrasp.formats.graspfile import write_grasp_file
    from meshgrasp.formats.graspnpz import write_grasp_npz

    path.parent.mkdir(parents=True, exist_ok=True)  # checked writable before sampling
    if path.suffix.lower() == ".npz":
        return write_grasp_npz(path, grasps, gripper=gripper, params=params)
    return write_grasp_file(path, grasps, obj=obj, gripper=gripper, params=params)


def summary_text(summary: dict[str, Any]) -> str:
    """The human-readable summary printed by ``meshgrasp sample``."""
    c = summary["counts"]
    extents = " x ".join(f"{e:.3g}" for e in summary["extents"])
    lines = [f"object        {summary['object']}  ({summary['faces']} faces, "
             f"{'watertight' if summary['watertight'] else 'open'}, characteristic length "
             f"{summary['characteristic_length']:.3g} m, extents {extents} m)",
             f"gripper       max width {summary['gripper']['max_width']:.4g} m, friction "
             f"{summary['friction']:g}, torsion {summary['torsion']:.4g} m, "
             f"{summary['num_edges']} cone edges, ray engine {summary['ray_engine']}",
             f"surface points {c['surface_samples']}, antipodal pairs {c['antipodal_pairs']}",
             f"candidates tried {c['candidates']}, collision-free {c['collision_free']}, "
             f"returned {c['returned']}, force closure {c['force_closure_returned']} "
             f"({100.0 * c['force_closure_returned'] / max(c['returned'], 1):.1f} %)"
             + (f", negatives drawn {c['negatives']}" if c.get("negatives") else "")]
    q = summary["epsilon"]
    if q:
        lines.append("epsilon       " + "  ".join(f"{k} {v:.4g}" for k, v in q.items()))
    lines.append("seconds       " + "  ".join(f"{k.replace('_', ' ')} {v:.3f}" for k, v in
                                              summary["seconds"].items()))
    if summary.get("out"):
        lines.append(f"wrote         {summary['out']}")
    if summary.get("rrd"):
        lines.append(f"recording     {summary['rrd']}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Sample, score, print the summary and write the outputs; returns the exit status."""
    import numpy as np

    from meshgrasp._checks import check_int
    from meshgrasp._strict_json import dumps as json_dumps
    from meshgrasp.gripper.parallel_jaw import gripper_from_spec
    from meshgrasp.mesh.objects import load_object
    from meshgrasp.outputs import check_distinct_outputs, check_output_file, spec_file
    from meshgrasp.sampling.antipodal import (
        check_antipodal_options,
        default_torsion,
        sample_antipodal_grasps,
    )

    if args.mesh.is_dir():
        raise ValueError(f"MESH: {args.mesh} is a folder, not a mesh file (for every mesh "
                         f"in it: meshgrasp generate {args.mesh} --out DIR)")
    if not args.mesh.is_file():
        raise FileNotFoundError(f"MESH: no such file: {args.mesh}")
    # a bare mesh records no friction, cone edges or scale: the shared fallbacks
    _options.fill_fallbacks(args, "friction", "num_edges", "approach_angles", "scale")
    # Before sampling: a result that cannot be written is lost. No output replaces an
    # input or the other output.
    check_distinct_outputs({"out": args.out, "rrd": args.rrd})
    inputs = {"MESH": args.mesh, "--gripper": spec_file(args.gripper)}
    for name in ("out", "rrd"):
        if getattr(args, name) is not None:
            check_output_file(name, getattr(args, name), inputs=inputs)
    # the suffix picks the writer (.npz, else HDF5): another would be HDF5 under its name
    if args.out is not None and args.out.suffix.lower() not in (".h5", ".hdf5", ".npz"):
        raise ValueError(f"out must name a .h5, .hdf5 or .npz file, got {str(args.out)!r}")
    if args.rrd is not None and args.rrd.suffix != ".rrd":
        raise ValueError(f"rrd must name an .rrd file, got {str(args.rrd)!r}")
    check_int("seed", args.seed, minimum=0)  # numpy's own message names no parameter
    # the sampler's options before the mesh is read (the sampler checks them again)
    check_antipodal_options(args.count, friction=args.friction, torsion=args.torsion,
                            num_edges=args.num_edges, approach_angles=args.approach_angles,
                            negatives=args.negatives)
    gripper = gripper_from_spec(args.gripper)
    if args.max_width is not None:
        gripper = dataclasses.replace(gripper, max_width=args.max_width)
    t0 = time.perf_counter()
    obj = load_object(args.mesh, scale=args.scale, decompose=args.decompose,
                      gripper_width=gripper.max_width)
    t_load = time.perf_counter() - t0
    torsion = args.torsion
    grasps, stats = sample_antipodal_grasps(
        obj, gripper, args.count, friction=args.friction, torsion=torsion,
        num_edges=args.num_edges, approach_angles=args.approach_angles, rng=args.seed,
        negatives=args.negatives, return_stats=True)
    if torsion is None:
        torsion = default_torsion(gripper, args.friction)
    grasps = grasps.sorted_best_first()
    params = {"count": args.count, "friction": args.friction, "torsion": torsion,
              "num_edges": args.num_edges, "approach_angles": args.approach_angles,
              "seed": args.seed, "scale": args.scale, "decompose": args.decompose,
              "negatives": args.negatives}
    # The sampler's own "total" leaves out load and write: name it so, and add a total
    # of every stage once the outputs are written.
    seconds = {"load": t_load, **{("sampler_total" if k == "total" else k): v
                                  for k, v in stats.seconds.items()}}
    summary: dict[str, Any] = {
        "object": obj.name, "faces": int(len(obj.mesh.faces)), "watertight": obj.watertight,
        "characteristic_length": float(obj.characteristic_length),
        "extents": [float(e) for e in obj.mesh.extents],  # bounding box x, y, z, metres
        "gripper": gripper.to_dict(), "friction": args.friction, "torsion": torsion,
        "num_edges": args.num_edges, "ray_engine": stats.ray_engine,
        "counts": {"surface_samples": stats.surface_samples,
                   "antipodal_pairs": stats.antipodal_pairs, "candidates": stats.candidates,
                   "collision_free": stats.collision_free, "returned": stats.returned,
                   "force_closure_returned": int(np.sum(grasps.force_closure)),
                   "negatives": stats.negatives},
        "epsilon": _quantiles(grasps.epsilon), "seconds": seconds}
    if args.out is not None:
        t1 = time.perf_counter()
        summary["out"] = str(_write(args.out, grasps, obj, gripper, params))
        seconds["write"] = time.perf_counter() - t1
    seconds["total"] = time.perf_counter() - t0
    if args.rrd is not None:
        summary["rrd"] = str(_record(args.rrd, obj, grasps, gripper, params, args.friction))
    print(json_dumps(summary, indent=2, default=str) if args.json else summary_text(summary))
    if not len(grasps):
        print(f"meshgrasp sample: no grasps found on {obj.name} (exit status 3): "
              f"{stats.antipodal_pairs} antipodal pairs fit the gripper's opening "
              f"({gripper.max_width:g} m), {stats.collision_free} poses were collision-free",
              file=sys.stderr)
        return 3
    return 0


def _record(path: Path, obj: Any, grasps: Any, gripper: Any, params: dict[str, Any],
            friction: float) -> Path:
    """Save a rerun recording of the object and its grasps (the best 50 drawn together)."""
    from meshgrasp import viz

    path.parent.mkdir(parents=True, exist_ok=True)  # checked writable before sampling
    with viz.open_recording(save=path) as recording:
        viz.log_grasp_scene(obj, grasps, gripper, summary=params, friction=friction,
                            max_grasps=50, recording=recording)
    return path
