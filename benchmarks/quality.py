"""Benchmark of the qualities beyond epsilon against their baselines, in one process.

* Robust quality: probability of force closure at 25 samples with contacts re-found by
  closing the jaws (``robust_quality(..., epsilon=False)``), grasps per second on one
  core (target: >= 100), against a brute-force reference written here: one sample at a
  time, the open gripper checked by fcl, the two closing rays cast by trimesh from the
  perturbed pads, one ``scipy.optimize.linprog`` closure LP per sample. The same draws go
  to both (sample verdicts must agree), and independent draws (400 per grasp) must agree
  within the binomial 95 % interval.
* Resistance: ``wrench_resistance`` (LP, 26 directions, batched; two contacts go through
  the exact projection of :mod:`meshgrasp.statics._minkowski`) vs one
  ``scipy.optimize.linprog`` per grasp holding all 26 directions (target: <= 0.2 ms per
  grasp), and vs the previous method, one HiGHS LP per grasp; values must agree to 1e-6
  relative. The SOCP is timed too.
* L-infinity epsilon: ``linf_epsilon`` vs the direct Minkowski hull (GraspIt!'s
  construction, ``linf_epsilon_direct``): exact for 2 soft / 3 point contacts (by
  projection; the hull refinement it replaced is timed beside it), a 1 % bracket for 4-5
  (targets: 5 ms; 10x faster than the direct hull).
* ``--physics`` (or ``--physics-only``): the ROC AUC of each metric (force closure,
  epsilon, robust PFC and epsilon under each ``collisions`` mode, resistance, L-infinity
  epsilon, the pad-patch closure and minimum friction of ``evaluate_poses``) against
  MuJoCo's shake label over the same grasps (``meshgrasp.physics.simulate.simulate_grasps``), on
  the non-convex bundled assets and PyBullet objects (CoACD, cached) or, with
  ``--physics-set convex``, five convex primitives; object-clustered bootstrap intervals.

Objects: PyBullet's random_urdfs meshes where pybullet is installed (``pip install
pybullet``), else trimesh primitives. The machine is shared: read the ratios.

Run: ``python benchmarks/quality.py [--quick] [--physics] [--markdown PATH]`` (each table
replaces its marked section of PATH; notes written around the markers stay);
``python benchmarks/quality.py --physics-only --markdown benchmarks/quality_results.md``
replaces only the physics section of the results file.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import trimesh  # noqa: E402

from meshgrasp.evaluate.robust import DEXNET_NOISE, perturbed_poses, robust_quality  # noqa: E402
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.sampling.antipodal import default_torsion, sample_antipodal_grasps  # noqa: E402
from meshgrasp.statics.closure import is_force_closure  # noqa: E402
from meshgrasp.statics.linf import _bracket_one, linf_epsilon, linf_epsilon_direct  # noqa: E402
from meshgrasp.statics.resistance import _lp_one as one_lp  # noqa: E402
from meshgrasp.statics.resistance import default_directions, wrench_resistance  # noqa: E402
from meshgrasp.statics.wrench import wrench_matrix  # noqa: E402
from meshgrasp.tolerances import RESISTANCE_ZERO_TOL  # noqa: E402

FRICTION = 0.5
SAMPLES = 25


def _objects(count: int) -> list:
    try:
        import pybullet_data

        base = Path(pybullet_data.getDataPath()) / "random_urdfs"
        files = sorted(base.glob("*/*.obj"))[:count]
        return [load_object(f, scale=0.015) for f in files]
    except ImportError:
        return [load_object(trimesh.creation.box(extents=(0.04, 0.05, 0.06))),
                load_object(trimesh.creation.cylinder(radius=0.025, height=0.07,
                                                      sections=32)),
                load_object(trimesh.creation.icosphere(subdivisions=3, radius=0.03))][:count]


# ----------------------------------------------------------------------- robust

def _brute_force(obj, gripper, poses, mus, torsion):
    """Per sample: fcl check, two trimesh rays, one linprog closure LP."""
    from scipy.optimize import linprog

    body = gripper.body()
    half = gripper.max_width / 2
    out = np.zeros(len(poses), dtype=bool)
    for s, (pose, mu) in enumerate(zip(poses, mus, strict=True)):
        if obj.collision.in_collision(body, pose[None])[0]:
            continue
        centre = pose[:3, :3] @ np.array([0.0, 0.0, gripper.tcp_offset]) + pose[:3, 3]
        x = pose[:3, 0]
        points, normals = [], []
        for sign in (-1.0, 1.0):  # finger at -x closes along +x, and the reverse
            origin = centre + sign * half * x
            direction = -sign * x
            loc, _, tri = obj.mesh.ray.intersects_location(origin[None], direction[None],
                                                          multiple_hits=True)
            if len(loc) == 0:
                break
            t = (loc - origin) @ direction
            ok = (t >= -1e-9) & (t <= 2 * half)
            if not ok.any():
                break
            k = np.flatnonzero(ok)[np.argmin(t[ok])]
            n = obj.mesh.face_normals[tri[k]]
            points.append(loc[k])
            normals.append(-n if n @ direction < 0 else n)
        if len(points) < 2:
            continue
        W = wrench_matrix(np.array(points), np.array(normals), friction=mu, num_edges=8,
                          torsion=torsion, center=obj.center_of_mass,
                          characteristic_length=obj.characteristic_length)
        K = W.shape[1]
        # max t: W x = 0, sum x = 1, x >= t  (variables x, t)
        A_eq = np.block([[W, np.zeros((6, 1))], [np.ones((1, K)), np.zeros((1, 1))]])
        b_eq = np.r_[np.zeros(6), 1.0]
        A_ub = np.hstack([-np.eye(K), np.ones((K, 1))])
        res = linprog(np.r_[np.zeros(K), -1.0], A_ub=A_ub, b_ub=np.zeros(K), A_eq=A_eq,
                      b_eq=b_eq, bounds=[(None, None)] * (K + 1), method="highs")
        out[s] = res.status == 0 and -res.fun > 1e-9 and np.linalg.matrix_rank(W) == 6
    return out


def bench_robust(objects, grasps_per_object: int, reference_grasps: int, ref_samples: int):
    gripper = ParallelJawGripper()
    torsion = default_torsion(gripper, FRICTION)
    rows = []
    for k, obj in enumerate(objects):
        grasps = sample_antipodal_grasps(obj, gripper, grasps_per_object, friction=FRICTION,
                                         rng=k)
        if len(grasps) == 0:
            continue
        robust_quality(obj, gripper, grasps.poses[:2], samples=2, epsilon=False, rng=0)  # warm
        t = time.perf_counter()
        fast = robust_quality(obj, gripper, grasps.poses, samples=SAMPLES, epsilon=False,
                              rng=1)
        t_fast = time.perf_counter() - t
        # same draws: per-sample verdicts of the fast path and the brute force
        sub = grasps.poses[:reference_grasps]
        moved, mus, _ = perturbed_poses(sub, tcp_offset=gripper.tcp_offset,
                                        center_of_mass=obj.center_of_mass, friction=FRICTION,
                                        samples=SAMPLES, noise=DEXNET_NOISE, rng=2)
        t = time.perf_counter()
        brute = _brute_force(obj, gripper, moved.reshape(-1, 4, 4), mus.reshape(-1), torsion)
        t_brute = (time.perf_counter() - t) / len(sub)
        same = robust_quality(obj, gripper, sub, samples=SAMPLES, epsilon=False, rng=2)
        p_brute = brute.reshape(len(sub), SAMPLES).mean(axis=1)
        agree_same = float(np.mean(np.abs(same.force_closure - p_brute) < 1e-12))
        # independent draws, many samples: within the binomial interval
        a = robust_quality(obj, gripper, sub, samples=ref_samples, epsilon=False, rng=3)
        moved, mus, _ = perturbed_poses(sub, tcp_offset=gripper.tcp_offset,
                                        center_of_mass=obj.center_of_mass, friction=FRICTION,
                                        samples=ref_samples, noise=DEXNET_NOISE, rng=4)
        b = _brute_force(obj, gripper, moved.reshape(-1, 4, 4), mus.reshape(-1),
                         torsion).reshape(len(sub), ref_samples).mean(axis=1)
        pa = a.force_closure
        half = 1.96 * np.sqrt((pa * (1 - pa) + b * (1 - b)) / ref_samples)
        inside = float(np.mean(np.abs(pa - b) <= np.maximum(half, 1.0 / ref_samples)))
        rows.append({"object": obj.name, "faces": len(obj.mesh.faces), "grasps": len(grasps),
                     "grasps_per_s": len(grasps) / t_fast,
                     "brute_ms_per_grasp": 1e3 * t_brute,
                     "ratio": t_brute / (t_fast / len(grasps)),
                     "same_draws_equal": agree_same, "independent_within_ci": inside,
                     "mean_pfc": float(fast.force_closure.mean())})
    return rows


# ------------------------------------------------------------------- resistance

def _linprog_resistance(W, contacts, tasks, fmax):
    """One linprog per grasp: max alpha with one force set per direction."""
    from scipy import sparse
    from scipy.optimize import linprog

    d, K = W.shape
    g = K // contacts
    m = len(tasks)
    eq = sparse.hstack([sparse.block_diag([W] * m), sparse.csr_matrix(tasks.reshape(-1, 1))])
    sums = np.zeros((contacts, K))
    sums[np.repeat(np.arange(contacts), g), np.arange(K)] = 1.0
    ub = sparse.hstack([sparse.block_diag([sums] * m), sparse.csr_matrix((contacts * m, 1))])
    c = np.zeros(K * m + 1)
    c[-1] = -1.0
    res = linprog(c, A_ub=ub, b_ub=np.full(contacts * m, fmax), A_eq=eq,
                  b_eq=np.zeros(d * m), bounds=[(0, None)] * (K * m + 1), method="highs")
    return -res.fun if res.status == 0 else 0.0


def bench_resistance(objects, count: int):
    gripper = ParallelJawGripper()
    torsion = default_torsion(gripper, FRICTION)
    contacts, normals, centers = [], [], []
    for k, obj in enumerate(objects):
        g = sample_antipodal_grasps(obj, gripper, math.ceil(count / len(objects)),
                                    friction=FRICTION, rng=10 + k)
        contacts.append(g.contacts)
        normals.append(g.normals)
        centers.append(np.broadcast_to(obj.center_of_mass, (len(g), 3)))
    P, N, C = (np.concatenate(x)[:count] for x in (contacts, normals, centers))
    mass, fmax = 0.2, 70.0
    kw = dict(friction=FRICTION, torsion=torsion, max_force=fmax, mass=mass, center=C)
    wrench_resistance(P[:4], N[:4], **{**kw, "center": C[:4]})  # warm
    t = time.perf_counter()
    ours = wrench_resistance(P, N, **kw)
    t_ours = (time.perf_counter() - t) / len(P)
    tasks = np.zeros((26, 6))
    tasks[:, :3] = mass * 9.81 * default_directions()
    W = wrench_matrix(P, N, friction=FRICTION, num_edges=8, torsion=torsion, center=C,
                      characteristic_length=1.0)
    # the previous method, in the same process: one HiGHS LP per grasp, shared alpha
    t = time.perf_counter()
    highs = np.array([one_lp(W[i], 2, tasks, fmax) for i in range(len(P))])
    t_highs = (time.perf_counter() - t) / len(P)
    highs[highs < RESISTANCE_ZERO_TOL * fmax / float(np.linalg.norm(tasks, axis=1).min())] = 0
    err_highs = float(np.max(np.abs(highs - ours) / np.maximum(1e-9, np.abs(highs))))
    nb = min(len(P), 100)
    t = time.perf_counter()
    base = np.array([_linprog_resistance(W[i], 2, tasks, fmax) for i in range(nb)])
    t_base = (time.perf_counter() - t) / nb
    err = float(np.max(np.abs(base - ours[:nb]) / np.maximum(1e-12, np.abs(base))))
    err_abs = float(np.max(np.abs(base - ours[:nb])))
    ns = min(len(P), 50)
    t = time.perf_counter()
    socp = wrench_resistance(P[:ns], N[:ns], **{**kw, "center": C[:ns]}, method="socp")
    t_socp = (time.perf_counter() - t) / ns
    return {"grasps": len(P), "ms_per_grasp": 1e3 * t_ours, "linprog_ms": 1e3 * t_base,
            "ratio": t_base / t_ours, "highs_ms": 1e3 * t_highs, "highs_ratio": t_highs / t_ours,
            "highs_rel_diff": err_highs, "max_rel_diff": err if err_abs > 1e-9 else 0.0,
            "socp_ms_per_grasp": 1e3 * t_socp,
            "socp_ge_lp": bool(np.all(socp >= ours[:ns] * (1 - 1e-6) - 1e-9)),
            "nonzero": float(np.mean(ours > 0))}


# ------------------------------------------------------------------------- linf

def _grasp(rng, n, torsion, edges):
    while True:
        p = rng.normal(size=(n, 3))
        p = 0.05 * p / np.linalg.norm(p, axis=1, keepdims=True)
        W = wrench_matrix(p, -p / 0.05 + 0.3 * rng.normal(size=p.shape),
                          friction=rng.uniform(0.3, 1.0), num_edges=edges, torsion=torsion,
                          characteristic_length=0.05)
        if is_force_closure(W):
            return W


def bench_linf(quick: bool):
    cases = [("2 soft", 2, 0.01, 8, 1e-9, True), ("3 point", 3, 0.0, 8, 1e-9, True),
             ("4 point", 4, 0.0, 4, 0.01, True), ("5 point", 5, 0.0, 4, 0.01, True),
             ("4 point", 4, 0.0, 8, 0.01, not quick), ("5 point", 5, 0.0, 8, 0.01, False)]
    rows = []
    rng = np.random.default_rng(0)
    for name, n, torsion, edges, rtol, direct in cases:
        grasps = [_grasp(rng, n, torsion, edges) for _ in range(3 if quick else 20)]
        linf_epsilon(grasps[0], n, rtol=rtol)  # warm
        times, gaps, errs, dtimes, rtimes = [], [], [], [], []
        for W in grasps:
            t = time.perf_counter()
            r = linf_epsilon(W, n, rtol=rtol)
            times.append(time.perf_counter() - t)
            gaps.append(float(r.gap[0]))
            if r.rounds[0] == 0:  # projected: time the hull refinement it replaced
                t = time.perf_counter()
                lo, _, _ = _bracket_one(W, n, rtol, 200, 8)
                rtimes.append(time.perf_counter() - t)
                errs.append(abs(lo - r.lower[0]) / max(r.lower[0], 1e-300))
            if direct:
                t = time.perf_counter()
                ref = linf_epsilon_direct(W, n)[0]
                dtimes.append(time.perf_counter() - t)
                inside = r.lower[0] <= ref * (1 + 1e-9) and r.upper[0] >= ref * (1 - 1e-9)
                errs.append(0.0 if inside else abs(r.lower[0] - ref) / ref)
            if direct and len(dtimes) >= (1 if edges == 8 and n >= 4 else 3):
                direct = False
        batch = np.stack(grasps)
        t = time.perf_counter()
        linf_epsilon(batch, n, rtol=rtol)
        t_batch = (time.perf_counter() - t) / len(grasps)
        rows.append({"case": f"{name}, {edges} edges", "points": (edges * (2 if torsion else 1)
                                                                  + 1) ** n,
                     "rtol": rtol, "ms": 1e3 * float(np.median(times)),
                     "batch_ms": 1e3 * t_batch,
                     "refine_ms": 1e3 * float(np.median(rtimes)) if rtimes else float("nan"),
                     "max_gap": max(gaps),
                     "direct_ms": 1e3 * float(np.median(dtimes)) if dtimes else float("nan"),
                     "ratio": (float(np.median(dtimes)) / float(np.median(times))
                               if dtimes else float("nan")),
                     "outside_bracket": max(errs) if errs else float("nan")})
    return rows


# ---------------------------------------------------------------- physics AUC

def _physics_mark(kind: str) -> tuple[str, str]:
    """The comments around one object set's physics section in the results file."""
    return f"<!-- physics-auc {kind} -->", f"<!-- /physics-auc {kind} -->"
NEGATIVES = 0.3  # share of ACRONYM-style negatives among the grasps of each object
NONCONVEX = 0.9  # an object is non-convex below this mesh volume / hull volume
BOOTSTRAP = 2000  # resamples of the objects for the 95 % intervals


def _auc(score: np.ndarray, label: np.ndarray) -> float:
    """ROC AUC (Mann-Whitney U with average ranks for ties); NaN with one class only."""
    from scipy.stats import rankdata

    pos, neg = int(label.sum()), int((~label).sum())
    if pos == 0 or neg == 0:
        return float("nan")
    ranks = rankdata(score)
    return float((ranks[label].sum() - pos * (pos + 1) / 2) / (pos * neg))


def _convex_objects() -> list:
    """Convex primitives: MuJoCo collides with convex parts, so these need no CoACD."""
    return [("box", load_object(trimesh.creation.box(extents=(0.04, 0.05, 0.08)))),
            ("cylinder", load_object(trimesh.creation.cylinder(radius=0.03, height=0.09,
                                                               sections=32))),
            ("sphere", load_object(trimesh.creation.icosphere(subdivisions=3, radius=0.035))),
            ("capsule", load_object(trimesh.creation.capsule(height=0.06, radius=0.02,
                                                             count=[16, 16]))),
            ("cone", load_object(trimesh.creation.cone(radius=0.035, height=0.07,
                                                       sections=32)))]


def _decompose_in_child(path: str) -> None:
    load_object(path, decompose=True)  # fills the CoACD cache


def _nonconvex_objects(folder: Path, pybullet: int) -> tuple[list, list[str]]:
    """The bundled assets and the first ``pybullet`` random_urdfs objects whose volume is
    under :data:`NONCONVEX` of their hull's, decomposed with CoACD (cached on disk; the
    first run takes minutes per object), as benchmarks/physics.py loads them (the same
    files, so the same cache entries). Returns ``[(name, object)]`` and the skipped names.
    """
    import multiprocessing

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from sampling import pybullet_objects

    files = {f"assets/{p.stem}": p for p in sorted((ROOT / "assets").glob("*.obj"))}
    files.update(pybullet_objects(folder, pybullet))
    objects, skipped = [], []
    for name, path in files.items():
        mesh = trimesh.load(path, force="mesh")
        if mesh.volume >= NONCONVEX * mesh.convex_hull.volume:
            continue
        # CoACD can abort the process: decompose in a child first, which fills the cache
        child = multiprocessing.get_context("spawn").Process(target=_decompose_in_child,
                                                             args=(str(path),))
        child.start()
        child.join()
        if child.exitcode != 0:
            skipped.append(name)
            continue
        objects.append((name, load_object(path, decompose=True)))
    return objects, skipped


def _physics_scores(name: str, obj, gripper, per_object: int, seed: int) -> dict:
    """One object's grasps (antipodal, then negatives), their MuJoCo label and metrics."""
    from meshgrasp.evaluate.poses import evaluate_poses
    from meshgrasp.physics.simulate import FORCE_LIMIT, MASS, simulate_grasps

    torsion = default_torsion(gripper, FRICTION)
    g, stats = sample_antipodal_grasps(obj, gripper, per_object, friction=FRICTION,
                                       negatives=NEGATIVES, rng=seed, return_stats=True)
    out: dict = {"name": name, "n": len(g), "negative": np.arange(len(g)) >= len(g) -
                 stats.negatives}
    if len(g) == 0:
        return out
    out["held"] = simulate_grasps(obj, gripper, g, protocol="shake", friction=FRICTION,
                                  rng=seed).held
    W = wrench_matrix(g.contacts, g.normals, friction=FRICTION, num_edges=8,
                      torsion=torsion, center=obj.center_of_mass,
                      characteristic_length=obj.characteristic_length)
    scores = {"force_closure": g.force_closure.astype(float), "epsilon": g.epsilon}
    for mode, suffix in (("fail", ""), ("score", "_score"), ("skip", "_skip")):
        r = robust_quality(obj, gripper, g, samples=SAMPLES, friction=FRICTION,
                           collisions=mode, rng=seed)
        # skip: NaN where every sample collides (the hand never gets there): lowest
        scores[f"robust_pfc{suffix}"] = np.nan_to_num(r.force_closure, nan=-1.0)
        scores[f"robust_epsilon{suffix}"] = np.nan_to_num(r.epsilon_mean, nan=-1.0)
        if mode == "fail":
            scores["robust_epsilon_q10"] = r.epsilon_quantile
            out["collided"] = r.collided
    scores["resistance_lp"] = wrench_resistance(
        g.contacts, g.normals, friction=FRICTION, torsion=torsion, max_force=FORCE_LIMIT,
        mass=MASS, center=obj.center_of_mass)
    scores["linf_epsilon"] = linf_epsilon(W, 2).value
    pe = evaluate_poses(obj, gripper, g.poses, friction=FRICTION, epsilon=False)
    scores["patch_closure"] = pe.force_closure.astype(float)
    # the lower the friction a grasp needs, the better: a score is its negative
    scores["patch_min_friction"] = -np.nan_to_num(pe.min_friction, nan=np.inf)
    out["scores"] = scores
    return out


def _cluster_bootstrap(rows: list, keys: list[str], select, rng) -> dict:
    """AUC per metric over the pooled grasps ``select(row)`` with a 95 % interval from
    resampling the objects (grasps of one object are not independent), and the
    interval of each metric's AUC minus the best one's on the same resamples."""
    parts = [(np.asarray(r["held"])[select(r)], {k: r["scores"][k][select(r)] for k in keys})
             for r in rows if "held" in r]

    def aucs(idx):
        label = np.concatenate([parts[i][0] for i in idx])
        return np.array([_auc(np.concatenate([parts[i][1][k] for i in idx]), label)
                         for k in keys])

    point = aucs(range(len(parts)))
    boot = np.array([aucs(rng.integers(0, len(parts), len(parts)))
                     for _ in range(BOOTSTRAP)])
    best = int(np.nanargmax(point)) if np.isfinite(point).any() else None
    # one label only: nothing to rank, no best and no differences
    diff = boot - boot[:, [best]] if best is not None else np.full_like(boot, np.nan)
    label = np.concatenate([p[0] for p in parts])
    with warnings.catch_warnings():  # a metric with no ranked resample is NaN, as meant
        warnings.simplefilter("ignore", RuntimeWarning)
        low, high = np.nanpercentile(boot, 2.5, axis=0), np.nanpercentile(boot, 97.5, axis=0)
        d_low = np.nanpercentile(diff, 2.5, axis=0)
        d_high = np.nanpercentile(diff, 97.5, axis=0)
    per_object = []
    for k in keys:
        v = [_auc(p[1][k], p[0]) for p in parts]
        per_object.append(float(np.nanmean(v)) if np.isfinite(v).any() else float("nan"))
    return {"grasps": len(label), "objects": len(parts), "held": float(label.mean()),
            "both_classes": int(sum(0 < p[0].mean() < 1 for p in parts)),
            "best": keys[best] if best is not None else None,
            "auc": dict(zip(keys, point, strict=True)),
            "low": dict(zip(keys, low, strict=True)),
            "high": dict(zip(keys, high, strict=True)),
            "diff_low": dict(zip(keys, d_low, strict=True)),
            "diff_high": dict(zip(keys, d_high, strict=True)),
            "per_object": dict(zip(keys, per_object, strict=True))}


def bench_physics_auc(objects: list, per_object: int, seed: int = 20) -> dict:
    """Which metric predicts MuJoCo's shake label best, over the same grasps.

    ``objects`` is ``[(name, GraspObject)]``. Per object ``per_object`` grasps, of which
    ``ceil(NEGATIVES * per_object)`` are ACRONYM-style negatives; the AUC is reported over
    the antipodal grasps alone (what the sampler keeps) and over all of them.
    """
    gripper = ParallelJawGripper()
    rows = []
    for k, (name, obj) in enumerate(objects):
        t = time.perf_counter()
        rows.append(_physics_scores(name, obj, gripper, per_object, seed + k))
        r = rows[-1]
        held = float(np.mean(r["held"])) if "held" in r else float("nan")
        print(f"physics-auc {name:16s} {r['n']:4d} grasps, held {held:.2f}, "
              f"{time.perf_counter() - t:.1f} s", flush=True)
    keys = list(next(r["scores"] for r in rows if "scores" in r))
    rng = np.random.default_rng(0)
    return {"rows": rows, "keys": keys, "per_object_count": per_object,
            "antipodal": _cluster_bootstrap(rows, keys, lambda r: ~r["negative"], rng),
            "all": _cluster_bootstrap(rows, keys, lambda r: np.ones(r["n"], bool), rng)}


def _physics_markdown(physics: dict, command: str) -> str:
    """The physics section, between :func:`_physics_mark` (replaced in place by a rerun)."""
    a, b = physics["antipodal"], physics["all"]
    rows = physics["rows"]
    collided = np.concatenate([r["collided"][~r["negative"]] for r in rows if "held" in r])
    mark = _physics_mark(physics["set"])
    lines = [mark[0], f"## Which metric predicts the physics label ({physics['set']} "
             "objects, MuJoCo shake, ROC AUC)", "", f"`{command}`. {physics['summary']}", "",
             f"Antipodal grasps: {a['grasps']} on {a['objects']} objects, "
             f"{100 * a['held']:.1f} % held ({a['both_classes']} objects have both "
             f"labels). With the negatives: {b['grasps']} grasps, {100 * b['held']:.1f} % "
             f"held. Under Dex-Net's noise {100 * collided.mean():.0f} % of the antipodal "
             "grasps' perturbed samples put the open hand into the object.", "",
             "| metric | AUC, antipodal | 95 % CI | minus best, 95 % CI | mean per object "
             "| AUC, with negatives | 95 % CI | minus best, 95 % CI |",
             "|---|---|---|---|---|---|---|---|"]
    for k in physics["keys"]:
        cells = [k]
        for s, extra in ((a, True), (b, False)):
            best = " **(best)**" if k == s["best"] else ""
            cells += [f"{s['auc'][k]:.3f}{best}", f"{s['low'][k]:.3f}-{s['high'][k]:.3f}",
                      "-" if k == s["best"] else
                      f"{s['diff_low'][k]:+.3f} to {s['diff_high'][k]:+.3f}"]
            if extra:
                cells.append(f"{s['per_object'][k]:.3f}")
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "Per object (antipodal grasps):", "",
              "| object | grasps | held | collided samples |", "|---|---|---|---|"]
    for r in rows:
        if "held" not in r:
            lines.append(f"| {r['name']} | 0 | - | - |")
            continue
        m = ~r["negative"]
        lines.append(f"| {r['name']} | {int(m.sum())} | {np.mean(r['held'][m]):.2f} | "
                     f"{np.mean(r['collided'][m]):.2f} |")
    lines.append(mark[1])
    return "\n".join(lines) + "\n"


def _replace_section(path: Path, text: str, mark: tuple[str, str]) -> None:
    """Write ``text`` over the marked section of ``path`` (appended when it has none)."""
    old = path.read_text() if path.exists() else ""
    if mark[0] in old and mark[1] in old:
        head, rest = old.split(mark[0], 1)
        tail = rest.split(mark[1], 1)[1].lstrip("\n")
        new = head + text + ("\n" + tail if tail else "")
    else:
        new = old.rstrip("\n") + "\n\n" + text if old else text
    path.write_text(new)


# ------------------------------------------------------------------------- main

def _mark(name: str) -> tuple[str, str]:
    return f"<!-- quality {name} -->", f"<!-- /quality {name} -->"


def _sections(robust, resistance, linf, quick: bool) -> list[tuple[str, str]]:
    """``(name, markdown)`` of each generated table, between its markers: a rerun with
    ``--markdown`` replaces them and keeps the notes written around them."""
    head = ["# Quality benchmark (benchmarks/quality.py)", "",
            f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, shared "
            "with other jobs (load average "
            f"{os.getloadavg()[0]:.1f}): absolute times are inflated, read the ratios."
            f"{' Quick run.' if quick else ''}"]
    rob = ["## Robust quality (probability of force closure, 25 samples, jaws re-closed)", "",
           "| object | faces | grasps | grasps/s (1 core) | brute force ms/grasp | ratio "
           "| same draws equal | independent within 95% CI | mean PFC |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in robust:
        rob.append(f"| {r['object']} | {r['faces']} | {r['grasps']} | "
                   f"{r['grasps_per_s']:.0f} | {r['brute_ms_per_grasp']:.1f} | "
                   f"{r['ratio']:.0f}x | {r['same_draws_equal']:.2f} | "
                   f"{r['independent_within_ci']:.2f} | {r['mean_pfc']:.2f} |")
    r = resistance
    res = ["## Resistance (LP, 26 directions, batched) vs one linprog per grasp", "",
           "| grasps | ms/grasp | linprog ms/grasp | ratio | max rel. diff | HiGHS LP "
           "ms/grasp (previous) | ratio | rel. diff | SOCP ms/grasp | SOCP >= LP | nonzero |",
           "|---|---|---|---|---|---|---|---|---|---|---|",
           f"| {r['grasps']} | {r['ms_per_grasp']:.3f} | {r['linprog_ms']:.2f} | "
           f"{r['ratio']:.0f}x | {r['max_rel_diff']:.1e} | {r['highs_ms']:.2f} | "
           f"{r['highs_ratio']:.0f}x | {r['highs_rel_diff']:.1e} | "
           f"{r['socp_ms_per_grasp']:.2f} | {r['socp_ge_lp']} | {r['nonzero']:.2f} |"]
    lin = ["## L-infinity epsilon vs the direct Minkowski hull", "",
           "| case | direct points | rtol | ms (median, one call) | ms/grasp (batch) "
           "| hull refinement ms | max gap | direct ms | ratio | outside bracket |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in linf:
        lin.append(f"| {r['case']} | {r['points']} | {r['rtol']:g} | {r['ms']:.2f} | "
                   f"{r['batch_ms']:.2f} | {r['refine_ms']:.1f} | "
                   f"{r['max_gap']:.1e} | {r['direct_ms']:.0f} | {r['ratio']:.0f}x | "
                   f"{r['outside_bracket']:.1e} |")
    out = []
    for name, lines in (("header", head), ("robust", rob), ("resistance", res),
                        ("linf", lin)):
        start, end = _mark(name)
        out.append((name, "\n".join([start, *lines, end]) + "\n"))
    return out


def _markdown(robust, resistance, linf, quick: bool, physics=None) -> str:
    parts = [text for _, text in _sections(robust, resistance, linf, quick)]
    if physics is not None:
        parts.append(_physics_markdown(physics, physics["command"]))
    return "\n".join(parts)


def _physics(args) -> dict:
    """Run :func:`bench_physics_auc` on the chosen set; the summary line for the table."""
    import tempfile

    t, c = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory() as tmp:
        if args.physics_set == "convex":
            objects, skipped = _convex_objects(), []
            kind = "five convex primitives (box, cylinder, sphere, capsule, cone)"
        else:
            objects, skipped = _nonconvex_objects(Path(tmp), args.pybullet)
            kind = (f"the non-convex objects (volume under {NONCONVEX:g} of the hull's) among "
                    f"the bundled assets and the first {args.pybullet} of PyBullet's "
                    "random_urdfs (scale 0.015), decomposed with CoACD for MuJoCo")
        physics = bench_physics_auc(objects, args.physics_grasps)
    neg = math.ceil(NEGATIVES * args.physics_grasps)
    physics["summary"] = (
        f"Objects: {kind}"
        + (f"; skipped (CoACD failed): {', '.join(skipped)}" if skipped else "")
        + f". Per object {args.physics_grasps} grasps from the antipodal sampler (default "
        f"Franka gripper, friction {FRICTION}), the last {neg} of them ACRONYM-style "
        f"negatives (`negatives={NEGATIVES}`); each simulated with MuJoCo's shake protocol "
        "(`simulate_grasps` defaults: 70 N per finger, 0.2 kg) and scored by every metric "
        f"(robust: {SAMPLES} samples of Dex-Net's noise, `collisions` fail / score / skip; "
        "resistance: 70 N, 0.2 kg, 26 directions; patch: `evaluate_poses`, whole pads at "
        "the 4 mm default; patch_min_friction ranked by its negative). AUC: pooled over "
        "the objects' grasps, ties at average rank; 95 % intervals from "
        f"{BOOTSTRAP} resamples of the objects (clustered: grasps of one object are not "
        "independent); 'minus best' is each metric's AUC minus the best one's on the same "
        "resamples (an interval that excludes 0 is a real difference); 'mean per object' "
        "averages the AUC of the objects that have both labels. "
        f"{time.perf_counter() - t:.0f} s wall, {time.process_time() - c:.0f} s CPU in "
        f"this process (load average {os.getloadavg()[0]:.1f} on "
        f"{os.cpu_count()} shared cores).")
    physics["set"] = args.physics_set
    physics["command"] = ("python benchmarks/quality.py --physics-only --markdown "
                          "benchmarks/quality_results.md"
                          + ("" if args.physics_set == "nonconvex" else
                             f" --physics-set {args.physics_set}")
                          + ("" if args.physics_grasps == 200 else
                             f" --physics-grasps {args.physics_grasps}")
                          + ("" if args.pybullet == 30 else f" --pybullet {args.pybullet}"))
    return physics


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--markdown", default=None, metavar="PATH")
    parser.add_argument("--physics", action="store_true",
                        help="also the ROC AUC of each metric against MuJoCo's shake label "
                        "(pip install 'meshgrasp[physics,objectsets]')")
    parser.add_argument("--physics-only", action="store_true",
                        help="only the ROC AUC table; with --markdown it replaces that "
                        "section of the file and keeps the others")
    parser.add_argument("--physics-set", choices=("nonconvex", "convex"), default="nonconvex")
    parser.add_argument("--physics-grasps", type=int, default=200,
                        help="grasps per object, 30 %% of them negatives (default 200)")
    parser.add_argument("--pybullet", type=int, default=30,
                        help="PyBullet random_urdfs objects considered (default 30)")
    args = parser.parse_args()
    if args.physics_only:
        physics = _physics(args)
        text = _physics_markdown(physics, physics["command"])
        print(text)
        if args.markdown:
            _replace_section(Path(args.markdown), text, _physics_mark(args.physics_set))
        return
    objects = _objects(2 if args.quick else 4)
    robust = bench_robust(objects, 60 if args.quick else 200, 3 if args.quick else 5,
                          100 if args.quick else 400)
    resistance = bench_resistance(objects, 200 if args.quick else 1000)
    linf = bench_linf(args.quick)
    physics = _physics(args) if args.physics else None
    text = _markdown(robust, resistance, linf, args.quick, physics)
    print(text)
    if args.markdown:  # each table replaces its marked section; the notes around stay
        path = Path(args.markdown)
        for name, section in _sections(robust, resistance, linf, args.quick):
            _replace_section(path, section, _mark(name))
        if physics is not None:
            _replace_section(path, _physics_markdown(physics, physics["command"]),
                             _physics_mark(args.physics_set))


if __name__ == "__main__":
    main()
