"""Shared by the tests that read rerun recordings back: rerun's own RRD reader, the
columns and colours it stores, a headless platform, and the hand-made box grasps the
viewer tests draw."""

from __future__ import annotations

import pathlib
import sys

import numpy as np
import rerun as rr

from meshgrasp.grasps import Grasps
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper, base_poses

ROOT = pathlib.Path(__file__).resolve().parents[1]
BOX = ROOT / "assets" / "box.obj"  # 6 x 4 x 10 cm, centred at the origin


def read_rrd(path: pathlib.Path) -> dict[str, list]:
    """Entity path -> record batches of its chunks, via rerun's RRD reader."""
    store = rr.chunk.RrdReader(path).stream().collect()
    out: dict[str, list] = {}
    for chunk in store.stream():
        out.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return out


def column(batches: list, name: str) -> list:
    """Every row of component column ``name`` (e.g. ``"Mesh3D:albedo_factor"``)."""
    rows: list = []
    for b in batches:
        if name in b.schema.names:
            rows += b.column(name).to_pylist()
    return rows


def rgba(packed: int) -> tuple[int, int, int, int]:
    """rerun stores colours as 0xRRGGBBAA."""
    return ((packed >> 24) & 255, (packed >> 16) & 255, (packed >> 8) & 255, packed & 255)


# Top grasps on the box: approach -z, close along x across its 6 cm; each at its own centre
# so that a grasp can be found again by its translation. Poses are in the default gripper's
# base frame (its grasp centre TCP_OFFSET along the approach).
TCP_OFFSET = ParallelJawGripper().tcp_offset
EPSILON = np.array([0.05, 0.20, 0.0, 0.10, 0.15, 0.0, 0.01])


def top_grasps(epsilon: np.ndarray = EPSILON) -> Grasps:
    n = len(epsilon)
    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, :3, :3] = np.diag([1.0, -1.0, -1.0])
    poses[:, 1, 3] = np.linspace(-0.015, 0.015, n)
    poses[:, 2, 3] = np.linspace(0.0, 0.03, n)
    x = np.array([1.0, 0.0, 0.0])
    centres = poses[:, :3, 3]
    contacts = np.stack([centres - 0.03 * x, centres + 0.03 * x], axis=1)
    normals = np.broadcast_to(np.stack([x, -x]), (n, 2, 3)).copy()
    return Grasps(poses=base_poses(poses, TCP_OFFSET), widths=np.full(n, 0.06),
                  contacts=contacts, normals=normals, force_closure=epsilon > 0,
                  epsilon=epsilon.astype(float), tcp_offsets=np.full(n, TCP_OFFSET))


def forks(data: dict[str, list]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The crowd: stems (d, 4, 3), U strips (d, 4, 3) and RGBA (d, 2, 4) of each drawn
    grasp's fork (two strips per grasp: stem, then fingers and crossbar)."""
    batches = data["/world/grasps/forks"]
    (strips,) = column(batches, "LineStrips3D:strips")
    (colours,) = column(batches, "LineStrips3D:colors")
    stems = np.asarray(strips[0::2])
    us = np.asarray(strips[1::2])
    return stems, us, np.asarray([rgba(c) for c in colours]).reshape(-1, 2, 4)


def which_grasp(stems: np.ndarray, grasps: Grasps) -> np.ndarray:
    """Index into ``grasps`` of each drawn fork: its stem starts at the pose's origin."""
    start = stems[:, 0]
    return np.argmin(np.linalg.norm(start[:, None] - grasps.poses[None, :, :3, 3], axis=2),
                     axis=1)


def headless(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
