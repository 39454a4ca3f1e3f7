"""Grasp candidates on a mesh: surface contacts and antipodal parallel-jaw grasps.

Two samplers (contact sets are in :mod:`meshgrasp.sampling.contact_sets`), each a pure function of
a :class:`~meshgrasp.mesh.objects.GraspObject`, its parameters and a random generator (same
seed, same output):

- :func:`sample_contacts`: area-weighted surface points with inward unit normals.
- :func:`sample_antipodal_grasps`: parallel-jaw grasps. A surface point is sampled, rays
  are cast inside its friction cone (into the object) to find the opposite contact where
  the ray leaves the object, pairs that fit the gripper opening and whose axis lies inside
  both friction cones are kept, the gripper is placed at several approach angles about
  the axis, poses where the fully open gripper collides with the object are dropped, and
  the rest are scored with two soft-finger contacts (force closure and epsilon, batched).

Statics (wrench matrices, closure, epsilon) come from :mod:`meshgrasp.statics.wrench`,
:mod:`meshgrasp.statics.closure` and :mod:`meshgrasp.statics.quality`; collision from the object's
:class:`~meshgrasp.mesh.collision.ObjectCollision`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import math
import time
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np

from meshgrasp._checks import check_instance, check_int, check_positive, check_rng
from meshgrasp.evaluate.scoring import PATCH_RADIUS_FRACTION, default_torsion, score_contacts
from meshgrasp.grasps import Grasps
from meshgrasp.limits import (
    MAX_APPROACH_ANGLES,
    MAX_BATCH_SIZE,
    MAX_GRASPS,
    MAX_NUM_EDGES,
    MAX_POINTS,
    MAX_RAYS_PER_SAMPLE,
    MAX_ROUND_POSES,
    MAX_ROUND_RAYS,
    MAX_SAMPLES,
    check_at_most,
)
from meshgrasp.mesh.surface import (
    cast_exit_rays,
    cone_directions,
    perpendicular,
    ray_engine_name,
    sample_surface,
)
from meshgrasp.sampling.negatives import check_fraction, sample_negative_grasps

if TYPE_CHECKING:  # pragma: no cover

    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.collision import GripperBody, ObjectCollision
    from meshgrasp.mesh.objects import GraspObject

__all__ = ["PATCH_RADIUS_FRACTION", "SamplingStats", "check_antipodal_sizes",
           "check_antipodal_options",
           "default_torsion", "sample_contacts", "sample_antipodal_grasps"]

logger = logging.getLogger(__name__)

#: Ray origins start this far inside the surface (relative to the characteristic length) so
#: that float32 ray engines (embree) never report the starting face itself.
_RAY_OFFSET = 1e-5

@dataclasses.dataclass(frozen=True)
class SamplingStats:
    """Counts and per-stage seconds of one :func:`sample_antipodal_grasps` call.

    Attributes
    ----------
    surface_samples : int
        Surface points drawn (first contacts).
    rays_cast : int
        Rays cast into the object (``rays_per_sample`` per surface point).
    antipodal_pairs : int
        Contact pairs whose width fits the opening and whose axis lies in both cones.
    candidates : int
        Gripper poses made (``approach_angles`` per antipodal pair): "candidates tried".
    collision_free : int
        Checked poses where the fully open gripper does not touch the object.
    scored_pairs : int
        Contact pairs scored (wrench matrix, closure, epsilon): each pair is scored once
        for all its collision-free approach angles.
    force_closure : int
        Returned grasps in force closure.
    returned : int
        Grasps returned (at most ``count``).
    rounds : int
        Sampling rounds (batches of surface points).
    seconds : dict of str to float
        Wall time per stage: ``sample`` (surface points and ray directions), ``rays``,
        ``pairs`` (filters and poses), ``collision``, ``scoring``, ``total``.
    ray_engine : str
        The ray engine used (:func:`meshgrasp.mesh.surface.ray_engine_name`): ``ray_pyembree``
        (embreex through trimesh), ``pyemblite`` or ``ray_triangle`` (trimesh's numpy
        engine).
    negatives : int
        Returned grasps drawn by the negatives' source (``negatives=``; 0 without it).
    collision_checked : int
        Poses checked for collision. Poses are checked in order, a block at a time, only
        until a round has the free poses it still needs, stopping at the last of them
        (:func:`_collision_free`): the grasps kept are the first free poses in order
        either way, so the unchecked rest changes nothing but this count and
        ``collision_free``.
    """

    surface_samples: int
    rays_cast: int
    antipodal_pairs: int
    candidates: int
    collision_free: int
    scored_pairs: int
    force_closure: int
    returned: int
    rounds: int
    seconds: dict[str, float]
    ray_engine: str
    negatives: int = 0
    collision_checked: int = 0

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able copy."""
        return dataclasses.asdict(self)


def _poses(p1: np.ndarray, p2: np.ndarray, angles: np.ndarray,
           tcp_offset: float) -> np.ndarray:
    """Object-from-gripper-base poses: x from p1 to p2, z at each approach angle, the grasp
    centre (``tcp_offset`` along +z from the base origin) midway between p1 and p2.

    ``p1, p2 (n, 3)``, ``angles (n, a)``, ``tcp_offset`` metres -> ``(n, a, 4, 4)``.
    """
    x = p2 - p1
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    u, w = perpendicular(x)
    c, s = np.cos(angles)[..., None], np.sin(angles)[..., None]
    z = c * u[:, None, :] + s * w[:, None, :]
    xb = np.broadcast_to(x[:, None, :], z.shape)
    y = np.cross(z, xb)
    poses = np.zeros(angles.shape + (4, 4))
    poses[..., :3, 0] = xb
    poses[..., :3, 1] = y
    poses[..., :3, 2] = z
    poses[..., :3, 3] = ((p1 + p2) / 2)[:, None, :] - tcp_offset * z
    poses[..., 3, 3] = 1.0
    return poses


class _StageTimer:
    """Wall seconds per named stage, summed over the rounds (``SamplingStats.seconds``)."""

    def __init__(self, stages: tuple[str, ...]) -> None:
        self.seconds = dict.fromkeys(stages, 0.0)
        self._start = time.perf_counter()

    @contextlib.contextmanager
    def __call__(self, stage: str) -> Iterator[None]:
        t = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[stage] = self.seconds.get(stage, 0.0) + time.perf_counter() - t

    def total(self) -> float:
        """Seconds since the timer was made."""
        return time.perf_counter() - self._start


@dataclasses.dataclass(frozen=True)
class _Pairs:
    """Antipodal contact pairs of one round, one per surface point that has one."""

    p1: np.ndarray  # (m, 3) metres: first contacts (the surface samples)
    p2: np.ndarray  # (m, 3) metres: second contacts (the ray exits)
    n1: np.ndarray  # (m, 3) inward unit normals at p1
    n2: np.ndarray  # (m, 3) inward unit normals at p2
    width: np.ndarray  # (m,) metres
    roll: np.ndarray  # (m,) radians: the first approach angle about the closing axis


def _antipodal_pairs(p1: np.ndarray, n1: np.ndarray, roll: np.ndarray,
                     hits: tuple[np.ndarray, np.ndarray, np.ndarray],
                     gripper: ParallelJawGripper, mu: float, rays_per_sample: int) -> _Pairs:
    """The pairs whose width fits the opening and whose axis lies in both friction cones:
    per surface point ``p1 (b, 3)``, the valid ray (of ``hits``, ``rays_per_sample`` per
    point) deepest inside the second cone."""
    ok, p2, n2 = hits
    b = len(p1)
    cos_cone = 1.0 / math.sqrt(1.0 + mu * mu)
    p1r = np.repeat(p1, rays_per_sample, axis=0)
    n1r = np.repeat(n1, rays_per_sample, axis=0)
    axis = p2 - p1r
    width = np.linalg.norm(axis, axis=1)
    axis /= np.where(width > 0, width, 1.0)[:, None]
    in1 = np.einsum("ij,ij->i", axis, n1r)
    in2 = -np.einsum("ij,ij->i", axis, n2)
    valid = (ok & (width >= gripper.min_width) & (width <= gripper.max_width)
             & (width > 0) & (in1 >= cos_cone) & (in2 >= cos_cone))
    score = np.where(valid, in2, -np.inf).reshape(b, rays_per_sample)
    best = np.argmax(score, axis=1)
    has = np.isfinite(score[np.arange(b), best])
    pick = np.flatnonzero(has) * rays_per_sample + best[has]
    return _Pairs(p1r[pick], p2[pick], n1r[pick], n2[pick], width[pick], roll[has])


def _approach_poses(pairs: _Pairs, approach_angles: int, tcp_offset: float) -> np.ndarray:
    """``(m * approach_angles, 4, 4)`` poses: each pair's approaches, evenly spaced about its
    closing axis from its ``roll``."""
    angles = (pairs.roll[:, None]
              + (2.0 * math.pi / approach_angles) * np.arange(approach_angles)[None, :])
    return _poses(pairs.p1, pairs.p2, angles, tcp_offset).reshape(-1, 4, 4)


#: Check every candidate's collision in one call, as before lazy checking (the "before"
#: path of ``benchmarks/throughput.py``; same grasps, more fcl calls). Not an option.
_CHECK_ALL = False

#: Fewest poses checked per collision block (per-call overhead: the AABB tests and the
#: ray-parity test of ``solid="contains"`` run once per block).
_MIN_BLOCK = 64


def _collision_free(collision: ObjectCollision, body: GripperBody, poses: np.ndarray,
                    need: int, make: Callable[[int, int], None] | None = None
                    ) -> tuple[np.ndarray, int]:
    """Which of ``poses (n, 4, 4)`` are collision-free, checked in order until ``need``
    free poses are known.

    The sampler keeps the first ``need`` free poses in order (:func:`_scored_grasps`), so
    the poses after them need no check: blocks are checked in order, each sized from the
    free fraction seen so far, and the check stops at the ``need``-th free pose
    (:meth:`~meshgrasp.mesh.collision.ObjectCollision.collision_prefix`) or when every pose
    is checked. Poses left unchecked are returned as not free; the kept grasps are the
    same as with every pose checked (``_CHECK_ALL``; tested).

    ``make(start, stop)``, when given, fills ``poses[start:stop]`` before they are
    checked (the sampler makes only the poses it checks, :func:`_approach_poses`).

    Returns
    -------
    free : (n,) bool
        True for checked, collision-free poses.
    checked : int
        Poses checked (a prefix of ``poses``).
    """
    n = len(poses)
    if _CHECK_ALL or n == 0:
        if make is not None:
            make(0, n)
        return ~np.asarray(collision.in_collision(body, poses), dtype=bool), n
    free = np.zeros(n, dtype=bool)
    checked = found = 0
    while checked < n and found < need:
        # free fraction so far, with one free and one colliding pose assumed (a prior)
        rate = (found + 1) / (checked + 2)
        block = max(_MIN_BLOCK, math.ceil(1.25 * (need - found) / rate))
        end = min(n, checked + block)
        if make is not None:
            make(checked, end)
        hit = np.asarray(collision.collision_prefix(body, poses[checked:end], need - found),
                         dtype=bool)
        stop = checked + len(hit)
        free[checked:stop] = ~hit
        found += len(hit) - int(np.count_nonzero(hit))
        checked = stop
    return free, checked


def _pose_maker(pairs: _Pairs, approach_angles: int, tcp_offset: float,
                poses: np.ndarray) -> Callable[[int, int], None]:
    """``make(start, stop)``: fills ``poses[start:stop]`` (of ``(m * approach_angles, 4,
    4)``) with :func:`_approach_poses` of the pairs they belong to, the same values as
    making every pose at once (each pose is computed from its own pair only; tested)."""
    def make(start: int, stop: int) -> None:
        if stop <= start:
            return
        first, last = start // approach_angles, -(-stop // approach_angles)
        part = _Pairs(*(getattr(pairs, f.name)[first:last]
                        for f in dataclasses.fields(_Pairs)))
        made = _approach_poses(part, approach_angles, tcp_offset)
        offset = first * approach_angles
        poses[start:stop] = made[start - offset:stop - offset]

    return make


def _scored_grasps(obj: GraspObject, pairs: _Pairs, poses: np.ndarray, free: np.ndarray,
                   need: int, *, approach_angles: int, friction: float, num_edges: int,
                   torsion: float, tcp_offset: float) -> tuple[Grasps, int]:
    """The first ``need`` collision-free poses as scored grasps, and the number of pairs
    scored. The score depends on the contacts only, not the approach: each pair is scored
    once for all its free approaches."""
    m = len(pairs.width)
    free_pair = free.reshape(m, approach_angles)
    pose_pair = np.repeat(np.arange(m), approach_angles)[free]
    scored = np.flatnonzero(free_pair.any(axis=1))
    keep_pose = np.flatnonzero(free)
    if len(keep_pose) > need:
        keep_pose = keep_pose[:need]
        pose_pair = pose_pair[:need]
        scored = np.unique(pose_pair)
    contacts = np.stack([pairs.p1[scored], pairs.p2[scored]], axis=1)
    normals = np.stack([pairs.n1[scored], pairs.n2[scored]], axis=1)
    closure, eps = score_contacts(obj, contacts, normals, friction=friction, num_edges=num_edges,
                          torsion=torsion)
    slot = np.searchsorted(scored, pose_pair)
    grasps = Grasps(poses=poses[keep_pose], widths=pairs.width[pose_pair],
                    contacts=contacts[slot], normals=normals[slot],
                    force_closure=closure[slot], epsilon=eps[slot],
                    tcp_offsets=np.full(len(keep_pose), tcp_offset))
    return grasps, len(scored)


def check_antipodal_sizes(count: int, *, num_edges: int, approach_angles: int,
                          rays_per_sample: int, max_samples: int | None,
                          batch_size: int | None) -> tuple[int, int, int, int, int, int]:
    """The sizes of :func:`sample_antipodal_grasps`, checked against their lower bounds and
    :mod:`meshgrasp.limits` (``ValueError`` naming the parameter), with the defaults of
    ``max_samples`` and ``batch_size`` filled in: ``(count, num_edges, approach_angles,
    rays_per_sample, max_samples, batch_size)``. :class:`meshgrasp.dataset.GenerateOptions`
    checks a run's sampler options with it before the run starts."""
    count = check_int("count", count, minimum=1, maximum=MAX_GRASPS)
    num_edges = check_int("num_edges", num_edges, minimum=3, maximum=MAX_NUM_EDGES)
    approach_angles = check_int("approach_angles", approach_angles, minimum=1,
                                maximum=MAX_APPROACH_ANGLES)
    rays_per_sample = check_int("rays_per_sample", rays_per_sample, minimum=1,
                                maximum=MAX_RAYS_PER_SAMPLE)
    max_samples = (max(2000, 200 * count) if max_samples is None
                   else check_int("max_samples", max_samples, minimum=1, maximum=MAX_SAMPLES))
    batch_size = (int(np.clip(4 * count, 256, 4096)) if batch_size is None
                  else check_int("batch_size", batch_size, minimum=1, maximum=MAX_BATCH_SIZE))
    # What one round holds: its poses and its rays.
    check_at_most("batch_size * approach_angles", batch_size * approach_angles,
                  MAX_ROUND_POSES, what="gripper poses per sampling round; fewer "
                  "approach_angles or a smaller batch_size")
    check_at_most("batch_size * rays_per_sample", batch_size * rays_per_sample,
                  MAX_ROUND_RAYS, what="rays per sampling round; fewer rays_per_sample or "
                  "a smaller batch_size")
    return count, num_edges, approach_angles, rays_per_sample, max_samples, batch_size


def check_antipodal_options(count: int, *, friction: float = 0.5,
                            torsion: float | None = None, num_edges: int = 8,
                            approach_angles: int = 8, rays_per_sample: int = 4,
                            max_samples: int | None = None, batch_size: int | None = None,
                            negatives: float = 0.0) -> tuple[Any, ...]:
    """Every option of :func:`sample_antipodal_grasps` but the object, gripper and seed,
    checked as it checks them (it calls this first), so that a caller can refuse bad
    options before it loads the object: ``ValueError`` naming the parameter.

    Returns
    -------
    tuple
        ``(count, num_edges, approach_angles, rays_per_sample, max_samples, batch_size,
        friction, torsion, negatives)``: the sizes as :func:`check_antipodal_sizes`
        returns them, ``friction`` and ``negatives`` as floats, ``torsion`` a float or
        None (the gripper's default).

    Examples
    --------
    >>> from meshgrasp.sampling.antipodal import check_antipodal_options
    >>> check_antipodal_options(10, friction=0.5)[6:]
    (0.5, None, 0.0)
    >>> check_antipodal_options(10, friction=float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: friction must be finite and > 0, got nan
    """
    sizes = check_antipodal_sizes(count, num_edges=num_edges,
                                  approach_angles=approach_angles,
                                  rays_per_sample=rays_per_sample, max_samples=max_samples,
                                  batch_size=batch_size)
    mu = check_positive("friction", friction)
    fraction = check_fraction("negatives", negatives)
    gamma = (None if torsion is None
             else check_positive("torsion", torsion, unit="metres", allow_zero=True))
    return (*sizes, mu, gamma, fraction)


# ---------------------------------------------------------------------------- public
def sample_contacts(obj: GraspObject, count: int, *,
                    rng: np.random.Generator | int | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Area-weighted random points on the object's surface with inward unit normals.

    Parameters
    ----------
    obj : GraspObject
        The object (its ``mesh`` is sampled).
    count : int
        Number of points, >= 0 and <= :data:`meshgrasp.limits.MAX_POINTS` (10 million).
    rng : numpy.random.Generator or int or None
        Random generator or seed.

    Returns
    -------
    points : (count, 3) float64, metres
        Points on the mesh faces (uniform in area).
    normals : (count, 3) float64
        Unit normals pointing INTO the object. These are the **face** normals of the
        triangles the points lie on (not interpolated vertex normals): they are the exact
        normals of the surface being grasped, flat within each face, and agree with the
        normals of the ray hits used by the antipodal sampler.

    Examples
    --------
    >>> import numpy as np
    >>> import trimesh
    >>> from meshgrasp import load_object, sample_contacts
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> points, normals = sample_contacts(box, 5, rng=0)
    >>> points.shape, bool(np.allclose(np.linalg.norm(normals, axis=1), 1.0))
    ((5, 3), True)
    """
    from meshgrasp.mesh.objects import GraspObject
    check_instance("obj", obj, GraspObject, "meshgrasp.load_object")
    count = check_int("count", count, minimum=0, maximum=MAX_POINTS)
    gen = check_rng("rng", rng)
    points, normals, _ = sample_surface(obj.mesh, count, gen)
    return points, normals


@overload
def sample_antipodal_grasps(obj: GraspObject, gripper: ParallelJawGripper, count: int, *,
                            friction: float = ..., torsion: float | None = ...,
                            num_edges: int = ..., approach_angles: int = ...,
                            rays_per_sample: int = ..., max_samples: int | None = ...,
                            batch_size: int | None = ..., negatives: float = ...,
                            rng: np.random.Generator | int | None = ...,
                            return_stats: Literal[False] = ...) -> Grasps: ...


@overload
def sample_antipodal_grasps(obj: GraspObject, gripper: ParallelJawGripper, count: int, *,
                            friction: float = ..., torsion: float | None = ...,
                            num_edges: int = ..., approach_angles: int = ...,
                            rays_per_sample: int = ..., max_samples: int | None = ...,
                            batch_size: int | None = ..., negatives: float = ...,
                            rng: np.random.Generator | int | None = ...,
                            return_stats: Literal[True]) -> tuple[Grasps, SamplingStats]: ...


def sample_antipodal_grasps(obj: GraspObject, gripper: ParallelJawGripper, count: int, *,
                            friction: float = 0.5, torsion: float | None = None,
                            num_edges: int = 8, approach_angles: int = 8,
                            rays_per_sample: int = 4, max_samples: int | None = None,
                            batch_size: int | None = None, negatives: float = 0.0,
                            rng: np.random.Generator | int | None = None,
                            return_stats: bool = False
                            ) -> Grasps | tuple[Grasps, SamplingStats]:
    """Sample collision-free parallel-jaw grasps and score them with two soft fingers.

    Parameters
    ----------
    obj : GraspObject
        The object (mesh, centre of mass, characteristic length, collision geometry).
    gripper : ParallelJawGripper
        The gripper; poses follow its convention (object-from-base; ``x`` closes from
        contact 0 to contact 1, ``z`` approaches, the grasp centre ``tcp_offset`` along
        ``+z`` from the base origin lies midway between the contacts).
    count : int
        Number of **collision-free, scored grasps wanted** (>= 1, at most
        :data:`meshgrasp.limits.MAX_GRASPS`, 100,000: sample again with another seed for
        more). Sampling proceeds in
        rounds of surface points until ``count`` grasps are found or ``max_samples``
        surface points were drawn; fewer may be returned (see the stats). Grasps are
        returned in sampling order, not sorted (use ``Grasps.sorted_best_first``).
    friction : float
        Coulomb friction coefficient mu, > 0; the cone half-angle is ``atan(mu)``.
    torsion : float or None, metres
        Soft-finger torsional coefficient gamma (``|tau_n| <= gamma * f_n``), >= 0; 0 makes
        the jaws point contacts with friction, and no two of those are force closure (they
        cannot resist a turn about the line through them; chapter 3). None uses
        :func:`default_torsion` (``(2/3) * mu * finger_width / 4``, 1.75 mm for the
        default gripper at mu = 0.5).
    num_edges : int
        Edges of each linearized friction cone (>= 3, <= 256).
    approach_angles : int
        Gripper orientations about each contact axis (>= 1, <= 360), equally spaced,
        starting at a random angle per pair.
    rays_per_sample : int
        Rays cast inside the friction cone of each surface point (>= 1, <= 256); the valid ray
        whose exit lies deepest inside the second cone is kept (one pair per point).
    max_samples : int, optional
        Most surface points to draw (<= 100 million); default ``max(2000, 200 * count)``.
    batch_size : int, optional
        Surface points per round (<= 65,536); default ``clip(4 * count, 256, 4096)``.
        Results depend on it (it fixes the order of random draws); keep it for
        reproducibility. One round holds at most :data:`meshgrasp.limits.MAX_ROUND_POSES`
        poses (``batch_size * approach_angles``) and
        :data:`meshgrasp.limits.MAX_ROUND_RAYS` rays (``batch_size * rays_per_sample``):
        the bounds of :mod:`meshgrasp.limits` keep a call's memory bounded.
    negatives : float
        Fraction of the returned grasps, in ``[0, 1]``, that are at least negatives:
        ``ceil(negatives * count)`` of the ``count`` grasps are collision-free poses that
        fail, drawn ACRONYM-style (approach along the surface normal at a random roll and
        standoff, the jaws closed on the mesh; :mod:`meshgrasp.sampling.negatives`) after the
        antipodal grasps, and labelled like them (``force_closure`` False, ``epsilon``
        0). Default 0: only antipodal grasps, exactly as without the option.
    rng : numpy.random.Generator or int or None
        Random generator or seed: the same seed gives the same grasps.
    return_stats : bool
        Also return a :class:`SamplingStats`.

    Returns
    -------
    grasps : Grasps
        ``contacts[:, 0]`` at ``(-w/2, 0, tcp_offset)`` and ``contacts[:, 1]`` at
        ``(+w/2, 0, tcp_offset)`` in the gripper's base frame; ``widths`` the distance
        between them; inward ``normals``; ``tcp_offsets`` the gripper's offset. Negatives
        (``negatives > 0``) come last; their contacts are each finger's first touch and
        their width the opening at contact.
    stats : SamplingStats
        Only with ``return_stats=True``.

    Examples
    --------
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, load_object, sample_antipodal_grasps
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> grasps = sample_antipodal_grasps(box, ParallelJawGripper(), 10, rng=0)
    >>> len(grasps), bool(grasps.force_closure.all()), bool((grasps.widths <= 0.08).all())
    (10, True, True)
    >>> grasps.poses.shape
    (10, 4, 4)
    """
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import GraspObject
    check_instance("obj", obj, GraspObject, "meshgrasp.load_object")
    check_instance("gripper", gripper, ParallelJawGripper)
    (count, num_edges, approach_angles, rays_per_sample, max_samples, batch_size, mu,
     torsion, negatives) = check_antipodal_options(
        count, friction=friction, torsion=torsion, num_edges=num_edges,
        approach_angles=approach_angles, rays_per_sample=rays_per_sample,
        max_samples=max_samples, batch_size=batch_size, negatives=negatives)

    num_negatives = math.ceil(negatives * count)
    gamma = default_torsion(gripper, mu) if torsion is None else torsion
    gen = check_rng("rng", rng)

    mesh = obj.mesh
    engine = ray_engine_name(mesh)
    logger.info("antipodal sampling on %s: ray engine %s", obj.name, engine)
    offset = _RAY_OFFSET * float(obj.characteristic_length)
    body = gripper.body()
    timer = _StageTimer(("sample", "rays", "pairs", "collision", "scoring"))
    n_samples = n_pairs = n_candidates = n_free = n_checked = n_closure = n_scored = 0
    rounds = 0
    kept: list[Grasps] = []
    found = 0
    antipodal = count - num_negatives  # the rest come from the negatives' source below
    while found < antipodal and n_samples < max_samples:
        rounds += 1
        b = min(batch_size, max_samples - n_samples)
        n_samples += b
        with timer("sample"):
            p1, n1, _ = sample_surface(mesh, b, gen)
            dirs = cone_directions(n1, math.atan(mu), rays_per_sample, gen)
            roll = gen.random(b) * (2.0 * math.pi)
        with timer("rays"):
            origins = np.repeat(p1 + offset * n1, rays_per_sample, axis=0)
            hits = cast_exit_rays(mesh, origins, dirs.reshape(-1, 3), 2.0 * offset)
        with timer("pairs"):
            pairs = _antipodal_pairs(p1, n1, roll, hits, gripper, mu, rays_per_sample)
            # made as they are checked (_collision_free): most are never needed
            poses = np.empty((len(pairs.width) * approach_angles, 4, 4))
            make = _pose_maker(pairs, approach_angles, gripper.tcp_offset, poses)
        n_pairs += len(pairs.width)
        n_candidates += len(poses)
        with timer("collision"):
            free, checked = _collision_free(obj.collision, body, poses, antipodal - found,
                                            make)
        n_free += int(free.sum())
        n_checked += checked
        with timer("scoring"):
            grasps, scored = _scored_grasps(obj, pairs, poses, free, antipodal - found,
                                            approach_angles=approach_angles, friction=mu,
                                            num_edges=num_edges, torsion=gamma,
                                            tcp_offset=gripper.tcp_offset)
        n_scored += scored
        n_closure += int(grasps.force_closure.sum())
        kept.append(grasps)
        found += len(grasps)
    seconds = timer.seconds
    if num_negatives:

        with timer("negatives"):
            negative = sample_negative_grasps(obj, gripper, num_negatives, friction=mu,
                                              torsion=gamma, num_edges=num_edges, rng=gen)
        kept.append(negative)
    seconds["total"] = timer.total()
    result = Grasps.concatenate(kept) if kept else Grasps.empty()
    if len(result) < count:
        logger.warning("found %d of %d grasps after %d surface samples (max_samples)",
                       len(result), count, n_samples)
    if not return_stats:
        return result
    stats = SamplingStats(surface_samples=n_samples, rays_cast=n_samples * rays_per_sample,
                          antipodal_pairs=n_pairs, candidates=n_candidates,
                          collision_free=n_free, scored_pairs=n_scored,
                          force_closure=n_closure,
                          returned=len(result), rounds=rounds, seconds=seconds,
                          ray_engine=engine,
                          negatives=len(negative) if num_negatives else 0,
                          collision_checked=n_checked)
    return result, stats
