"""Our MuJoCo labels against ACRONYM's FleX labels on ACRONYM's two example objects.

Run:  python benchmarks/physics_flex.py --acronym DIR [--grasps 2000] [--bootstrap 2000]
      python benchmarks/physics_flex.py --acronym DIR --hypotheses

``DIR`` holds ACRONYM's ``grasps/*.h5`` and ``meshes/`` as the NVlabs/acronym repository
ships them under ``data/examples/`` (a mug and a table, 2,000 Franka grasps each, labelled
in FleX: ``grasps/qualities/flex/object_in_gripper``). Nothing is fitted to those labels:
each protocol runs at meshgrasp's defaults (friction 0.5, 0.2 kg, 70 N, pose noise, seed
0), and shake and acronym once more with the file's own ``object/mass`` and
``object/friction``. The choices tried while writing the ``acronym`` protocol were looked
at on the even grasps only; the odd ones are the held-out half.

Per object and protocol: the share held, and our label read as a prediction of FleX's:
accuracy with a bootstrap 95 % interval (grasps resampled), precision, recall, Cohen's
kappa, and the constant baseline (always "success": FleX's success rate); then how often
our protocols agree with each other, and the share held by jaw width at contact. Writes
benchmarks/physics_flex_results.md.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import itertools
import pathlib
import sys
import time

import h5py
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from meshgrasp.formats.posefiles import read_acronym  # noqa: E402
from meshgrasp.gripper.jaws import close_jaws  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.physics import scene as physics_scene  # noqa: E402
from meshgrasp.physics.protocols import PROTOCOLS  # noqa: E402
from meshgrasp.physics.scene import SimOptions  # noqa: E402
from meshgrasp.physics.simulate import make_trial, simulate_grasps  # noqa: E402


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


def read_labelled(path: pathlib.Path, count: int) -> tuple[str, dict, np.ndarray, float, float]:
    """One of ACRONYM's labelled files: the object's name, ``read_acronym``'s record with
    its first ``count`` poses, their FleX success labels ``(n,) bool``, and the file's
    ``object/mass`` (kg) and ``object/friction``."""
    info = read_acronym(path)
    info["poses"] = info["poses"][:count]
    with h5py.File(path, "r") as f:
        flex = f["grasps/qualities/flex/object_in_gripper"][()][:count] > 0
        mass = float(f["object/mass"][()])
        friction = float(f["object/friction"][()])
    return path.name.split("_")[0].lower(), info, flex, mass, friction


#: Jaw widths at contact (m) of the per-width table: where the protocols part from FleX.
WIDTH_BINS = (0.0, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--acronym", type=pathlib.Path, required=True,
                    help="folder with ACRONYM's grasps/ and meshes/ (data/examples/)")
    ap.add_argument("--grasps", type=int, default=2000, help="first N grasps per object")
    ap.add_argument("--bootstrap", type=int, default=2000, help="bootstrap rounds")
    ap.add_argument("--hypotheses", action="store_true",
                    help="the contact-model study on the even grasps instead (module docstring)")
    args = ap.parse_args()
    files = sorted((args.acronym / "grasps").glob("*.h5"))
    if not files:
        sys.exit(f"--acronym {args.acronym}: no grasps/*.h5 there")
    if args.hypotheses:
        hypotheses(files, args)
        return
    rng = np.random.default_rng(0)
    rows, agreement, widths = [], [], []
    for path in files:
        name, info, flex, mass, friction = read_labelled(path, args.grasps)
        poses = info["poses"]
        obj = load_object(args.acronym / info["file"], scale=info["scale"], decompose=True)
        own = f"file's mass {mass:.3g} kg and friction {friction:g}"
        runs = {p: {"protocol": p} for p in PROTOCOLS}
        runs[f"shake, {own}"] = {"protocol": "shake", "mass": mass, "friction": friction}
        runs[f"acronym, {own}"] = {"protocol": "acronym", "mass": mass, "friction": friction}
        held = {}
        for label, kw in runs.items():
            c = time.process_time()
            held[label] = simulate_grasps(obj, info["gripper"], poses, rng=0, **kw).held
            rate = len(poses) / (time.process_time() - c)
            # The odd grasps were never looked at while the protocol was chosen.
            odd = np.arange(len(poses)) % 2 == 1
            row = {"object": name, "n": len(poses), "flex": float(flex.mean()),
                   "protocol": label, "rate": rate,
                   "held_out": float((held[label][odd] == flex[odd]).mean()),
                   **scores(held[label], flex, rng, args.bootstrap)}
            rows.append(row)
            print(f"{name:6s} {label:40s} held {row['held']:.3f} accuracy {row['accuracy']:.3f}"
                  f" [{row['lo']:.3f}, {row['hi']:.3f}] held-out {row['held_out']:.3f} "
                  f"precision {row['precision']:.2f} recall {row['recall']:.2f} kappa "
                  f"{row['kappa']:.2f} (always success {row['flex']:.3f}; {rate:.0f} "
                  "grasps/s)", flush=True)
        for a, b in itertools.combinations(PROTOCOLS, 2):
            agreement.append((name, a, b, float((held[a] == held[b]).mean())))
        width = close_jaws(obj, info["gripper"], poses).widths
        for lo, hi in itertools.pairwise(WIDTH_BINS):
            sel = (width >= lo) & (width < hi)
            if sel.any():
                widths.append((name, lo, hi, int(sel.sum()), float(flex[sel].mean()),
                               [float(held[p][sel].mean()) for p in PROTOCOLS]))
    _write(rows, agreement, widths, args)


def _write(rows: list[dict], agreement: list[tuple], widths: list[tuple], args) -> None:
    import mujoco

    lines = ["# MuJoCo labels vs ACRONYM's FleX labels", "",
             f"`python benchmarks/physics_flex.py --acronym DIR --grasps {args.grasps} "
             f"--bootstrap {args.bootstrap}` (MuJoCo {mujoco.__version__}). ACRONYM's two "
             "example objects (NVlabs/acronym `data/examples/`), their own poses and FleX "
             "labels; each protocol at meshgrasp's defaults (friction 0.5, 0.2 kg, 70 N, "
             "pose noise 0.5 mm / 0.5 deg, seed 0, convex parts by CoACD, trials started as "
             f"`SimOptions(start={SimOptions().start!r})` starts them), and shake and "
             "acronym with the file's `object/mass` and `object/friction`. Nothing is fitted "
             "to the labels; the protocol choices tried while writing `acronym` were "
             "looked at on the even grasps only, and *held-out* is the accuracy on the odd "
             "ones. Our *held* read as a prediction of FleX's success: accuracy (95 % "
             "bootstrap interval over grasps), precision, recall, Cohen's kappa; 'always "
             "success' is the accuracy of the constant baseline (FleX's success rate); "
             "grasps per CPU second of each run.", "",
             "| object | grasps | protocol | held | accuracy [95 %] | held-out | precision "
             "| recall | kappa | always success | grasps/s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['object']} | {r['n']} | {r['protocol']} | {100 * r['held']:.1f} %"
                     f" | {100 * r['accuracy']:.1f} % [{100 * r['lo']:.1f}, "
                     f"{100 * r['hi']:.1f}] | {100 * r['held_out']:.1f} % | "
                     f"{r['precision']:.2f} | {r['recall']:.2f} | {r['kappa']:.2f} | "
                     f"{100 * r['flex']:.1f} % | {r['rate']:.0f} |")
    lines += ["", "Our protocols against each other (share of grasps with the same label):",
              "", "| object | protocols | agree |", "|---|---|---|"]
    lines += [f"| {o} | {a} / {b} | {100 * v:.1f} % |" for o, a, b, v in agreement]
    lines += ["", "Held by jaw width at contact (`close_jaws`; grasps that collide or touch "
              "nothing are left out):", "",
              "| object | width (mm) | grasps | FleX | " + " | ".join(PROTOCOLS) + " |",
              "|---|---|---|---|" + "---|" * len(PROTOCOLS)]
    lines += [f"| {o} | {1000 * lo:.0f}-{1000 * hi:.0f} | {n} | {100 * f:.0f} % | "
              + " | ".join(f"{100 * v:.0f} %" for v in ours) + " |"
              for o, lo, hi, n, f, ours in widths]
    lines.append("")
    (ROOT / "benchmarks" / "physics_flex_results.md").write_text("\n".join(lines))


#: MuJoCo's own default contact softness (``solref``, ``solimp``; MuJoCo's XML reference).
MUJOCO_SOFTNESS = ((0.02, 1.0), (0.9, 0.95, 0.001))

#: The contact-model changes of ``--hypotheses``: label -> (SimOptions changes, solref,
#: solimp); None keeps meshgrasp's constant.
HYPOTHESES = {
    "defaults": ({}, None, None),
    "MuJoCo's default softness (solref 0.02 1, solimp 0.9 0.95 0.001)":
        ({}, *MUJOCO_SOFTNESS),
    "its solref only (0.02 1)": ({}, MUJOCO_SOFTNESS[0], None),
    "its solimp only (0.9 0.95 0.001)": ({}, None, MUJOCO_SOFTNESS[1]),
    "stiffer: solref 0.004 1 (time step 2 ms)": ({"timestep": 0.002}, (0.004, 1.0), None),
    "no torsional friction (0 m)": ({"torsional_friction": 0.0}, None, None),
    "torsional friction 0.006 m": ({"torsional_friction": 0.006}, None, None),
    "one contact point per pair (multiccd off)": ({"multiccd": False}, None, None),
}

#: Jaw width at contact (m) from which a grasp counts as closing across the mug's body.
WIDE = 0.07


@contextlib.contextmanager
def softness(solref, solimp):
    """The scene's contact softness set to ``solref`` / ``solimp`` (None: unchanged)."""
    saved = physics_scene.CONTACT_SOLREF, physics_scene.CONTACT_SOLIMP
    physics_scene.CONTACT_SOLREF = saved[0] if solref is None else solref
    physics_scene.CONTACT_SOLIMP = saved[1] if solimp is None else solimp
    try:
        yield
    finally:
        physics_scene.CONTACT_SOLREF, physics_scene.CONTACT_SOLIMP = saved


def penetration(mass: float, changes: dict) -> float:
    """Deepest penetration (m) of the fingers into a 5 cm box of ``mass`` kg squeezed at
    70 N for 0.6 s, at the current softness and ``changes``."""
    import mujoco
    import trimesh

    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

    box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.04)), name="box")
    trial = make_trial(box, ParallelJawGripper(), protocol="acronym", friction=1.0,
                       mass=mass, force_limit=70.0,
                       options=dataclasses.replace(SimOptions(), **changes))
    hand = np.eye(4)
    hand[2, 3] = -trial.tcp[2]  # the grasp centre at the box's centre, closing along x
    begin, _ = trial.closing(hand)
    trial._place(hand, begin)
    for _ in range(int(round(0.6 / trial.dt))):
        mujoco.mj_step(trial.model, trial.data)
    d = trial.data
    return -min((d.contact[i].dist for i in range(d.ncon)), default=0.0)


def hypotheses(files: list[pathlib.Path], args) -> None:
    """``--hypotheses``: each contact-model change against FleX on the even grasps."""
    import mujoco

    rows = []
    for path in files:
        name, info, flex, mass, friction = read_labelled(path, args.grasps)
        even = np.arange(len(flex)) % 2 == 0
        poses, flex = info["poses"][even], flex[even]
        obj = load_object(args.acronym / info["file"], scale=info["scale"], decompose=True)
        wide = close_jaws(obj, info["gripper"], poses).widths >= WIDE
        runs = {"shake (defaults)": {"protocol": "shake"},
                "acronym (file's mass and friction)": {"protocol": "acronym", "mass": mass,
                                                        "friction": friction}}
        for run, kw in runs.items():
            for label, (changes, solref, solimp) in HYPOTHESES.items():
                with softness(solref, solimp):
                    held = simulate_grasps(obj, info["gripper"], poses, rng=0,
                                           options=dataclasses.replace(SimOptions(),
                                                                       **changes), **kw).held
                row = {"object": name, "n": len(poses), "run": run, "change": label,
                       "held": float(held.mean()),
                       "accuracy": float((held == flex).mean()), "kappa": kappa(held, flex),
                       "wide": int(wide.sum()), "wide_flex": float(flex[wide].mean()),
                       "wide_held": float(held[wide].mean()),
                       "wide_agree": float((held[wide] == flex[wide]).mean()),
                       "wide_chance": float(held[wide].mean() * flex[wide].mean()
                                            + (1 - held[wide].mean())
                                            * (1 - flex[wide].mean()))}
                rows.append(row)
                print(f"{name:6s} {run:36s} {label:66s} held {row['held']:.3f} accuracy "
                      f"{row['accuracy']:.3f} kappa {row['kappa']:.2f}; >= 70 mm: held "
                      f"{row['wide_held']:.2f} (FleX {row['wide_flex']:.2f}) agree "
                      f"{row['wide_agree']:.2f} (chance {row['wide_chance']:.2f})", flush=True)
    sink = {}
    for label, (changes, solref, solimp) in HYPOTHESES.items():
        with softness(solref, solimp):
            sink[label] = (penetration(0.013, changes), penetration(0.2, changes))
    lines = ["# Contact-model hypotheses against ACRONYM's FleX labels", "",
             f"`python benchmarks/physics_flex.py --acronym DIR --hypotheses` (MuJoCo "
             f"{mujoco.__version__}; trials as `SimOptions(start={SimOptions().start!r})` "
             "starts them). The even grasps of ACRONYM's two example objects (the half "
             "looked at while choosing; nothing is fitted). Each row changes one thing of "
             "the contact model from meshgrasp's defaults (solref 0.008 1, solimp 0.95 "
             "0.99 0.001, torsional friction 0.002 m, multiccd on). *>= 70 mm*: the grasps "
             "whose jaws close at 70 mm or wider (the mug's 7.6 cm body), the share held by "
             "FleX and by us, our agreement with FleX on them and what two independent "
             "labelings with those shares would agree on by chance. *Sinks*: how deep a "
             "finger pushing at 70 N sinks into a 5 cm box of 13 g (the mug's file mass) "
             "and of 0.2 kg (our default), in mm.", "",
             "| object | run | change | held | agrees with FleX | kappa | >= 70 mm: "
             "grasps | FleX holds | we hold | agree (chance) | sinks, 13 g / 0.2 kg |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        s13, s200 = sink[r["change"]]
        lines.append(f"| {r['object']} | {r['run']} | {r['change']} | {100 * r['held']:.1f} % "
                     f"| {100 * r['accuracy']:.1f} % | {r['kappa']:.2f} | {r['wide']} | "
                     f"{100 * r['wide_flex']:.0f} % | {100 * r['wide_held']:.0f} % | "
                     f"{100 * r['wide_agree']:.0f} % ({100 * r['wide_chance']:.0f} %) | "
                     f"{1e3 * s13:.2f} / {1e3 * s200:.2f} |")
    lines.append("")
    (ROOT / "benchmarks" / "physics_flex_hypotheses.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
