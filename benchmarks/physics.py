"""Physics check benchmark: speed, agreement with the analytic labels, label stability.

Run:  python benchmarks/physics.py [--grasps 40] [--pybullet 30] [--quick]
      python benchmarks/physics.py --poseeval-only [--pose-grasps 16]   (section 4 only)
      python benchmarks/physics.py --speed-only [--acronym DIR]          (section 0 only)

0. Before and after issue 23's contact start: on the bundled assets (and ACRONYM's
   example mug, with its own poses, when ``--acronym`` names a folder holding ACRONYM's
   ``grasps/`` and ``meshes/``) the shake labels of the same grasps at the same settings
   from the trials before (``SimOptions(start="open")``: fully open, the whole stroke's
   closing, every step) and now (the default: the fingers 2 mm before the first touch,
   closing until at rest, a held trial ending at rest in the last stillness), alternated
   ``--rounds`` times in one process: both rates in grasps per CPU second (the fastest
   round), their ratio, the share of labels kept, the steps per trial, the share of the
   CPU time inside MuJoCo's rollout and its microseconds per step; ``--baseline DIR``
   (a copy of the package before the change) checks in a child process that the open
   start is that code, exactly. ``--speed-only`` runs this section alone and replaces it
   in the results file.

1. Speed: shake-protocol trials per CPU second (per core: one process, one thread) on the
   bundled assets and the first ``--pybullet`` of PyBullet's random_urdfs objects (when
   pybullet_data is installed: ``pip install 'meshgrasp[objectsets]'``), beside the analytic
   sampler+scorer run in the same process on the same objects (the ratio is printed).
2. Agreement, per object and overall: force closure as a predictor of "held" (accuracy,
   precision, recall) and epsilon as a score of it (ROC AUC).
3. Stability: the share of labels that stay the same when the seed (pose noise), the time
   step, the solver, its iterations, the cone or impratio change; the time step checked
   against a four times finer one.
4. Pose evaluation vs physics: the sampler's grasps plus ACRONYM-style negatives
   (``negatives=0.3``) re-evaluated from their poses by
   :func:`meshgrasp.evaluate.poses.evaluate_poses` with the point model (``pad="point"``) and
   the patch model (whole pads) at several patch tolerances (4 mm, the default), each
   verdict at mu 0.5 read as a prediction of *held*, per object and overall, by grasp
   source and by how far the pads are tilted against the surface, and on unfiltered
   ACRONYM-style candidates (no model chose them). ``--poseeval-only`` runs this section
   alone and replaces it in the results file, keeping the other sections.

Writes benchmarks/physics_results.md and benchmarks/physics_plot.png. Objects are
decomposed with CoACD (cached), so non-convex objects collide as they are shaped.
"""

from __future__ import annotations

import argparse
import dataclasses
import pathlib
import sys
import tempfile
import time

import numpy as np
from scipy.stats import rankdata

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from meshgrasp.evaluate.poses import evaluate_poses  # noqa: E402
from meshgrasp.gripper.jaws import PAD_COMPLIANCE, PATCH_TOLERANCE  # noqa: E402
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.physics import batch as physics_batch  # noqa: E402
from meshgrasp.physics.simulate import SimOptions, simulate_grasps  # noqa: E402
from meshgrasp.sampling.antipodal import sample_antipodal_grasps  # noqa: E402
from meshgrasp.sampling.negatives import normal_approach_poses  # noqa: E402

sys.path.insert(0, str(ROOT / "benchmarks"))
from sampling import pybullet_objects  # noqa: E402

GOAL = 40.0  # grasps per second per core, issue 11
PATCH_TOLERANCES = (0.0005, 0.001, 0.002, 0.004, 0.008)  # metres, the patch model's sweep
SETTLED_TOLERANCE = PATCH_TOLERANCE  # the default: 46 mm pad tilted 5 deg, 46 * sin(5) = 4 mm
POSE_NEGATIVES = 0.3  # share of ACRONYM-style negatives among the pose-evaluation grasps
TILT_BINS = (0.0, 2.0, 5.0, 15.0, 90.0)  # degrees between the closing axis and the normal
POSE_MARK = ("<!-- poseeval -->", "<!-- /poseeval -->")
SPEED_MARK = ("<!-- speed -->", "<!-- /speed -->")
SPEED_GOAL = 200.0  # shake grasps per CPU second, issue 23
OPT_IN = {  # faster settings that change labels: measured in the speed section, opt-in only
    "multiccd off": {"multiccd": False},
    "time step 6 ms": {"timestep": 0.006},
    "time step 8 ms": {"timestep": 0.008},
}
VARIANTS = {  # label-stability study: each changes one setting from the default
    "seed 1": ({}, 1),
    "seed 2": ({}, 2),
    "timestep 0.002": ({"timestep": 0.002}, 0),
    "timestep 0.001": ({"timestep": 0.001}, 0),
    "solver CG": ({"solver": "CG"}, 0),
    "iterations 100": ({"iterations": 100}, 0),
    "impratio 20": ({"impratio": 20.0}, 0),
    "cone pyramidal": ({"cone": "pyramidal"}, 0),
    "no multiccd": ({"multiccd": False}, 0),
}


def roc_auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve (Mann-Whitney U / (n1 n0)); NaN with one class only."""
    labels = np.asarray(labels, dtype=bool)
    n1, n0 = int(labels.sum()), int((~labels).sum())
    if n1 == 0 or n0 == 0:
        return float("nan")
    ranks = rankdata(scores)
    return float((ranks[labels].sum() - n1 * (n1 + 1) / 2) / (n1 * n0))


def agreement(fc: np.ndarray, held: np.ndarray, eps: np.ndarray | None = None
              ) -> dict[str, float]:
    tp = int((fc & held).sum())
    return {"n": len(held), "held": float(held.mean()) if len(held) else float("nan"),
            "fc": float(fc.mean()) if len(fc) else float("nan"),
            "accuracy": float((fc == held).mean()) if len(held) else float("nan"),
            "precision": tp / fc.sum() if fc.sum() else float("nan"),
            "recall": tp / held.sum() if held.sum() else float("nan"),
            "auc": roc_auc(eps, held) if eps is not None else float("nan")}


def _objects(folder: pathlib.Path, pybullet: int, quick: bool) -> dict[str, pathlib.Path]:
    files = {f"assets/{p.stem}": p for p in sorted((ROOT / "assets").glob("*.obj"))}
    if quick:
        files = dict(list(files.items())[:3])
    elif pybullet:
        files.update(pybullet_objects(folder, pybullet))
    return files


def _decompose_in_child(path: str) -> None:
    load_object(path, decompose=True)  # fills the CoACD cache


def _load(path: pathlib.Path):
    """The object decomposed with CoACD, or None when CoACD aborts on it (a native
    assertion kills the process: it runs first in a child, which fills the cache)."""
    import multiprocessing

    child = multiprocessing.get_context("spawn").Process(target=_decompose_in_child,
                                                         args=(str(path),))
    child.start()
    child.join()
    if child.exitcode != 0:
        print(f"{path.name}: CoACD failed (exit code {child.exitcode}); skipped", flush=True)
        return None
    return load_object(path, decompose=True)  # from the cache


def _tilt_degrees(grasps) -> np.ndarray:
    """(n,) the larger of the two angles between the closing axis and a contact normal:
    how far a flat pad is tilted against the surface at the sampled contact."""
    axis = grasps.poses[:, :3, 0]
    cos = np.abs(np.einsum("nj,nkj->nk", axis, grasps.normals)).min(axis=1)
    return np.degrees(np.arccos(np.clip(cos, 0.0, 1.0)))


def _balanced(a: dict[str, float], fc: np.ndarray, held: np.ndarray) -> float:
    """Balanced accuracy (mean of the recall of held and of slipped grasps); NaN with one
    class only."""
    if held.all() or not held.any():
        return float("nan")
    return (a["recall"] + float((~fc & ~held).sum() / (~held).sum())) / 2


def pose_agreement(files: dict[str, pathlib.Path], gripper: ParallelJawGripper,
                   count: int) -> tuple[list[dict], dict[str, np.ndarray]]:
    """Section 4: per object, ``count`` sampler grasps (``POSE_NEGATIVES`` of them
    ACRONYM-style negatives) simulated (shake) and re-evaluated from their poses with the
    point model and the patch model at each of ``PATCH_TOLERANCES``. Returns per-object
    rows and the pooled per-grasp arrays."""
    models = {"point": {"pad": "point"},
              **{_patch(t): {"patch_tolerance": t} for t in PATCH_TOLERANCES}}
    rows: list[dict] = []
    pooled: dict[str, list] = {k: [] for k in ("held", "negative", "tilt", "sampler",
                                               *models)}
    unfiltered: dict[str, list] = {k: [] for k in ("held", *models)}
    for i, (name, path) in enumerate(files.items()):
        obj = _load(path)
        if obj is None:
            continue
        grasps, stats = sample_antipodal_grasps(obj, gripper, count, rng=i,
                                                negatives=POSE_NEGATIVES, return_stats=True)
        if len(grasps) == 0:
            continue
        held = simulate_grasps(obj, gripper, grasps, rng=0).held
        negative = np.arange(len(grasps)) >= len(grasps) - stats.negatives
        row: dict = {"name": name, "n": len(grasps), "negatives": int(negative.sum()),
                     "held": float(held.mean())}
        verdicts = {"sampler": grasps.force_closure}
        for model, kwargs in models.items():
            verdicts[model] = evaluate_poses(obj, gripper, grasps.poses, friction=0.5,
                                             epsilon=False, **kwargs).force_closure
        for model, fc in verdicts.items():
            row[model] = agreement(fc, held)
            pooled[model].append(fc)
        pooled["held"].append(held)
        pooled["negative"].append(negative)
        pooled["tilt"].append(_tilt_degrees(grasps))
        rows.append(row)
        # Unfiltered ACRONYM-style candidates (collision-free, both pads touch, no closure
        # filter): no model chose them, so they compare the models without selection bias.
        cand = normal_approach_poses(obj, gripper, 8 * count, np.random.default_rng(100 + i))
        cand = cand[evaluate_poses(obj, gripper, cand, epsilon=False).scored][:count]
        if len(cand):
            unfiltered["held"].append(simulate_grasps(obj, gripper, cand, rng=0).held)
            for model, kwargs in models.items():
                unfiltered[model].append(evaluate_poses(
                    obj, gripper, cand, friction=0.5, epsilon=False, **kwargs).force_closure)
        print(f"poses {name:26s} {len(grasps):3d} grasps ({row['negatives']} negatives) held "
              f"{row['held']:.2f} accuracy point {row['point']['accuracy']:.2f} patch "
              f"{row[_patch(PAD_COMPLIANCE)]['accuracy']:.2f} patch 4 mm "
              f"{row[_patch(SETTLED_TOLERANCE)]['accuracy']:.2f}", flush=True)
    out = {k: np.concatenate(v) for k, v in pooled.items()}
    out.update({f"unfiltered {k}": np.concatenate(v) for k, v in unfiltered.items()})
    return rows, out


def _patch(tolerance: float) -> str:
    return f"patch {1000 * tolerance:g} mm"


def _pose_section(rows: list[dict], pooled: dict[str, np.ndarray], count: int) -> list[str]:
    held, negative, tilt = pooled["held"], pooled["negative"], pooled["tilt"]
    shown = ("point", _patch(PAD_COMPLIANCE), _patch(SETTLED_TOLERANCE))
    lines = [POSE_MARK[0], "## Pose evaluation vs physics: point and patch models", "",
             f"`python benchmarks/physics.py --poseeval-only --pose-grasps {count}`. Per "
             f"object {count} grasps from the antipodal sampler, {POSE_NEGATIVES:.0%} of them "
             "(rounded up) ACRONYM-style negatives (`negatives=0.3`: approach along a "
             "surface normal, jaws closed until they touch, kept when not force closure "
             "with the settled 4 mm patches, their optimistic pad-normal bound, the strict "
             "0.5 mm patches or two soft fingers at first touch), so both labels occur. "
             "Each grasp "
             "simulated (shake, the defaults above) and re-evaluated from its pose with "
             "`evaluate_poses(..., friction=0.5)`: **point** = `pad=\"point\"` (the "
             "closing line through the grasp centre: the sampler's, Dex-Net's and "
             "GraspNet's model), **patch 0.5 mm** = whole pads with the strict "
             "`patch_tolerance=PAD_COMPLIANCE` (pad points within 0.5 mm of the first "
             "touch), **patch 4 mm** = whole pads with the default `patch_tolerance` "
             "(`PATCH_TOLERANCE`: the pad settled flat over a tilt of up to 5 degrees "
             "across its 46 mm). Force closure read as a "
             "prediction of *held*: accuracy / precision / recall ('-' where undefined: no "
             "predicted or no held grasp). Because the negatives are chosen to fail the "
             "default (patch 4 mm), its errors on them are exactly the held negatives; the "
             "unfiltered candidates at the end compare the models without that bias. The "
             "run that chose the 4 mm default (negatives filtered at first touch only) is "
             "in docs/evaluate.md.", "",
             "| object | grasps | negatives | held | " + " | ".join(
                 f"{m} {k}" for m in shown for k in ("acc", "prec", "rec")) + " |",
             "|---|---|---|---|" + "---|" * 9]

    def cells(a: dict) -> str:
        return f"{_fmt(a['accuracy'])} | {_fmt(a['precision'])} | {_fmt(a['recall'])}"

    for r in rows:
        lines.append(f"| {r['name']} | {r['n']} | {r['negatives']} | {_fmt(r['held'])} | "
                     + " | ".join(cells(r[m]) for m in shown) + " |")
    overall = {m: agreement(pooled[m], held) for m in ("sampler", *shown)}
    lines += [f"| **all ({len(rows)} objects)** | {len(held)} | {int(negative.sum())} | "
              f"{_fmt(float(held.mean()))} | "
              + " | ".join(cells(overall[m]) for m in shown) + " |", "",
              "Per-object accuracy, mean over objects: " + ", ".join(
                  f"{m} {_fmt(np.mean([r[m]['accuracy'] for r in rows]))}" for m in shown)
              + "; objects where point is more accurate than patch 0.5 mm: "
              f"{sum(r['point']['accuracy'] > r[shown[1]]['accuracy'] for r in rows)}, "
              f"less: {sum(r['point']['accuracy'] < r[shown[1]]['accuracy'] for r in rows)}"
              "; than patch 4 mm: "
              f"{sum(r['point']['accuracy'] > r[shown[2]]['accuracy'] for r in rows)}, "
              f"less: {sum(r['point']['accuracy'] < r[shown[2]]['accuracy'] for r in rows)}."
              f" Predicting *held* for every grasp scores accuracy {_fmt(float(held.mean()))}"
              " (balanced accuracy 0.50): accuracy alone rewards saying closure.", "",
              "Overall, by grasp source, and for the sampler's antipodal grasps by pad tilt "
              "(the larger angle between the closing axis and a sampled contact normal; the "
              "sampler allows up to atan(0.5) = 26.6 degrees). 'closure': share predicted "
              "closure; 'acc': accuracy against *held*; 'bal': balanced accuracy (mean "
              "recall of held and of slipped grasps; '-' with one class):", "",
              "| grasps | n | held | sampler label closure | " + " | ".join(
                  f"{m} {k}" for m in shown for k in ("closure", "acc", "bal")) + " |",
              "|---|---|---|---|" + "---|" * 9]
    groups = {"all": np.ones_like(held), "antipodal (sampler)": ~negative,
              "negatives": negative}
    for lo, hi in zip(TILT_BINS[:-1], TILT_BINS[1:], strict=True):
        groups[f"antipodal, tilt {lo:g}-{hi:g} deg"] = ~negative & (tilt >= lo) & (tilt < hi)
    for label, sel in groups.items():
        if not sel.any():
            continue
        h = held[sel]
        a = {m: agreement(pooled[m][sel], h) for m in ("sampler", *shown)}
        lines.append(f"| {label} | {int(sel.sum())} | {_fmt(a['point']['held'])} | "
                     f"{_fmt(a['sampler']['fc'])} | " + " | ".join(
                         f"{_fmt(a[m]['fc'])} | {_fmt(a[m]['accuracy'])} | "
                         f"{_fmt(_balanced(a[m], pooled[m][sel], h))}" for m in shown) + " |")
    lines += ["", "The patch model's tolerance, all grasps (and the negatives alone):", "",
              "| patch_tolerance | closure | accuracy | balanced accuracy | precision | "
              "recall | negatives: closure | negatives: accuracy |",
              "|---|---|---|---|---|---|---|---|"]
    for t in PATCH_TOLERANCES:
        fc = pooled[_patch(t)]
        a, n = agreement(fc, held), agreement(fc[negative], held[negative])
        lines.append(f"| {1000 * t:g} mm | {_fmt(a['fc'])} | {_fmt(a['accuracy'])} | "
                     f"{_fmt(_balanced(a, fc, held))} | {_fmt(a['precision'])} | "
                     f"{_fmt(a['recall'])} | {_fmt(n['fc'])} | {_fmt(n['accuracy'])} |")
    u_held = pooled["unfiltered held"]
    lines += ["", f"Unfiltered ACRONYM-style candidates: per object up to {count} poses drawn "
              "as the negatives are (approach along a surface normal) and kept only when "
              "the open gripper is collision-free and both pads touch, with no closure "
              "filter, so no contact model chose them: the fair comparison of the models "
              f"on poses from anywhere ({len(u_held)} poses, held "
              f"{_fmt(float(u_held.mean()))}):", "",
              "| model | closure | accuracy | balanced accuracy | precision | recall |",
              "|---|---|---|---|---|---|"]
    for m in ("point", *(_patch(t) for t in PATCH_TOLERANCES)):
        fc = pooled[f"unfiltered {m}"]
        a = agreement(fc, u_held)
        lines.append(f"| {m} | {_fmt(a['fc'])} | {_fmt(a['accuracy'])} | "
                     f"{_fmt(_balanced(a, fc, u_held))} | {_fmt(a['precision'])} | "
                     f"{_fmt(a['recall'])} |")
    lines += ["", POSE_MARK[1]]
    return lines


def _acronym_mug(folder: pathlib.Path):
    """ACRONYM's example mug (object, gripper, its 2,000 poses) from ``folder`` (holding
    ACRONYM's ``grasps/`` and ``meshes/``), or None when it is not there."""
    from meshgrasp.formats.posefiles import read_acronym

    files = sorted((folder / "grasps").glob("Mug_*.h5"))
    if not files:
        return None
    info = read_acronym(files[0])
    obj = load_object(folder / info["file"], scale=info["scale"], decompose=True)
    return obj, info["gripper"], info["poses"], folder / info["file"], info["scale"]


OLD = {"start": "open"}  # the trials before issue 23's contact start: the code before, bit for bit


def _count_steps(counter: dict[str, float]):
    """A ``_Roller.__call__`` that adds the CPU time inside ``mujoco.rollout`` and the
    steps it ran (trials x steps) to ``counter``."""
    real = physics_batch._Roller.__call__

    def timed(self, initial, control):
        c = time.process_time()
        out = real(self, initial, control)
        counter["inside"] += time.process_time() - c
        counter["steps"] += control.shape[0] * control.shape[1]
        return out
    return real, timed


def speed_comparison(files: dict[str, pathlib.Path], gripper: ParallelJawGripper,
                     count: int, acronym: pathlib.Path | None,
                     acronym_count: int, rounds: int = 2,
                     baseline: pathlib.Path | None = None) -> list[dict]:
    """Section 0: per object, the shake labels of the same grasps at the same settings
    from the trials before issue 23 (``SimOptions(start="open")``: fully open, the whole
    stroke's closing) and from the default (the contact start), alternated ``rounds``
    times in one process, with their CPU times (the fastest round of each), the time
    inside ``mujoco.rollout`` and the steps rolled out; then the opt-in settings against
    the default, once each; with ``baseline`` (a copy of the package before the change),
    :func:`baseline_check`."""
    cases, specs = [], []
    for i, (name, path) in enumerate(files.items()):
        obj = _load(path)
        if obj is None:
            continue
        grasps = sample_antipodal_grasps(obj, gripper, count, rng=i)
        if len(grasps):
            cases.append((name, obj, gripper, grasps))
            specs.append((path, 1.0, gripper, grasps))
    if acronym is not None:
        mug = _acronym_mug(acronym)
        if mug is None:
            print(f"--acronym {acronym}: no grasps/Mug_*.h5 there; ACRONYM's mug skipped")
        else:
            cases.append(("ACRONYM mug (its poses)", mug[0], mug[1], mug[2][:acronym_count]))
            specs.append((*mug[3:], mug[1], mug[2][:acronym_count]))
    counter = {"inside": 0.0, "steps": 0.0}
    real, timed = _count_steps(counter)
    rows = []
    physics_batch._Roller.__call__ = timed  # type: ignore[method-assign]
    try:
        for name, obj, grip, grasps in cases:
            row = {"name": name, "n": len(grasps), "opt": {}}
            simulate_grasps(obj, grip, grasps[:1], rng=0)  # compile caches, imports
            for key in ("old", "new"):
                row[key] = {"cpu": np.inf, "inside": 0.0, "steps": 0.0}
            for _ in range(rounds):
                for key, changes in (("old", OLD), ("new", {})):
                    counter.update(inside=0.0, steps=0.0)
                    c = time.process_time()
                    res = simulate_grasps(obj, grip, grasps, rng=0,
                                          options=dataclasses.replace(SimOptions(), **changes))
                    cpu = time.process_time() - c
                    r = row[key]
                    if cpu < r["cpu"]:  # the round least slowed by the other jobs
                        r["cpu"], r["inside"] = cpu, counter["inside"]
                    r["steps"] = counter["steps"]
                    r["held"] = res.held
                    r["table"] = np.concatenate(
                        [res.held[:, None], res.time_of_loss[:, None], res.contacts,
                         res.drift[:, None]], axis=1)
            for label, changes in OPT_IN.items():
                c = time.process_time()
                res = simulate_grasps(obj, grip, grasps, rng=0,
                                      options=dataclasses.replace(SimOptions(), **changes))
                row["opt"][label] = (time.process_time() - c, res.held)
            rows.append(row)
            old, new = row["old"], row["new"]
            print(f"speed {name:26s} {len(grasps):4d} grasps before {_rate(row, 'old'):6.1f}/s "
                  f"now {_rate(row, 'new'):6.1f}/s ratio {old['cpu'] / new['cpu']:.2f} labels "
                  f"kept {(old['held'] == new['held']).mean():.3f} steps/trial "
                  f"{old['steps'] / len(grasps):.0f} -> {new['steps'] / len(grasps):.0f}",
                  flush=True)
    finally:
        physics_batch._Roller.__call__ = real  # type: ignore[method-assign]
    if baseline is not None:
        baseline_check(rows, specs, baseline)
    return rows


_BASELINE_CHILD = """
import pathlib, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
import meshgrasp
from meshgrasp.mesh.objects import load_object
from meshgrasp.physics.simulate import simulate_grasps
cases = np.load(sys.argv[2], allow_pickle=True)["cases"]
out = {}
for i, (path, scale, gripper, poses) in enumerate(cases):
    obj = load_object(path, scale=scale, decompose=True)
    r = simulate_grasps(obj, gripper, poses, rng=0)
    out[str(i)] = np.concatenate([r.held[:, None], r.time_of_loss[:, None], r.contacts,
                                  r.drift[:, None]], axis=1)
np.savez(sys.argv[3], package=meshgrasp.__file__, **out)
"""


def baseline_check(rows: list[dict], cases: list[tuple], baseline: pathlib.Path) -> None:
    """Whether ``start="open"`` is the code before: the package under ``baseline`` (a
    copy of the tree before the change) simulates the same grasps in a child process;
    its held, times of loss, contacts and drift must equal the open start's."""
    import subprocess

    with tempfile.TemporaryDirectory() as tmp:
        spec = pathlib.Path(tmp) / "cases.npz"
        table = np.empty(len(cases), dtype=object)
        table[:] = [(str(path), scale, grip, np.asarray(getattr(g, "poses", g)))
                    for path, scale, grip, g in cases]
        np.savez(spec, cases=table)
        result = pathlib.Path(tmp) / "out.npz"
        subprocess.run([sys.executable, "-c", _BASELINE_CHILD, str(baseline.resolve()),
                        str(spec), str(result)], check=True)
        got = np.load(result)
        for i, row in enumerate(rows):
            mine = row["old"]["table"]
            row["baseline_same"] = bool(np.array_equal(got[str(i)], mine, equal_nan=True))
            verdict = "equals" if row["baseline_same"] else "DIFFERS FROM"
            print(f"baseline {row['name']}: the open start {verdict} {got['package']} "
                  "(held, time of loss, contacts, drift)", flush=True)


def _rate(row: dict, key: str) -> float:
    """Grasps per CPU second of ``row``'s run ``key`` (its fastest round)."""
    return row["n"] / row[key]["cpu"]


def _speed_section(rows: list[dict], args) -> list[str]:
    def total(rs, key, field):
        return sum(r[key][field] for r in rs)

    def rate(rs, key):
        return sum(r["n"] for r in rs) / total(rs, key, "cpu")

    assets = [r for r in rows if r["name"].startswith("assets/")]
    lines = [SPEED_MARK[0], "## Shake trials before and after the contact start (issue 23)",
             "", f"`python benchmarks/physics.py --speed-only --grasps {args.grasps}"
             + (" --acronym DIR" if args.acronym else "") + "` (MuJoCo "
             f"{__import__('mujoco').__version__}, one process, one thread, CPU seconds on "
             "a shared 2-core machine that other jobs loaded). Per object the same "
             f"grasps ({args.grasps} from the antipodal sampler; on ACRONYM's mug its own "
             f"first {args.acronym_grasps} poses) simulated at the defaults (shake, 70 N, "
             "0.2 kg, pose noise 0.5 mm / 0.5 deg, seed 0) **before**: the fingers fully "
             "open, closing for the whole stroke plus 0.1 s (`SimOptions(start=\"open\")`, "
             "the code before the change: see `--baseline` below), and **now**: the default, the "
             "fingers 2 mm before the first touch, closing until the grasp is at rest; "
             f"alternated, {args.rounds} rounds each, the fastest round of each counted "
             "(the one least slowed by the other jobs). 'labels kept': the share of *held* "
             "unchanged. 'steps': MuJoCo steps rolled out per trial. 'in rollout': the "
             "share of the CPU time spent inside `mujoco.rollout` (MuJoCo's own stepping), "
             "and its microseconds per step. The sections after this one come from the "
             "last full run (`python benchmarks/physics.py`).", "",
             "| object | grasps | before grasps/s | now grasps/s | ratio | labels kept | "
             "held (before / now) | steps (before / now) | in rollout | us per step |",
             "|---|---|---|---|---|---|---|---|---|---|"]

    def cells(rs):
        n = sum(r["n"] for r in rs)
        kept = np.concatenate([r["old"]["held"] == r["new"]["held"] for r in rs]).mean()
        held = [np.concatenate([r[k]["held"] for r in rs]).mean() for k in ("old", "new")]
        steps = [total(rs, k, "steps") / n for k in ("old", "new")]
        inside = total(rs, "new", "inside") / total(rs, "new", "cpu")
        per_step = 1e6 * total(rs, "new", "inside") / total(rs, "new", "steps")
        return (f"{n} | {rate(rs, 'old'):.1f} | {rate(rs, 'new'):.1f} | "
                f"{rate(rs, 'new') / rate(rs, 'old'):.2f} | {100 * kept:.1f} % | "
                f"{held[0]:.2f} / {held[1]:.2f} | {steps[0]:.0f} / {steps[1]:.0f} | "
                f"{100 * inside:.0f} % | {per_step:.1f} |")
    for r in rows:
        lines.append(f"| {r['name']} | " + cells([r]))
    for label, rs in (("**bundled assets**", assets), ("**all**", rows)):
        if rs:
            lines.append(f"| {label} | " + cells(rs))
    checked = [r for r in rows if "baseline_same" in r]
    if checked:
        same = sum(r["n"] for r in checked if r["baseline_same"])
        lines += ["", f"`--baseline DIR` (the package before the change, run in a child "
                  f"process on the same poses): the open start gave its held, times of loss, "
                  f"contacts and drift exactly on {same} of {sum(r['n'] for r in checked)} "
                  "grasps (objects compared whole)."]
    lines += ["", "Settings that are faster but change labels (opt-in only, through "
              "`SimOptions`; each run once on the same grasps in the same process, after "
              "the default): grasps per CPU second, the ratio to the default's rate, and "
              "the share of the default's labels they keep.", "",
              "| setting | " + " | ".join(f"{g} grasps/s | ratio | labels kept"
                                          for g in ("assets", "ACRONYM mug")) + " |",
              "|---|" + "---|" * 6]
    mug = [r for r in rows if not r["name"].startswith("assets/")]
    for label in OPT_IN:
        out = []
        for rs in (assets, mug):
            if not rs:
                out.append("- | - | -")
                continue
            t = sum(r["opt"][label][0] for r in rs)
            kept = np.concatenate([r["opt"][label][1] == r["new"]["held"] for r in rs]).mean()
            out.append(f"{sum(r['n'] for r in rs) / t:.1f} | "
                       f"{total(rs, 'new', 'cpu') / t:.2f} | {100 * kept:.1f} %")
        lines.append(f"| {label} | " + " | ".join(out) + " |")
    lines += ["", SPEED_MARK[1]]
    return lines


def _splice(section: list[str], marks: tuple[str, str]) -> None:
    """Replace (or insert before the plot) the section between ``marks`` in the results."""
    path = ROOT / "benchmarks" / "physics_results.md"
    text = path.read_text() if path.exists() else ""
    block = "\n".join(section)
    if marks[0] in text and marks[1] in text:
        head, rest = text.split(marks[0], 1)
        text = head + block + rest.split(marks[1], 1)[1]
    elif marks is SPEED_MARK and "## Speed" in text:
        head, tail = text.split("## Speed", 1)
        text = head + block + "\n\n## Speed" + tail
    elif "![agreement and stability]" in text:
        head, tail = text.split("![agreement and stability]", 1)
        text = head + block + "\n\n![agreement and stability]" + tail
    else:
        text = text + "\n" + block + "\n"
    path.write_text(text)


def _splice_pose_section(section: list[str]) -> None:
    """Replace (or insert before the plot) the pose-evaluation section of the results."""
    _splice(section, POSE_MARK)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--grasps", type=int, default=40)
    ap.add_argument("--pybullet", type=int, default=30)
    ap.add_argument("--stability-objects", type=int, default=7)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--pose-grasps", type=int, default=16,
                    help="grasps per object for the pose-evaluation section")
    ap.add_argument("--poseeval-only", action="store_true",
                    help="run only the pose-evaluation section and replace it in the results")
    ap.add_argument("--speed-only", action="store_true",
                    help="run only the batched-vs-plain section and replace it in the results")
    ap.add_argument("--acronym", type=pathlib.Path, default=None,
                    help="folder with ACRONYM's grasps/ and meshes/ (its example mug)")
    ap.add_argument("--acronym-grasps", type=int, default=200,
                    help="ACRONYM mug poses in the speed section")
    ap.add_argument("--rounds", type=int, default=3,
                    help="alternated rounds of the speed section's before/now runs")
    ap.add_argument("--baseline", type=pathlib.Path, default=None,
                    help="a copy of the package before the contact start (e.g. git archive "
                         "of its commit): checks that start='open' gives its labels")
    args = ap.parse_args()
    gripper = ParallelJawGripper()
    if args.speed_only:
        files = {f"assets/{p.stem}": p for p in sorted((ROOT / "assets").glob("*.obj"))}
        rows = speed_comparison(files, gripper, args.grasps, args.acronym,
                                args.acronym_grasps, args.rounds, args.baseline)
        _splice(_speed_section(rows, args), SPEED_MARK)
        return
    if args.poseeval_only:
        with tempfile.TemporaryDirectory() as tmp:
            files = _objects(pathlib.Path(tmp), args.pybullet, args.quick)
            pose_rows, pooled = pose_agreement(files, gripper, args.pose_grasps)
        _splice_pose_section(_pose_section(pose_rows, pooled, args.pose_grasps))
        return
    rows, sims, skipped = [], {}, []
    t_analytic = t_physics = 0.0
    n_total = 0
    with tempfile.TemporaryDirectory() as tmp:
        files = _objects(pathlib.Path(tmp), args.pybullet, args.quick)
        pose_rows, pooled = pose_agreement(files, gripper, args.pose_grasps)
        for i, (name, path) in enumerate(files.items()):
            obj = _load(path)  # CoACD, cached in the default folder
            if obj is None:
                skipped.append(name)
                continue
            c = time.process_time()
            grasps = sample_antipodal_grasps(obj, gripper, args.grasps, rng=i)
            t_analytic += time.process_time() - c
            if len(grasps) == 0:
                continue
            simulate_grasps(obj, gripper, grasps[:1], rng=0)  # compile caches, imports
            c = time.process_time()
            res = simulate_grasps(obj, gripper, grasps, rng=0)
            dt = time.process_time() - c
            t_physics += dt
            n_total += len(grasps)
            sims[name] = (obj, grasps, res)
            row = agreement(grasps.force_closure, res.held, grasps.epsilon)
            row.update(name=name, rate=len(grasps) / dt, parts=len(obj.parts))
            rows.append(row)
            print(f"{name:28s} {len(grasps):3d} grasps {len(obj.parts):2d} parts held "
                  f"{row['held']:.2f} fc {row['fc']:.2f} AUC {row['auc']:.2f} "
                  f"{row['rate']:.1f}/s", flush=True)
    fc = np.concatenate([s[1].force_closure for s in sims.values()])
    held = np.concatenate([s[2].held for s in sims.values()])
    eps = np.concatenate([s[1].epsilon for s in sims.values()])
    overall = agreement(fc, held, eps)
    rate = n_total / t_physics
    analytic_rate = n_total / t_analytic
    print(f"physics (shake): {rate:.1f} grasps per CPU second; analytic sampling+scoring "
          f"{analytic_rate:.1f}; ratio analytic/physics {analytic_rate / rate:.1f}; goal "
          f"{GOAL:.0f}/s: {rate / GOAL:.2f}x")
    weak = {}  # the issue's earlier trial squeezed with 20 N per finger
    for protocol in ("shake", "six-directions"):
        held_w = np.concatenate([simulate_grasps(o, gripper, g, protocol=protocol,
                                                 force_limit=20.0, rng=0).held
                                 for o, g, _ in sims.values()])
        weak[protocol] = agreement(fc, held_w, eps)
        print(f"20 N, {protocol}: held {weak[protocol]['held']:.2f}, accuracy "
              f"{weak[protocol]['accuracy']:.2f}, AUC {weak[protocol]['auc']:.2f}", flush=True)
    protocol_rates = {}
    for protocol in ("tug", "six-directions"):
        count, cpu = 0, 0.0
        for obj, grasps, _ in list(sims.values())[:7]:
            c = time.process_time()
            simulate_grasps(obj, gripper, grasps, protocol=protocol, rng=0)
            cpu += time.process_time() - c
            count += len(grasps)
        protocol_rates[protocol] = count / cpu
        print(f"physics ({protocol}): {count / cpu:.1f} grasps per CPU second")
    stability = {}
    subset = list(sims.values())[:args.stability_objects]
    base = np.concatenate([s[2].held for s in subset])
    for label, (changes, seed) in VARIANTS.items():
        opts = dataclasses.replace(SimOptions(), **changes)
        held_v = np.concatenate([simulate_grasps(o, gripper, g, rng=seed, options=opts).held
                                 for o, g, _ in subset])
        stability[label] = float((held_v == base).mean())
        print(f"stability {label:16s}: {100 * stability[label]:.1f}% of {len(base)} labels "
              "unchanged", flush=True)
    _write(rows, overall, rate, analytic_rate, protocol_rates, stability, len(base), args,
           skipped, weak)
    _splice_pose_section(_pose_section(pose_rows, pooled, args.pose_grasps))
    assets = {k: v for k, v in files.items() if k.startswith("assets/")}
    _splice(_speed_section(speed_comparison(assets, gripper, args.grasps, args.acronym,
                                            args.acronym_grasps, args.rounds,
                                            args.baseline), args),
            SPEED_MARK)
    _plot(rows, sims, stability)


def _fmt(v: float, digits: int = 2) -> str:
    return "-" if not np.isfinite(v) else f"{v:.{digits}f}"


def _write(rows, overall, rate, analytic_rate, protocol_rates, stability, n_stab, args,
           skipped, weak):
    lines = ["# Physics check: speed, agreement, stability", "",
             "`python benchmarks/physics.py` (MuJoCo "
             f"{__import__('mujoco').__version__}, CPU; one process on a shared 2-core "
             "machine that other jobs loaded: CPU seconds, not wall time, are counted). "
             f"{args.grasps} sampled grasps per object (antipodal sampler, default Franka "
             "gripper, friction 0.5); objects decomposed with CoACD; default settings "
             "(shake protocol, 70 N per finger, 0.2 kg, pose noise 0.5 mm / 0.5 deg, time "
             "step 4 ms, Newton, elliptic cones, impratio 10).", "",
             "## Speed", "",
             "| protocol | grasps per CPU second |", "|---|---|",
             f"| shake | {rate:.1f} |",
             *(f"| {p} | {r:.1f} |" for p, r in protocol_rates.items()),
             f"| (analytic sampling + scoring, same objects, same process) | "
             f"{analytic_rate:.1f} |", "",
             f"Goal: {GOAL:.0f} grasps/s per core with shake: {rate / GOAL:.2f} x the goal. "
             "GraspGen's data generator simulates in Isaac Sim with 1,024 parallel "
             "environments on a GPU; we found no published grasps-per-second figure for it "
             "(neither the paper nor the repository states one), so no ratio is given.", "",
             "## Agreement of the analytic labels with the physics label (shake)", "",
             "Force closure read as a prediction of *held*: accuracy, precision (held among "
             "force-closure grasps), recall (force closure among held grasps); epsilon as a "
             "score of *held*: ROC AUC (0.5 = chance; '-' when every grasp has the same "
             "label).", "",
             "| object | grasps | parts | held | force closure | accuracy | precision | "
             "recall | epsilon AUC | grasps/s |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['name']} | {r['n']} | {r['parts']} | {_fmt(r['held'])} | "
                     f"{_fmt(r['fc'])} | {_fmt(r['accuracy'])} | {_fmt(r['precision'])} | "
                     f"{_fmt(r['recall'])} | {_fmt(r['auc'])} | {r['rate']:.1f} |")
    o = overall
    lines += [f"| **all** | {o['n']} | | {_fmt(o['held'])} | {_fmt(o['fc'])} | "
              f"{_fmt(o['accuracy'])} | {_fmt(o['precision'])} | {_fmt(o['recall'])} | "
              f"{_fmt(o['auc'])} | {rate:.1f} |", "",
              *([f"Skipped (CoACD aborted on them): {', '.join(skipped)}.", ""]
                if skipped else []),
              "At the Franka hand's 70 N nearly every force-closure grasp holds a 0.2 kg "
              "object. With 20 N per finger (the force of the issue's earlier trial), over "
              "all the grasps above:", "",
              "| 20 N per finger | held | accuracy | precision | recall | epsilon AUC |",
              "|---|---|---|---|---|---|",
              *(f"| {p} | {_fmt(w['held'])} | {_fmt(w['accuracy'])} | "
                f"{_fmt(w['precision'])} | {_fmt(w['recall'])} | {_fmt(w['auc'])} |"
                for p, w in weak.items()), "",
              "## Label stability", "",
              f"Share of {n_stab} shake labels (the first objects above) unchanged when one "
              "setting changes from the default; the default is kept only where every "
              "change of seed, time step (down to a quarter), solver and iterations keeps "
              ">= 95 %.", "", "| change | labels unchanged |", "|---|---|"]
    lines += [f"| {k} | {100 * v:.1f} % |" for k, v in stability.items()]
    lines += ["", (
        "The last two rows change the contact model, not a numerical setting: pyramidal "
        "cones made squeezed fingers chatter (contacts lost and regained) and one contact "
        "point per convex pair gives a flat pad no resistance to turning about its "
        "normal, so the defaults fix elliptic cones and multiccd; the labels are not "
        "meant to survive those changes.")]
    lines += ["", "![agreement and stability](physics_plot.png)", ""]
    (ROOT / "benchmarks" / "physics_results.md").write_text("\n".join(lines))


def _plot(rows, sims, stability):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    names = [r["name"].split("/")[-1] for r in rows]
    x = np.arange(len(rows))
    axes[0].bar(x - 0.2, [r["fc"] for r in rows], 0.4, label="force closure")
    axes[0].bar(x + 0.2, [r["held"] for r in rows], 0.4, label="held (MuJoCo shake)")
    axes[0].set_xticks(x, names, rotation=90, fontsize=6)
    axes[0].set_ylabel("share of grasps")
    axes[0].legend(fontsize=8)
    axes[0].set_title("analytic vs physics labels per object")
    for name, (_, grasps, res) in sims.items():
        held, eps = res.held, grasps.epsilon
        if held.all() or not held.any():
            continue
        order = np.argsort(-eps)
        tpr = np.concatenate([[0], np.cumsum(held[order]) / held.sum()])
        fpr = np.concatenate([[0], np.cumsum(~held[order]) / (~held).sum()])
        axes[1].plot(fpr, tpr, lw=1, label=name.split("/")[-1])
    axes[1].plot([], [], " ", label="(objects with both labels)")
    axes[1].plot([0, 1], [0, 1], "k--", lw=0.8)
    axes[1].set_xlabel("false positive rate")
    axes[1].set_ylabel("true positive rate")
    axes[1].set_title("epsilon as a score of held (ROC)")
    axes[1].legend(fontsize=5, ncol=2)
    keys = list(stability)
    axes[2].barh(keys, [100 * stability[k] for k in keys])
    axes[2].axvline(95, color="r", ls="--", lw=1)
    axes[2].set_xlim(50, 100)
    axes[2].set_xlabel("labels unchanged (%)")
    axes[2].set_title("label stability (one setting changed)")
    fig.tight_layout()
    fig.savefig(ROOT / "benchmarks" / "physics_plot.png", dpi=110)


if __name__ == "__main__":
    main()
