"""Pose evaluation with epsilon (issue 25): the pose sections of ``benchmarks/throughput.py``
on their own, with the flat-patch check and the cost breakdown.

* The pose sections (``throughput.epsilon_stage``, ``throughput.patch_stage``): poses per
  CPU second without epsilon, with epsilon before (every facet of each closure pose's
  hull) and after (certified column subsets), alternated, the ratio; the extremes against
  every pad point.
* Flat patches: ``--flat-poses`` box poses with pads aligned with its faces (the outline
  argument's exact case): every closure pose's epsilon from ``evaluate_poses`` (subsets)
  against the full hull of the same columns (``method="hull"``), largest relative
  difference.
* Breakdown per closure pose of each case: qhull calls (rounds), columns of the subset
  that certified, CPU ms in qhull, ms in the rest of the subset loop.

``--splice FILE`` replaces the pose sections of ``throughput_results.md`` (from "## Pose
evaluation with epsilon" to the line before "Command:") with this run's.

  python benchmarks/poses_epsilon.py --quick
  python benchmarks/poses_epsilon.py --acronym ACRONYM --flat-poses 10000 \\
      --markdown benchmarks/poses_epsilon_results.md --splice benchmarks/throughput_results.md
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core: before numpy is imported

import argparse  # noqa: E402
import pathlib  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import throughput as tp  # noqa: E402

from meshgrasp.evaluate.poses import _torsion_for, evaluate_poses, patch_wrenches  # noqa: E402
from meshgrasp.statics import quality  # noqa: E402
from meshgrasp.statics.quality import closure_and_epsilon  # noqa: E402


def closure_columns(obj, gripper, result) -> np.ndarray:
    """(c, 6, 64) patch columns of the closure poses of ``result`` at its friction."""
    rows = np.flatnonzero(result.force_closure)
    j = result.jaws
    return patch_wrenches(j.patch_points[rows], j.patch_normals[rows], j.patch_corners[rows],
                          friction=result.friction,
                          torsion=_torsion_for(gripper, result.torsion, result.friction),
                          num_edges=8, center=np.asarray(obj.center_of_mass),
                          characteristic_length=float(obj.characteristic_length))


def flat_check(n: int) -> dict:
    import trimesh

    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import load_object

    gripper = ParallelJawGripper()
    box = load_object(trimesh.creation.box(extents=(0.05, 0.06, 0.07)), name="box")
    poses = tp.aligned_box_poses(gripper, n, seed=1)
    res, _, cpu_after = tp.timed(evaluate_poses, box, gripper, poses)
    W = closure_columns(box, gripper, res)
    c0 = time.process_time()
    closure, every = closure_and_epsilon(W, method="hull")
    cpu_hull = time.process_time() - c0
    got = res.epsilon[res.force_closure]
    return {"poses": n, "closure": len(W), "same_closure": bool(closure.all()),
            "max_rel": float(np.max(np.abs(got - every) / every)),
            "after_s": cpu_after, "hull_s": cpu_hull}


def _recorder(build, calls: list):
    """``build`` (quality.qhull) that appends (columns, CPU seconds) to ``calls``."""
    def recorded(points, **kwargs):
        c0 = time.process_time()
        hull = build(points, **kwargs)
        calls.append((len(points), time.process_time() - c0))
        return hull
    return recorded


def breakdown(cases, rows) -> list[dict]:
    """qhull calls, certifying subset sizes and CPU time per closure pose."""
    out = []
    build = quality.qhull
    for (name, obj, gripper, _), row in zip(cases, rows, strict=True):
        W = closure_columns(obj, gripper, row["result"])
        calls: list[tuple[int, float]] = []
        quality.qhull = _recorder(build, calls)
        try:
            sizes = []
            c0 = time.process_time()
            for Wi in W:
                start = len(calls)
                closure_and_epsilon(Wi[None], method="subsets")
                sizes.append(calls[-1][0] if len(calls) > start else 0)
            total = time.process_time() - c0
        finally:
            quality.qhull = build
        qhull_s = sum(t for _, t in calls)
        closure_and_epsilon(W[:1], method="hull")  # warm
        c0 = time.process_time()
        closure_and_epsilon(W, method="hull")
        hull_s = time.process_time() - c0
        n = max(len(W), 1)
        out.append({"case": name, "closure": len(W), "rounds": len(calls) / n,
                    "columns": float(np.mean(sizes)) if sizes else float("nan"),
                    "qhull_ms": 1e3 * qhull_s / n, "rest_ms": 1e3 * (total - qhull_s) / n,
                    "full_ms": 1e3 * hull_s / n})
    return out


def report(eps, patches, flat, parts, args) -> list[str]:
    lines = ["# Pose evaluation with epsilon (benchmarks/poses_epsilon.py)", "",
             f"{platform.machine()}, {os.cpu_count()} cores shared with other work, Python "
             f"{platform.python_version()}, one BLAS thread.", "",
             *tp.pose_lines(eps, patches), "",
             "## Flat patches: epsilon against the full hull", ""]
    if flat:
        lines += ["| poses | closure | max rel. diff. | same closure | CPU s, evaluate_poses "
                  "(subsets) | CPU s, full hulls |", "|---|---|---|---|---|---|",
                  f"| {flat['poses']:,} box poses, pads aligned | {flat['closure']:,} | "
                  f"{flat['max_rel']:.1g} | {flat['same_closure']} | {flat['after_s']:.1f} | "
                  f"{flat['hull_s']:.1f} |"]
    else:
        lines.append("(not run: --flat-poses 0)")
    lines += ["", "## Breakdown per closure pose (after)", "",
              "| poses | closure | qhull calls | columns certifying (of 64) | qhull ms | "
              "rest ms | full hull ms (before) |", "|---|---|---|---|---|---|---|"]
    for p in parts:
        lines.append(f"| {p['case']} | {p['closure']} | {p['rounds']:.1f} | "
                     f"{p['columns']:.1f} | {p['qhull_ms']:.2f} | {p['rest_ms']:.2f} | "
                     f"{p['full_ms']:.1f} |")
    lines += ["", "Command: `python benchmarks/poses_epsilon.py "
              + " ".join(sys.argv[1:]).replace(str(args.acronym or ""), "ACRONYM") + "`",
              f"(ACRONYM: its `data/examples` folder). Measured "
              f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, load average "
              f"{os.getloadavg()[0]:.1f} at the end."]
    return lines


def splice(path: pathlib.Path, eps, patches) -> None:
    """Replace the pose sections of throughput_results.md with this run's."""
    text = path.read_text().splitlines()
    start = next(i for i, line in enumerate(text)
                 if line.startswith("## Pose evaluation with epsilon"))
    end = next(i for i, line in enumerate(text) if line.startswith("Command:"))
    path.write_text("\n".join(text[:start] + tp.pose_lines(eps, patches) + [""] + text[end:])
                    + "\n")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--acronym", type=pathlib.Path, default=None,
                        help="folder with ACRONYM's grasps/ and meshes/")
    parser.add_argument("--patch-poses", type=int, default=6,
                        help="closure poses per case compared against all pad points")
    parser.add_argument("--flat-poses", type=int, default=1000,
                        help="aligned box poses checked against the full hull (0: none)")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--markdown", type=pathlib.Path, default=None)
    parser.add_argument("--splice", type=pathlib.Path, default=None,
                        help="throughput_results.md whose pose sections this run replaces")
    args = parser.parse_args()
    cases = tp.epsilon_cases(args.quick, args.acronym)
    eps = tp.epsilon_stage(cases)
    for r in eps:
        print({k: v for k, v in r.items() if k != "result"}, flush=True)
    patches = tp.patch_stage([(c, r["result"]) for c, r in zip(cases, eps, strict=True)],
                             2 if args.quick else args.patch_poses)
    parts = breakdown(cases, eps)
    print(parts, flush=True)
    flat = flat_check(100 if args.quick else args.flat_poses) if args.flat_poses else None
    print(flat, flush=True)
    lines = report(eps, patches, flat, parts, args)
    print("\n".join(lines))
    if args.markdown:
        args.markdown.write_text("\n".join(lines) + "\n")
    if args.splice:
        splice(args.splice, eps, patches)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
