"""``meshgrasp export``: every grasp of a dataset as one Parquet table."""

from __future__ import annotations

import argparse

HELP = "write every grasp of a dataset folder to one Parquet file"

DESCRIPTION = """\
Write every grasp of a dataset folder (made by `meshgrasp generate`) to one Parquet
table, one row per grasp, for pyarrow, pandas, polars or DuckDB. Needs pyarrow
(pip install 'meshgrasp[parquet]'); pandas, polars and DuckDB are not meshgrasp
dependencies. A dataset with no grasps yet gives a file with the same columns and no rows.

Columns: object (the object's key), grasp (index in its file), scale, friction,
force_closure, epsilon, contacts and normals (k*3 floats, row-major), and for
parallel-jaw grasps pose (16 floats: the row-major 4x4 object-from-gripper transform)
and width (metres). Only finished objects have rows (failed or unfinished ones have no
file), so a dataset can be exported while `meshgrasp generate` still runs on it. The same
table as numpy columns, in Python: meshgrasp.dataset.load(DIR).

Examples:
  meshgrasp export data/ --parquet data/grasps.parquet
  python -c "import pyarrow.parquet as pq; print(pq.read_table('data/grasps.parquet'))"
  # these two need pandas or DuckDB installed (not meshgrasp dependencies):
  python -c "import pandas; print(pandas.read_parquet('data/grasps.parquet').describe())"
  duckdb -c "SELECT object, avg(epsilon) FROM 'data/grasps.parquet' GROUP BY object"
"""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``export`` and its options."""
    p = subparsers.add_parser("export", help=HELP, description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dir", metavar="DIR", help="dataset folder written by `meshgrasp generate`")
    p.add_argument("--parquet", required=True, metavar="FILE", help="Parquet file to write")
    return p


def run(args: argparse.Namespace) -> int:
    """Export the dataset; returns the exit status."""
    import pyarrow.parquet as pq

    from meshgrasp.dataset import export_parquet

    path = export_parquet(args.dir, args.parquet)
    meta = pq.read_metadata(path)
    note = " (the dataset has no grasps yet: the columns, no rows)" if not meta.num_rows else ""
    print(f"wrote {meta.num_rows} grasps to {path}{note}")
    return 0
