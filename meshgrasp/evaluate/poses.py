"""Evaluate gripper poses: close the jaws, score the contact patches, GraspNet's metric.

:func:`evaluate_poses` takes any parallel-jaw poses (from a network, a dataset, a planner)
and answers "does this pose grasp the object, and how well?":

1. :func:`meshgrasp.gripper.jaws.close_jaws` checks the open gripper for collision and closes each
   finger's pad on the mesh, giving a contact patch per finger.
2. Each patch becomes wrench columns (:func:`patch_wrenches`), and the grasp is scored:
   force closure and epsilon at ``friction``, and the smallest coefficient of a grid
   (GraspNet-1Billion's 0.2, 0.4, ..., 1.2) at which it is force closure.

How a patch becomes wrench columns
----------------------------------
A patch is summarised by its extreme points (up to four per pad, see
:mod:`meshgrasp.gripper.jaws`), each with the contact normal the pad gives there.

* A patch with two or more distinct extreme points (a line or an area) becomes **point
  contacts with friction at those points** (hard fingers, ``num_edges`` cone edges each).
  Friction spread across the patch is what resists twisting and tilting: the corners of
  a flat patch generate the same wrench cone as frictional contact over the whole patch,
  so the patch's torsion follows its size with no extra parameter.
* A patch that is a single point (a pad touching a curved surface or a corner) becomes a
  **soft finger** at that point with torsional coefficient ``torsion`` (default
  :func:`meshgrasp.sampling.antipodal.default_torsion`, the sampler's: the pad's own small contact
  area, ``(2/3) * mu * a``), so a single-point patch is scored exactly as the antipodal
  sampler scores its contacts.

When the extreme points are exact (the outline argument)
--------------------------------------------------------
For a fixed cone edge ``d_j`` the wrench column ``[d_j ; (p - c) x d_j / rho]`` is affine
in the contact point ``p``, so a patch point that is a convex combination of the extremes
*and has their normal* (hence their cone edges) has columns that are the same convex
combinations of theirs. The extremes' columns then have the hull of every pad point's
columns: the same closure, epsilon and minimum friction as the whole patch, exactly, when

1. every point of the patch has **one shared normal**, that of its extremes, and
2. every patch point lies in the extremes' convex hull,

as on a flat face whose patch is a rectangle of the pad grid or a segment
(``tests/evaluate/test_patch_outline.py``: the conditions on 10,000 poses, epsilon equal
to the all-points hull to 1e-9 relative). Condition 1 fails on a curved patch (normals
differ across it: facet normals at border and settled points); condition 2 on a flat
patch whose outline has corners the four diagonal extremes miss (a face turned on the
pad, a face's corner inside the pad). There the extremes' hull is inside the patch's, so
closure stays conservative and epsilon is at most the whole patch's: an approximation,
measured in ``benchmarks/throughput.py`` (``benchmarks/throughput_results.md``).

Epsilon without every facet
---------------------------
A closure pose's 64 columns (two patches of four extreme points, eight cone edges each)
have a hull of about 4,000 facets, 25-37 ms of qhull. Epsilon is read instead from hulls
of growing subsets of the columns (:func:`meshgrasp.statics.closure_and_epsilon` with
``method="subsets"``, its module docstring): a subset's hull lies inside the whole
hull, so its inradius is at most the whole one's; when every column lies behind the
subset hull's lowest facet, that facet supports the whole hull too, so the two inradii
are equal. The number is the whole hull's epsilon, certified, not an estimate (about 24
of the 64 columns and 5 rounds of qhull per closure pose;
``benchmarks/throughput_results.md``). Flat and curved patches are treated
alike: the number is the epsilon of the extremes' columns either way, exactly the whole
patch's on a flat patch (the outline argument above), from below on a curved one.

Why not one soft contact per patch: a soft finger at the patch centre resists neither a
tilt about the pad's plane axes (which a flat patch resists by its normal pressure) nor a
torsion larger than its fixed gamma; two soft fingers on opposite pads are closure only
when the line between them lies inside both cones, which two first-touch points taken
independently rarely satisfy on a flat face. Point contacts over the patch give both
without a model of pressure.

Friction grid and monotonicity
------------------------------
Closure is monotone in ``mu``: the pyramid edges at ``mu1 < mu2`` are convex combinations
of the edges at ``mu2`` and the normal, and with the default torsion (proportional to
``mu``) the torsion bounds grow too. The smallest grid coefficient is therefore found by
bisection over the grid (three closure tests for six values), seeded by the verdict at
``friction``.
"""

from __future__ import annotations

import dataclasses
import functools
import io
import logging
import os
import pathlib
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import check_bool, check_instance, check_int, check_positive
from meshgrasp.evaluate.scoring import default_torsion
from meshgrasp.gripper.jaws import PAD_SPACING, PATCH_TOLERANCE, JawClosure, as_poses, close_jaws
from meshgrasp.statics.closure import is_force_closure
from meshgrasp.statics.quality import closure_and_epsilon
from meshgrasp.statics.wrench import wrench_matrix

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import GraspObject

__all__ = ["GRASPNET_FRICTIONS", "GRASPNET_TOP_K", "PoseEvaluation", "evaluate_poses",
           "check_pose_options",
           "patch_wrenches", "average_precision"]

logger = logging.getLogger(__name__)

#: GraspNet-1Billion's friction grid (Fang et al., CVPR 2020; graspnetAPI's
#: ``list_coe_of_friction``): a grasp's score is the smallest of these at which it is
#: force closure.
GRASPNET_FRICTIONS = (0.2, 0.4, 0.6, 0.8, 1.0, 1.2)

#: GraspNet-1Billion's precision is averaged over the top 1 ... 50 grasps.
GRASPNET_TOP_K = 50

#: How epsilon is read from the patch columns (:func:`meshgrasp.statics.closure_and_epsilon`):
#: ``"subsets"``, the lowest facet of hulls of growing column subsets certified on every
#: column, the same number as ``"hull"`` (every facet), 2.8-4.3x faster per closure pose
#: (``benchmarks/throughput_results.md``); the benchmark sets
#: ``"hull"`` for its "before".
_EPSILON_METHOD = "subsets"

#: Poses closed and scored at once: bounds the memory of the pad rays (about 30 MB per
#: chunk for the Franka hand's 136 pad points per finger).
_CHUNK = 2048


@dataclasses.dataclass(frozen=True, eq=False)
class PoseEvaluation:
    """Per-pose results of :func:`evaluate_poses`.

    A pose is *scored* when its open gripper is collision-free and both fingers touched.
    Rows that are not scored have ``force_closure`` False and NaN ``epsilon`` and
    ``min_friction``: "not evaluated" is not "not closure".

    Attributes
    ----------
    poses : (n, 4, 4) float64
        The poses evaluated (object-from-gripper, gripper base frame), metres.
    collides : (n,) bool
        The fully open gripper touches the object (flagged, not scored).
    contact : (n,) bool
        Both fingers touched the object on closing.
    widths : (n,) float64, metres
        Opening at contact (NaN without contact).
    contacts : (n, 2, 3) float64, metres
        Each finger's first-touch point on the object (NaN without contact).
    normals : (n, 2, 3) float64
        Unit contact normals there, pointing into the object.
    force_closure : (n,) bool
        Force closure of the patch contacts at ``friction``.
    epsilon : (n,) float64
        Ferrari-Canny epsilon at ``friction`` (0 when not closure; NaN when not scored or
        when computed with ``epsilon=False``).
    min_friction : (n,) float64
        The smallest coefficient of ``friction_grid`` at which the grasp is force
        closure; ``inf`` when it is not closure at the largest; NaN when not scored.
    friction : float
        The coefficient of ``force_closure`` and ``epsilon``.
    friction_grid : tuple of float
        The grid of ``min_friction``, increasing.
    torsion : float or None, metres
        The soft-finger torsion of single-point patches; None: the default, which
        follows each coefficient (:func:`meshgrasp.sampling.antipodal.default_torsion`).
    jaws : JawClosure
        The closing itself: patches, their extreme points and normals.
    """

    poses: np.ndarray
    collides: np.ndarray
    contact: np.ndarray
    widths: np.ndarray
    contacts: np.ndarray
    normals: np.ndarray
    force_closure: np.ndarray
    epsilon: np.ndarray
    min_friction: np.ndarray
    friction: float
    friction_grid: tuple[float, ...]
    torsion: float | None
    jaws: JawClosure

    def __len__(self) -> int:
        return len(self.collides)

    @property
    def scored(self) -> np.ndarray:
        """(n,) bool: collision-free poses where both fingers touched."""
        return self.contact & ~self.collides

    def success(self) -> np.ndarray:
        """(n, G) bool: force closure at each coefficient of ``friction_grid``."""
        grid = np.asarray(self.friction_grid)
        with np.errstate(invalid="ignore"):
            return self.min_friction[:, None] <= grid[None, :]

    def success_rates(self) -> dict[float, float]:
        """Fraction of **all** poses (collisions and misses count as failures) that are
        force closure at each coefficient of ``friction_grid``."""
        ok = self.success()
        n = max(len(self), 1)
        return {float(mu): float(ok[:, j].sum()) / n
                for j, mu in enumerate(self.friction_grid)}

    def summary(self, *, scores: object = None, labels: object = None,
                label_name: str | None = None,
                top_k: int = GRASPNET_TOP_K) -> dict[str, Any]:
        """The JSON-able summary of the evaluation (what ``meshgrasp evaluate --poses``
        prints).

        Parameters
        ----------
        scores : (n,) float64, optional
            The poses' own confidences: adds ``average_precision``
            (:func:`average_precision`, over ``friction_grid``).
        labels : (n,) bool, optional
            The poses' own success labels: adds ``labels`` (how often force closure
            agrees with them), under ``label_name``.
        top_k : int
            Ranks of the average precision (>= 1).

        Returns
        -------
        dict
            ``poses``, ``collides``, ``no_contact``, ``scored``, ``friction``,
            ``force_closure`` (counts), ``success_rate`` (per coefficient, as text),
            ``epsilon_closure`` (min, median, max of the finite epsilons of closure
            poses, when there are some), and ``average_precision`` / ``labels`` when
            given.
        """
        n = len(self)
        out: dict[str, Any] = {
            "poses": n, "collides": int(self.collides.sum()),
            "no_contact": int((~self.collides & ~self.contact).sum()),
            "scored": int(self.scored.sum()),
            "friction": self.friction,
            "force_closure": int(self.force_closure.sum()),
            "success_rate": {f"{mu:g}": rate for mu, rate in self.success_rates().items()},
        }
        eps = self.epsilon[self.force_closure]
        eps = eps[np.isfinite(eps)]
        if len(eps):
            out["epsilon_closure"] = dict(zip(("min", "median", "max"),
                                              map(float, np.quantile(eps, [0, 0.5, 1])),
                                              strict=True))
        if scores is not None:
            per, ap = average_precision(scores, self.min_friction,
                                        friction_grid=self.friction_grid, top_k=top_k)
            out["average_precision"] = {"top_k": top_k, "mean": ap,
                                        **{f"{mu:g}": float(v)
                                           for mu, v in zip(self.friction_grid, per,
                                                            strict=True)}}
        if labels is not None:
            lab = np.asarray(labels, dtype=bool)
            closure = self.force_closure
            out["labels"] = {"source": label_name, "positive": int(lab.sum()),
                             "agreement": float(np.mean(lab == closure)) if n
                             else float("nan"),
                             "closure_of_positives": float(closure[lab].mean())
                             if lab.any() else float("nan"),
                             "closure_of_negatives": float(closure[~lab].mean())
                             if (~lab).any() else float("nan")}
        return out

    def save(self, path: str | os.PathLike) -> pathlib.Path:
        """Write the per-pose columns as an ``.npz`` archive at ``path`` exactly (numpy
        would add ``.npz`` to another name), atomically; its folder is created.

        The archive holds ``poses``, ``collides``, ``contact``, ``widths``, ``contacts``,
        ``normals``, ``force_closure``, ``epsilon``, ``min_friction``, ``friction_grid``
        and ``patch_sizes`` (the jaws' patch sizes); returns the path written.
        """
        from meshgrasp._files import write_bytes

        buffer = io.BytesIO()
        np.savez(buffer, poses=self.poses, collides=self.collides,
                 contact=self.contact, widths=self.widths, contacts=self.contacts,
                 normals=self.normals, force_closure=self.force_closure,
                 epsilon=self.epsilon, min_friction=self.min_friction,
                 friction_grid=np.asarray(self.friction_grid),
                 patch_sizes=self.jaws.patch_sizes)
        out = pathlib.Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        return write_bytes(out, buffer.getvalue())


def _torsion_for(gripper: ParallelJawGripper, torsion: float | None, mu: float) -> float:

    return default_torsion(gripper, mu) if torsion is None else torsion


def patch_wrenches(points: np.ndarray, normals: np.ndarray, corners: np.ndarray, *,
                   friction: float | np.ndarray, torsion: float, num_edges: int,
                   center: np.ndarray, characteristic_length: float) -> np.ndarray:
    """Wrench matrices of patch contacts (the module docstring's model).

    Parameters
    ----------
    points : (b, 2, 4, 3) float64, metres
        Extreme points of both patches (:attr:`JawClosure.patch_points`).
    normals : (b, 2, 4, 3) float64
        Unit inward contact normals at them.
    corners : (b, 2) int
        Distinct extreme points per patch; 1 makes the patch a soft finger.
    friction : float or (b,) float64
        Coulomb coefficient per grasp (> 0).
    torsion : float, metres
        Torsional coefficient of single-point patches (>= 0; 0: hard point contacts).
    num_edges : int
        Cone edges ``m``.
    center : (3,) float64, metres
        Torque reference (the centre of mass).
    characteristic_length : float, metres

    Returns
    -------
    W : (b, 6, 8 m) float64
        Per finger ``4 m`` columns: a line or area patch's four extreme points with ``m``
        cone edges each (repeated points where the patch is a line), or a single-point
        patch's ``2 m`` soft-finger generators twice (with ``torsion = 0`` its ``m`` hard
        edges four times), so every grasp has the same column count. Repeated columns
        change neither closure nor the hull.

    Examples
    --------
    Two single-point patches facing each other across a 5 cm object: soft fingers, force
    closure.

    >>> import numpy as np
    >>> from meshgrasp import is_force_closure
    >>> from meshgrasp.evaluate.poses import patch_wrenches
    >>> points = np.zeros((1, 2, 4, 3))
    >>> points[0, 0, :, 0], points[0, 1, :, 0] = -0.025, 0.025
    >>> normals = np.zeros((1, 2, 4, 3))
    >>> normals[0, 0, :, 0], normals[0, 1, :, 0] = 1.0, -1.0
    >>> W = patch_wrenches(points, normals, np.ones((1, 2), int), friction=0.5, torsion=0.005,
    ...                    num_edges=8, center=np.zeros(3), characteristic_length=0.05)
    >>> W.shape, is_force_closure(W)
    ((1, 6, 64), array([ True]))
    """
    b = len(points)
    mu = np.asarray(friction, dtype=np.float64).reshape(-1)
    common: dict[str, Any] = dict(num_edges=num_edges, center=center,
                                  characteristic_length=characteristic_length)
    hard = wrench_matrix(points.reshape(b, 8, 3), normals.reshape(b, 8, 3),
                         friction=np.broadcast_to(mu[:, None], (b, 8)), torsion=0.0,
                         **common).reshape(b, 6, 2, 4 * num_edges)
    single = corners == 1  # (b, 2)
    if torsion > 0.0 and single.any():
        soft = wrench_matrix(points[:, :, 0], normals[:, :, 0],
                             friction=np.broadcast_to(mu[:, None], (b, 2)), torsion=torsion,
                             **common).reshape(b, 6, 2, 2 * num_edges)
        hard = np.where(single[:, None, :, None], np.concatenate([soft, soft], axis=3), hard)
    return hard.reshape(b, 6, 8 * num_edges)


def check_pose_options(*, friction: float = 0.5, torsion: float | None = None,
                       num_edges: int = 8, friction_grid: Sequence[float] = GRASPNET_FRICTIONS
                       ) -> tuple[float, float | None, int, tuple[float, ...]]:
    """The scoring options of :func:`evaluate_poses`, checked as it checks them (it calls
    this first), so that a caller can refuse bad options before it reads the poses or
    the mesh: ``ValueError`` naming the parameter.

    Returns
    -------
    tuple
        ``(friction, torsion, num_edges, friction_grid)``: floats (``torsion`` None stays
        None: the gripper's default), an int, and the grid sorted.

    Examples
    --------
    >>> from meshgrasp.evaluate.poses import check_pose_options
    >>> check_pose_options(friction=0.4, friction_grid=[0.8, 0.2])
    (0.4, None, 8, (0.2, 0.8))
    >>> check_pose_options(num_edges=2)
    Traceback (most recent call last):
    ...
    ValueError: num_edges must be >= 3, got 2
    """
    mu = check_positive("friction", friction)
    if torsion is not None:
        torsion = check_positive("torsion", torsion, allow_zero=True, unit="metres")
    num_edges = check_int("num_edges", num_edges, minimum=3)
    if isinstance(friction_grid, str) or np.ndim(friction_grid) != 1:
        raise ValueError(f"friction_grid must be a sequence of coefficients, got "
                         f"{friction_grid!r}")
    grid = tuple(sorted(check_positive("friction_grid", v) for v in friction_grid))
    if not grid:
        raise ValueError("friction_grid must hold at least one coefficient")
    return mu, torsion, num_edges, grid


def evaluate_poses(obj: GraspObject, gripper: ParallelJawGripper, poses: object, *,
                   friction: float = 0.5, torsion: float | None = None, num_edges: int = 8,
                   friction_grid: Sequence[float] = GRASPNET_FRICTIONS,
                   epsilon: bool = True, pad: str | tuple[float, float] = "finger",
                   pad_spacing: float = PAD_SPACING,
                   patch_tolerance: float = PATCH_TOLERANCE,
                   settled_normals: str = "facet") -> PoseEvaluation:
    """Close the jaws on the object from each pose and score the contact patches.

    Parameters
    ----------
    obj : GraspObject
        The object.
    gripper : ParallelJawGripper
        The gripper the poses place.
    poses : (n, 4, 4) or (4, 4) float64, or Grasps
        Object-from-gripper transforms in the gripper's base frame (``+z`` approaches,
        ``x`` closes), metres; a ``Grasps`` gives its ``poses``.
        :func:`meshgrasp.formats.posefiles.read_poses` reads ACRONYM, GraspGen, GraspNet
        and ``.npz`` files into this form.
    friction : float
        Coulomb coefficient of ``force_closure`` and ``epsilon`` (> 0).
    torsion : float or None, metres
        Soft-finger torsional coefficient of single-point patches (>= 0); None follows
        each coefficient (:func:`meshgrasp.sampling.antipodal.default_torsion`).
    num_edges : int
        Edges of each linearized cone (>= 3).
    friction_grid : sequence of float
        Coefficients for ``min_friction``, > 0 (sorted here); GraspNet's by default.
    epsilon : bool
        Compute the Ferrari-Canny epsilon of closure grasps (hulls of column subsets,
        certified: the module docstring; the costly part); False leaves ``epsilon`` NaN.
    pad : "finger", "point" or (width, length)
        The pad region (:func:`meshgrasp.gripper.jaws.pad_grid`): the finger's whole inner face,
        or ``"point"``: the single closing line through the grasp centre, the contact
        model of the antipodal sampler, Dex-Net and GraspNet.
    pad_spacing, patch_tolerance : float, metres
        See :func:`meshgrasp.gripper.jaws.close_jaws`.
    settled_normals : {"facet", "pad"}
        See :func:`meshgrasp.gripper.jaws.close_jaws`.

    Returns
    -------
    PoseEvaluation

    Examples
    --------
    A 5 cm wide box, the grasp centre at its centre, the jaws closing along ``x``: the flat
    pads hold it from the smallest coefficient of GraspNet's grid, 0.2.

    >>> import numpy as np
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, evaluate_poses, load_object
    >>> from meshgrasp.gripper.parallel_jaw import base_poses
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.06, 0.06)))
    >>> gripper = ParallelJawGripper()
    >>> result = evaluate_poses(box, gripper, base_poses(np.eye(4), gripper.tcp_offset))
    >>> result.collides, result.force_closure, result.min_friction
    (array([False]), array([ True]), array([0.2]))
    >>> round(float(result.epsilon[0]), 3)
    0.206
    """
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import GraspObject
    check_instance("obj", obj, GraspObject, "meshgrasp.load_object")
    check_instance("gripper", gripper, ParallelJawGripper)
    poses = as_poses(poses)
    mu, torsion, num_edges, grid = check_pose_options(
        friction=friction, torsion=torsion, num_edges=num_edges, friction_grid=friction_grid)
    epsilon = check_bool("epsilon", epsilon)
    run = functools.partial(_evaluate, obj, gripper, mu=mu, torsion=torsion,
                            num_edges=num_edges, grid=grid, epsilon=epsilon, pad=pad,
                            pad_spacing=pad_spacing, patch_tolerance=patch_tolerance,
                            settled_normals=settled_normals)
    if len(poses) <= _CHUNK:
        return run(poses)
    return _concatenate([run(poses[i:i + _CHUNK]) for i in range(0, len(poses), _CHUNK)])


def _concatenate(parts: list) -> Any:
    """Join results of consecutive chunks (array fields along the first axis)."""
    first = parts[0]
    values = {}
    for f in dataclasses.fields(first):
        v = getattr(first, f.name)
        if isinstance(v, np.ndarray):
            values[f.name] = np.concatenate([getattr(p, f.name) for p in parts])
        elif isinstance(v, JawClosure):
            values[f.name] = _concatenate([getattr(p, f.name) for p in parts])
        else:
            values[f.name] = v
    return type(first)(**values)


def _evaluate(obj: GraspObject, gripper: ParallelJawGripper, poses: np.ndarray, *,
              mu: float, torsion: float | None, num_edges: int, grid: tuple[float, ...],
              epsilon: bool, pad: str | tuple[float, float], pad_spacing: float,
              patch_tolerance: float, settled_normals: str) -> PoseEvaluation:
    """:func:`evaluate_poses` on validated arguments, one chunk of poses."""
    jaws = close_jaws(obj, gripper, poses, pad=pad, pad_spacing=pad_spacing,
                      patch_tolerance=patch_tolerance, settled_normals=settled_normals)
    n = len(poses)
    rows = np.flatnonzero(jaws.contact)
    center = np.asarray(obj.center_of_mass, dtype=np.float64)
    length = float(obj.characteristic_length)
    pts, nrm = jaws.patch_points[rows], jaws.patch_normals[rows]
    corners = jaws.patch_corners[rows]

    def wrenches(sel: np.ndarray, value: float) -> np.ndarray:
        return patch_wrenches(pts[sel], nrm[sel], corners[sel], friction=value,
                              torsion=_torsion_for(gripper, torsion, value),
                              num_edges=num_edges, center=center,
                              characteristic_length=length)

    def closure_at(sel: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Closure of scored rows ``sel`` at per-row coefficients ``values``."""
        out = np.zeros(len(sel), dtype=bool)
        for value in np.unique(values):
            at = np.flatnonzero(values == value)
            out[at] = is_force_closure(wrenches(sel[at], float(value)))
        return out

    m = len(rows)
    every = np.arange(m)
    closure = closure_at(every, np.full(m, mu))
    min_mu = _min_friction(closure_at, closure, mu, np.asarray(grid))

    force_closure = np.zeros(n, dtype=bool)
    force_closure[rows] = closure
    eps = np.full(n, np.nan)
    if epsilon and m:
        eps[rows] = 0.0
        held = np.flatnonzero(closure)
        if held.size:
            # growing column subsets, certified on every column: the full hull's epsilon
            _, eps[rows[held]] = closure_and_epsilon(wrenches(held, mu),
                                                     method=_EPSILON_METHOD)
    min_friction = np.full(n, np.nan)
    min_friction[rows] = min_mu
    return PoseEvaluation(poses=poses, collides=jaws.collides, contact=jaws.contact,
                          widths=jaws.widths, contacts=jaws.first_touch,
                          normals=jaws.first_normals, force_closure=force_closure,
                          epsilon=eps, min_friction=min_friction, friction=mu,
                          friction_grid=grid, torsion=torsion, jaws=jaws)


def _min_friction(closure_at: Callable[[np.ndarray, np.ndarray], np.ndarray],
                  closure_main: np.ndarray, mu: float, grid: np.ndarray) -> np.ndarray:
    """(m,) smallest grid coefficient with closure (inf: none), by bisection on the grid.

    Index ``lo`` is known not closure (-1: below the grid), ``hi`` known closure
    (``len(grid)``: above it); the verdict at ``mu`` narrows them first.
    """
    m, G = len(closure_main), len(grid)
    lo = np.full(m, -1)
    hi = np.full(m, G)
    below = int(np.searchsorted(grid, mu, side="right")) - 1  # grid[below] <= mu
    if below >= 0 and grid[below] == mu:
        hi[closure_main], lo[~closure_main] = below, below
    else:
        # closure at mu implies closure at every larger coefficient, and vice versa
        hi[closure_main] = below + 1
        lo[~closure_main] = below
    while True:
        todo = np.flatnonzero(hi - lo > 1)
        if todo.size == 0:
            break
        mid = (lo[todo] + hi[todo]) // 2
        ok = closure_at(todo, grid[mid])
        hi[todo[ok]] = mid[ok]
        lo[todo[~ok]] = mid[~ok]
    out = np.full(m, np.inf)
    found = hi < G
    out[found] = grid[hi[found]]
    return out


def average_precision(scores: object, min_friction: object, *,
                      friction_grid: Sequence[float] = GRASPNET_FRICTIONS,
                      top_k: int = GRASPNET_TOP_K) -> tuple[np.ndarray, float]:
    """GraspNet-1Billion's average precision of scored poses.

    The poses are ranked by ``scores`` (highest first). For each coefficient ``mu`` of
    the grid, a pose is a success when it is force closure at ``mu``
    (``min_friction <= mu``; collisions, misses and unscored poses never are), the
    precision at ``k`` is the number of successes among the first ``k`` poses divided
    by ``k`` (with fewer than ``k`` poses, every pose is counted and still divided by
    ``k``), and ``AP_mu`` is the mean precision over ``k = 1 .. top_k``. ``AP`` is the
    mean of ``AP_mu`` over the grid. This follows graspnetAPI's ``eval_scene`` (Fang et
    al., "GraspNet-1Billion", CVPR 2020) for one set of poses, without its pose
    non-maximum suppression and its per-object top-10 selection, which belong to scenes.

    Parameters
    ----------
    scores : (n,) float64
        Confidence of each pose (higher is better); ties keep the input order.
    min_friction : (n,) float64
        :attr:`PoseEvaluation.min_friction` (NaN and inf are failures).
    friction_grid : sequence of float
        The coefficients.
    top_k : int
        Ranks averaged (>= 1).

    Returns
    -------
    ap_per_friction : (G,) float64
        ``AP_mu`` for each coefficient, in ``[0, 1]``.
    ap : float
        Their mean.

    Examples
    --------
    Three poses ranked by score; the best holds at 0.2, the next is unscored (NaN), the
    last holds from 0.6:

    >>> import numpy as np
    >>> from meshgrasp.evaluate.poses import average_precision
    >>> per_mu, ap = average_precision([0.9, 0.5, 0.1], [0.2, np.nan, 0.6], top_k=3)
    >>> per_mu.round(3)
    array([0.611, 0.611, 0.722, 0.722, 0.722, 0.722])
    >>> round(ap, 3)
    0.685
    """
    top_k = check_int("top_k", top_k, minimum=1)
    s = np.asarray(scores, dtype=np.float64)
    f = np.asarray(min_friction, dtype=np.float64)
    if s.ndim != 1 or f.shape != s.shape:
        raise ValueError(f"scores and min_friction must be (n,) arrays of one length, got "
                         f"shapes {s.shape} and {f.shape}")
    if np.isnan(s).any():
        raise ValueError("scores must not contain NaN")
    grid = np.asarray(sorted(float(v) for v in friction_grid))
    order = np.argsort(-s, kind="stable")[:top_k]
    with np.errstate(invalid="ignore"):
        ok = f[order][:, None] <= grid[None, :]  # (min(n, K), G)
    hits = np.cumsum(ok, axis=0)
    if len(hits) < top_k:  # ranks past the last pose keep its count
        last = hits[-1:] if len(hits) else np.zeros((1, len(grid)))
        hits = np.concatenate([hits, np.repeat(last, top_k - len(hits), axis=0)])
    precision = hits / np.arange(1, top_k + 1)[:, None]
    per = precision.mean(axis=0)
    return per, float(per.mean())
