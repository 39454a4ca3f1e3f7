"""Physics check benchmark: speed, agreement with the analytic labels, label stability.

Run:  python benchmarks/physics.py [--grasps 40] [--pybullet 30] [--quick]

1. Speed: shake-protocol trials per CPU second (per core: one process, one thread) on the
   bundled assets and the first ``--pybullet`` of PyBullet's random_urdfs objects (when
   pybullet_data is installed: ``pip install 'meshgrasp[objectsets]'``), beside the analytic
   sampler+scorer run in the same process on the same objects (the ratio is printed).
2. Agreement, per object and overall: force closure as a predictor of "held" (accuracy,
   precision, recall) and epsilon as a score of it (ROC AUC).
3. Stability: the share of labels that stay the same when the seed (pose noise), the time
   step, the solver, its iterations, the cone or impratio change; the time step checked
   against a four times finer one.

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

from meshgrasp.grippers import ParallelJawGripper  # noqa: E402
from meshgrasp.objects import load_object  # noqa: E402
from meshgrasp.physics import SimOptions, simulate_grasps  # noqa: E402
from meshgrasp.sampling import sample_antipodal_grasps  # noqa: E402

sys.path.insert(0, str(ROOT / "benchmarks"))
from sampling import pybullet_objects  # noqa: E402

GOAL = 40.0  # grasps per second per core, issue 11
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


def agreement(fc: np.ndarray, held: np.ndarray, eps: np.ndarray) -> dict[str, float]:
    tp = int((fc & held).sum())
    return {"n": len(held), "held": float(held.mean()) if len(held) else float("nan"),
            "fc": float(fc.mean()) if len(fc) else float("nan"),
            "accuracy": float((fc == held).mean()) if len(held) else float("nan"),
            "precision": tp / fc.sum() if fc.sum() else float("nan"),
            "recall": tp / held.sum() if held.sum() else float("nan"),
            "auc": roc_auc(eps, held)}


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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--grasps", type=int, default=40)
    ap.add_argument("--pybullet", type=int, default=30)
    ap.add_argument("--stability-objects", type=int, default=7)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    gripper = ParallelJawGripper()
    rows, sims, skipped = [], {}, []
    t_analytic = t_physics = 0.0
    n_total = 0
    with tempfile.TemporaryDirectory() as tmp:
        files = _objects(pathlib.Path(tmp), args.pybullet, args.quick)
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
    weak = {}  # the earlier trial squeezed with 20 N per finger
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
