"""Stable placements: the poses in which an object rests on a horizontal plane.

:func:`stable_placements` lists an object's resting poses on the plane ``z = 0`` with the
probability of each (trimesh's ``poses.compute_stable_poses``: the share of random drops,
from the quasi-static solid angle of each facet of the convex hull, that end on it) and
keeps those that are really at rest:

- its probability is at least ``min_probability`` (default 0.005, the threshold of
  Contact-GraspNet's ``tools/create_table_top_scenes.py``, which samples only poses above
  it), and
- its **tipping angle** is at least ``min_tipping_angle`` (default 1 degree): the centre of
  mass projects inside the support polygon (the convex hull of the hull vertices that
  touch the plane) with a margin ``d`` to the nearest edge, and ``atan(d / h)`` (``h`` the
  height of the centre of mass above the plane) is the tilt of the plane the pose
  survives. A pose whose centre of mass projects on or outside that polygon rolls.

An object with no such pose (a sphere: 1280 facets of probability 0.001 each; a mesh
finer still) has no placement: :func:`stable_placements` returns an empty
:class:`Placements` (and logs it, INFO) and the scene generator leaves the object out of
its scenes, with one warning and the object listed in the manifest (it is never placed
half-balanced).

Frame of a placement: ``transforms[i]`` maps the object frame to the plane frame, with
the lowest point of the object on ``z = 0`` and its centre of mass on the ``z`` axis
(``x = y = 0``); a yaw about ``z`` and a shift in ``x, y`` keep it at rest.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import check_positive

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.mesh.objects import GraspObject

__all__ = ["Placements", "stable_placements", "support_margin", "MIN_PROBABILITY",
           "MIN_TIPPING_ANGLE"]

logger = logging.getLogger(__name__)

#: Smallest probability of a kept pose (Contact-GraspNet's scene generator's threshold).
MIN_PROBABILITY = 0.005
#: Smallest tipping angle of a kept pose, degrees (module docstring).
MIN_TIPPING_ANGLE = 1.0
#: Height above the lowest vertex within which a hull vertex touches the plane, metres.
CONTACT_HEIGHT = 1e-6


@dataclasses.dataclass(frozen=True, eq=False)
class Placements:
    """An object's resting poses on the plane ``z = 0``, most probable first.

    Attributes
    ----------
    transforms : (k, 4, 4) float64
        Plane-from-object transforms (module docstring: lowest point on ``z = 0``, centre
        of mass on the ``z`` axis).
    probabilities : (k,) float64
        Probability of each pose among all of the object's resting poses (they sum to at
        most 1: poses left out take the rest).
    tipping_angles : (k,) float64, degrees
        The tilt of the plane each pose survives (module docstring).
    """

    transforms: np.ndarray
    probabilities: np.ndarray
    tipping_angles: np.ndarray

    def __len__(self) -> int:
        return len(self.transforms)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One pose drawn with its probability (renormalised over the kept poses).

        Returns
        -------
        (4, 4) float64
        """
        if len(self) == 0:
            raise ValueError("no stable placement to sample from")
        p = self.probabilities / self.probabilities.sum()
        return self.transforms[int(rng.choice(len(self), p=p))]


def support_margin(vertices: Any, center_of_mass: Any) -> tuple[float, float]:
    """How far the centre of mass projects inside the support polygon, and its height.

    Parameters
    ----------
    vertices : (n, 3) float64, metres
        The object's (hull) vertices in the plane frame; the plane is ``z = min z``.
    center_of_mass : (3,) float64, metres
        In the same frame.

    Returns
    -------
    margin : float, metres
        Signed distance from the centre of mass's projection to the nearest edge of the
        support polygon (the convex hull of the vertices within :data:`CONTACT_HEIGHT` of
        the plane): positive inside, negative outside; ``-inf`` when fewer than three
        vertices touch (an edge or a point has no inside).
    height : float, metres
        Height of the centre of mass above the plane.

    Examples
    --------
    A 10 cm cube resting on a face: the centre of mass is 5 cm inside every edge, 5 cm up.

    >>> import trimesh
    >>> cube = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    >>> [round(v, 6) for v in support_margin(cube.vertices, [0, 0, 0])]
    [0.05, 0.05]
    """
    from scipy.spatial import ConvexHull, QhullError

    v = np.asarray(vertices, dtype=np.float64)
    com = np.asarray(center_of_mass, dtype=np.float64)
    z0 = float(v[:, 2].min())
    foot = v[v[:, 2] <= z0 + CONTACT_HEIGHT, :2]
    height = float(com[2] - z0)
    if len(foot) < 3:
        return -math.inf, height
    try:
        hull = ConvexHull(foot)
    except QhullError:  # collinear feet: an edge, no inside
        return -math.inf, height
    eq = hull.equations  # a . x + b <= 0 inside, |a| = 1
    return float(-(eq[:, :2] @ com[:2] + eq[:, 2]).max()), height


def stable_placements(obj: GraspObject, *, min_probability: float = MIN_PROBABILITY,
                      min_tipping_angle: float = MIN_TIPPING_ANGLE) -> Placements:
    """The object's resting poses on a plane that are really at rest (module docstring).

    Parameters
    ----------
    obj : GraspObject
        The object (its convex hull and centre of mass decide).
    min_probability : float
        Smallest probability of a kept pose, in [0, 1).
    min_tipping_angle : float, degrees
        Smallest tipping angle of a kept pose, >= 0.

    Returns
    -------
    Placements
        Possibly empty (a sphere): see the module docstring.

    Examples
    --------
    A 4 x 6 x 10 cm box rests on its faces; the largest ones are the most probable:

    >>> import trimesh
    >>> from meshgrasp import load_object
    >>> from meshgrasp.scene.placement import stable_placements
    >>> box = load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))
    >>> placements = stable_placements(box)
    >>> len(placements), placements.probabilities.round(3).tolist()
    (6, [0.281, 0.281, 0.158, 0.158, 0.061, 0.061])
    >>> float(placements.tipping_angles[0].round(1))   # on a 6 x 10 face: atan(0.03 / 0.02)
    56.3
    """
    import trimesh

    p_min = check_positive("min_probability", min_probability, allow_zero=True)
    if p_min >= 1:
        raise ValueError(f"min_probability must be in [0, 1), got {min_probability!r}")
    angle_min = check_positive("min_tipping_angle", min_tipping_angle, allow_zero=True,
                               unit="degrees")
    com = np.asarray(obj.center_of_mass, dtype=np.float64)
    hull = obj.mesh.convex_hull
    # trimesh keeps the poses of probability > threshold, copying the hull for each: just
    # below p_min keeps exactly ours (>= p_min), and a sphere's 1,280 improbable poses cost
    # no copies (0.74 -> 0.1 s)
    threshold = float(np.nextafter(p_min, -np.inf)) if p_min > 0 else 0.0
    transforms, probabilities = trimesh.poses.compute_stable_poses(
        hull, center_mass=com, sigma=0.0, n_samples=1, threshold=threshold)
    kept_t, kept_p, kept_a = [], [], []
    for tf, prob in zip(np.asarray(transforms), np.asarray(probabilities), strict=True):
        if prob < p_min:
            continue
        verts = trimesh.transform_points(hull.vertices, tf)
        c = trimesh.transform_points(com[None], tf)[0]
        margin, height = support_margin(verts, c)
        angle = math.degrees(math.atan2(margin, height)) if margin > -math.inf else -90.0
        if not angle >= angle_min:
            continue
        shift = np.eye(4)
        shift[:3, 3] = (-c[0], -c[1], -float(verts[:, 2].min()))
        kept_t.append(shift @ tf)
        kept_p.append(float(prob))
        kept_a.append(angle)
    if not kept_t:
        logger.info("%s has no stable placement (no resting pose of probability >= %g "
                       "with a tipping angle >= %g degrees): it rolls", obj.name, p_min,
                       angle_min)
        return Placements(np.zeros((0, 4, 4)), np.zeros(0), np.zeros(0))
    order = np.argsort(-np.asarray(kept_p), kind="stable")
    return Placements(np.asarray(kept_t)[order], np.asarray(kept_p)[order],
                      np.asarray(kept_a)[order])
