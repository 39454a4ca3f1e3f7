"""``meshgrasp generate``: a grasp dataset over an object set, parallel and resumable."""

from __future__ import annotations

import argparse
import sys

from meshgrasp.commands import _options

RESUME_HINT = "run the same command again to resume (finished objects are kept)"

# Library parameter names -> this command's option destinations, for error messages
# (meshgrasp.cli.cli_words).
CLI_NAMES = {"out_dir": "out"}

HELP = "sample and score grasps on every object of a set: one HDF5 file per object"

DESCRIPTION = """\
Sample and score grasps on every object of a set and write a dataset folder:

  DIR/grasps/KEY.h5     one file per object, in ACRONYM's HDF5 layout, read by ACRONYM's
                        load_grasps / load_mesh(f, mesh_root_dir=ROOT) as they are:
                        grasps/transforms (n,4,4) object-from-gripper-BASE (gripper/tcp_offset
                        along +z to the grasp centre), grasps/qualities/flex/object_in_gripper
                        (force closure, or the physics check: NOT a FleX simulation),
                        grasps/qualities/{force_closure,epsilon}, grasps/widths,
                        grasps/contacts, object/file (relative to the mesh root),
                        object/scale, gripper/...
  DIR/manifest.json     parameters, package versions, seed, every object and its status,
                        mesh_root (and mesh_root_relative to DIR)
  DIR/failures.jsonl    every object that failed and why (bad mesh, timeout, worker crash)

OBJECTS are mesh files (.obj .stl .ply .off .glb .gltf), folders (searched recursively),
quoted glob patterns ('meshes/**/*.obj'), or manifest files: a .json list of paths or of
{"file": ..., "scale": ..., "friction": ..., "key": ...}, a .csv with a 'file' column and
optional 'scale', 'friction', 'key' columns, or a .txt with one path per line. Paths in a
manifest are relative to it; a manifest's per-object scale/friction wins over --scale and
--friction, which set it for every other object. An object's KEY is its path below the
folder or glob root it was found under (else its file name), without the suffix, or the
manifest's 'key'; keys must be unique.

A bad object never stops the run: it is recorded and the rest go on. Stop the run at any
time (Ctrl-C, kill): only the objects in flight are lost. Run the same command again to
resume: finished objects (their file exists) are skipped, the rest (failed ones too) are
done; other parameters on an existing DIR are refused unless --overwrite. The output is
the same whatever --workers, the executor or interruptions: each object's random
generator comes from --seed and the object's key.

With --executor dask the workers read the meshes and write the files themselves: DIR and
the meshes must be on a filesystem every worker sees at the same path. The scheduler's
dashboard link is printed once; the run follows the cluster as workers join and leave,
and waits (saying so) while none is connected, at most --timeout seconds if given.

A progress bar on stderr shows objects done, grasps per second and the ETA; a summary
table follows at the end. An object on which the sampler finds no grasp (too big for the
gripper, say) is finished with status "no grasps" (no_grasps in manifest.json), not
"generated". Exit status: 0 when every object finished, 1 when any object failed, timed
out or crashed its worker, 3 when none failed but no object has a grasp (see the README's
"Exit codes").

Examples:
  meshgrasp generate assets/ --out data/ --count 200 --workers 2
  meshgrasp generate objects.csv --out data/ --friction 0.4 --timeout 120
  meshgrasp generate 'meshes/**/*.obj' --out data/ --scale 0.001      (meshes in mm)
  meshgrasp generate assets/ --out /shared/data/ --executor dask --scheduler tcp://head:8786
  meshgrasp export data/ --parquet data/grasps.parquet
"""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``generate`` and its options."""
    p = subparsers.add_parser("generate", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("objects", nargs="+", metavar="OBJECTS",
                   help="mesh files, folders, glob patterns or manifest files")
    p.add_argument("--out", required=True, metavar="DIR", help="dataset folder (resumed if "
                   "it exists)")
    _options.add(p, "--count", dest="grasps_per_object")
    _options.add(p, "--sampler")
    p.add_argument("--contacts", type=int, default=3, metavar="CONTACTS",
                   help="contacts per set with --sampler contacts, at most 64 (default: 3; "
                   ">= 7 with --friction 0, frictionless fixtures)")
    _options.add(p, *_options.SAMPLING, "--mesh-root")
    p.add_argument("--density", type=float, default=None, metavar="KG_M3",
                   help="object density, kg/m^3: stores object/density, mass and inertia "
                   "(ACRONYM's keys) with each file (default: none stored)")
    _options.add(p, "--workers", "--executor")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address, e.g. tcp://host:8786 (default: a local "
                   "cluster of --workers processes)")
    p.add_argument("--decompose", action="store_true",
                   help="convex decomposition with CoACD at load (cached on disk)")
    p.add_argument("--timeout", type=float, default=None, metavar="SECONDS",
                   help="time allowed per object; a slower object is recorded as a timeout "
                   "(with dask, also the longest wait while no worker is connected; "
                   "default: no limit)")
    p.add_argument("--overwrite", action="store_true",
                   help="regenerate everything, even if DIR holds grasps made with other "
                   "parameters")
    _options.add(p, "--no-progress")
    p.add_argument("--metrics", default=None, metavar="LIST",
                   help="extra quality columns, comma-separated: robust (probability of "
                   "force closure under pose/friction noise; a perturbed pose whose open "
                   "gripper collides fails; robust:score scores it anyway, as Dex-Net does, "
                   "robust:skip leaves it out), resistance (multiples of the "
                   "weight held with bounded finger forces), linf (L-infinity epsilon); "
                   "see docs/quality.md")
    p.add_argument("--physics", action="store_true",
                   help="also label every grasp in MuJoCo (pip install 'meshgrasp[physics]';"
                   " see `meshgrasp simulate --help`)")
    _options.add(p, "--protocol")
    p.add_argument("--physics-trials", type=int, default=1, metavar="K",
                   help="with --physics: trials per grasp, each with its own pose noise, 1 "
                   "to 100 (default: 1); the label is the first, physics_held_fraction the "
                   "share that held")
    p.add_argument("--physics-also", default=None, metavar="PROTOCOLS",
                   help="with --physics: other protocols (comma-separated) run as many "
                   "times: they count in physics_held_fraction, not in the label")
    _options.add(p, "--hull")
    return p


def run(args: argparse.Namespace) -> int:
    """Generate the dataset and print its summary; the exit status (module DESCRIPTION)."""
    import logging

    from meshgrasp.dataset import generate

    if args.executor == "dask":  # the scheduler, its dashboard link and the cluster's size
        logging.getLogger("meshgrasp.dataset.executors").setLevel(
            min(logging.INFO, logging.getLogger().getEffectiveLevel()))

    _options.fill_fallbacks(args, "friction")  # object files record none
    gripper = None
    jaw_only = {"--max-width": args.max_width, "--approach-angles": args.approach_angles}
    if args.sampler != "antipodal":
        given = [name for name, value in jaw_only.items() if value is not None]
        if given:
            raise ValueError(f"{', '.join(given)}: only with --sampler antipodal")
    elif args.gripper is not None or args.max_width is not None:
        import dataclasses

        from meshgrasp.gripper.parallel_jaw import gripper_from_spec

        gripper = gripper_from_spec(args.gripper)
        if args.max_width is not None:
            gripper = dataclasses.replace(gripper, max_width=args.max_width)
    options = {name: value for name, value in (("torsion", args.torsion),
                                               ("num_edges", args.num_edges),
                                               ("approach_angles", args.approach_angles))
               if value is not None}
    if args.negatives:  # 0 keeps the parameters (and resumed datasets) as before
        from meshgrasp.sampling.negatives import check_fraction

        if args.sampler != "antipodal":
            raise ValueError("--negatives needs --sampler antipodal")
        options["negatives"] = check_fraction("negatives", args.negatives)
    summary = generate(args.objects, args.out, grasps_per_object=args.grasps_per_object,
                       sampler=args.sampler, contacts=args.contacts, gripper=gripper,
                       workers=args.workers, executor=args.executor, scheduler=args.scheduler,
                       seed=args.seed, scale=args.scale, friction=args.friction,
                       sampler_options=options or None, mesh_root=args.mesh_root,
                       density=args.density,
                       decompose=args.decompose, timeout=args.timeout,
                       overwrite=args.overwrite, progress=not args.no_progress,
                       physics=args.protocol if args.physics else None,
                       physics_hull=bool(args.hull),
                       physics_trials=args.physics_trials,
                       physics_also=args.physics_also,
                       metrics=args.metrics)
    print(summary.table())
    print(f"dataset: {summary.out_dir}")
    if summary.failures:
        print(f"failures: {summary.out_dir / 'failures.jsonl'}", file=sys.stderr)
        return 1
    if summary.dataset_grasps == 0:
        print(f"meshgrasp generate: no object of the set has any grasp (status no_grasps in "
              f"{summary.out_dir / 'manifest.json'})", file=sys.stderr)
        return 3
    return 0
