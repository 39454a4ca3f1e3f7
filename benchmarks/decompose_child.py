"""What running CoACD in a child process costs: in-process ``coacd.run_coacd`` (the
baseline, which a native abort takes down with the caller) against
:func:`meshgrasp.mesh.convex_parts._run_coacd` (a child process per run), same meshes, same
parameters, same process, each timed best of ``--repeat``.

  python benchmarks/decompose_child.py            # the module's default settings
  python benchmarks/decompose_child.py --fast     # the test suite's fast settings

Prints a markdown table; the committed copy is benchmarks/decompose_child_results.md.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from meshgrasp.mesh import convex_parts as dec  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402

FAST = {"resolution": 200, "mcts_iterations": 20, "mcts_nodes": 5,
        "preprocess_resolution": 20, "mcts_max_depth": 1}


def _meshes() -> dict[str, object]:
    import trimesh

    a = trimesh.creation.box((0.1, 0.02, 0.02))
    b = trimesh.creation.box((0.02, 0.1, 0.02))
    b.apply_translation((0.04, 0.04, 0.0))
    meshes = {"box (12 faces)": trimesh.creation.box((0.05, 0.05, 0.05)),
              "L of two bars": load_object(trimesh.util.concatenate([a, b])).mesh,
              "torus (5120 faces)": trimesh.creation.torus(0.04, 0.015, 64, 40)}
    mug = ROOT / "assets" / "mug.obj"
    if mug.is_file():
        meshes["assets/mug.obj"] = load_object(mug).mesh
    return meshes


def _medians(runs, repeat: int) -> list[float]:
    """Median seconds of each callable, run interleaved (the machine's load drifts)."""
    times: list[list[float]] = [[] for _ in runs]
    for _ in range(repeat):
        for run, out in zip(runs, times, strict=True):
            start = time.perf_counter()
            run()
            out.append(time.perf_counter() - start)
    return [float(np.median(t)) for t in times]


def main() -> None:
    import coacd

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="the tests' fast settings")
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    params = {**dec.DEFAULTS, **(FAST if args.fast else {}), "seed": 0}
    coacd.set_log_level("error")
    print(f"CoACD {dec.coacd_version()}, {'fast' if args.fast else 'default'} settings, "
          f"median of {args.repeat}, interleaved\n")
    print("| mesh | faces | in-process s | child s | overhead s | ratio |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, mesh in _meshes().items():
        v = np.asarray(mesh.vertices, dtype=np.float64)
        f = np.asarray(mesh.faces, dtype=np.int64)
        inproc, child = _medians(
            [lambda v=v, f=f: coacd.run_coacd(coacd.Mesh(v, f.astype(np.int32)), **params),
             lambda v=v, f=f: dec._run_coacd(v, f, params)], args.repeat)
        print(f"| {name} | {len(f)} | {inproc:.3f} | {child:.3f} | {child - inproc:+.3f} "
              f"| {child / inproc:.2f} |")


if __name__ == "__main__":
    main()
