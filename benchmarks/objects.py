"""The whole pipeline over an object set: load, sample, score and write every object.

Runs :func:`meshgrasp.dataset.generate` over an object set with 1 worker and with
``--workers K`` (the baseline and the parallel run, same process, fresh folders) and reports
wall time, scored grasps per second, parallel efficiency ``(T1 / TK) / K``, per-stage worker
seconds per object, force-closure fraction and the epsilon distribution.

Object sets:
  assets            the bundled objects in assets/ (metres)
  pybullet-random   PyBullet's 1,000 random_urdfs objects (pybullet_data/random_urdfs/
                    NNN/NNN.obj at their URDF scale 0.015; pip install pybullet)

Writes benchmarks/results/objects_<set>.{json,md,png}; the committed summary is
benchmarks/objects_results.md and benchmarks/objects_plot.png (``--commit-copy``).

  python benchmarks/objects.py --set pybullet-random --limit 200 --workers 2
  python benchmarks/objects.py --quick
  python benchmarks/objects.py --set assets --negatives 0.3 --commit-copy

``--negatives FRACTION`` generates with ACRONYM-style negatives (``generate(...,
sampler_options={"negatives": FRACTION})``, the CLI's ``--negatives``) and reports the
negative fraction per object (grasps that are not force closure, whatever their source)
beside the share drawn from the negatives' source, the objects with at least 25 %
negatives among those with 20+ grasps (issue 10's bar) and those with at least 5
negatives (GraspGen drops objects with fewer from discriminator training). Its results
go to ``objects_<set>_negatives.*`` and, with ``--commit-copy``, to the set's own section
of objects_results.md (the other sections are kept).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import shutil
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from meshgrasp import dataset  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results"
STAGES = ("load", "sampling/sample", "sampling/rays", "sampling/pairs", "sampling/collision",
          "sampling/scoring", "write")
PYBULLET_SCALE = 0.015  # the scale in every random_urdfs/NNN/NNN.urdf


def object_set(name: str, limit: int | None) -> tuple[list[pathlib.Path], float]:
    """Mesh files of an object set and their scale to metres."""
    if name == "assets":
        files, scale = sorted((ROOT / "assets").glob("*.obj")), 1.0
    else:
        try:
            import pybullet_data
        except ImportError:
            sys.exit("--set pybullet-random needs PyBullet's data: pip install pybullet")
        folder = pathlib.Path(pybullet_data.getDataPath()) / "random_urdfs"
        files, scale = sorted(folder.glob("*/*.obj")), PYBULLET_SCALE
    return (files[:limit] if limit else files), scale


GRASPGEN_MIN_NEGATIVES = 5  # GraspGen's discriminator data drops objects with fewer


def negatives_mark(setname: str) -> tuple[str, str]:
    """The markers of a set's negatives section in objects_results.md."""
    return f"<!-- negatives:{setname} -->", f"<!-- /negatives:{setname} -->"


def run_once(files: list[pathlib.Path], scale: float, workers: int, grasps: int,
             work: pathlib.Path, negatives: float = 0.0) -> dict:
    out = work / f"w{workers}"
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    options = {"negatives": negatives} if negatives else None
    summary = dataset.generate(files, out, grasps_per_object=grasps, workers=workers,
                               scale=scale, seed=0, progress=False, sampler_options=options)
    wall = time.perf_counter() - t0
    manifest = json.loads((out / "manifest.json").read_text())
    done = [e for e in manifest["objects"] if e["status"] == "done"]
    per_object = {s: [] for s in STAGES}
    for e in done:
        sampler = (e.get("sampler_stats") or {}).get("seconds", {})
        for s in STAGES:
            v = sampler.get(s.split("/", 1)[1]) if s.startswith("sampling/") else \
                e["seconds"].get(s)
            per_object[s].append(float(v or 0.0))
    table = dataset.load(out) if done else {"epsilon": np.zeros(0),
                                            "force_closure": np.zeros(0, bool)}
    fc_per_object = [e["num_force_closure"] / e["num_grasps"] for e in done if e["num_grasps"]]
    return {
        "workers": workers, "wall_s": wall, "objects": len(files), "done": summary.done,
        "failed": summary.failed + summary.timeouts + summary.crashed,
        "warned": summary.warned,
        "failures": [f"{f['key']}: {f['error_type']}: {f['message'][:80]}"
                     for f in summary.failures],
        "grasps": summary.grasps, "grasps_per_s": summary.grasps / wall,
        "force_closure_fraction": summary.force_closure / max(summary.grasps, 1),
        "stage_s_per_object": {s: float(np.mean(v)) if v else 0.0
                               for s, v in per_object.items()},
        "total_s_per_object": float(np.mean([e["seconds"]["total"] for e in done]))
        if done else 0.0,
        "fc_per_object": fc_per_object,
        "epsilon_quantiles": {q: float(np.quantile(table["epsilon"], q / 100))
                              for q in (5, 25, 50, 75, 95)} if len(table["epsilon"]) else {},
        "epsilon": table["epsilon"].tolist(),
        "negatives_per_object": [
            {"key": e["key"], "grasps": e["num_grasps"],
             "negatives": e["num_grasps"] - e["num_force_closure"],
             "from_negatives_source": int((e.get("sampler_stats") or {}).get("negatives", 0))}
            for e in done],
        "negatives_total": sum(e["num_grasps"] - e["num_force_closure"] for e in done),
    }


def negatives_markdown(setname: str, args: argparse.Namespace, run: dict,
                       baseline: dict) -> str:
    """The negative fraction per object (not force closure, whatever the source), with
    and without ``--negatives`` (the baseline, same objects, same process)."""
    rows = run["negatives_per_object"]
    before = {r["key"]: r for r in baseline["negatives_per_object"]}
    frac = np.array([r["negatives"] / r["grasps"] for r in rows if r["grasps"]])
    base = np.array([r["negatives"] / r["grasps"] for r in before.values() if r["grasps"]])
    big = [r for r in rows if r["grasps"] >= 20]
    lines = [f"## Negatives: `{setname}`, `--negatives {args.negatives}`", "",
             f"`python benchmarks/objects.py --set {setname}"
             + (f" --limit {args.limit}" if args.limit else "")
             + f" --grasps-per-object {args.grasps_per_object} --negatives {args.negatives}`"
             f" ({time.strftime('%Y-%m-%d')}). A negative is a grasp whose label is not "
             "force closure, from either source; 'from the negatives source' counts the "
             "ACRONYM-style candidates (`meshgrasp.sampling.negatives`).", ""]
    if len(frac):
        lines += [f"- {len(rows)} objects, {sum(r['grasps'] for r in rows)} grasps; negative "
                  f"fraction per object min / median / max: {frac.min():.1%} / "
                  f"{np.median(frac):.1%} / {frac.max():.1%} (without `--negatives`, same "
                  f"objects and seed: {base.min():.1%} / {np.median(base):.1%} / "
                  f"{base.max():.1%}; pooled {run['negatives_total'] / run['grasps']:.1%} vs "
                  f"{baseline['negatives_total'] / max(baseline['grasps'], 1):.1%})",
                  f"- objects with 20+ grasps at >= 25 % negatives: "
                  f"{sum(r['negatives'] >= 0.25 * r['grasps'] for r in big)} of {len(big)}",
                  f"- objects with >= {GRASPGEN_MIN_NEGATIVES} negatives (kept by GraspGen's "
                  f"discriminator data): "
                  f"{sum(r['negatives'] >= GRASPGEN_MIN_NEGATIVES for r in rows)} of "
                  f"{len(rows)}", ""]
    if len(rows) <= 40:
        lines += ["| object | grasps | negatives | negative fraction | from the negatives "
                  "source | without `--negatives` |", "|---|---:|---:|---:|---:|---:|"]
        for r in rows:
            b = before.get(r["key"])
            was = f"{b['negatives'] / max(b['grasps'], 1):.1%} of {b['grasps']}" if b else "-"
            lines.append(f"| {r['key']} | {r['grasps']} | {r['negatives']} | "
                         f"{r['negatives'] / max(r['grasps'], 1):.1%} | "
                         f"{r['from_negatives_source']} | {was} |")
    return "\n".join(lines) + "\n"


def splice(path: pathlib.Path, mark: tuple[str, str], text: str) -> None:
    """Replace the marked section of ``path`` with ``text`` (append it when absent)."""
    old = path.read_text() if path.exists() else ""
    block = f"{mark[0]}\n{text}{mark[1]}\n"
    if mark[0] in old and mark[1] in old:
        head, rest = old.split(mark[0], 1)
        tail = rest.split(mark[1], 1)[1].lstrip("\n")
        path.write_text(head + block + ("\n" + tail if tail else ""))
    else:
        path.write_text(old.rstrip("\n") + "\n\n" + block if old else block)


def markdown(setname: str, args: argparse.Namespace, runs: list[dict]) -> str:
    base = runs[0]
    lines = [f"# Object-set benchmark: `{setname}`", "",
             f"`python benchmarks/objects.py --set {setname}"
             + (f" --limit {args.limit}" if args.limit else "")
             + f" --workers {args.workers} --grasps-per-object {args.grasps_per_object}`  ",
             f"{platform.machine()}, {os.cpu_count()} cores (shared with other work: timings "
             f"are noisy), Python {platform.python_version()}, "
             f"{time.strftime('%Y-%m-%d')}. Wall time includes starting the worker pool.", "",
             "| workers | objects done / failed (with warnings) | grasps | wall s | "
             "scored grasps/s | speed-up | parallel efficiency | force closure |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in runs:
        speedup = base["wall_s"] / r["wall_s"]
        lines.append(f"| {r['workers']} | {r['done']} / {r['failed']} ({r['warned']}) | "
                     f"{r['grasps']} | "
                     f"{r['wall_s']:.1f} | {r['grasps_per_s']:.0f} | {speedup:.2f}x | "
                     f"{speedup / r['workers']:.0%} | {r['force_closure_fraction']:.1%} |")
    lines += ["", "Per-stage worker time per object (ms, mean over objects):", "",
              "| workers | " + " | ".join(STAGES) + " | total |",
              "|---:|" + "---:|" * (len(STAGES) + 1)]
    for r in runs:
        lines.append(f"| {r['workers']} | " + " | ".join(
            f"{1000 * r['stage_s_per_object'][s]:.1f}" for s in STAGES)
            + f" | {1000 * r['total_s_per_object']:.1f} |")
    q = runs[-1]["epsilon_quantiles"]
    if q:
        lines += ["", "Epsilon quantiles (5/25/50/75/95 %): "
                  + " / ".join(f"{q[k]:.4f}" for k in sorted(q))]
    failures = runs[-1]["failures"]
    if failures:
        lines += ["", f"Failures ({len(failures)}):", ""] + [f"- {f}" for f in failures[:10]]
    return "\n".join(lines) + "\n"


def plot(setname: str, runs: list[dict], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 2, figsize=(9, 6.5))
    last = runs[-1]
    ms = [1000 * last["stage_s_per_object"][s] for s in STAGES]
    ax[0, 0].barh([s.replace("sampling/", "") for s in STAGES], ms, color="tab:blue")
    ax[0, 0].invert_yaxis()
    ax[0, 0].set_xlabel("ms per object (mean)")
    ax[0, 0].set_title(f"per-stage worker time ({last['workers']} workers)")
    ax[0, 1].bar([str(r["workers"]) for r in runs], [r["grasps_per_s"] for r in runs],
                 color="tab:green")
    ax[0, 1].set_xlabel("workers")
    ax[0, 1].set_ylabel("scored grasps / s (wall)")
    ax[0, 1].set_title("throughput")
    ax[1, 0].hist(last["fc_per_object"], bins=20, range=(0, 1), color="tab:orange")
    ax[1, 0].set_xlabel("force-closure fraction per object")
    ax[1, 0].set_ylabel("objects")
    eps = np.asarray(last["epsilon"])
    ax[1, 1].hist(eps, bins=40, color="tab:purple")
    ax[1, 1].set_xlabel("epsilon (Ferrari-Canny, L1)")
    ax[1, 1].set_ylabel("grasps")
    fig.suptitle(f"meshgrasp over {setname}: {last['done']} objects, {last['grasps']} grasps")
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", default="assets", choices=("assets", "pybullet-random"))
    parser.add_argument("--limit", type=int, default=None, help="first N objects of the set")
    parser.add_argument("--workers", type=int, default=2, help="the parallel run's workers")
    parser.add_argument("--grasps-per-object", type=int, default=100)
    parser.add_argument("--quick", action="store_true", help="a short run (assets, 20 grasps)")
    parser.add_argument("--negatives", type=float, default=0.0, metavar="FRACTION",
                        help="generate with ACRONYM-style negatives and report the negative "
                        "fraction per object (one run, 1 worker)")
    parser.add_argument("--commit-copy", action="store_true",
                        help="also write benchmarks/objects_results.md and objects_plot.png")
    args = parser.parse_args()
    if args.quick:
        args.grasps_per_object = 20
        args.limit = args.limit or 5
    files, scale = object_set(args.set, args.limit)
    RESULTS.mkdir(parents=True, exist_ok=True)
    if args.negatives:
        with tempfile.TemporaryDirectory(prefix="meshgrasp-bench-") as tmp:
            baseline = run_once(files, scale, 1, args.grasps_per_object, pathlib.Path(tmp))
            run = run_once(files, scale, 1, args.grasps_per_object, pathlib.Path(tmp),
                           negatives=args.negatives)
        md = negatives_markdown(args.set, args, run, baseline)
        stem = f"objects_{args.set}_negatives"
        (RESULTS / f"{stem}.json").write_text(json.dumps(
            {"set": args.set, "limit": args.limit, "negatives": args.negatives,
             "grasps_per_object": args.grasps_per_object,
             "negatives_per_object": run["negatives_per_object"]}, indent=1))
        (RESULTS / f"{stem}.md").write_text(md)
        if args.commit_copy:
            splice(ROOT / "benchmarks" / "objects_results.md", negatives_mark(args.set), md)
        print(md)
        return
    with tempfile.TemporaryDirectory(prefix="meshgrasp-bench-") as tmp:
        runs = [run_once(files, scale, w, args.grasps_per_object, pathlib.Path(tmp))
                for w in sorted({1, args.workers})]
    stem = f"objects_{args.set}"
    (RESULTS / f"{stem}.json").write_text(json.dumps(
        {"set": args.set, "limit": args.limit, "grasps_per_object": args.grasps_per_object,
         "runs": runs}, indent=1))
    md = markdown(args.set, args, runs)
    (RESULTS / f"{stem}.md").write_text(md)
    plot(args.set, runs, RESULTS / f"{stem}.png")
    if args.commit_copy:
        # Every set measured so far (results/objects_*.md), PyBullet's first; its plot.
        parts = sorted((q for q in RESULTS.glob("objects_*.md")
                        if not q.stem.endswith("_negatives")),
                       key=lambda q: "pybullet" not in q.name)
        summary = ROOT / "benchmarks" / "objects_results.md"
        kept = summary.read_text() if summary.exists() else ""  # the negatives section
        summary.write_text(
            "\n".join(q.read_text().replace("# Object-set", "## Object-set") for q in parts))
        for name in ("pybullet-random", "assets"):  # the negatives sections, kept
            mark = negatives_mark(name)
            if mark[0] in kept and mark[1] in kept:
                section = kept.split(mark[0], 1)[1].split(mark[1], 1)[0]
                splice(summary, mark, section.lstrip("\n"))
        png = RESULTS / "objects_pybullet-random.png"  # the public set's plot when measured
        shutil.copy(png if png.exists() else RESULTS / f"{stem}.png",
                    ROOT / "benchmarks" / "objects_plot.png")
    print(md)


if __name__ == "__main__":
    main()
