"""The narrowest-width search of the size check (``meshgrasp.mesh.sizes.narrowest_width``),
before and after the difference screen, in one process.

``load_object`` runs it for every object wider than the gripper's opening in every axis
(a 10 cm sphere, anything not modelled in metres). Before: the hull of all ``n**2``
pairwise differences of the (at most 256) hull corners, de-duplicated by ``np.unique``
(the baseline below is that code, copied); after: only the differences that can be
corners of that hull, de-duplicated by one lexsort.

* Inputs: the assets at four times their size, a 40,962-vertex icosphere, a box, a tilted
  thin plate, random clouds and (where present) PyBullet's random_urdfs objects
  (``--pybullet-dir``, the first ``--pybullet`` of them). Per input: CPU seconds of each
  (the best of ``--repeat`` runs, the two alternated), the ratio, the largest relative
  difference of the widths, and whether they are the same float.
* ``load_object`` end to end on three large objects (a mug modelled in millimetres, a 10 cm
  icosphere of 40,962 vertices, a PyBullet object 8 m across), each from a file, with the
  baseline patched in and without, alternated.

CPU seconds are ``time.process_time`` (one BLAS thread, set before NumPy loads).

  python benchmarks/narrowest_width.py --quick
  python benchmarks/narrowest_width.py --markdown benchmarks/narrowest_width_results.md
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core: before numpy is imported

import argparse  # noqa: E402
import contextlib  # noqa: E402
import logging  # noqa: E402
import pathlib  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Iterator  # noqa: E402

import numpy as np  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import trimesh  # noqa: E402

import meshgrasp.mesh.sizes as sizes  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.statics.hull import facets, qhull  # noqa: E402

PYBULLET = pathlib.Path("/tmp/h5/pyb/pybullet_data/random_urdfs")


def baseline_width(vertices: np.ndarray) -> float:
    """narrowest_width as it was before the screen (main at 4b44cf8), copied."""
    points = np.asarray(vertices, dtype=np.float64)
    if len(points) > 4096:
        keep = np.concatenate([np.linspace(0, len(points) - 1, 4096).astype(np.int64),
                               points.argmin(axis=0), points.argmax(axis=0)])
        points = points[np.unique(keep)]
    hull = qhull(points) if len(points) > 3 and np.all(np.isfinite(points)) else None
    corners = points if hull is None else points[hull.vertices]
    if len(corners) > 256:
        corners = corners[np.linspace(0, len(corners) - 1, 256).astype(np.int64)]
    differences = (corners[:, None, :] - corners[None, :, :]).reshape(-1, 3)
    found = facets(np.unique(differences, axis=0)) if len(corners) > 3 else None
    if found is None:
        return 0.0
    return max(0.0, float(found.offsets.min()))


def _tilted(vertices: np.ndarray, seed: int) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return vertices @ Rotation.random(random_state=seed).as_matrix().T


def inputs(pybullet: int, pybullet_dir: pathlib.Path) -> Iterator[tuple[str, np.ndarray]]:
    """(name, (n, 3) vertices) of the benchmark's inputs."""
    for path in sorted((ROOT / "assets").glob("*.obj")):
        yield f"{path.stem} x4", trimesh.load(path, force="mesh").vertices * 4.0
    yield "icosphere 40,962 v, 10 cm", trimesh.creation.icosphere(6, radius=0.05).vertices
    yield "box 20x30x10 cm", trimesh.creation.box(extents=(0.2, 0.3, 0.1)).vertices
    yield "thin plate 30x30x0.2 cm, tilted", _tilted(
        trimesh.creation.box(extents=(0.3, 0.3, 0.002)).vertices, 1)
    rng = np.random.default_rng(0)
    yield "gaussian cloud 1,000", rng.normal(size=(1000, 3)) * 0.1
    yield "cube cloud 5,000", rng.random((5000, 3))
    yield "sphere cloud 2,000 (on the sphere)", _on_sphere(rng, 2000)
    for path in sorted(pybullet_dir.glob("*/*.obj"))[:pybullet]:
        yield f"pybullet {path.parent.name}", trimesh.load(path, force="mesh").vertices


def _on_sphere(rng: np.random.Generator, n: int) -> np.ndarray:
    points = rng.normal(size=(n, 3))
    return points / np.linalg.norm(points, axis=1)[:, None] * 0.1


def _cpu(fn: Callable[[], object]) -> float:
    start = time.process_time()
    fn()
    return time.process_time() - start


def _relative(a: float, b: float) -> float:
    return 0.0 if a == b else abs(a - b) / max(abs(a), abs(b))


def width_table(pybullet: int, pybullet_dir: pathlib.Path, repeat: int) -> list[str]:
    rows = ["| input | vertices | baseline CPU s | new CPU s | ratio | rel. diff. | same float |",
            "|---|---:|---:|---:|---:|---:|---|"]
    total_old = total_new = 0.0
    worst, same, pybullet_rows = 0.0, 0, []
    for name, vertices in inputs(pybullet, pybullet_dir):
        old_s, new_s = [], []
        for _ in range(repeat):  # alternated
            old_s.append(_cpu(lambda v=vertices: baseline_width(v)))
            new_s.append(_cpu(lambda v=vertices: sizes.narrowest_width(v)))
        old, new = baseline_width(vertices), sizes.narrowest_width(vertices)
        rel = _relative(old, new)
        worst, same = max(worst, rel), same + (old == new)
        total_old, total_new = total_old + min(old_s), total_new + min(new_s)
        line = (f"| {name} | {len(vertices):,} | {min(old_s):.4f} | {min(new_s):.4f} | "
                f"{min(old_s) / max(min(new_s), 1e-9):.1f}x | {rel:.0e} | {old == new} |")
        (pybullet_rows if name.startswith("pybullet") else rows).append(line)
        print(line, flush=True)
    if pybullet_rows:
        olds = [float(r.split("|")[3]) for r in pybullet_rows]
        news = [float(r.split("|")[4]) for r in pybullet_rows]
        rows.append(f"| pybullet random_urdfs, {len(pybullet_rows)} objects (sum) | | "
                    f"{sum(olds):.3f} | {sum(news):.3f} | {sum(olds) / sum(news):.1f}x | "
                    f"max {max(_rel_of(r) for r in pybullet_rows):.0e} | "
                    f"{sum(r.endswith('True |') for r in pybullet_rows)}/{len(pybullet_rows)} |")
    rows.append(f"| **all (sum of best)** | | {total_old:.3f} | {total_new:.3f} | "
                f"{total_old / total_new:.1f}x | max {worst:.0e} | {same} same |")
    return rows


def _rel_of(row: str) -> float:
    return float(row.split("|")[6])


@contextlib.contextmanager
def _baseline_patched() -> Iterator[None]:
    real = sizes.narrowest_width
    sizes.narrowest_width = baseline_width  # size_hint reads the module's name
    try:
        yield
    finally:
        sizes.narrowest_width = real


def load_table(pybullet_dir: pathlib.Path, repeat: int) -> list[str]:
    rows = ["| object | vertices | baseline load CPU s | new load CPU s | ratio | "
            "same warning |", "|---|---:|---:|---:|---:|---|"]
    logging.getLogger("meshgrasp").setLevel(logging.ERROR)  # the size warnings
    with tempfile.TemporaryDirectory() as tmp:
        objects = []
        mug = trimesh.load(ROOT / "assets" / "mug.obj", force="mesh")
        mug.vertices = mug.vertices * 1000.0
        objects.append(("mug in millimetres (unscaled)", mug))
        objects.append(("icosphere 10 cm", trimesh.creation.icosphere(6, radius=0.05)))
        pyb = sorted(pybullet_dir.glob("*/*.obj"))
        if pyb:
            objects.append((f"pybullet {pyb[0].parent.name} (8 m)",
                            trimesh.load(pyb[0], force="mesh")))
        else:
            torus = trimesh.load(ROOT / "assets" / "torus.obj", force="mesh")
            torus.vertices = torus.vertices * 4.0
            objects.append(("torus x4", torus))
        for name, mesh in objects:
            path = pathlib.Path(tmp) / f"{len(rows)}.ply"
            mesh.export(path)
            old_s, new_s = [], []
            for _ in range(repeat):
                with _baseline_patched():
                    old_s.append(_cpu(lambda p=path: load_object(p)))
                new_s.append(_cpu(lambda p=path: load_object(p)))
            hints = []
            for patched in (True, False):
                with _baseline_patched() if patched else contextlib.nullcontext():
                    hints.append(sizes.size_hint(load_object(path).mesh.vertices))
            line = (f"| {name} | {len(mesh.vertices):,} | {min(old_s):.3f} | "
                    f"{min(new_s):.3f} | {min(old_s) / min(new_s):.2f}x | "
                    f"{hints[0] == hints[1]} |")
            rows.append(line)
            print(line, flush=True)
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--pybullet", type=int, default=100,
                        help="how many random_urdfs objects (0: none)")
    parser.add_argument("--pybullet-dir", type=pathlib.Path, default=PYBULLET)
    parser.add_argument("--quick", action="store_true", help="2 repeats, 10 PyBullet objects")
    parser.add_argument("--markdown", type=pathlib.Path, help="write the results here")
    args = parser.parse_args(argv)
    if args.quick:
        args.repeat, args.pybullet = 2, min(args.pybullet, 10)
    load = os.getloadavg()
    widths = width_table(args.pybullet, args.pybullet_dir, args.repeat)
    loads = load_table(args.pybullet_dir, args.repeat)
    after = os.getloadavg()
    command = "python benchmarks/narrowest_width.py" + "".join(
        f" {a}" for a in (argv if argv is not None else sys.argv[1:]))
    text = "\n".join([
        "# Narrowest width (benchmarks/narrowest_width.py)", "",
        f"`{command}`  ",
        f"{platform.machine()}, {os.cpu_count()} cores shared with other work, Python "
        f"{platform.python_version()}, numpy {np.__version__}, one BLAS thread; load "
        f"average {load[0]:.2f} before, {after[0]:.2f} after; {time.strftime('%Y-%m-%d')}.",
        "", "Baseline: the hull of all n**2 differences of the hull corners, np.unique "
        "(main at 4b44cf8, copied into the script); new: meshgrasp.mesh.sizes.narrowest_width "
        "(the screened differences, lexsort). CPU s: the best of the runs, the two "
        "alternated. Rel. diff.: |baseline - new| / the larger.", "",
        "## narrowest_width", "", *widths, "",
        "## load_object end to end (from a PLY file; the size check computes the width)", "",
        "Same warning: the size hint's text from the baseline's width and the new one's.", "",
        *loads, ""])
    print(text)
    if args.markdown:
        args.markdown.write_text(text)


if __name__ == "__main__":
    main()
