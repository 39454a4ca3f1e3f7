"""Throughput (issue 25): each stage before and after, in one run, as ratios.

* ``collision``: the antipodal sampler's collision stage. Before: every candidate pose of a
  round checked (``sampling.antipodal._CHECK_ALL``); after: poses checked in order, a block
  at a time, until the round has the free poses it still needs. Same grasps (compared byte
  for byte here); poses checked, collision seconds, sampler seconds.
* ``write``: one grasp file of ``--count`` grasps (``write_grasp_file``), and its parts: the
  HDF5 image built in memory, and the atomic write of its bytes with and without the flush
  to disk. Measured only: the writer is unchanged (the flush is what makes a full disk
  one error that leaves nothing behind, ``tests/test_output_safety.py``).
* ``load``: ``load_object`` over the objects (reading, repairing: for VHACD piece soups
  mostly uniting the pieces), CPU milliseconds per object in a fresh process (one BLAS
  thread, best of 3 rounds), and a digest of every loaded mesh. ``--baseline DIR`` (a
  folder holding another version's ``meshgrasp`` package, e.g. ``git archive COMMIT
  meshgrasp | tar -x -C DIR``) measures that version too, the two alternated, as before
  and after: the same digest is the same meshes, byte for byte.
* ``start-up``: a two-worker pool's start in a fresh process, the start methods
  alternated: seconds until its first task starts and until the last of 4 (one task per
  worker, so two replacements start too). Before: spawned workers (``--baseline``'s
  package when given), each importing trimesh & co. itself; after: workers forked from a
  forkserver that imported them once (``dataset.executors``).
* ``run``: ``generate`` over the objects, in this process (serial executor): before (the
  old collision stage) and after. Then the issue's command, ``meshgrasp generate ...
  --workers 2``, in fresh processes, before (``--baseline``'s package, else this checkout
  with spawned workers) and after alternated ``--pool-repeats`` times: grasps per wall
  second of the whole command (interpreter start to exit) and of the summary's run (its
  wall time, with and without its start-up), the files byte-identical to the serial run's.
* ``epsilon``: ``evaluate_poses`` with epsilon, poses per CPU second, on the mug (half
  sampler grasps, half ACRONYM-style candidates), a box with pads aligned with its faces
  (flat patches) and on ACRONYM's mug grasps (``--acronym DIR`` holding its ``grasps/``
  and ``meshes/``). Before: epsilon from every facet of each closure pose's hull
  (``method="hull"``); after: from hulls of growing column subsets, certified on every
  column (``method="subsets"``, :mod:`meshgrasp.statics.quality`), alternated with
  the run without epsilon; the largest relative difference of the two epsilons and
  whether the verdicts agree. Against the goal of 1,000 poses per CPU second.
* ``patches``: the four extreme points a patch is summarised by, against every pad point
  of the patch (hard contacts at each, the same cone edges): epsilon of both column sets
  per closure pose, relative difference, split by flat patches (one shared normal per
  finger, every patch point in the extremes' hull: exact by the outline argument) and the
  rest (curved patches, or flat ones whose outline has more corners than the extremes:
  the summary's approximation, measured).

  python benchmarks/throughput.py --quick
  python benchmarks/throughput.py --objects DIR --scale 0.01 --acronym ACRONYM \\
      --markdown benchmarks/throughput_results.md

``DIR`` for the issue's run: PyBullet's random_urdfs 7, 19, 33, ..., 990 (their ``.obj``
files in one folder), scale 0.01, 200 grasps each.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core: before numpy is imported

import argparse  # noqa: E402
import contextlib  # noqa: E402
import pathlib  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from meshgrasp import dataset  # noqa: E402
from meshgrasp._files import hdf5_image  # noqa: E402
from meshgrasp.evaluate import poses as poses_module  # noqa: E402
from meshgrasp.evaluate.poses import evaluate_poses  # noqa: E402
from meshgrasp.formats import graspfile  # noqa: E402
from meshgrasp.gripper import jaws as jaws_module  # noqa: E402
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.sampling import antipodal  # noqa: E402
from meshgrasp.sampling.negatives import normal_approach_poses  # noqa: E402
from meshgrasp.statics.quality import epsilon_quality  # noqa: E402
from meshgrasp.statics.wrench import wrench_matrix  # noqa: E402

GRASP_FIELDS = ("poses", "widths", "contacts", "normals", "force_closure", "epsilon")


@contextlib.contextmanager
def before():
    """The old path: every candidate's collision checked."""
    antipodal._CHECK_ALL = True
    try:
        yield
    finally:
        antipodal._CHECK_ALL = False


def timed(fn, *args, **kwargs):
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0, time.process_time() - c0


def object_files(folder: pathlib.Path | None, quick: bool) -> list[pathlib.Path]:
    if folder is None:
        files = sorted((ROOT / "assets").glob("*.obj"))
        return files[:3] if quick else files
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() == ".obj")
    return files[:6] if quick else files


# ------------------------------------------------------------------------------ stages
def collision_stage(files, scale, count, gripper) -> dict:
    rows = []
    for path in files:
        out = {}
        for name, context in (("before", before), ("after", contextlib.nullcontext)):
            obj = load_object(path, scale=scale)  # a fresh object: its BVH built in the stage
            with context():
                grasps, stats = antipodal.sample_antipodal_grasps(
                    obj, gripper, count, rng=np.random.default_rng(1), return_stats=True)
            out[name] = (grasps, stats)
        (g0, s0), (g1, s1) = out["before"], out["after"]
        rows.append({"object": path.stem,
                     "same": all(getattr(g0, f).tobytes() == getattr(g1, f).tobytes()
                                 for f in GRASP_FIELDS),
                     "checked": (s0.collision_checked, s1.collision_checked),
                     "collision": (s0.seconds["collision"], s1.seconds["collision"]),
                     "sampler": (s0.seconds["total"], s1.seconds["total"])})
    return {"rows": rows, **{k: tuple(sum(r[k][i] for r in rows) for i in (0, 1))
                             for k in ("checked", "collision", "sampler")},
            "same": all(r["same"] for r in rows)}


def write_stage(files, scale, count, gripper, repeats: int) -> dict:
    from meshgrasp._files import write_bytes

    obj = load_object(files[0], scale=scale)
    grasps = antipodal.sample_antipodal_grasps(obj, gripper, count, rng=1)
    params = {"sampler": "antipodal", "seed": 0, "gripper": gripper.to_dict()}
    info = graspfile._with_tcp_offset(graspfile._gripper_dict(gripper), grasps)

    def per_file(fn) -> float:
        fn()
        t0 = time.perf_counter()
        for _ in range(repeats):
            fn()
        return (time.perf_counter() - t0) / repeats

    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "g.h5"
        total = per_file(lambda: graspfile.write_grasp_file(path, grasps, obj=obj,
                                                            gripper=gripper, params=params))

        def image() -> bytes:
            with hdf5_image() as (f, buffer):
                graspfile._write(f, grasps, obj, info, params, None)
            return buffer.getvalue()

        data = image()
        build = per_file(image)
        flushed = per_file(lambda: write_bytes(path, data))
        unflushed = per_file(lambda: write_bytes(path, data, fsync=False))
    return {"total": total, "image": build, "write": flushed, "unflushed": unflushed,
            "bytes": len(data), "grasps": len(grasps)}


_STARTUP_CODE = """
import operator, sys, time
t0 = time.time()
sys.path.insert(0, sys.argv[1])
from meshgrasp.dataset import _worker, executors
if hasattr(executors, "START_METHOD"):
    executors.START_METHOD = sys.argv[2]
extra = {"preload": _worker.WORKER_MODULES} if hasattr(_worker, "WORKER_MODULES") else {}
starts = []
executors.run_tasks([time.time] * 4, operator.call,
                    on_result=lambda task, started: starts.append(started),
                    workers=2, warmup=_worker._warm_up, max_tasks_per_child=1, **extra)
print(min(starts) - t0, max(starts) - t0)
"""


def startup_stage(baseline: pathlib.Path | None, repeats: int = 3) -> dict:
    """Seconds from a fresh process's start until a two-worker pool's first task starts,
    and until the last of 4 (one task per worker: two replacements), median of
    ``repeats``, alternated: before spawned (``baseline``'s package when given), after
    forked from the preloading forkserver."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    roots = {"before": (baseline.resolve() if baseline else ROOT, "spawn"),
             "after": (ROOT, "forkserver")}
    seen: dict[str, list] = {name: [] for name in roots}
    for _ in range(repeats):
        for name, (root, method) in roots.items():
            out = subprocess.run([sys.executable, "-c", _STARTUP_CODE, str(root), method],
                                 capture_output=True, text=True, check=True,
                                 cwd=tempfile.gettempdir(), env=env)
            seen[name].append(tuple(map(float, out.stdout.split())))
    return {name: {"first": float(np.median([r[0] for r in rows])),
                   "last": float(np.median([r[1] for r in rows]))}
            for name, rows in seen.items()}


_LOAD_CODE = """
import hashlib, sys, time
sys.path.insert(0, sys.argv[1])
from meshgrasp.mesh.objects import load_object
files, scale = sys.argv[3:], float(sys.argv[2])
load_object(files[0], scale=scale)  # imports, embree
digest, best = hashlib.sha256(), float("inf")
for rounds in range(3):
    t = time.process_time()
    objects = [load_object(f, scale=scale) for f in files]
    best = min(best, time.process_time() - t)
for obj in objects:
    digest.update(obj.mesh.vertices.tobytes())
    digest.update(obj.mesh.faces.tobytes())
print(best / len(files), digest.hexdigest())
"""


def load_stage(files, scale, baseline: pathlib.Path | None, repeats: int = 2) -> dict:
    """CPU seconds per object of ``load_object`` (best of 3 rounds in a fresh process) for
    this checkout and, with ``baseline``, for the ``meshgrasp`` package under that folder,
    alternated ``repeats`` times (the best of each kept); the meshes' digests."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    roots = {"after": ROOT} | ({"before": baseline.resolve()} if baseline else {})
    seconds = {name: float("inf") for name in roots}
    digests: dict[str, set] = {name: set() for name in roots}
    for _ in range(repeats):
        for name, root in roots.items():
            out = subprocess.run([sys.executable, "-c", _LOAD_CODE, str(root), str(scale),
                                  *map(str, files)], capture_output=True, text=True,
                                 check=True, cwd=tempfile.gettempdir(), env=env)
            per_object, digest = out.stdout.split()
            seconds[name] = min(seconds[name], float(per_object))
            digests[name].add(digest)
    return {"seconds": seconds,
            "same": len(set().union(*digests.values())) == 1 if baseline else None}


def _tree(out: pathlib.Path) -> tuple:
    return tuple((p.name, p.read_bytes()) for p in sorted((out / "grasps").glob("*")))


def run_stage(files, scale, count, baseline: pathlib.Path | None, repeats: int) -> dict:
    """The serial runs in this process (old and new collision stage), then the issue's
    command with ``--workers 2`` in fresh processes, before and after alternated."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = pathlib.Path(tmp) / "objects"
        folder.mkdir()
        for p in files:
            (folder / p.name).symlink_to(p.resolve())
        common = dict(grasps_per_object=count, seed=0, scale=scale, progress=False)
        summaries, trees = {}, set()
        for name, context in (("before", before), ("after", contextlib.nullcontext)):
            out = pathlib.Path(tmp) / name
            with context():
                summaries[name] = dataset.generate(folder, out, **common, executor="serial")
            trees.add(_tree(out))
        pool = pool_runs(folder, pathlib.Path(tmp), scale, count, baseline, repeats, trees)
    return {"summaries": summaries, "same": len(trees) == 1, "pool": pool}


_SPAWN_CLI = ("import sys; from meshgrasp.dataset import executors; "
              "executors.START_METHOD = 'spawn'; from meshgrasp.cli import main; "
              "sys.exit(main(sys.argv[1:]))")


def _summary_numbers(text: str) -> dict:
    """The summary table's wall time, start-up and grasps written."""
    import re

    wall = re.search(r"wall time +([\d.]+) s(?: \(start-up ([\d.]+) s\))?", text)
    grasps = re.search(r"grasps written +(\d+)", text)
    if wall is None or grasps is None:
        raise RuntimeError(f"no summary in the command's output: {text[-500:]}")
    return {"wall": float(wall[1]), "startup": float(wall[2] or 0.0),
            "grasps": int(grasps[1])}


def pool_runs(folder, tmp, scale, count, baseline, repeats: int, trees: set) -> dict:
    """``meshgrasp generate FOLDER --workers 2`` in fresh processes, before and after
    alternated ``repeats`` times: per run the command's own wall seconds and the summary's
    numbers; every run's files added to ``trees``."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    args = ["generate", str(folder), "--scale", str(scale), "--count", str(count),
            "--workers", "2", "--no-progress"]
    if baseline is not None:
        before_cmd = [sys.executable, "-m", "meshgrasp"]
        before_env = {**env, "PYTHONPATH": str(baseline.resolve())}
    else:
        before_cmd, before_env = [sys.executable, "-c", _SPAWN_CLI], env
    reaper = _subreaper()
    runs: dict[str, list] = {"before": [], "after": []}
    for i in range(repeats):
        for name, cmd, run_env in (("before", before_cmd, before_env),
                                   ("after", [sys.executable, "-m", "meshgrasp"], env)):
            out = tmp / f"pool-{name}-{i}"
            cpu0 = _children_cpu()
            t0 = time.perf_counter()
            done = subprocess.run([*cmd, *args, "--out", str(out)], capture_output=True,
                                  text=True, check=True, cwd=tempfile.gettempdir(),
                                  env=run_env)
            wall = time.perf_counter() - t0
            _reap_orphans()
            numbers = _summary_numbers(done.stdout + done.stderr)
            runs[name].append({**numbers, "command": wall,
                               "cpu": _children_cpu() - cpu0 if reaper else float("nan"),
                               "load": os.getloadavg()[0]})
            trees.add(_tree(out))
    return runs


def _subreaper() -> bool:
    """Linux: make this process the reaper of its orphaned descendants (a forkserver
    outlives the command that started it by moments), so their CPU time is counted."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    return ctypes.CDLL(None, use_errno=True).prctl(36, 1, 0, 0, 0) == 0  # SET_CHILD_SUBREAPER


def _reap_orphans(wait: float = 10.0) -> None:
    """Wait for every descendant left (a forkserver, its last workers) to end."""
    deadline = time.monotonic() + wait
    while time.monotonic() < deadline:
        try:
            pid, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return
        if pid == 0:
            time.sleep(0.02)


def _children_cpu() -> float:
    """CPU seconds (user + system) of the ended processes this one has reaped."""
    import resource

    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def pose_mix(obj, gripper, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    grasps = antipodal.sample_antipodal_grasps(obj, gripper, n // 2, rng=rng)
    return np.concatenate([grasps.poses,
                           normal_approach_poses(obj, gripper, n - len(grasps), rng)])


def aligned_box_poses(gripper, n: int, seed: int) -> np.ndarray:
    """Jaws closing along a box's x, the pads' edges along its y and z (a quarter turn
    about x at random), the grasp centre up to 2 cm off centre: flat patches whose
    outline is a rectangle of the pad grid (the outline argument's exact case)."""
    from meshgrasp.frames import base_poses

    rng = np.random.default_rng(seed)
    tcp = np.tile(np.eye(4), (n, 1, 1))
    turns = rng.integers(0, 4, n) * (np.pi / 2)
    c, s = np.cos(turns), np.sin(turns)
    tcp[:, 1, 1], tcp[:, 1, 2], tcp[:, 2, 1], tcp[:, 2, 2] = c, -s, s, c
    tcp[:, 1:3, 3] = rng.uniform(-0.02, 0.02, size=(n, 2))
    return base_poses(tcp, gripper.tcp_offset)


def epsilon_cases(quick: bool, acronym: pathlib.Path | None) -> list:
    import trimesh

    gripper = ParallelJawGripper()
    mug = load_object(ROOT / "assets" / "mug.obj", name="mug")
    box = load_object(trimesh.creation.box(extents=(0.05, 0.06, 0.07)), name="box")
    cases = [("mug (mixed poses)", mug, gripper, pose_mix(mug, gripper, 100 if quick else 400,
                                                         seed=1)),
             ("box, pads aligned with its faces", box, gripper,
              aligned_box_poses(gripper, 50 if quick else 200, seed=1))]
    if acronym is not None:
        from meshgrasp.formats.posefiles import read_acronym

        files = sorted((acronym / "grasps").glob("Mug_*.h5"))
        if files:
            info = read_acronym(files[0])
            obj = load_object(acronym / info["file"], scale=info["scale"], name="acronym mug")
            poses = info["poses"][: 100 if quick else 500]
            cases.append(("ACRONYM mug (its poses)", obj, info["gripper"], poses))
    return cases


@contextlib.contextmanager
def epsilon_method(method: str):
    """evaluate_poses' epsilon read with ``method``: "hull" (every facet, before) or
    "subsets" (certified column subsets, after)."""
    saved = poses_module._EPSILON_METHOD
    poses_module._EPSILON_METHOD = method
    try:
        yield
    finally:
        poses_module._EPSILON_METHOD = saved


def epsilon_stage(cases, repeats: int = 2) -> list[dict]:
    """Poses per CPU second without epsilon, with it before (every facet) and after
    (certified subsets), the three alternated ``repeats`` times (best of each), and the
    largest relative difference of the two epsilons."""
    rows = []
    for name, obj, gripper, poses in cases:
        evaluate_poses(obj, gripper, poses[:16], epsilon=False)  # warm: embree, fcl
        cpu = {"none": [], "hull": [], "subsets": []}
        out = {}
        for _ in range(repeats):
            out["none"], _, c = timed(evaluate_poses, obj, gripper, poses, epsilon=False)
            cpu["none"].append(c)
            for method in ("hull", "subsets"):
                with epsilon_method(method):
                    out[method], _, c = timed(evaluate_poses, obj, gripper, poses)
                cpu[method].append(c)
        best = {k: min(v) for k, v in cpu.items()}
        closure = int(out["none"].force_closure.sum())
        held = out["hull"].force_closure
        e0, e1 = out["hull"].epsilon[held], out["subsets"].epsilon[held]
        rows.append({"case": name, "poses": len(poses), "closure": closure,
                     "no_epsilon": len(poses) / best["none"],
                     "before": len(poses) / best["hull"],
                     "epsilon": len(poses) / best["subsets"],
                     "hull_ms": {k: 1e3 * max(best[k] - best["none"], 0.0) / max(closure, 1)
                                 for k in ("hull", "subsets")},
                     "same_closure": bool(np.array_equal(held, out["subsets"].force_closure)),
                     "max_rel": float(np.max(np.abs(e1 - e0) / e0)) if held.any() else 0.0,
                     "result": out["subsets"]})
    return rows


def _all_point_columns(obj, gripper, pose, closure, mu: float):
    """Columns of hard contacts at every pad point of both patches (the jaws' own rays and
    normals, :func:`meshgrasp.gripper.jaws.close_jaws`'s steps), the extremes' columns,
    and whether the patch is flat (one shared normal per finger, every patch point in the
    extremes' hull)."""
    grid = closure.grid
    dist, normals, facets, hits = jaws_module._cast_pads(obj, grid, pose[None])
    first = dist.min(axis=2)
    settled = (dist > first[..., None] + jaws_module.PAD_COMPLIANCE)[..., None]
    normals = np.where(settled, facets, normals)
    mask = closure.patch[0]
    points = [hits[0, f][mask[f]] for f in (0, 1)]
    nrm = [normals[0, f][mask[f]] for f in (0, 1)]
    common = dict(friction=mu, num_edges=8, center=obj.center_of_mass,
                  characteristic_length=obj.characteristic_length, torsion=0.0)
    cols = np.concatenate([wrench_matrix(p, n, **common) for p, n in zip(points, nrm,
                                                                          strict=True)],
                          axis=1)
    ext = closure.patch_points[0]
    flat = True
    for f in (0, 1):
        shared = np.abs(nrm[f] - nrm[f][0]).max() < 1e-12
        corners = np.unique(ext[f], axis=0)
        flat &= shared and _inside(points[f], corners)
    return cols, flat


def _inside(points: np.ndarray, corners: np.ndarray, tol: float = 1e-9) -> bool:
    """Every point in the convex hull of ``corners`` (a point, a segment or a polygon),
    within ``tol`` metres."""
    from scipy.optimize import nnls

    A = np.vstack([corners.T, np.ones(len(corners))])
    for p in points:
        lam, residual = nnls(A, np.r_[p, 1.0])
        if residual > tol:
            return False
    return True


def patch_stage(cases, per_case: int) -> list[dict]:
    rows = []
    for (name, obj, gripper, poses), result in cases:
        closure = np.flatnonzero(result.force_closure
                                 & (result.jaws.patch_corners >= 2).all(axis=1))[:per_case]
        flat_err, curved_err, seconds = [], [], []
        for i in closure:
            one = jaws_module.close_jaws(obj, gripper, poses[i])
            cols, flat = _all_point_columns(obj, gripper, poses[i], one, result.friction)
            t0 = time.perf_counter()
            eps_all = float(epsilon_quality(np.unique(cols, axis=1)))
            seconds.append(time.perf_counter() - t0)
            err = (eps_all - result.epsilon[i]) / eps_all
            (flat_err if flat else curved_err).append(err)
        rows.append({"case": name, "compared": len(closure), "flat": np.array(flat_err),
                     "curved": np.array(curved_err), "hull_seconds": float(np.mean(seconds))
                     if seconds else float("nan")})
    return rows


# ------------------------------------------------------------------------------ report
def _ratio(before: float, after: float) -> str:
    return f"{before / after:.1f}x" if after > 0 else "n/a"


def _load_row(ld: dict) -> str:
    after = 1e3 * ld["seconds"]["after"]
    if "before" not in ld["seconds"]:
        return f"| load: CPU ms per object | | {after:.1f} | | |"
    before = 1e3 * ld["seconds"]["before"]
    return (f"| load: CPU ms per object | {before:.1f} | {after:.1f} | "
            f"{_ratio(before, after)} | {ld['same']} (meshes, bytes) |")


def _pool_rows(pool: dict, same: bool) -> list[str]:
    """The ``--workers 2`` rows: medians over the runs, the range in brackets."""
    def stat(name: str, fn) -> tuple[float, str]:
        values = [fn(r) for r in pool[name]]
        return float(np.median(values)), f"{min(values):,.0f}-{max(values):,.0f}"

    rows = []
    for label, fn in (
            ("whole command (interpreter start to exit)", lambda r: r["grasps"] / r["command"]),
            ("summary's wall time", lambda r: r["grasps"] / r["wall"]),
            ("summary's wall time less its start-up",
             lambda r: r["grasps"] / max(r["wall"] - r["startup"], 1e-9))):
        (b, b_range), (a, a_range) = stat("before", fn), stat("after", fn)
        rows.append(f"| run, --workers 2, {label}: grasps per wall second | {b:,.0f} "
                    f"({b_range}) | {a:,.0f} ({a_range}) | {_ratio(1 / b, 1 / a)} | "
                    f"{same} |")
    (b, b_range), (a, a_range) = (stat(n, lambda r: r["cpu"]) for n in ("before", "after"))
    rows.append(f"| run, --workers 2: CPU seconds of all its processes (median) | "
                f"{b:.1f} | {a:.1f} | {_ratio(b, a)} | |")
    (b, b_range), (a, a_range) = (stat(n, lambda r: r["grasps"] / r["cpu"] * 2) for n in
                                  ("before", "after"))
    rows.append(f"| run, --workers 2: grasps per second if its CPU seconds were spread over "
                f"two idle cores (2 x grasps / CPU s) | {b:,.0f} | {a:,.0f} | "
                f"{_ratio(1 / b, 1 / a)} | |")
    b, a = (float(np.median([r["startup"] for r in pool[n]])) for n in ("before", "after"))
    rows.append(f"| run, --workers 2: the summary's start-up, s (median) | {b:.1f} | "
                f"{a:.1f} | {_ratio(b, a)} | |")
    loads = [r["load"] for runs in pool.values() for r in runs]
    rows.append(f"| run, --workers 2: load average during the runs | "
                f"{min(loads):.1f}-{max(loads):.1f} | | | |")
    return rows


def report(col, ld, wr, st, run, eps, patches, args) -> list[str]:
    lines = ["# Throughput, stage by stage (benchmarks/throughput.py)", "",
             f"{platform.machine()}, {os.cpu_count()} cores shared with other work (the "
             f"ratios are what matter; the absolute rates follow the machine's load), Python "
             f"{platform.python_version()}, one BLAS thread; objects: "
             f"{args.objects or 'assets/*.obj'} (scale {args.scale}), {args.count} grasps "
             "each.", "",
             "| stage | before | after | ratio | same output |", "|---|---|---|---|---|",
             f"| collision: poses checked | {col['checked'][0]:,} | {col['checked'][1]:,} | "
             f"{_ratio(*col['checked'])} | {col['same']} (grasps, bytes) |",
             f"| collision: seconds | {col['collision'][0]:.2f} | {col['collision'][1]:.2f} | "
             f"{_ratio(*col['collision'])} | |",
             f"| sampler: seconds | {col['sampler'][0]:.2f} | {col['sampler'][1]:.2f} | "
             f"{_ratio(*col['sampler'])} | |",
             _load_row(ld),
             f"| write: ms per file ({wr['grasps']} grasps, {wr['bytes'] / 1e3:.0f} kB) | "
             f"{1e3 * wr['total']:.1f} | {1e3 * wr['total']:.1f} (unchanged) | 1.0x | |"]
    s = run["summaries"]
    b, a = s["before"], s["after"]
    lines += [f"| write, of which the HDF5 image | {1e3 * wr['image']:.1f} | | | |",
              f"| write, of which the bytes (flushed / not flushed) | {1e3 * wr['write']:.1f} / "
              f"{1e3 * wr['unflushed']:.1f} | | | |",
              f"| run (serial, this process): grasps per wall second | "
              f"{b.grasps_per_second:.0f} | {a.grasps_per_second:.0f} | "
              f"{_ratio(1 / max(b.grasps_per_second, 1e-9), 1 / max(a.grasps_per_second, 1e-9))}"
              " | "
              f"{run['same']} (files, bytes) |",
              *_pool_rows(run["pool"], run["same"]),
              f"| start-up: first task of a 2-worker pool, s from process start | "
              f"{st['before']['first']:.2f} | {st['after']['first']:.2f} | "
              f"{_ratio(st['before']['first'], st['after']['first'])} | |",
              f"| start-up: 4th task (two replacement workers), s | "
              f"{st['before']['last']:.2f} | {st['after']['last']:.2f} | "
              f"{_ratio(st['before']['last'], st['after']['last'])} | |", "",
              *pose_lines(eps, patches)]
    return lines


def pose_lines(eps, patches) -> list[str]:
    """The report's pose sections: epsilon before and after, the patch summary."""
    lines = ["## Pose evaluation with epsilon (goal: 1,000 poses per CPU second)", "",
             "Before: epsilon from every facet of each closure pose's hull; after: from "
             "hulls of growing column subsets, certified on every column (the same number).",
             "", "| poses | n | closure | poses/CPU-s, no epsilon | poses/CPU-s, epsilon "
             "before | after | ratio | ms per closure pose, before / after | max rel. diff. "
             "| same closure |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in eps:
        ms = r["hull_ms"]
        lines.append(f"| {r['case']} | {r['poses']} | {r['closure']} | {r['no_epsilon']:.0f} "
                     f"| {r['before']:.0f} | {r['epsilon']:.0f} | "
                     f"{_ratio(1 / r['before'], 1 / r['epsilon'])} | {ms['hull']:.1f} / "
                     f"{ms['subsets']:.1f} | {r['max_rel']:.1g} | {r['same_closure']} |")
    lines += ["", "## Patch summary: extreme points against every pad point of the patch", "",
              "Relative difference (epsilon of all pad points - epsilon of the extremes) / "
              "epsilon of all pad points, per closure pose with two line or area patches.", "",
              "| poses | compared | flat (exact) | max rel. diff. | curved / other | "
              "median | max | hull of all points, s |", "|---|---|---|---|---|---|---|---|"]
    for r in patches:
        f, c = r["flat"], r["curved"]
        lines.append(f"| {r['case']} | {r['compared']} | {len(f)} | "
                     f"{np.abs(f).max() if len(f) else float('nan'):.2g} | {len(c)} | "
                     f"{np.median(c) if len(c) else float('nan'):.3g} | "
                     f"{c.max() if len(c) else float('nan'):.3g} | {r['hull_seconds']:.2f} |")
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objects", type=pathlib.Path, default=None,
                        help="folder of .obj files (default: the bundled assets)")
    parser.add_argument("--scale", type=float, default=1.0)
    parser.add_argument("--count", type=int, default=200, help="grasps per object")
    parser.add_argument("--acronym", type=pathlib.Path, default=None,
                        help="folder with ACRONYM's grasps/ and meshes/")
    parser.add_argument("--patch-poses", type=int, default=10,
                        help="closure poses per case compared against all pad points")
    parser.add_argument("--baseline", type=pathlib.Path, default=None,
                        help="folder holding another version's meshgrasp package: its "
                             "load stage, pool start-up and --workers 2 run are measured "
                             "too, as before")
    parser.add_argument("--pool-repeats", type=int, default=3,
                        help="--workers 2 runs of each version, alternated")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--markdown", type=pathlib.Path, default=None)
    args = parser.parse_args()
    files = object_files(args.objects, args.quick)
    gripper = ParallelJawGripper()
    load_object(files[0], scale=args.scale)  # warm: imports, embree
    col = collision_stage(files, args.scale, args.count, gripper)
    print(f"collision: checked {col['checked']}, seconds {col['collision']}, "
          f"same {col['same']}", flush=True)
    ld = load_stage(files, args.scale, args.baseline)
    print(f"load: {ld}", flush=True)
    wr = write_stage(files, args.scale, args.count, gripper, 5 if args.quick else 20)
    print(f"write: {wr}", flush=True)
    st = startup_stage(args.baseline)
    print(f"start-up: {st}", flush=True)
    run = run_stage(files, args.scale, args.count, args.baseline, args.pool_repeats)
    print({k: (v.grasps_per_second, v.seconds, v.startup_seconds)
           for k, v in run["summaries"].items()}, run["pool"], "same", run["same"],
          flush=True)
    cases = epsilon_cases(args.quick, args.acronym)
    eps = epsilon_stage(cases)
    for r in eps:
        print({k: v for k, v in r.items() if k != "result"}, flush=True)
    patches = patch_stage([(c, r["result"]) for c, r in zip(cases, eps, strict=True)],
                          2 if args.quick else args.patch_poses)
    lines = report(col, ld, wr, st, run, eps, patches, args)
    print("\n".join(lines))
    if args.markdown:
        args.markdown.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
