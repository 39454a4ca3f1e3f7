"""``meshgrasp generate``: a grasp dataset over an object set, parallel and resumable."""

from __future__ import annotations

import argparse
import sys

HELP = "sample and score grasps on every object of a set: one HDF5 file per object"

DESCRIPTION = """\
Sample and score grasps on every object of a set and write a dataset folder:

  DIR/grasps/KEY.h5     one file per object, in ACRONYM's HDF5 layout
                        (grasps/transforms (n,4,4), grasps/qualities/{force_closure,epsilon},
                        grasps/widths, grasps/contacts, object/file, object/scale, gripper/...)
  DIR/manifest.json     parameters, package versions, seed, every object and its status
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

A progress bar on stderr shows objects done, grasps per second and the ETA; a summary
table follows at the end. Exit status 1 when any object failed.

Examples:
  meshgrasp generate assets/ --out data/ --grasps-per-object 200 --workers 2
  meshgrasp generate objects.csv --out data/ --friction 0.4 --timeout 120
  meshgrasp generate 'meshes/**/*.obj' --out data/ --scale 0.001      (meshes in mm)
  meshgrasp generate assets/ --out data/ --executor dask --scheduler tcp://head:8786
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
    p.add_argument("--grasps-per-object", type=int, default=100, metavar="N",
                   help="collision-free grasps wanted per object (antipodal; fewer when an "
                   "object has fewer) or contact sets per object (default: 100)")
    p.add_argument("--sampler", choices=("antipodal", "contacts"), default="antipodal",
                   help="antipodal: parallel-jaw grasps; contacts: n-finger contact sets "
                   "(default: antipodal)")
    p.add_argument("--contacts", type=int, default=3, metavar="CONTACTS",
                   help="contacts per set with --sampler contacts (default: 3; >= 7 with "
                   "--friction 0, frictionless fixtures)")
    p.add_argument("--gripper", default=None, metavar="SPEC",
                   help="gripper preset name, JSON object or JSON file (default: panda)")
    p.add_argument("--workers", type=int, default=1, metavar="WORKERS",
                   help="worker processes (default: 1)")
    p.add_argument("--executor", choices=("process", "dask", "serial"), default="process",
                   help="process: a local process pool; dask: a Dask cluster (pip install "
                   "'meshgrasp[dask]'); serial: in this process (default: process)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address, e.g. tcp://host:8786 (default: a local "
                   "cluster of --workers processes)")
    p.add_argument("--seed", type=int, default=0, metavar="SEED",
                   help="global seed (default: 0)")
    p.add_argument("--scale", type=float, default=None, metavar="FACTOR",
                   help="source units to metres, e.g. 0.001 for millimetres (default: 1)")
    p.add_argument("--friction", type=float, default=0.5, metavar="MU",
                   help="Coulomb friction coefficient, > 0 (0 only with --sampler contacts"
                   " and --contacts 7 or more) (default: 0.5)")
    p.add_argument("--decompose", action="store_true",
                   help="convex decomposition with CoACD at load (cached on disk)")
    p.add_argument("--timeout", type=float, default=None, metavar="SECONDS",
                   help="time allowed per object; a slower object is recorded as a timeout")
    p.add_argument("--overwrite", action="store_true",
                   help="regenerate everything, even if DIR holds grasps made with other "
                   "parameters")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def run(args: argparse.Namespace) -> int:
    """Generate the dataset and print its summary; 0 when every object succeeded, else 1."""
    from meshgrasp.dataset import generate

    gripper = None
    if args.sampler == "antipodal" and args.gripper is not None:
        from meshgrasp.grippers import gripper_from_spec

        gripper = gripper_from_spec(args.gripper)
    summary = generate(args.objects, args.out, grasps_per_object=args.grasps_per_object,
                       sampler=args.sampler, contacts_per_set=args.contacts, gripper=gripper,
                       workers=args.workers, executor=args.executor, scheduler=args.scheduler,
                       seed=args.seed, scale=args.scale, friction=args.friction,
                       decompose=args.decompose, timeout=args.timeout,
                       overwrite=args.overwrite, progress=not args.no_progress)
    print(summary.table())
    print(f"dataset: {summary.out_dir}")
    if summary.failures:
        print(f"failures: {summary.out_dir / 'failures.jsonl'}", file=sys.stderr)
    return 0 if not summary.failures else 1
