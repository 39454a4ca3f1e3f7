"""Our MuJoCo labels against ACRONYM's FleX labels on ACRONYM's two example objects.

Run:  python benchmarks/physics_flex.py --acronym DIR [--grasps 2000] [--bootstrap 2000]

``DIR`` holds ACRONYM's ``grasps/*.h5`` and ``meshes/`` as the NVlabs/acronym repository
ships them under ``data/examples/`` (a mug and a table, 2,000 Franka grasps each, labelled
in FleX: ``grasps/qualities/flex/object_in_gripper``). Nothing is fitted to those labels:
each protocol runs at meshgrasp's defaults (friction 0.5, 0.2 kg, 70 N, pose noise, seed
0), and shake once more with the file's own ``object/mass`` and ``object/friction``.

Per object and protocol: the share held, and our label read as a prediction of FleX's:
accuracy with a bootstrap 95 % interval (grasps resampled), precision, recall, Cohen's
kappa, and the constant baseline (always "success": FleX's success rate); then how often
our protocols agree with each other. Writes benchmarks/physics_flex_results.md.
"""

from __future__ import annotations

import argparse
import itertools
import pathlib
import sys
import time

import h5py
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from meshgrasp.dataset.physics_labels import _read_acronym  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.physics.protocols import PROTOCOLS  # noqa: E402
from meshgrasp.physics.simulate import simulate_grasps  # noqa: E402


def kappa(pred: np.ndarray, truth: np.ndarray) -> float:
    """Cohen's kappa of two boolean labelings (NaN when chance agreement is 1)."""
    po = float((pred == truth).mean())
    pe = float(pred.mean() * truth.mean() + (1 - pred.mean()) * (1 - truth.mean()))
    return float("nan") if pe == 1 else (po - pe) / (1 - pe)


def scores(pred: np.ndarray, truth: np.ndarray, rng: np.random.Generator,
           rounds: int) -> dict[str, float]:
    """Accuracy (with a bootstrap 95 % interval), precision, recall and kappa of ``pred``
    as a prediction of ``truth``."""
    tp = int((pred & truth).sum())
    idx = rng.integers(0, len(truth), size=(rounds, len(truth)))
    boot = (pred[idx] == truth[idx]).mean(axis=1)
    lo, hi = np.quantile(boot, [0.025, 0.975])
    return {"held": float(pred.mean()), "accuracy": float((pred == truth).mean()),
            "lo": float(lo), "hi": float(hi),
            "precision": tp / pred.sum() if pred.sum() else float("nan"),
            "recall": tp / truth.sum() if truth.sum() else float("nan"),
            "kappa": kappa(pred, truth)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--acronym", type=pathlib.Path, required=True,
                    help="folder with ACRONYM's grasps/ and meshes/ (data/examples/)")
    ap.add_argument("--grasps", type=int, default=2000, help="first N grasps per object")
    ap.add_argument("--bootstrap", type=int, default=2000, help="bootstrap rounds")
    args = ap.parse_args()
    files = sorted((args.acronym / "grasps").glob("*.h5"))
    if not files:
        sys.exit(f"--acronym {args.acronym}: no grasps/*.h5 there")
    rng = np.random.default_rng(0)
    rows, agreement = [], []
    for path in files:
        name = path.name.split("_")[0].lower()
        info = _read_acronym(path)
        with h5py.File(path, "r") as f:
            flex = f["grasps/qualities/flex/object_in_gripper"][()][:args.grasps] > 0
            mass = float(f["object/mass"][()])
            friction = float(f["object/friction"][()])
        poses = info["poses"][:args.grasps]
        obj = load_object(args.acronym / info["file"], scale=info["scale"], decompose=True)
        runs = {p: {"protocol": p} for p in PROTOCOLS}
        runs[f"shake, file's mass {mass:.3g} kg and friction {friction:g}"] = {
            "protocol": "shake", "mass": mass, "friction": friction}
        held = {}
        for label, kw in runs.items():
            c = time.process_time()
            held[label] = simulate_grasps(obj, info["gripper"], poses, rng=0, **kw).held
            rate = len(poses) / (time.process_time() - c)
            row = {"object": name, "n": len(poses), "flex": float(flex.mean()),
                   "protocol": label, "rate": rate, **scores(held[label], flex, rng,
                                                             args.bootstrap)}
            rows.append(row)
            print(f"{name:6s} {label:40s} held {row['held']:.3f} accuracy {row['accuracy']:.3f}"
                  f" [{row['lo']:.3f}, {row['hi']:.3f}] precision {row['precision']:.2f} "
                  f"recall {row['recall']:.2f} kappa {row['kappa']:.2f} (always success "
                  f"{row['flex']:.3f}; {rate:.0f} grasps/s)", flush=True)
        for a, b in itertools.combinations(PROTOCOLS, 2):
            agreement.append((name, a, b, float((held[a] == held[b]).mean())))
    _write(rows, agreement, args)


def _write(rows: list[dict], agreement: list[tuple], args) -> None:
    import mujoco

    lines = ["# MuJoCo labels vs ACRONYM's FleX labels", "",
             f"`python benchmarks/physics_flex.py --acronym DIR --grasps {args.grasps} "
             f"--bootstrap {args.bootstrap}` (MuJoCo {mujoco.__version__}). ACRONYM's two "
             "example objects (NVlabs/acronym `data/examples/`), their own poses and FleX "
             "labels; each protocol at meshgrasp's defaults (friction 0.5, 0.2 kg, 70 N, "
             "pose noise 0.5 mm / 0.5 deg, seed 0, convex parts by CoACD), and shake with "
             "the file's `object/mass` and `object/friction`. Nothing is fitted to the "
             "labels. Our *held* read as a prediction of FleX's success: accuracy (95 % "
             "bootstrap interval over grasps), precision, recall, Cohen's kappa; 'always "
             "success' is the accuracy of the constant baseline (FleX's success rate).", "",
             "| object | grasps | protocol | held | accuracy [95 %] | precision | recall | "
             "kappa | always success |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['object']} | {r['n']} | {r['protocol']} | {100 * r['held']:.1f} %"
                     f" | {100 * r['accuracy']:.1f} % [{100 * r['lo']:.1f}, "
                     f"{100 * r['hi']:.1f}] | {r['precision']:.2f} | {r['recall']:.2f} | "
                     f"{r['kappa']:.2f} | {100 * r['flex']:.1f} % |")
    lines += ["", "Our protocols against each other (share of grasps with the same label):",
              "", "| object | protocols | agree |", "|---|---|---|"]
    lines += [f"| {o} | {a} / {b} | {100 * v:.1f} % |" for o, a, b, v in agreement]
    lines.append("")
    (ROOT / "benchmarks" / "physics_flex_results.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
