"""Ray casting without embreex: pyemblite and trimesh's numpy engine against embree (embreex
through trimesh), same rays, same answers.

embreex has wheels for x86_64 and for Apple silicon on macOS 13+; on Linux aarch64 (and
older Apple-silicon macOS) the library casts its rays through pyemblite, or, without it,
trimesh's pure-numpy ``ray_triangle`` engine. All three run here in the same process on the
same rays (pyemblite where installed):

* ``exit rays``: 10,000 of the sampler's rays (from just inside the surface, in the friction
  cone) on a 5,120-face icosphere, through ``meshgrasp.mesh.surface.cast_exit_rays``;
* ``quick start``: ``sample_antipodal_grasps`` on the bundled mug, 200 grasps, seed 0 (what
  ``meshgrasp sample assets/mug.obj`` runs): its ``rays`` stage and the whole call;
* ``close_jaws``: the jaws closed from those 200 poses (272 pad rays per pose).

Each row gives the times, the ratios to embreex and whether the answers agree (the same
exits and points to 1e-9 m; the same grasps; the same contacts and widths).

  python benchmarks/ray_engines.py --markdown benchmarks/ray_engines_results.md
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core: before numpy is imported

import argparse  # noqa: E402
import importlib.util  # noqa: E402
import pathlib  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import trimesh  # noqa: E402
from trimesh.ray.ray_triangle import RayMeshIntersector  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from meshgrasp import ParallelJawGripper, load_object, sample_antipodal_grasps  # noqa: E402
from meshgrasp.gripper.jaws import close_jaws  # noqa: E402
from meshgrasp.mesh import surface as _surface  # noqa: E402


def timed(fn, engine: str = "embree"):
    """``fn()`` and its seconds; ``engine="numpy"`` keeps pyemblite off, ``"pyemblite"``
    on (for meshes forced onto trimesh's numpy engine; embreex meshes are unaffected)."""
    _surface.USE_PYEMBLITE = engine == "pyemblite"
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


HAS_EMBLITE = importlib.util.find_spec("pyemblite") is not None


def _forced(mesh):
    mesh.ray = RayMeshIntersector(mesh)
    return mesh


def bench_exit_rays(rays: int) -> dict:
    fast = trimesh.creation.icosphere(subdivisions=4, radius=0.04)
    slow, lite = _forced(fast.copy()), _forced(fast.copy())
    rng = np.random.default_rng(0)
    per = 4
    p, n, _ = _surface.sample_surface(fast, rays // per, rng)
    d = _surface.cone_directions(n, np.arctan(0.5), per, rng).reshape(-1, 3)
    offset = 1e-5 * 0.04  # the sampler's start depth for a 4 cm object
    o = np.repeat(p + offset * n, per, axis=0)
    _surface.cast_exit_rays(fast, o[:10], d[:10], 2 * offset)  # build embree's BVH
    a, t_fast = timed(lambda: _surface.cast_exit_rays(fast, o, d, 2 * offset))
    b, t_slow = timed(lambda: _surface.cast_exit_rays(slow, o, d, 2 * offset), "numpy")
    agree = bool(np.array_equal(a[0], b[0]) and np.allclose(a[1], b[1], atol=1e-9))
    t_lite = float("nan")
    if HAS_EMBLITE:
        _surface.cast_exit_rays(lite, o[:10], d[:10], 2 * offset)  # build its scene
        c, t_lite = timed(lambda: _surface.cast_exit_rays(lite, o, d, 2 * offset),
                          "pyemblite")
        agree &= bool(np.array_equal(a[0], c[0]) and np.allclose(a[1], c[1], atol=1e-9))
    return {"work": f"{len(o):,} exit rays, {len(fast.faces):,}-face icosphere",
            "embree": t_fast, "pyemblite": t_lite, "numpy": t_slow, "agree": agree,
            "note": f"{int(a[0].sum()):,} exits"}


def bench_quick_start(count: int) -> list[dict]:
    gripper = ParallelJawGripper()
    path = ROOT / "assets" / "mug.obj"
    fast, slow, lite = load_object(path), load_object(path), load_object(path)
    _forced(slow.mesh)
    _forced(lite.mesh)
    sample_antipodal_grasps(fast, gripper, 5, rng=1)  # warm: embree's BVH, fcl

    def run(obj, engine):
        return timed(lambda: sample_antipodal_grasps(obj, gripper, count, rng=0,
                                                     return_stats=True), engine)

    (ga, sa), t_fast = run(fast, "embree")
    (gb, sb), t_slow = run(slow, "numpy")
    same = len(ga) == len(gb) and np.allclose(ga.contacts, gb.contacts, atol=1e-9)
    rays_lite = t_lite = float("nan")
    if HAS_EMBLITE:
        run(lite, "pyemblite")  # warm: its scene
        (gc, sc), t_lite = run(lite, "pyemblite")
        rays_lite = sc.seconds["rays"]
        same &= len(ga) == len(gc) and np.allclose(ga.contacts, gc.contacts, atol=1e-9)
    rows = [{"work": f"quick start (mug, {count} grasps, {sa.rays_cast:,} rays): rays stage",
             "embree": sa.seconds["rays"], "pyemblite": rays_lite,
             "numpy": sb.seconds["rays"], "agree": same,
             "note": f"pairs {sa.antipodal_pairs}/{sb.antipodal_pairs}, force closure "
                     f"{sa.force_closure}/{sb.force_closure}"},
            {"work": "quick start: the whole sampler call", "embree": t_fast,
             "pyemblite": t_lite, "numpy": t_slow, "agree": same, "note": ""}]
    ja, t_fast = timed(lambda: close_jaws(fast, gripper, ga.poses))
    jb, t_slow = timed(lambda: close_jaws(slow, gripper, ga.poses), "numpy")
    both = ja.contact & jb.contact
    agree = bool(np.array_equal(ja.contact, jb.contact)
                 and np.array_equal(ja.collides, jb.collides)
                 and np.allclose(ja.widths[both], jb.widths[both], atol=1e-9))
    t_lite = float("nan")
    if HAS_EMBLITE:
        jc, t_lite = timed(lambda: close_jaws(lite, gripper, ga.poses), "pyemblite")
        both = ja.contact & jc.contact
        agree &= bool(np.array_equal(ja.contact, jc.contact)
                      and np.allclose(ja.widths[both], jc.widths[both], atol=1e-9))
    rows.append({"work": f"close_jaws, {len(ga.poses)} poses on the mug", "embree": t_fast,
                 "pyemblite": t_lite, "numpy": t_slow, "agree": agree,
                 "note": f"{int(ja.contact.sum())} in contact"})
    return rows


def markdown(rows: list[dict]) -> str:
    head = (f"# Ray engines: pyemblite and trimesh's numpy engine vs embreex\n\n"
            f"Measured {time.strftime('%Y-%m-%d %H:%M')} on {platform.machine()} (Python "
            f"{platform.python_version()}, trimesh {trimesh.__version__}; 2 cores shared "
            f"with other jobs, BLAS pinned to 1 thread), the engines in one process on the "
            f"same rays. `python benchmarks/ray_engines.py`.\n\n"
            "| work | embreex s | pyemblite s | ratio | numpy engine s | ratio | "
            "same answers | |\n|---|---|---|---|---|---|---|---|\n")
    body = "".join(f"| {r['work']} | {r['embree']:.4f} | {r['pyemblite']:.4f} | "
                   f"{r['pyemblite'] / r['embree']:.1f}x | {r['numpy']:.3f} | "
                   f"{r['numpy'] / r['embree']:.0f}x | {'yes' if r['agree'] else 'NO'} | "
                   f"{r['note']} |\n" for r in rows)
    return head + body


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rays", type=int, default=10_000)
    parser.add_argument("--count", type=int, default=200)
    parser.add_argument("--markdown", type=pathlib.Path)
    args = parser.parse_args()
    if _surface.ray_engine_name(trimesh.creation.box()) != "ray_pyembree":
        sys.exit("embreex is not installed here: nothing to compare the numpy engine with")
    rows = [bench_exit_rays(args.rays), *bench_quick_start(args.count)]
    text = markdown(rows)
    print(text)
    if args.markdown:
        args.markdown.write_text(text)


if __name__ == "__main__":
    main()
