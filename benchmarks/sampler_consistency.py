"""The sampler's own grasps re-evaluated from their poses: how often the labels agree.

Run:  python benchmarks/sampler_consistency.py [--grasps 200]

Per bundled asset, ``--grasps`` antipodal grasps (seed 0, default Franka gripper, mu 0.5)
re-evaluated from their poses by :func:`meshgrasp.evaluate.poses.evaluate_poses` with the point
model (``pad="point"``, the sampler's own contact model), whole pads at the default
``patch_tolerance`` (:data:`meshgrasp.gripper.jaws.PATCH_TOLERANCE`, the settled pad) and whole pads
at the strict first-touch :data:`meshgrasp.gripper.jaws.PAD_COMPLIANCE`. Agreement is the share of
grasps whose force-closure verdict equals the sampler's label; the last columns restrict it
to poses whose closing axis is within 5 degrees of both sampled normals. Writes
benchmarks/sampler_consistency_results.md.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from meshgrasp.evaluate.poses import evaluate_poses  # noqa: E402
from meshgrasp.gripper.jaws import PAD_COMPLIANCE, PATCH_TOLERANCE  # noqa: E402
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.sampling.antipodal import sample_antipodal_grasps  # noqa: E402

ASSETS = ("box", "cylinder", "sphere", "mug", "torus", "l_bracket", "t_shape")
FLUSH_DEGREES = 5.0


def _pct(v: float) -> str:
    return "-" if not np.isfinite(v) else f"{100 * v:.1f}%"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--grasps", type=int, default=200)
    args = ap.parse_args()
    gripper = ParallelJawGripper()
    models = {"point": {"pad": "point"},
              f"whole pads {1000 * PATCH_TOLERANCE:g} mm (default)": {},
              f"whole pads {1000 * PAD_COMPLIANCE:g} mm (strict)": {
                  "patch_tolerance": PAD_COMPLIANCE}}
    head = ["asset", "grasps", "sampler closure"]
    head += [f"agreement, {m}" for m in models]
    head += [f"closure, {m}" for m in list(models)[1:]]
    head += [f"agreement within {FLUSH_DEGREES:g} deg, {m}" for m in list(models)[1:]]
    lines = ["# The sampler's grasps re-evaluated from their poses", "",
             f"`python benchmarks/sampler_consistency.py --grasps {args.grasps}` (seed 0, "
             "Franka hand, mu 0.5). Agreement: share of grasps whose force-closure verdict "
             "equals the sampler's label. 'within 5 deg': poses whose closing axis is within "
             "5 degrees of both sampled normals (their count in brackets).", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    pooled: dict[str, list] = {"label": [], "flush": [], **{m: [] for m in models}}
    for name in ASSETS:
        obj = load_object(ROOT / "assets" / f"{name}.obj")
        grasps = sample_antipodal_grasps(obj, gripper, args.grasps, rng=0)
        label = grasps.force_closure
        cos = np.abs(np.einsum("nj,nkj->nk", grasps.poses[:, :3, 0], grasps.normals))
        flush = cos.min(axis=1) >= np.cos(np.radians(FLUSH_DEGREES))
        fc = {m: evaluate_poses(obj, gripper, grasps.poses, friction=0.5, epsilon=False,
                                **kw).force_closure for m, kw in models.items()}
        pooled["label"].append(label)
        pooled["flush"].append(flush)
        for m in models:
            pooled[m].append(fc[m])
        cells = [name, str(len(grasps)), _pct(label.mean())]
        cells += [_pct((fc[m] == label).mean()) for m in models]
        cells += [_pct(fc[m].mean()) for m in list(models)[1:]]
        cells += [f"{_pct((fc[m] == label)[flush].mean()) if flush.any() else '-'} "
                  f"({int(flush.sum())})" for m in list(models)[1:]]
        lines.append("| " + " | ".join(cells) + " |")
        print(" | ".join(cells), flush=True)
    label, flush = np.concatenate(pooled["label"]), np.concatenate(pooled["flush"])
    fc = {m: np.concatenate(pooled[m]) for m in models}
    cells = ["**all**", str(len(label)), _pct(label.mean())]
    cells += [_pct((fc[m] == label).mean()) for m in models]
    cells += [_pct(fc[m].mean()) for m in list(models)[1:]]
    cells += [f"{_pct((fc[m] == label)[flush].mean())} ({int(flush.sum())})"
              for m in list(models)[1:]]
    lines += ["| " + " | ".join(cells) + " |", ""]
    print(" | ".join(cells))
    (ROOT / "benchmarks" / "sampler_consistency_results.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
