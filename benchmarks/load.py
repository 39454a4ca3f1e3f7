"""load_object on large meshes against trimesh's own load and watertight check.

For each clean watertight mesh (tori of 10k to 1M faces, and the 327,680- and 1,310,720-face
icospheres of issue 8), written once as a binary PLY file in a temporary folder, in the same
process:

  trimesh   ``trimesh.load(path)`` (its default processing, which merges vertices) and
            ``mesh.is_watertight``
  ours      ``meshgrasp.load_object(path)``

Time is the best of ``--repeat`` runs of each, alternated; the ratio is ours / trimesh.
Peak memory is tracemalloc's peak during one more call of each (numpy's arrays are traced;
native allocations inside fcl, qhull or embree are not, and none of those run at load),
next to the size of the loaded mesh's own vertex and face arrays. ``--deferred`` also times
what load_object no longer does up front: the convex hull (first ``obj.parts``) and the fcl
BVH (first collision query).

  python benchmarks/load.py                 # the table, printed
  python benchmarks/load.py --quick         # 10k and 100k faces only
  python benchmarks/load.py --deferred --write   # also write benchmarks/load_results.md
"""

from __future__ import annotations

import argparse
import gc
import logging
import os
import pathlib
import platform
import sys
import tempfile
import time
import tracemalloc

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import trimesh  # noqa: E402

from meshgrasp.mesh.objects import load_object  # noqa: E402

# (name, constructor): tori of 2 * major * minor faces (14 cm across, 4 cm thick), and the
# icospheres the issue measured (20 * 4**k faces; 7 cm across, within the default
# gripper's 8 cm opening, so no size warning).
MESHES = [
    ("torus-10k", lambda: _torus(100, 50)),
    ("torus-30k", lambda: _torus(173, 87)),
    ("torus-100k", lambda: _torus(316, 158)),
    ("torus-300k", lambda: _torus(548, 274)),
    ("icosphere-327k", lambda: trimesh.creation.icosphere(subdivisions=7, radius=0.035)),
    ("torus-1M", lambda: _torus(1000, 500)),
    ("icosphere-1.3M", lambda: trimesh.creation.icosphere(subdivisions=8, radius=0.035)),
]
QUICK = ("torus-10k", "torus-100k")


def _torus(major: int, minor: int) -> trimesh.Trimesh:
    return trimesh.creation.torus(0.05, 0.02, major_sections=major, minor_sections=minor)


def _trimesh_load(path: str) -> None:
    mesh = trimesh.load(path)
    assert mesh.is_watertight


def _ours(path: str) -> None:
    obj = load_object(path)
    assert obj.watertight


def _best_time(fn, path: str, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        gc.collect()
        t = time.perf_counter()
        fn(path)
        best = min(best, time.perf_counter() - t)
    return best


def _peak_mb(fn, path: str) -> float:
    gc.collect()
    tracemalloc.start()
    try:
        fn(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return peak / 2**20


def measure(name: str, path: str, repeat: int, deferred: bool) -> dict:
    times = {"trimesh": np.inf, "ours": np.inf}
    for _ in range(repeat):  # alternate, so both see the same machine load
        times["trimesh"] = min(times["trimesh"], _best_time(_trimesh_load, path, 1))
        times["ours"] = min(times["ours"], _best_time(_ours, path, 1))
    row = {"name": name, "trimesh_s": times["trimesh"], "ours_s": times["ours"],
           "trimesh_mb": _peak_mb(_trimesh_load, path), "ours_mb": _peak_mb(_ours, path)}
    obj = load_object(path)
    row["faces"] = len(obj.mesh.faces)
    row["arrays_mb"] = (obj.mesh.vertices.nbytes + obj.mesh.faces.nbytes) / 2**20
    if deferred:
        from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

        t = time.perf_counter()
        _ = obj.parts
        row["hull_s"] = time.perf_counter() - t
        body = ParallelJawGripper().body()
        t = time.perf_counter()
        obj.collision.in_collision(body, np.eye(4))
        row["collision_s"] = time.perf_counter() - t
    return row


def markdown(rows: list[dict], args: argparse.Namespace) -> str:
    head = ["faces", "mesh", "trimesh s", "ours s", "ratio", "trimesh peak MB",
            "ours peak MB", "mesh arrays MB", "ours peak / arrays"]
    if args.deferred:
        head += ["first parts (hull) s", "first collision (BVH) s"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---:|" * len(head)]
    for r in rows:
        cells = [f"{r['faces']:,}", r["name"], f"{r['trimesh_s']:.3f}", f"{r['ours_s']:.3f}",
                 f"{r['ours_s'] / r['trimesh_s']:.2f}x", f"{r['trimesh_mb']:.0f}",
                 f"{r['ours_mb']:.0f}", f"{r['arrays_mb']:.1f}",
                 f"{r['ours_mb'] / r['arrays_mb']:.1f}x"]
        if args.deferred:
            cells += [f"{r['hull_s']:.2f}", f"{r['collision_s']:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="10k and 100k faces only")
    parser.add_argument("--repeat", type=int, default=3, help="timed runs of each (best kept)")
    parser.add_argument("--deferred", action="store_true",
                        help="also time the first hull and the first collision query")
    parser.add_argument("--write", action="store_true",
                        help="write the table to benchmarks/load_results.md")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    chosen = [(n, make) for n, make in MESHES if not args.quick or n in QUICK]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, make in chosen:
            path = os.path.join(tmp, f"{name}.ply")
            make().export(path)
            rows.append(measure(name, path, args.repeat, args.deferred))
            r = rows[-1]
            print(f"{name}: {r['faces']} faces, trimesh {r['trimesh_s']:.3f} s, ours "
                  f"{r['ours_s']:.3f} s ({r['ours_s'] / r['trimesh_s']:.2f}x), peak MB "
                  f"{r['trimesh_mb']:.0f} / {r['ours_mb']:.0f}", flush=True)
    table = markdown(rows, args)
    print(table)
    if args.write:
        note = (f"`python benchmarks/load.py{' --deferred' if args.deferred else ''} "
                f"--repeat {args.repeat}`  \n{platform.machine()}, {os.cpu_count()} cores "
                "shared with other jobs (timings are noisy; the ratio, measured in one process "
                f"with the runs alternated, is what counts), Python {platform.python_version()}, "
                f"trimesh {trimesh.__version__}, numpy {np.__version__}, "
                f"{time.strftime('%Y-%m-%d')}.\n")
        text = ("# Load benchmark (benchmarks/load.py)\n\n" + note + "\n"
                "trimesh: `trimesh.load(path)` + `mesh.is_watertight`; ours: "
                "`load_object(path)`. Time: best of the runs. Peak memory: tracemalloc's "
                "peak during one call (numpy arrays; native allocations are not traced). "
                "Mesh arrays: the loaded mesh's vertices and faces.\n\n" + table)
        (ROOT / "benchmarks" / "load_results.md").write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
