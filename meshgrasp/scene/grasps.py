"""Scene-valid grasps: each object's grasps, placed in the scene and filtered.

Where an object's grasps come from (:class:`ObjectGrasps`):

- :meth:`ObjectGrasps.sample`: sampled on the fly (:func:`meshgrasp.sample_antipodal_grasps`);
- :meth:`ObjectGrasps.from_file`: a grasp file of ours (:mod:`meshgrasp.formats.graspfile`:
  poses, contacts, widths and the success label ``object_in_gripper``), or ACRONYM's own
  (read by :func:`meshgrasp.read_poses`; ACRONYM stores no contacts, so the jaws are
  closed on the object from each pose, :func:`meshgrasp.close_jaws`, and a pose whose
  jaws touch nothing is dropped).

:func:`filter_scene_grasps` moves every object's grasps to its placement and keeps a grasp
only when, in this order of reasons:

1. ``"approach"``: its approach axis (the pose's ``+z``) is within ``max_approach_angle``
   degrees of the support's downward normal ``(0, 0, -1)`` (no limit by default);
2. ``"support"``: the open gripper (:meth:`ParallelJawGripper.body` at ``max_width``)
   touches neither the support nor lies inside it;
3. ``"objects"``: the open gripper touches no other object of the scene.

The object's own grasps were collision-free on it already (the sampler and ACRONYM check
the open gripper against the object), so it is not checked against its own object again.
A grasp removed counts once, under its first reason.
"""

from __future__ import annotations

import dataclasses
import logging
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp.formats.graspfile import SUCCESS_ANALYTIC, read_grasp_file
from meshgrasp.formats.posefiles import read_poses
from meshgrasp.grasps import Grasps
from meshgrasp.gripper.jaws import close_jaws
from meshgrasp.mesh.collision import ObjectCollision
from meshgrasp.sampling.antipodal import sample_antipodal_grasps

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import GraspObject
    from meshgrasp.scene.layout import Scene, SceneObject

__all__ = ["ObjectGrasps", "SceneGrasps", "filter_scene_grasps", "REASONS"]

logger = logging.getLogger(__name__)

#: Why a grasp is removed from a scene, in the order they are checked.
REASONS = ("approach", "support", "objects")


@dataclasses.dataclass(frozen=True, eq=False)
class ObjectGrasps:
    """One object's grasps in its own frame.

    Attributes
    ----------
    poses : (k, 4, 4) float64
        Object-from-gripper-BASE transforms (+z approach, x closing).
    contacts : (k, 2, 3) float64, metres
        The two contacts, object frame.
    widths : (k,) float64, metres
    success : (k,) bool
        The success label (force closure, or the physics check's label when it ran).
    epsilon : (k,) float64
        Ferrari-Canny epsilon (NaN where the source has none).
    source : str
        What ``success`` is: ``"analytic:force_closure"``, the physics check's
        ``"mujoco:<protocol>"`` (a grasp file's ``object_in_gripper`` source), or the key an
        ACRONYM file's label was read from.
    """

    poses: np.ndarray
    contacts: np.ndarray
    widths: np.ndarray
    success: np.ndarray
    epsilon: np.ndarray
    source: str = SUCCESS_ANALYTIC

    def __len__(self) -> int:
        return len(self.poses)

    @classmethod
    def empty(cls) -> ObjectGrasps:
        """No grasps."""
        return cls(np.zeros((0, 4, 4)), np.zeros((0, 2, 3)), np.zeros(0),
                   np.zeros(0, dtype=bool), np.zeros(0))

    @classmethod
    def sample(cls, obj: GraspObject, gripper: ParallelJawGripper, count: int, *,
               friction: float = 0.5, rng: Any = None) -> ObjectGrasps:
        """``count`` antipodal grasps sampled and scored on ``obj``."""
        g = sample_antipodal_grasps(obj, gripper, count, friction=friction, rng=rng)
        return cls(g.poses, g.contacts, g.widths, g.force_closure, g.epsilon)

    @classmethod
    def from_file(cls, path: str | os.PathLike, obj: GraspObject,
                  gripper: ParallelJawGripper) -> ObjectGrasps:
        """The grasps of a grasp file (module docstring): ours, else ACRONYM's."""
        try:
            gf = read_grasp_file(path)
        except (ValueError, KeyError):
            gf = None
        if gf is not None and isinstance(gf.grasps, Grasps):
            g = gf.grasps
            success = g.force_closure if gf.success is None else gf.success
            return cls(g.poses, g.contacts, g.widths, np.asarray(success, dtype=bool),
                       g.epsilon, gf.success_source or SUCCESS_ANALYTIC)
        poses = read_poses(path, gripper=gripper)
        closed = close_jaws(obj, gripper, poses.poses, pad="point", check_collision=False)
        keep = np.asarray(closed.contact, dtype=bool)
        labels = (np.ones(len(poses), dtype=bool) if poses.labels is None
                  else np.asarray(poses.labels, dtype=bool))
        return cls(poses.poses[keep], closed.first_touch[keep], closed.widths[keep],
                   labels[keep], np.full(int(keep.sum()), np.nan),
                   f"file:{poses.label_name}" if poses.label_name else "none: all kept as "
                   "successes")


@dataclasses.dataclass(frozen=True, eq=False)
class SceneGrasps:
    """The grasps kept in a scene, in the world frame, grouped by object.

    Attributes
    ----------
    poses : (m, 4, 4) float64
        World-from-gripper-BASE transforms.
    contacts : (m, 2, 3) float64, metres, world frame
    widths : (m,) float64, metres
    success : (m,) bool
    epsilon : (m,) float64
    object_index : (m,) int64
        Which scene object (0 to n - 1, placement order) each grasp is on; sorted.
    source_index : (m,) int64
        Row of the grasp in its object's :class:`ObjectGrasps`.
    removed : dict of str to (n,) int64
        Per reason of :data:`REASONS`, grasps removed on each scene object.
    """

    poses: np.ndarray
    contacts: np.ndarray
    widths: np.ndarray
    success: np.ndarray
    epsilon: np.ndarray
    object_index: np.ndarray
    source_index: np.ndarray
    removed: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(self.poses)

    @property
    def ends(self) -> np.ndarray:
        """(n,) int64: the end of each object's run of grasps (Contact-GraspNet's
        ``obj_grasp_idcs``: object i's grasps are rows ``ends[i-1]:ends[i]``)."""
        n = len(next(iter(self.removed.values())))
        return np.searchsorted(self.object_index, np.arange(n), side="right").astype(np.int64)


def filter_scene_grasps(scene: Scene, objects: Sequence[SceneObject],
                        grasps: Sequence[ObjectGrasps], gripper: ParallelJawGripper, *,
                        max_approach_angle: float | None = None,
                        support_collision: ObjectCollision | None = None) -> SceneGrasps:
    """Keep the grasps whose open gripper is free in the scene (module docstring).

    Parameters
    ----------
    scene : Scene
    objects : sequence of SceneObject
        The list the scene was arranged from (``scene.objects`` indexes it).
    grasps : sequence of ObjectGrasps
        One per entry of ``objects``, in its frame.
    gripper : ParallelJawGripper
    max_approach_angle : float or None, degrees
        Keep only grasps approaching within this angle of straight down, in [0, 180].
    support_collision : ObjectCollision, optional
        The support's fcl geometry, to reuse over scenes (built from ``scene.support``
        when omitted).

    Returns
    -------
    SceneGrasps
    """
    if len(grasps) != len(objects):
        raise ValueError(f"grasps must hold one entry per object ({len(objects)}), "
                         f"got {len(grasps)}")
    limit = None
    if max_approach_angle is not None:
        limit = float(max_approach_angle)
        if not 0.0 <= limit <= 180.0:
            raise ValueError("max_approach_angle must be in [0, 180] degrees, got "
                             f"{max_approach_angle!r}")
    n = len(scene)
    removed = {reason: np.zeros(n, dtype=np.int64) for reason in REASONS}
    table = scene.support.collision() if support_collision is None else support_collision
    body = gripper.body()
    rows: list[tuple[int, np.ndarray, np.ndarray]] = []  # (scene object, kept rows, poses)
    for i, (index, tf) in enumerate(zip(scene.objects, scene.transforms, strict=True)):
        g = grasps[index]
        world = tf @ g.poses
        keep = np.ones(len(g), dtype=bool)
        if limit is not None:
            cos = np.clip(-world[:, 2, 2], -1.0, 1.0)
            ok = np.degrees(np.arccos(cos)) <= limit + 1e-9
            removed["approach"][i] = int((~ok).sum())
            keep &= ok
        todo = np.flatnonzero(keep)
        hit = table.in_collision(body, world[todo]) if len(todo) else np.zeros(0, bool)
        removed["support"][i] = int(hit.sum())
        keep[todo[hit]] = False
        for j, (other, tf_other) in enumerate(zip(scene.objects, scene.transforms,
                                                  strict=True)):
            todo = np.flatnonzero(keep)
            if j == i or len(todo) == 0:
                continue
            relative = np.linalg.inv(tf_other) @ world[todo]
            hit = objects[other].collision.in_collision(body, relative)
            removed["objects"][i] += int(hit.sum())
            keep[todo[hit]] = False
        rows.append((i, np.flatnonzero(keep), world))
    poses, contacts, widths, success, epsilon, obj_i, src = [], [], [], [], [], [], []
    for i, kept, world in rows:
        g = grasps[scene.objects[i]]
        tf = scene.transforms[i]
        poses.append(world[kept])
        contacts.append(g.contacts[kept] @ tf[:3, :3].T + tf[:3, 3])
        widths.append(g.widths[kept])
        success.append(g.success[kept])
        epsilon.append(g.epsilon[kept])
        obj_i.append(np.full(len(kept), i, dtype=np.int64))
        src.append(kept.astype(np.int64))

    def cat(parts: list[np.ndarray], shape: tuple[int, ...], dtype: Any) -> np.ndarray:
        return (np.concatenate(parts).astype(dtype) if parts
                else np.zeros((0, *shape), dtype=dtype))

    return SceneGrasps(poses=cat(poses, (4, 4), np.float64),
                       contacts=cat(contacts, (2, 3), np.float64),
                       widths=cat(widths, (), np.float64), success=cat(success, (), bool),
                       epsilon=cat(epsilon, (), np.float64),
                       object_index=cat(obj_i, (), np.int64),
                       source_index=cat(src, (), np.int64), removed=removed)
