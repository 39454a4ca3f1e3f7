"""Loading VHACD piece soups (issue 25): ``load_object``'s CPU time before and after, in one
run, and whether it loads the same objects.

PyBullet's random URDF objects are concatenated convex pieces, so their load is mostly the
repair's union of the pieces (``meshgrasp.mesh._union``). Each version runs in its own
process (one BLAS thread), loads the objects once to warm up, then times ``--rounds``
rounds, the two versions' rounds alternated (so both see the same load on a shared
machine): the CPU seconds of each round, the process's and its main thread's (manifold3d
runs TBB worker threads, whose CPU time the process's includes). Printed: each version's
best round, the ratio of the bests, and the median over the rounds of the ratio of each
round to its pair.

Before is the ``meshgrasp`` package of ``--baseline DIR`` (a folder holding another
version's package, e.g. ``git archive COMMIT meshgrasp | tar -x -C DIR``) or of
``--commit REV`` (archived here into a temporary folder). The same output means, for every
object, the same bytes of the mesh's vertices and faces (and their dtypes and shapes), the
same ``repairs``, centre of mass (bytes), its method, characteristic length and watertight
flag; ``--check DIR`` compares so every ``.obj`` under a second folder too (e.g. all 1,000
random URDF objects), one load each.

    python benchmarks/load_pieces.py --objects DIR --scale 0.01 --commit 848c4a5 \\
        --check pybullet_data/random_urdfs --markdown benchmarks/load_pieces_results.md
"""

from __future__ import annotations

import argparse
import os
import pathlib
import platform
import subprocess
import sys
import tarfile
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]

_CODE = """
import hashlib, logging, sys, time, warnings
sys.path.insert(0, sys.argv[1])
logging.disable(logging.CRITICAL)
warnings.simplefilter("ignore")
from meshgrasp.mesh.objects import load_object
mode, scale, files = sys.argv[2], float(sys.argv[3]), sys.argv[4:]

def digest(obj):
    h = hashlib.sha256()
    for a in (obj.mesh.vertices, obj.mesh.faces, obj.center_of_mass):
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    h.update(repr((obj.repairs, obj.center_of_mass_method, obj.characteristic_length,
                   obj.watertight)).encode())
    return h.hexdigest()

if mode == "time":  # one round per line read, its CPU seconds and the digests printed
    for f in files:
        load_object(f, scale=scale)  # warm: imports, embree
    print("ready", flush=True)
    for _ in sys.stdin:
        t, m = time.process_time(), time.thread_time()
        objects = [load_object(f, scale=scale) for f in files]
        print(time.process_time() - t, time.thread_time() - m, *map(digest, objects),
              flush=True)
else:
    for f in files:
        try:
            print(digest(load_object(f, scale=scale)))
        except Exception as exc:
            print("error", type(exc).__name__, str(exc).replace(" ", "_")[:200])
"""


_ENV = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1"}


def _check(root: pathlib.Path, scale: float, files: list[pathlib.Path]) -> list[str]:
    """One digest (or error) line per file, loaded by the package under ``root``."""
    out = subprocess.run([sys.executable, "-c", _CODE, str(root), "check", str(scale),
                          *map(str, files)], capture_output=True, text=True, check=True,
                         cwd=tempfile.gettempdir(), env=_ENV)
    return out.stdout.split("\n")[:-1]


def _timer(root: pathlib.Path, scale: float, files: list[pathlib.Path]) -> subprocess.Popen:
    """A process of the package under ``root`` that times one round per line it reads."""
    proc = subprocess.Popen([sys.executable, "-c", _CODE, str(root), "time", str(scale),
                             *map(str, files)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            text=True, cwd=tempfile.gettempdir(), env=_ENV)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
    return proc


def _round(proc: subprocess.Popen) -> list[str]:
    assert proc.stdin is not None and proc.stdout is not None
    proc.stdin.write("go\n")
    proc.stdin.flush()
    return proc.stdout.readline().split()


def _archive(commit: str, into: pathlib.Path) -> pathlib.Path:
    """The ``meshgrasp`` package of ``commit``, extracted under ``into``."""
    tar = into / "meshgrasp.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(tar), commit, "meshgrasp"],
                   check=True)
    with tarfile.open(tar) as archive:
        archive.extractall(into, filter="data")
    return into


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objects", type=pathlib.Path, required=True,
                        help="folder of .obj files to time")
    parser.add_argument("--scale", type=float, default=1.0)
    parser.add_argument("--baseline", type=pathlib.Path, default=None,
                        help="folder holding the meshgrasp package to compare against")
    parser.add_argument("--commit", default=None,
                        help="git revision whose meshgrasp package is the baseline")
    parser.add_argument("--rounds", type=int, default=7,
                        help="timed rounds of each version, alternated")
    parser.add_argument("--check", type=pathlib.Path, default=None,
                        help="folder whose .obj files (recursively) are compared too")
    parser.add_argument("--markdown", type=pathlib.Path, default=None)
    args = parser.parse_args()
    if (args.baseline is None) == (args.commit is None):
        parser.error("give one of --baseline DIR and --commit REV")
    files = sorted(args.objects.glob("*.obj"))
    if not files:
        parser.error(f"--objects {str(args.objects)!r} holds no .obj files")
    with tempfile.TemporaryDirectory() as tmp:
        before = (args.baseline.resolve() if args.baseline is not None
                  else _archive(args.commit, pathlib.Path(tmp)))
        roots = {"before": before, "after": ROOT}
        procs = {name: _timer(root, args.scale, files) for name, root in roots.items()}
        rounds: dict[str, list[tuple[float, float]]] = {name: [] for name in roots}
        digests: dict[str, set[tuple[str, ...]]] = {name: set() for name in roots}
        loads = []
        for _ in range(args.rounds):
            for name, proc in procs.items():
                total, main, *found = _round(proc)
                rounds[name].append((float(total), float(main)))
                digests[name].add(tuple(found))
                loads.append(os.getloadavg()[0])
            print(" ".join(f"{name} {1000 * rounds[name][-1][0] / len(files):.1f} ms"
                           for name in procs), flush=True)
        for proc in procs.values():
            assert proc.stdin is not None
            proc.stdin.close()
            proc.wait()
        same = len(digests["before"] | digests["after"]) == 1
        checked = differ = 0
        if args.check is not None:
            more = sorted(args.check.rglob("*.obj"))
            found = {name: _check(root, args.scale, more) for name, root in roots.items()}
            checked = len(more)
            differ = sum(a != b for a, b in zip(found["before"], found["after"], strict=True))
    def ms(name: str, which: int) -> float:  # the best round, ms per object
        return 1000 * min(r[which] for r in rounds[name]) / len(files)

    def ratio(which: int) -> float:  # the median over the rounds, each against its pair
        return float(np.median([b[which] / a[which] for b, a in
                                zip(rounds["before"], rounds["after"], strict=True)]))

    lines = [
        "# Loading VHACD piece soups (benchmarks/load_pieces.py)",
        "",
        f"{platform.machine()}, 2 cores shared with other work (load average "
        f"{min(loads):.1f}-{max(loads):.1f} during the timed runs), Python "
        f"{platform.python_version()}, one BLAS thread; {len(files)} objects from "
        f"{args.objects.name}/ at scale {args.scale:g}; before: "
        f"{args.commit if args.commit else args.baseline}.",
        "",
        "| measure | before | after | ratio of the bests | median ratio of the pairs | "
        "same output |",
        "|---|---|---|---|---|---|",
        f"| load_object: CPU ms per object (best of {args.rounds} alternated rounds) | "
        f"{ms('before', 0):.1f} | {ms('after', 0):.1f} | "
        f"{ms('before', 0) / ms('after', 0):.2f}x | {ratio(0):.2f}x | {same} |",
        f"| of which the main thread (the rest: manifold3d's TBB worker threads) | "
        f"{ms('before', 1):.1f} | {ms('after', 1):.1f} | "
        f"{ms('before', 1) / ms('after', 1):.2f}x | {ratio(1):.2f}x | |",
    ]
    if args.check is not None:
        lines.append(f"| objects compared under {args.check.name}/ | {checked} | | | | "
                     f"{differ == 0} ({differ} differ) |")
    print("\n".join(lines))
    if args.markdown:
        args.markdown.write_text("\n".join(lines) + "\n")
    return 0 if same and differ == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
