"""Run CoACD once in a child process: ``python -P _coacd_child.py FOLDER [PARENT_PID]``.

CoACD's C++ asserts abort the whole process (SIGABRT) on meshes it cannot handle, so
:func:`meshgrasp.mesh.convex_parts.decompose` runs it here, in a process of its own, and reads the
exit status. The script imports only numpy and coacd (not meshgrasp, which the child's
``sys.path`` may not reach), reads ``FOLDER/input.npz`` (``vertices (n, 3) float64``,
``faces (f, 3) int64``, ``params``: a JSON string of ``coacd.run_coacd`` keywords) and
writes ``FOLDER/output.npz`` (``vertices``, ``faces``, ``vertex_counts``, ``face_counts``:
the parts stacked). Given the parent's process id, the child ends when its parent does
(:func:`meshgrasp._lifeline.die_with_parent`: on Linux the kernel kills it even inside
CoACD's native code), so a worker killed by a time limit's backstop, the OOM killer or
``kill -9`` leaves no CoACD running on. Exit status 0 on success; 1 with
``ExceptionType: message`` as the last line of stderr when Python raised; a negative
status (a signal) when CoACD aborted.
"""

from __future__ import annotations

import json
import pathlib
import sys


def main(folder: str, parent_pid: str | None = None) -> int:
    if parent_pid is not None:
        try:
            from meshgrasp._lifeline import die_with_parent
        except ImportError:  # meshgrasp out of reach: the child outlives a killed parent
            pass
        else:
            die_with_parent(int(parent_pid))
    import numpy as np

    try:
        import coacd

        with np.load(pathlib.Path(folder) / "input.npz", allow_pickle=False) as data:
            vertices = np.asarray(data["vertices"], dtype=np.float64)
            faces = np.asarray(data["faces"], dtype=np.int32)
            params = json.loads(str(data["params"]))
        # "error" is a valid spdlog level for coacd; an invalid level aborts the process.
        coacd.set_log_level("error")
        result = coacd.run_coacd(coacd.Mesh(vertices, faces), **params)
        parts = [(np.asarray(v, dtype=np.float64).reshape(-1, 3),
                  np.asarray(f, dtype=np.int64).reshape(-1, 3))
                 for v, f in result if len(f) > 0]
        with open(pathlib.Path(folder) / "output.npz", "wb") as fh:
            np.savez(fh,
                     vertices=np.vstack([v for v, _ in parts] or [np.zeros((0, 3))]),
                     faces=np.vstack([f for _, f in parts]
                                     or [np.zeros((0, 3), dtype=np.int64)]),
                     vertex_counts=np.array([len(v) for v, _ in parts], dtype=np.int64),
                     face_counts=np.array([len(f) for _, f in parts], dtype=np.int64))
    except Exception as exc:
        print(f"{type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
