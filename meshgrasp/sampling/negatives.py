"""Negative grasps: collision-free gripper poses that fail, from a broader candidate source.

The antipodal sampler proposes only contact pairs inside each other's friction cones, so
almost all of its grasps are force closure (1-2 % are not). Networks trained to tell good
grasps from bad (GraspGen's discriminator, ACRONYM-style classifiers) need failures that
look like real attempts. :func:`sample_negative_grasps` draws them the way ACRONYM draws
its candidates:

1. a surface point ``p`` (area-weighted) with inward normal ``n``;
2. the gripper approaching along the normal (its ``+z`` is ``n``), at a uniformly random
   roll about it, and a random standoff: the fingertips at ``p + s n`` with ``s`` uniform
   in ``[0, L]`` (``L`` the pad length, fingertip to finger base), so the surface enters
   between the fingers by anything from nothing to the whole finger;
3. the jaws closed on the mesh from that pose (:func:`meshgrasp.gripper.jaws.close_jaws`, whole
   pads) and the patches scored (:func:`meshgrasp.evaluate.poses.evaluate_poses`).

A candidate is kept as a negative when its open gripper is collision-free, both fingers
touch, and it is **not** force closure at the sampler's friction and torsion under each
of four contact models: the settled patches (the default ``patch_tolerance``,
:data:`meshgrasp.gripper.jaws.PATCH_TOLERANCE`, 4 mm), the same patches with the pad's normal at
the settled points (``settled_normals="pad"``: the object turned flush on both pads, the
optimistic bound), the strict first-touch patches (:data:`meshgrasp.gripper.jaws.PAD_COMPLIANCE`,
0.5 mm) and two soft fingers at its first-touch points (the sampler's contact model):
whichever a reader re-scores it with, it fails. The settled models are the ones that
matter for training: a candidate that fails only at first touch often holds once the
pads settle (in MuJoCo 64 % of the negatives filtered at first touch only held, 25 % of
those filtered as here, ``benchmarks/physics_results.md``), and its "fail" label would be
wrong. Negatives are
labelled like the sampler's own failures: ``force_closure`` False, ``epsilon`` 0, their
first-touch points and normals as ``contacts`` and ``normals``, and the width at contact.
"""

from __future__ import annotations

import logging
import math
from typing import TYPE_CHECKING

import numpy as np

from meshgrasp._checks import check_int, check_positive
from meshgrasp.evaluate.poses import evaluate_poses
from meshgrasp.evaluate.scoring import score_contacts
from meshgrasp.grasps import Grasps
from meshgrasp.gripper.jaws import PAD_COMPLIANCE, pad_grid, tcp_offset
from meshgrasp.limits import MAX_GRASPS, MAX_NUM_EDGES, MAX_SAMPLES
from meshgrasp.mesh.surface import perpendicular, sample_surface

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import GraspObject

__all__ = ["check_fraction", "normal_approach_poses", "sample_negative_grasps"]

logger = logging.getLogger(__name__)


def check_fraction(name: str, value: object) -> float:
    """``value`` as a float in ``[0, 1]``, else ``ValueError`` naming ``name``.

    Examples
    --------
    >>> from meshgrasp.sampling.negatives import check_fraction
    >>> check_fraction("negatives", 0.25)
    0.25
    >>> check_fraction("negatives", 2)
    Traceback (most recent call last):
    ...
    ValueError: negatives must be a fraction in [0, 1], got 2
    """
    v = check_positive(name, value, allow_zero=True)  # type: ignore[arg-type]
    if v > 1.0:
        raise ValueError(f"{name} must be a fraction in [0, 1], got {value!r}")
    return v


def normal_approach_poses(obj: GraspObject, gripper: ParallelJawGripper, count: int,
                          rng: np.random.Generator) -> np.ndarray:
    """ACRONYM-style candidate poses ``(count, 4, 4)`` (module docstring, steps 1-2).

    Poses are object-from-gripper in the frame of ``gripper.boxes()`` (the base frame),
    metres.

    Examples
    --------
    >>> import numpy as np
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, load_object
    >>> from meshgrasp.sampling.negatives import normal_approach_poses
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.06, 0.06)))
    >>> poses = normal_approach_poses(box, ParallelJawGripper(), 4, np.random.default_rng(0))
    >>> poses.shape, bool(np.allclose(np.linalg.det(poses[:, :3, :3]), 1.0))
    ((4, 4, 4), True)
    """
    grid = pad_grid(gripper)
    length = grid.tip - float(grid.uv[:, 1].min())
    p, n, _ = sample_surface(obj.mesh, count, rng)
    roll = rng.random(count) * (2.0 * math.pi)
    standoff = rng.random(count) * length
    u, w = perpendicular(n)
    x = np.cos(roll)[:, None] * u + np.sin(roll)[:, None] * w
    poses = np.zeros((count, 4, 4))
    poses[:, :3, 0] = x
    poses[:, :3, 1] = np.cross(n, x)
    poses[:, :3, 2] = n
    poses[:, :3, 3] = p + (standoff - grid.tip)[:, None] * n
    poses[:, 3, 3] = 1.0
    return poses


def sample_negative_grasps(obj: GraspObject, gripper: ParallelJawGripper, count: int, *,
                           friction: float, torsion: float, num_edges: int,
                           rng: np.random.Generator,
                           max_candidates: int | None = None) -> Grasps:
    """Up to ``count`` negative grasps (module docstring), in sampling order.

    Parameters
    ----------
    obj : GraspObject
    gripper : ParallelJawGripper
    count : int
        Negatives wanted (>= 0, <= :data:`meshgrasp.limits.MAX_GRASPS`).
    friction : float
        Coulomb coefficient they must fail at (> 0).
    torsion : float, metres
        Soft-finger torsion of the sampler (single-point patches and the two-contact
        check).
    num_edges : int
        Cone edges (3 to 256).
    rng : numpy.random.Generator
    max_candidates : int, optional
        Most candidate poses drawn (<= 100 million); default ``max(2000, 200 * count)``.
        Fewer negatives than ``count`` are returned (with a logged warning) when they run
        out.

    Returns
    -------
    Grasps
        ``force_closure`` False and ``epsilon`` 0 throughout.

    Examples
    --------
    >>> import numpy as np
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, load_object
    >>> from meshgrasp.sampling.negatives import sample_negative_grasps
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.06, 0.06)))
    >>> negatives = sample_negative_grasps(box, ParallelJawGripper(), 3, friction=0.5,
    ...                                    torsion=0.005, num_edges=8,
    ...                                    rng=np.random.default_rng(0))
    >>> len(negatives), bool(negatives.force_closure.any())
    (3, False)
    """
    count = check_int("count", count, minimum=0, maximum=MAX_GRASPS)
    num_edges = check_int("num_edges", num_edges, minimum=3, maximum=MAX_NUM_EDGES)
    if max_candidates is not None:
        max_candidates = check_int("max_candidates", max_candidates, minimum=1,
                                   maximum=MAX_SAMPLES)
    if count == 0:
        return Grasps.empty()
    budget = max(2000, 200 * count) if max_candidates is None else max_candidates
    batch = int(np.clip(4 * count, 64, 2048))
    kept: list[Grasps] = []
    found = drawn = 0
    while found < count and drawn < budget:
        b = min(batch, budget - drawn)
        drawn += b
        poses = normal_approach_poses(obj, gripper, b, rng)
        result = evaluate_poses(obj, gripper, poses, friction=friction, torsion=torsion,
                                num_edges=num_edges, epsilon=False)
        cand = np.flatnonzero(result.scored & ~result.force_closure)  # settled patches
        for other in ({"patch_tolerance": PAD_COMPLIANCE}, {"settled_normals": "pad"}):
            if len(cand):
                again = evaluate_poses(obj, gripper, poses[cand], friction=friction,
                                       torsion=torsion, num_edges=num_edges, epsilon=False,
                                       **other)
                cand = cand[again.scored & ~again.force_closure]
        if len(cand):
            closure_point, _ = score_contacts(obj, result.contacts[cand], result.normals[cand],
                                      friction=friction, num_edges=num_edges, torsion=torsion)
            cand = cand[~closure_point][:count - found]
        if len(cand) == 0:
            continue
        kept.append(Grasps(poses=poses[cand], widths=result.widths[cand],
                           contacts=result.contacts[cand], normals=result.normals[cand],
                           force_closure=np.zeros(len(cand), dtype=bool),
                           epsilon=np.zeros(len(cand)),
                           tcp_offsets=np.full(len(cand), tcp_offset(gripper))))
        found += len(cand)
    if found < count:
        logger.warning("found %d of %d negative grasps after %d candidate poses", found,
                       count, drawn)
    return Grasps.concatenate(kept) if kept else Grasps.empty()
