"""Benchmark of the statics core against its baselines, in one process.

Suite: two soft-finger contacts and 3, 4, 5 point contacts with friction, on a box and a
sphere, cone edges 4, 8, 16, friction drawn from [0.3, 1.0], half of the grasps of each row
force closure and half not. Per row:

* epsilon_quality vs a bare ``scipy.spatial.ConvexHull`` of the same columns, separately
  on closure grasps (target: at most 1.15x) and non-closure grasps (target: 3x faster);
* epsilon_quality vs a per-facet-QP epsilon (the method Dex-Net uses: the distance from
  the origin to every hull facet by its own small QP), written here (target: 50x faster,
  values equal to 1e-6 relative);
* is_force_closure vs ``scipy.optimize.linprog(method="highs")`` on the textbook LP
  (target: 2x faster per grasp).

Then: a batch of 1,000 grasps through is_force_closure vs linprog per grasp (target: 5x
faster per grasp), and wrench_matrix for 10,000 two-contact soft-finger grasps vs their
closure tests (target: under 5%).

Two soft fingers from the wrench set's structure (:mod:`meshgrasp.statics.pair_epsilon`): per
``m`` in 4, 8, 16, a batch of pairs through ``pair_closure_and_epsilon`` vs one bare
``ConvexHull`` per pair and vs ``closure_and_epsilon`` (the general path), in the same run
(target: 10x faster than one qhull call per pair); then the agreement run, ``--pairs``
random and antipodal pairs (boxes with exactly and nearly antiparallel normals, spheres,
random pairs, and the sampler's pairs on the bundled mug and torus; m from 4 to 16,
friction 0.1-1.5, gamma > 0) against ``closure_and_epsilon``: verdicts identical and
epsilon equal to 1e-9 relative (target). Three point contacts
(:mod:`meshgrasp.statics.triple_epsilon`) the same way, on sphere sets (no target: measured).

Run: ``python benchmarks/statics.py [--quick] [--pairs N] [--pairs-only] [--markdown PATH]``.
Prints a table and writes JSON to ``benchmarks/results/statics.json`` (``statics_pairs.json``
with ``--pairs-only``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from meshgrasp.statics._certify import decide  # noqa: E402
from meshgrasp.statics.closure import is_force_closure  # noqa: E402
from meshgrasp.statics.pair_epsilon import pair_closure_and_epsilon  # noqa: E402
from meshgrasp.statics.quality import closure_and_epsilon, epsilon_quality  # noqa: E402
from meshgrasp.statics.triple_epsilon import triple_closure_and_epsilon  # noqa: E402
from meshgrasp.statics.wrench import wrench_matrix  # noqa: E402

TORSION = 0.005  # soft-finger gamma, metres
BOX_HALF = np.array([0.05, 0.03, 0.02])  # metres
SPHERE_RADIUS = 0.04


# ------------------------------------------------------------------------ grasps

def _box_surface(rng, shape):
    """Uniform-by-area points on the box surface and inward normals."""
    areas = np.array([BOX_HALF[1] * BOX_HALF[2], BOX_HALF[0] * BOX_HALF[2],
                      BOX_HALF[0] * BOX_HALF[1]])
    axis = rng.choice(3, size=shape, p=areas / areas.sum())
    sign = np.where(rng.random(shape) < 0.5, 1.0, -1.0)
    p = rng.uniform(-1, 1, size=shape + (3,)) * BOX_HALF
    np.put_along_axis(p, axis[..., None], (sign * BOX_HALF[axis])[..., None], axis=-1)
    n = np.zeros(shape + (3,))
    np.put_along_axis(n, axis[..., None], -sign[..., None], axis=-1)
    return p, n


def _sphere_surface(rng, shape):
    u = rng.normal(size=shape + (3,))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    return SPHERE_RADIUS * u, -u


def _soft_pairs(rng, obj, count):
    """Two contacts roughly opposite each other (a jaw-like pair), so closure is common."""
    surface = _box_surface if obj == "box" else _sphere_surface
    p1, n1 = surface(rng, (count,))
    if obj == "sphere":
        u = -p1 / SPHERE_RADIUS + 0.35 * rng.normal(size=p1.shape)
        u /= np.linalg.norm(u, axis=-1, keepdims=True)
        p2, n2 = SPHERE_RADIUS * u, -u
    else:
        axis = np.argmax(np.abs(n1), axis=-1)
        p2 = p1 + 0.25 * rng.normal(size=p1.shape) * BOX_HALF
        p2 = np.clip(p2, -BOX_HALF, BOX_HALF)
        opposite = -np.take_along_axis(p1, axis[:, None], axis=-1)[:, 0]
        np.put_along_axis(p2, axis[:, None], opposite[:, None], axis=-1)
        n2 = -n1
    return np.stack([p1, p2], axis=1), np.stack([n1, n2], axis=1)


def _contact_sets(rng, obj, contacts, count):
    if contacts == "2soft":
        return _soft_pairs(rng, obj, count)
    surface = _box_surface if obj == "box" else _sphere_surface
    return surface(rng, (count, int(contacts)))


def _length(obj):
    return float(np.linalg.norm(BOX_HALF)) if obj == "box" else SPHERE_RADIUS


def make_row(rng, obj, contacts, edges, per_class):
    """``per_class`` closure and ``per_class`` non-closure wrench matrices for one row."""
    torsion = TORSION if contacts == "2soft" else 0.0
    keep = {True: [], False: []}
    for _ in range(200):
        p, n = _contact_sets(rng, obj, contacts, 400)
        mu = rng.uniform(0.3, 1.0, size=p.shape[:2])
        W = wrench_matrix(p, n, friction=mu, num_edges=edges, torsion=torsion,
                          characteristic_length=_length(obj))
        verdict = decide(W)
        for label in (True, False):
            need = per_class - len(keep[label])
            keep[label].extend(W[verdict == label][:max(need, 0)])
        if all(len(v) >= per_class for v in keep.values()):
            break
    return np.array(keep[True]), np.array(keep[False])


# --------------------------------------------------------------------- baselines

def bare_hull(W):
    from scipy.spatial import ConvexHull, QhullError

    try:
        return ConvexHull(W.T)
    except QhullError:
        return None


def map_hulls(Ws):
    """One bare ConvexHull per wrench matrix."""
    return [bare_hull(W) for W in Ws]


def textbook_linprog(W):
    """max t s.t. W x = 0, sum x = 1, x >= t, x >= 0 (scipy.optimize.linprog, HiGHS)."""
    from scipy.optimize import linprog

    d, K = W.shape
    res = linprog(np.r_[np.zeros(K), -1.0],
                  A_ub=np.hstack([-np.eye(K), np.ones((K, 1))]), b_ub=np.zeros(K),
                  A_eq=np.hstack([np.vstack([W, np.ones(K)]), np.zeros((d + 1, 1))]),
                  b_eq=np.r_[np.zeros(d), 1.0],
                  bounds=[(0, None)] * K + [(None, None)], method="highs")
    return res.status == 0 and -res.fun > 1e-9


def per_facet_qp_epsilon(W):
    """Dex-Net's epsilon: for each hull facet, a QP for the nearest point of the facet
    (``min ||V a||^2, a >= 0, sum a = 1`` over its vertices ``V``); the minimum over facets.
    Clarabel solves each QP (Dex-Net used cvxopt)."""
    import clarabel
    from scipy import sparse

    hull = bare_hull(W)
    pts = W.T
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    best = np.inf
    for simplex in hull.simplices:
        V = pts[simplex].T
        k = V.shape[1]
        P = sparse.csc_matrix(np.triu(2.0 * V.T @ V))
        A = sparse.csc_matrix(np.vstack([np.ones((1, k)), -np.eye(k)]))
        b = np.zeros(k + 1)
        b[0] = 1.0
        sol = clarabel.DefaultSolver(P, np.zeros(k), A, b,
                                     [clarabel.ZeroConeT(1), clarabel.NonnegativeConeT(k)],
                                     settings).solve()
        a = np.clip(np.asarray(sol.x), 0, None)
        best = min(best, float(np.linalg.norm(V @ (a / a.sum()))))
    return best


def timed(fn, *args, repeats=1):
    """(result, best-of-repeats seconds)."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn(*args)
        best = min(best, time.perf_counter() - t0)
    return out, best


# ------------------------------------------------------------------------- suite

def run_row(rng, obj, contacts, edges, args):
    yes, no = make_row(rng, obj, contacts, edges, args.per_class)
    row = dict(object=obj, contacts=contacts, num_edges=edges, columns=int(yes.shape[2]),
               closure_grasps=len(yes), non_closure_grasps=len(no))
    r = args.repeats

    def pair(W):
        """Best-of-r seconds for the bare hull and for epsilon_quality, interleaved so that
        load from other processes hits both alike."""
        t_hull, t_eps, value = np.inf, np.inf, None
        for _ in range(r):
            t_hull = min(t_hull, timed(bare_hull, W)[1])
            value, t = timed(epsilon_quality, W)
            t_eps = min(t_eps, t)
        return t_hull, t_eps, value

    hull_yes = eps_yes = hull_no = eps_no = 0.0
    values = []
    for W in yes:
        th, te, v = pair(W)
        hull_yes, eps_yes = hull_yes + th, eps_yes + te
        values.append(v)
    for W in no:
        th, te, v = pair(W)
        hull_no, eps_no = hull_no + th, eps_no + te
        assert v == 0.0
    assert all(v > 0 for v in values)
    row.update(hull_closure_ms=1e3 * hull_yes / len(yes), eps_closure_ms=1e3 * eps_yes / len(yes),
               hull_non_ms=1e3 * hull_no / len(no), eps_non_ms=1e3 * eps_no / len(no))
    row["eps_over_hull_closure"] = eps_yes / hull_yes
    row["hull_over_eps_non"] = hull_no / eps_no

    k = min(args.facet_qp, len(yes))
    qp_t, ours_t, rel = 0.0, 0.0, 0.0
    for W, v in zip(yes[:k], values[:k], strict=True):
        ref, t = timed(per_facet_qp_epsilon, W)
        qp_t += t
        ours_t += timed(epsilon_quality, W, repeats=r)[1]
        rel = max(rel, abs(ref - v) / ref)
    row.update(facet_qp_ms=1e3 * qp_t / k, facet_qp_speedup=qp_t / ours_t,
               facet_qp_max_rel_diff=rel)

    lp_t, ours_t, mismatch = 0.0, 0.0, 0
    for W, label in [(W, True) for W in yes] + [(W, False) for W in no]:
        t_ref = t_mine = np.inf
        for _ in range(r):
            ref, t = timed(textbook_linprog, W)
            t_ref = min(t_ref, t)
            mine, t = timed(is_force_closure, W)
            t_mine = min(t_mine, t)
        lp_t, ours_t = lp_t + t_ref, ours_t + t_mine
        mismatch += int(ref != label) + int(mine != label)
    total = len(yes) + len(no)
    row.update(linprog_ms=1e3 * lp_t / total, closure_ms=1e3 * ours_t / total,
               closure_speedup=lp_t / ours_t, verdict_mismatches=mismatch)
    return row


def run_batch(rng, args):
    """1,000 grasps (half closure) of one configuration through the batched path."""
    out = []
    for obj, contacts, edges in (("box", "2soft", 8), ("sphere", "4", 8)):
        yes, no = make_row(rng, obj, contacts, edges, args.batch // 2)
        W = np.concatenate([yes, no])
        W = W[rng.permutation(len(W))]
        verdict, t_batch = timed(is_force_closure, W, repeats=args.repeats)
        sub = W[: args.batch_baseline]
        t_lp = sum(timed(textbook_linprog, w)[1] for w in sub) / len(sub)
        agree = all(textbook_linprog(w) == v for w, v in zip(sub, verdict, strict=False))
        out.append(dict(object=obj, contacts=contacts, num_edges=edges, grasps=len(W),
                        batched_ms_per_grasp=1e3 * t_batch / len(W),
                        linprog_ms_per_grasp=1e3 * t_lp,
                        speedup=t_lp / (t_batch / len(W)), agree_with_linprog=bool(agree)))
    return out


def run_assembly(rng, args):
    """wrench_matrix for many two-contact soft-finger grasps vs their closure tests."""
    count = args.assembly
    p, n = _soft_pairs(rng, "box", count)
    mu = rng.uniform(0.3, 1.0, size=(count, 2))

    def assemble():
        return wrench_matrix(p, n, friction=mu, num_edges=8, torsion=TORSION,
                             characteristic_length=_length("box"))

    W, t_w = timed(assemble, repeats=3)
    verdict, t_c = timed(is_force_closure, W)
    return dict(grasps=count, assembly_s=t_w, closure_s=t_c, ratio=t_w / t_c,
                closure_fraction=float(np.mean(verdict)))


# ------------------------------------------------------------ two soft fingers

def _mesh_pairs(count):
    """The antipodal sampler's contact pairs on the bundled mug and torus (object frame
    about the centre of mass), with each object's characteristic length."""
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import load_object
    from meshgrasp.sampling.antipodal import sample_antipodal_grasps

    out = []
    for name in ("mug", "torus"):
        obj = load_object(ROOT / "assets" / f"{name}.obj")
        g = sample_antipodal_grasps(obj, ParallelJawGripper(), count, rng=0)
        _, first = np.unique(g.contacts.reshape(len(g), -1), axis=0, return_index=True)
        out.append((g.contacts[first] - obj.center_of_mass, g.normals[first],
                    float(obj.characteristic_length)))
    return out


def _pair_batch(rng, kind, count, meshes):
    """``count`` soft pairs of one kind: (points, normals, characteristic length)."""
    if kind in ("box", "box-tilted"):
        p, n = _soft_pairs(rng, "box", count)
        if kind == "box-tilted":
            n[:, 1] += 10.0 ** rng.uniform(-6, -2, (count, 1)) * rng.normal(size=(count, 3))
        return p, n, _length("box")
    if kind == "sphere":
        p, n = _soft_pairs(rng, "sphere", count)
        return p, n, _length("sphere")
    if kind == "random":
        p = 0.05 * rng.normal(size=(count, 2, 3))
        return p, -p + 0.03 * rng.normal(size=p.shape), 0.05
    p_all, n_all, rho = meshes[int(rng.integers(len(meshes)))]
    pick = rng.integers(0, len(p_all), count)
    return p_all[pick], n_all[pick], rho


PAIR_KINDS = ("box", "box-tilted", "sphere", "random", "mesh")


def run_pair_speed(rng, args, meshes):
    """Per m: the batched pair path vs one qhull call per pair, same pairs, same run."""
    out = []
    for m in (4, 8, 16):
        ps, ns, rhos = zip(*(_pair_batch(rng, kind, args.pair_batch // len(PAIR_KINDS),
                                         meshes) for kind in PAIR_KINDS), strict=True)
        p, n = np.concatenate(ps), np.concatenate(ns)
        rho = np.concatenate([np.full(len(q), r) for q, r in zip(ps, rhos, strict=True)])
        mu = rng.uniform(0.1, 1.5, (len(p), 2))
        kw = dict(friction=mu, num_edges=m, torsion=TORSION, characteristic_length=rho)
        W = wrench_matrix(p, n, **kw)
        sub = rng.choice(len(W), size=min(args.pair_baseline, len(W)), replace=False)
        t_pair = t_hull = t_general = np.inf
        for _ in range(args.repeats):  # interleaved, best of: load hits both alike
            (c1, e1, report), t = timed(partial(pair_closure_and_epsilon, p, n,
                                                return_report=True, **kw))
            t_pair = min(t_pair, t / len(W))
            t_hull = min(t_hull, timed(partial(map_hulls, W[sub]))[1] / len(sub))
            (c0, e0), t = timed(closure_and_epsilon, W[sub])
            t_general = min(t_general, t / len(sub))
        out.append(dict(num_edges=m, pairs=len(W), baseline_pairs=len(sub),
                        pair_ms=1e3 * t_pair, hull_ms=1e3 * t_hull, general_ms=1e3 * t_general,
                        speedup_vs_hull=t_hull / t_pair, speedup_vs_general=t_general / t_pair,
                        fast_fraction=report.fast / report.grasps,
                        closure_fraction=float(np.mean(c1)),
                        agree=bool(np.array_equal(c0, c1[sub])
                                   and np.allclose(e0, e1[sub], rtol=1e-9, atol=0.0))))
    return out


def run_triple_speed(rng, args):
    """Three point contacts on the sphere (the box's often have parallel planes, which go
    to qhull): the batched triple path vs one qhull call per grasp, per m."""
    out = []
    for m in (4, 8, 16):
        count = args.pair_batch // 4
        p, n = _sphere_surface(rng, (count, 3))
        mu = rng.uniform(0.3, 1.0, (count, 3))
        kw = dict(friction=mu, num_edges=m, characteristic_length=_length("sphere"))
        W = wrench_matrix(p, n, **kw)
        sub = rng.choice(count, size=min(args.pair_baseline, count), replace=False)
        t_fast = t_hull = t_general = np.inf
        for _ in range(args.repeats):
            (c1, e1, report), t = timed(partial(triple_closure_and_epsilon, p, n,
                                                return_report=True, **kw))
            t_fast = min(t_fast, t / count)
            t_hull = min(t_hull, timed(partial(map_hulls, W[sub]))[1] / len(sub))
            (c0, e0), t = timed(closure_and_epsilon, W[sub])
            t_general = min(t_general, t / len(sub))
        out.append(dict(num_edges=m, grasps=count, baseline_grasps=len(sub),
                        triple_ms=1e3 * t_fast, hull_ms=1e3 * t_hull, general_ms=1e3 * t_general,
                        speedup_vs_hull=t_hull / t_fast, speedup_vs_general=t_general / t_fast,
                        fast_fraction=report.fast / report.grasps,
                        closure_fraction=float(np.mean(c1)),
                        agree=bool(np.array_equal(c0, c1[sub])
                                   and np.allclose(e0, e1[sub], rtol=1e-9, atol=0.0))))
    return out


def run_pair_agreement(rng, args, meshes):
    """``args.pairs`` pairs in batches of mixed kind and m vs closure_and_epsilon."""
    total = mismatches = fallbacks = boundary = closure = 0
    worst_rel = worst_abs = 0.0
    small = 0  # closure grasps with epsilon below 1e-6
    per_kind = {k: 0 for k in PAIR_KINDS}
    t_pair = t_general = 0.0
    while total < args.pairs:
        kind = PAIR_KINDS[int(rng.integers(len(PAIR_KINDS)))]
        m = int(rng.integers(4, 17))
        count = min(200, args.pairs - total)
        p, n, rho = _pair_batch(rng, kind, count, meshes)
        mu = rng.uniform(0.1, 1.5, (count, 2))
        gamma = float(rng.uniform(1e-4, 2e-2))
        kw = dict(friction=mu, num_edges=m, torsion=gamma, characteristic_length=rho)
        t0 = time.perf_counter()
        c1, e1, report = pair_closure_and_epsilon(p, n, return_report=True, **kw)
        t1 = time.perf_counter()
        c0, e0 = closure_and_epsilon(wrench_matrix(p, n, **kw))
        t2 = time.perf_counter()
        t_pair, t_general = t_pair + t1 - t0, t_general + t2 - t1
        mismatches += int(np.sum(c0 != c1))
        both = (e0 > 0) & (c0 == c1)
        diff = np.abs(e1 - e0)
        if both.any():
            worst_rel = max(worst_rel, float((diff[both] / e0[both]).max()))
        worst_abs = max(worst_abs, float(diff.max()))
        mismatches += int(np.sum((e0 == 0) != (e1 == 0)))
        small += int(np.sum(c0 & (e0 < 1e-6)))
        fallbacks += sum(report.fallback.values())
        boundary += report.boundary
        closure += int(c0.sum())
        per_kind[kind] += count
        total += count
    return dict(pairs=total, closure=closure, verdict_mismatches=mismatches,
                max_rel_diff=worst_rel, max_abs_diff=worst_abs, tiny_epsilon=small,
                fallbacks=fallbacks, boundary=boundary, per_kind=per_kind,
                pair_s=t_pair, general_s=t_general)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="small run (a smoke test)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--markdown", type=Path, default=None,
                    help="also write the summary as Markdown to this path")
    ap.add_argument("--pairs", type=int, default=None,
                    help="pairs in the two-soft-finger agreement run (default 100,000; "
                         "2,000 with --quick)")
    ap.add_argument("--pairs-only", action="store_true",
                    help="run only the two-soft-finger sections")
    args = ap.parse_args(argv)
    if args.pairs is None:
        args.pairs = 2000 if args.quick else 100_000
    args.pair_batch = 500 if args.quick else 2000
    args.pair_baseline = 50 if args.quick else 200
    args.per_class = 4 if args.quick else 15
    args.repeats = 2 if args.quick else 3
    args.facet_qp = 1 if args.quick else 2
    args.batch = 200 if args.quick else 1000
    args.batch_baseline = 50 if args.quick else 200
    args.assembly = 2000 if args.quick else 10000
    rng = np.random.default_rng(args.seed)
    # Warm up lazy imports and solver instances outside the timings.
    warm = wrench_matrix(np.eye(3), -np.eye(3), friction=0.5)
    epsilon_quality(warm)
    textbook_linprog(warm)

    rows, batch, assembly, summary, targets = [], [], {}, {}, {}
    if not args.pairs_only:
        rows, batch, assembly, summary, targets = run_suite(rng, args)
    pairs = run_pairs(rng, args)
    summary.update(pairs["summary"])
    targets.update(pairs["targets"])
    for name, ok in targets.items():
        print(f"[{'met' if ok else 'MISSED'}] {name}")
    if args.quick:
        print("(--quick: a smoke test with fewer grasps per row, a 200-grasp batch, 2,000 "
              "assembly pairs and 2,000 agreement pairs; the targets are judged on the full "
              "run)")

    machine = dict(platform=platform.platform(), processor=platform.processor(),
                   python=platform.python_version(), cpus=os.cpu_count(),
                   numpy=np.__version__)
    result = dict(quick=args.quick, seed=args.seed, machine=machine, rows=rows, batch=batch,
                  assembly=assembly, pair_speed=pairs["speed"], triple_speed=pairs["triple"],
                  pair_agreement=pairs["agreement"], summary=summary,
                  targets={k: bool(v) for k, v in targets.items()})
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    name = "statics_pairs.json" if args.pairs_only else "statics.json"
    (out / name).write_text(json.dumps(result, indent=1))
    if args.markdown:
        args.markdown.write_text(to_markdown(result))
    return 0


def run_pairs(rng, args):
    """The two-soft-finger sections: speed per m, then the agreement run."""
    meshes = _mesh_pairs(40 if args.quick else 150)
    pair_closure_and_epsilon(*_pair_batch(rng, "sphere", 4, meshes)[:2], friction=0.5,
                             torsion=TORSION)  # warm-up
    print()
    print("two soft fingers, batched pair path vs one qhull call per pair (ms per pair):")
    speed = run_pair_speed(rng, args, meshes)
    for r in speed:
        print(f"  m={r['num_edges']:>2}: pair {r['pair_ms']:.4f} ({r['pairs']} pairs), bare "
              f"ConvexHull {r['hull_ms']:.3f}, closure_and_epsilon {r['general_ms']:.3f} "
              f"({r['baseline_pairs']} pairs) = {r['speedup_vs_hull']:.0f}x / "
              f"{r['speedup_vs_general']:.0f}x; fast path {r['fast_fraction']:.1%}, "
              f"agree: {r['agree']}", flush=True)
    print("three point contacts (sphere), batched triple path vs one qhull call per grasp:")
    triple = run_triple_speed(rng, args)
    for r in triple:
        print(f"  m={r['num_edges']:>2}: triple {r['triple_ms']:.4f} ({r['grasps']} grasps), "
              f"bare ConvexHull {r['hull_ms']:.3f}, closure_and_epsilon {r['general_ms']:.3f} "
              f"= {r['speedup_vs_hull']:.1f}x / {r['speedup_vs_general']:.1f}x; fast path "
              f"{r['fast_fraction']:.1%}, closure {r['closure_fraction']:.0%}, agree: "
              f"{r['agree']}", flush=True)
    t0 = time.perf_counter()
    agree = run_pair_agreement(rng, args, meshes)
    print(f"agreement over {agree['pairs']} pairs ({agree['closure']} closure; "
          f"{agree['fallbacks']} to qhull, {agree['boundary']} with the LP verdict) in "
          f"{time.perf_counter() - t0:.0f} s: {agree['verdict_mismatches']} verdict "
          f"mismatches, epsilon max relative difference {agree['max_rel_diff']:.1e} "
          f"(max absolute {agree['max_abs_diff']:.1e}; {agree['tiny_epsilon']} closure grasps "
          f"with epsilon < 1e-6); pair path {agree['pair_s']:.1f} s vs general path "
          f"{agree['general_s']:.1f} s = {agree['general_s'] / agree['pair_s']:.0f}x")
    summary = {"pair_speedup_vs_hull": [r["speedup_vs_hull"] for r in speed],
               "pair_speedup_vs_general": [r["speedup_vs_general"] for r in speed],
               "pair_agreement_pairs": agree["pairs"],
               "pair_verdict_mismatches": agree["verdict_mismatches"],
               "pair_max_rel_diff": agree["max_rel_diff"]}
    targets = {
        "two soft fingers >= 10x faster than one qhull call per pair (batched, every m)":
            all(r["speedup_vs_hull"] >= 10.0 for r in speed),
        f"two soft fingers equal closure_and_epsilon on {agree['pairs']:,} pairs "
        "(verdicts identical, epsilon to 1e-9 relative)":
            agree["verdict_mismatches"] == 0 and agree["max_rel_diff"] <= 1e-9,
    }
    summary["triple_speedup_vs_hull"] = [r["speedup_vs_hull"] for r in triple]
    return dict(speed=speed, agreement=agree, triple=triple, summary=summary, targets=targets)


def run_suite(rng, args):
    """The general statics suite (rows, batched closure, wrench assembly)."""
    rows = []
    header = (f"{'object':7}{'contacts':>9}{'edges':>6}{'K':>4} | {'hull ms':>8}{'eps ms':>8}"
              f"{'ratio':>7} | {'hull ms':>8}{'eps ms':>8}{'speedup':>8} | {'QP ms':>9}"
              f"{'speedup':>8}{'rel diff':>9} | {'linprog':>8}{'ours':>7}{'speedup':>8}")
    print("epsilon on closure grasps | epsilon on non-closure | per-facet QP | closure LP")
    print(header)
    print("-" * len(header))
    for obj in ("box", "sphere"):
        for contacts in ("2soft", "3", "4", "5"):
            for edges in (4, 8, 16):
                r = run_row(rng, obj, contacts, edges, args)
                rows.append(r)
                print(f"{obj:7}{contacts:>9}{edges:>6}{r['columns']:>4} | "
                      f"{r['hull_closure_ms']:8.3f}{r['eps_closure_ms']:8.3f}"
                      f"{r['eps_over_hull_closure']:7.2f} | {r['hull_non_ms']:8.3f}"
                      f"{r['eps_non_ms']:8.3f}{r['hull_over_eps_non']:8.1f} | "
                      f"{r['facet_qp_ms']:9.1f}{r['facet_qp_speedup']:8.0f}"
                      f"{r['facet_qp_max_rel_diff']:9.1e} | {r['linprog_ms']:8.3f}"
                      f"{r['closure_ms']:7.3f}{r['closure_speedup']:8.1f}", flush=True)
    batch = run_batch(rng, args)
    assembly = run_assembly(rng, args)

    def med(key):
        return statistics.median(r[key] for r in rows)

    summary = {
        "eps_over_hull_closure_median": med("eps_over_hull_closure"),
        "hull_over_eps_non_closure_median": med("hull_over_eps_non"),
        "facet_qp_speedup_median": med("facet_qp_speedup"),
        "facet_qp_speedup_min": min(r["facet_qp_speedup"] for r in rows),
        "facet_qp_max_rel_diff": max(r["facet_qp_max_rel_diff"] for r in rows),
        "closure_speedup_median": med("closure_speedup"),
        "closure_speedup_min": min(r["closure_speedup"] for r in rows),
        "batched_speedup": [b["speedup"] for b in batch],
        "assembly_over_closure": assembly["ratio"],
        "verdict_mismatches": sum(r["verdict_mismatches"] for r in rows),
    }
    targets = {
        "epsilon <= 1.15x bare hull on closure grasps (median)":
            summary["eps_over_hull_closure_median"] <= 1.15,
        "epsilon >= 3x faster than bare hull on non-closure grasps (median)":
            summary["hull_over_eps_non_closure_median"] >= 3.0,
        "epsilon >= 50x faster than per-facet QP (median)":
            summary["facet_qp_speedup_median"] >= 50.0,
        "epsilon equals per-facet QP to 1e-6 relative":
            summary["facet_qp_max_rel_diff"] <= 1e-6,
        "closure >= 2x faster than linprog per grasp (median)":
            summary["closure_speedup_median"] >= 2.0,
        "batched closure >= 5x faster than linprog per grasp":
            all(s >= 5.0 for s in summary["batched_speedup"]),
        "wrench assembly < 5% of closure time": summary["assembly_over_closure"] < 0.05,
    }
    print()
    for b in batch:
        print(f"batched closure, {b['grasps']} grasps ({b['object']}, {b['contacts']}, "
              f"{b['num_edges']} edges): {b['batched_ms_per_grasp']:.3f} ms/grasp vs linprog "
              f"{b['linprog_ms_per_grasp']:.3f} ms/grasp = {b['speedup']:.1f}x "
              f"(verdicts agree: {b['agree_with_linprog']})")
    print(f"wrench assembly, {assembly['grasps']} soft-finger pairs: "
          f"{1e3 * assembly['assembly_s']:.1f} ms vs closure {1e3 * assembly['closure_s']:.0f} ms"
          f" = {100 * assembly['ratio']:.1f}%")
    print()
    print("medians over the suite:", json.dumps({k: v for k, v in summary.items()
                                                  if not isinstance(v, list)}, indent=1))
    return rows, batch, assembly, summary, targets


def to_markdown(result):
    s = result["summary"]
    m = result["machine"]
    flags = (" --quick" if result["quick"] else "") + (" --pairs-only" if not result["rows"]
                                                        else "")
    lines = ["# Statics benchmark results", "",
             f"Measured with `python benchmarks/statics.py{flags}` on {m['platform']}, "
             f"{m['cpus']} CPUs, Python {m['python']}, numpy {m['numpy']} (shared, noisy "
             "machine: ratios matter, not absolute times).", "",
             "| target | measured | status |", "|---|---|---|"]
    meas = []
    if result["rows"]:
        meas += [
            f"{s['eps_over_hull_closure_median']:.2f}x",
            f"{s['hull_over_eps_non_closure_median']:.1f}x faster",
            f"{s['facet_qp_speedup_median']:.0f}x (min {s['facet_qp_speedup_min']:.0f}x)",
            f"{s['facet_qp_max_rel_diff']:.1e}",
            f"{s['closure_speedup_median']:.1f}x (min {s['closure_speedup_min']:.1f}x)",
            ", ".join(f"{v:.1f}x" for v in s["batched_speedup"]),
            f"{100 * s['assembly_over_closure']:.1f}%",
        ]
    meas += [", ".join(f"{v:.0f}x" for v in s["pair_speedup_vs_hull"]) + " (m = 4, 8, 16)",
             f"{s['pair_verdict_mismatches']} mismatches, {s['pair_max_rel_diff']:.1e}"]
    for (name, ok), val in zip(result["targets"].items(), meas, strict=True):
        lines.append(f"| {name} | {val} | {'met' if ok else '**MISSED**'} |")
    if result["rows"]:
        lines += _suite_markdown(result)
    lines += _pairs_markdown(result)
    return "\n".join(lines)


def _suite_markdown(result):
    lines = ["", "Per row (times per grasp, ms):", "",
             "| object | contacts | edges | K | hull (closure) | eps (closure) | ratio | "
             "hull (non) | eps (non) | speedup | facet-QP | speedup | rel diff | linprog | "
             "closure | speedup |", "|" + "---|" * 16]
    for r in result["rows"]:
        lines.append(
            f"| {r['object']} | {r['contacts']} | {r['num_edges']} | {r['columns']} | "
            f"{r['hull_closure_ms']:.3f} | {r['eps_closure_ms']:.3f} | "
            f"{r['eps_over_hull_closure']:.2f} | {r['hull_non_ms']:.3f} | {r['eps_non_ms']:.3f} | "
            f"{r['hull_over_eps_non']:.1f} | {r['facet_qp_ms']:.1f} | "
            f"{r['facet_qp_speedup']:.0f} | {r['facet_qp_max_rel_diff']:.1e} | "
            f"{r['linprog_ms']:.3f} | {r['closure_ms']:.3f} | {r['closure_speedup']:.1f} |")
    lines += [""]
    for b in result["batch"]:
        lines.append(f"- Batched closure, {b['grasps']} grasps ({b['object']}, "
                     f"{b['contacts']} contacts, {b['num_edges']} edges): "
                     f"{b['batched_ms_per_grasp']:.3f} ms/grasp vs linprog "
                     f"{b['linprog_ms_per_grasp']:.3f} ms/grasp = {b['speedup']:.1f}x.")
    a = result["assembly"]
    lines.append(f"- Wrench assembly for {a['grasps']} two-contact soft-finger grasps: "
                 f"{1e3 * a['assembly_s']:.1f} ms vs {1e3 * a['closure_s']:.0f} ms for their "
                 f"closure tests ({100 * a['ratio']:.1f}%).")
    return lines


def _pairs_markdown(result):
    lines = ["", "## Two soft fingers from the wrench set's structure (pair_epsilon)", "",
             "Batched `pair_closure_and_epsilon` vs one bare `ConvexHull` per pair and vs "
             "`closure_and_epsilon` (closure decided first, then qhull), the same pairs (a "
             "fifth each of box, box with nearly antiparallel normals, sphere, random and "
             "mesh pairs), best of the interleaved repeats; ms per pair:", "",
             "| m | pairs | pair path | bare ConvexHull | closure_and_epsilon | vs hull | "
             "vs general path | fast path | agree |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in result["pair_speed"]:
        lines.append(f"| {r['num_edges']} | {r['pairs']} | {r['pair_ms']:.4f} | "
                     f"{r['hull_ms']:.3f} | {r['general_ms']:.3f} | "
                     f"{r['speedup_vs_hull']:.0f}x | {r['speedup_vs_general']:.0f}x | "
                     f"{r['fast_fraction']:.1%} | {r['agree']} |")
    lines += ["", "Three point contacts (`triple_closure_and_epsilon`, sphere sets; no target: "
              "the issue asked whether it beats qhull), ms per grasp:", "",
              "| m | grasps | triple path | bare ConvexHull | closure_and_epsilon | vs hull | "
              "vs general path | fast path | closure | agree |",
              "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in result["triple_speed"]:
        lines.append(f"| {r['num_edges']} | {r['grasps']} | {r['triple_ms']:.4f} | "
                     f"{r['hull_ms']:.3f} | {r['general_ms']:.3f} | "
                     f"{r['speedup_vs_hull']:.1f}x | {r['speedup_vs_general']:.1f}x | "
                     f"{r['fast_fraction']:.1%} | {r['closure_fraction']:.0%} | {r['agree']} |")
    a = result["pair_agreement"]
    kinds = ", ".join(f"{k} {v:,}" for k, v in a["per_kind"].items())
    lines += ["", f"Agreement with `closure_and_epsilon` over {a['pairs']:,} pairs ({kinds}; "
              f"m from 4 to 16, friction 0.1-1.5, gamma 1e-4-2e-2 m): {a['closure']:,} "
              f"closure, {a['verdict_mismatches']} verdict mismatches, epsilon max relative "
              f"difference {a['max_rel_diff']:.1e} (max absolute {a['max_abs_diff']:.1e}; "
              f"{a['tiny_epsilon']} closure grasps with epsilon below 1e-6). "
              f"{a['fallbacks']} pairs went to qhull, {a['boundary']} took the LP verdict "
              f"near the boundary. Total time {a['pair_s']:.1f} s vs {a['general_s']:.1f} s "
              f"({a['general_s'] / a['pair_s']:.0f}x).", ""]
    return lines


if __name__ == "__main__":
    raise SystemExit(main())
