"""``meshgrasp export``: a dataset as one Parquet table, GraspGen JSON or GraspNet arrays."""

from __future__ import annotations

import argparse

# Library parameter names -> this command's option destinations, for error messages
# (meshgrasp.cli.cli_words).
CLI_NAMES = {"path": "parquet", "out_dir": "dir"}

HELP = "export a dataset folder: one Parquet table, GraspGen JSON or GraspNet arrays"

DESCRIPTION = """\
Export the grasps of a dataset folder (made by `meshgrasp generate`). One flag per format;
give one or more. Only finished objects are exported (failed or unfinished ones have no
file), so a dataset can be exported while `meshgrasp generate` still runs on it. A grasp
file that cannot be read (truncated, damaged) stops the export with an error naming it;
`meshgrasp generate` run again on the folder makes that object anew.

--parquet FILE    one table, one row per grasp, for pyarrow, pandas, polars or DuckDB
                  (needs pyarrow: pip install 'meshgrasp[parquet]'). Columns: object (the
                  key), grasp (index in its file), pair (the contact pair's index in its
                  object: the approach angles of one pair share it and its epsilon),
                  scale, friction, force_closure, object_in_gripper (the success label),
                  epsilon, contacts and normals (k*3 floats, row-major), and for
                  parallel-jaw grasps pose (16 floats: the row-major 4x4
                  object-from-gripper-BASE transform, ACRONYM's frame), tcp_offset (base
                  origin to grasp centre along the pose's +z, metres) and width (metres).
                  The file's key-value metadata holds the frame, units, gripper, mesh root
                  and label source (meshgrasp:frame, meshgrasp:units, ...). Parquet has
                  no fixed-size list type: DuckDB reads pose as DOUBLE[] with 16 values
                  per row; cast it with pose::DOUBLE[16].
--graspgen DIR    GraspGen's per-object JSON (DIR/KEY.json): object.file (relative to the
                  dataset's mesh root), object.scale, grasps.transforms (object-from-
                  gripper-base, GraspGen's frame too), grasps.object_in_gripper,
                  grasps.contact_locations (n x 2 x 3).
--graspnet DIR    GraspNet-1Billion's (n, 17) grasp arrays (DIR/KEY.npy, read by
                  graspnetAPI.GraspGroup(path)): score (= epsilon), width, height, depth,
                  rotation (9), translation (3), object_id; GraspNet's frame: approach
                  along x, width along y, the jaws closing depth beyond the origin, so
                  rotation = [z, x, y] of our pose and translation = pose origin +
                  (tcp_offset - depth) * z (depth: its palm at our finger bases,
                  0.0174 m for the Franka hand; docs/interop.md).
                  DIR/objects.json maps object ids to keys and mesh files.

--only-closure and --min-epsilon E keep only force-closure grasps / grasps with
epsilon >= E, in every format. The same table as numpy columns, in Python:
meshgrasp.dataset.load(DIR). docs/interop.md has the frames and a training recipe.

Examples:
  meshgrasp export data/ --parquet data/grasps.parquet
  meshgrasp export data/ --graspgen data/graspgen --graspnet data/graspnet --only-closure
  python -c "import pyarrow.parquet as pq; print(pq.read_table('data/grasps.parquet'))"
  # these need pandas or DuckDB (not meshgrasp dependencies): pip install pandas duckdb
  python -c "import pandas; print(pandas.read_parquet('data/grasps.parquet').describe())"
  python -c "import duckdb; duckdb.sql(\\"SELECT object, count(DISTINCT pair) AS pairs, \
avg(epsilon) AS eps FROM 'data/grasps.parquet' GROUP BY object\\").show()"
  python -c "import duckdb; duckdb.sql(\\"SELECT pose::DOUBLE[16] AS pose, width \
FROM 'data/grasps.parquet' WHERE force_closure LIMIT 3\\").show()"
"""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``export`` and its options."""
    p = subparsers.add_parser("export", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dir", metavar="DIR", help="dataset folder written by `meshgrasp generate`")
    p.add_argument("--parquet", default=None, metavar="FILE", help="Parquet file to write")
    p.add_argument("--graspgen", default=None, metavar="GRASPGEN_DIR",
                   help="folder for GraspGen's per-object JSON files")
    p.add_argument("--graspnet", default=None, metavar="GRASPNET_DIR",
                   help="folder for GraspNet's (n, 17) grasp arrays (.npy)")
    p.add_argument("--only-closure", action="store_true",
                   help="export force-closure grasps only")
    p.add_argument("--min-epsilon", type=float, default=None, metavar="E",
                   help="export grasps with epsilon >= E only (default: every grasp)")
    return p


def run(args: argparse.Namespace) -> int:
    """Export the dataset; returns the exit status."""
    if args.parquet is None and args.graspgen is None and args.graspnet is None:
        raise ValueError("give at least one of --parquet FILE, --graspgen DIR, "
                         "--graspnet DIR")
    from meshgrasp.dataset.tables import check_min_epsilon

    # the filter before the dataset is read (check_export_outputs reads its manifest)
    filters = {"only_closure": args.only_closure,
               "min_epsilon": check_min_epsilon(args.min_epsilon)}
    # Every output before any is written: none over the dataset's own files nor over a
    # file another export writes (each export checks its file names again, before writing).
    from meshgrasp.dataset.exports import check_export_outputs

    check_export_outputs(args.dir, parquet=args.parquet, graspgen=args.graspgen,
                         graspnet=args.graspnet)
    if args.parquet is not None:
        import pyarrow.parquet as pq

        from meshgrasp.dataset import export_parquet

        path = export_parquet(args.dir, args.parquet, **filters)
        meta = pq.read_metadata(path)
        note = (" (no grasps to export: the columns, no rows)" if not meta.num_rows
                else "")
        print(f"wrote {meta.num_rows} grasps to {path}{note}")
    if args.graspgen is not None:
        from meshgrasp.dataset.exports import export_graspgen

        files = export_graspgen(args.dir, args.graspgen, **filters, name="graspgen")
        print(f"wrote {len(files)} GraspGen files to {args.graspgen}")
    if args.graspnet is not None:
        from meshgrasp.dataset.exports import export_graspnet

        files = export_graspnet(args.dir, args.graspnet, **filters, name="graspnet")
        print(f"wrote {len(files)} GraspNet arrays to {args.graspnet}")
    return 0
