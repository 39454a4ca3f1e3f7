"""n-finger contact sets on a mesh: 3-5 point contacts with friction, or 7+ frictionless
contacts, chosen so that random sets are likely to close, scored and returned best first
(:func:`sample_contact_sets`). Scored like the antipodal grasps of
:mod:`meshgrasp.sampling.antipodal`, whose scoring they share.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from meshgrasp._checks import check_instance, check_int, check_positive, check_rng
from meshgrasp.evaluate.scoring import score_contacts
from meshgrasp.grasps import ContactSets
from meshgrasp.limits import (
    MAX_CONTACTS,
    MAX_GRASPS,
    MAX_NUM_EDGES,
    MAX_POINTS,
    MAX_POOL_FACTOR,
    check_at_most,
)
from meshgrasp.mesh.surface import sample_surface
from meshgrasp.statics.closure import balancing_support
from meshgrasp.statics.theorems import li_closure
from meshgrasp.statics.wrench import wrench_matrix

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.mesh.objects import GraspObject

__all__ = ["check_contact_count", "check_contact_set_sizes", "sample_contact_sets"]


#: Random vertices tried per pool by the frictionless contact-set sampler.
_VERTEX_TRIES = 8


def _li_candidates(contacts: np.ndarray, normals: np.ndarray, friction: float) -> np.ndarray:
    """(s,) bool: the sets ``(s, 3, 3)`` that Li et al.'s theorem (true cones) does not rule out.

    The linearized pyramids are inscribed in the true cones, so a set that is not force
    closure with the true cones is not with the pyramids either: rejecting those without
    an LP leaves the linearized verdict unchanged.
    """
    return np.asarray(li_closure(contacts, normals, friction=friction),
                      dtype=bool).reshape(len(contacts))


def _greedy_opposing(points: np.ndarray, normals: np.ndarray, k: int, center: np.ndarray,
                     length: float, rng: np.random.Generator) -> np.ndarray:
    """Pick ``k`` of the ``m`` pool contacts of each set so that their wrenches cancel.

    ``points, normals (s, m, 3)`` -> indices ``(s, k)``. Each contact is represented by its
    unit frictionless wrench ``u = [n ; (p - c) x n / rho]`` (normalised). The first
    contact is the pool's first; each next one minimises ``|sum of chosen u + u_j|`` plus
    a small random jitter. A set whose wrenches sum to zero has the strictly positive
    combination ``x = 1`` with ``W x = 0``: exactly what closure asks for, so cancelling
    sets are likely to close (and spread over the object, to balance torques).
    """
    s, m, _ = points.shape
    u = np.concatenate([normals, np.cross(points - center, normals) / length], axis=2)
    u /= np.linalg.norm(u, axis=2, keepdims=True)
    idx = np.zeros((s, k), dtype=np.int64)
    used = np.zeros((s, m), dtype=bool)
    used[:, 0] = True
    total = u[:, 0].copy()
    rows = np.arange(s)
    for j in range(1, k):
        cost = np.linalg.norm(total[:, None, :] + u, axis=2) + 0.1 * rng.random((s, m))
        cost[used] = np.inf
        pick = np.argmin(cost, axis=1)
        idx[:, j] = pick
        used[rows, pick] = True
        total += u[rows, pick]
    return idx


def _vertex_sets(points: np.ndarray, normals: np.ndarray, k: int, center: np.ndarray,
                 length: float, greedy: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Frictionless sets from random vertices of each pool's balance polytope.

    The contacts of a balancing support (:func:`meshgrasp.statics.closure.balancing_support`) of
    the pool's frictionless wrenches are form closure by themselves; the support is padded
    to ``k`` with the greedy picks. A pool with no balancing subset keeps its greedy set.
    Flat faces make low-rank supports common (two opposite contacts on one line), hence
    several random vertices per pool.
    """
    W = wrench_matrix(points, normals, center=center, characteristic_length=length)
    out = greedy.copy()
    for i in range(points.shape[0]):
        support = balancing_support(W[i], rng, max_size=k, tries=_VERTEX_TRIES)
        if support is not None:
            chosen = set(support.tolist())
            rest = [j for j in greedy[i] if j not in chosen]
            out[i] = np.concatenate([support, rest[:k - len(support)]])
    return out


def check_contact_count(contacts: int, friction: float, torsion: float, *,
                        name: str = "contacts") -> None:
    """The contact count :func:`sample_contact_sets` accepts for ``friction`` and
    ``torsion``, else ``ValueError`` naming ``name``: frictionless contacts (0) need at least
    7 (fewer can never be in form closure in 3-D); with friction, at least 3 (2 with
    torsion > 0).

    Examples
    --------
    >>> from meshgrasp.sampling.contact_sets import check_contact_count
    >>> check_contact_count(3, 0.5, 0.0)
    >>> check_contact_count(3, 0.0, 0.0)
    Traceback (most recent call last):
    ...
    ValueError: contacts must be >= 7 for frictionless contacts (friction=0): ...
    """
    if friction == 0.0 and contacts < 7:
        raise ValueError(f"{name} must be >= 7 for frictionless contacts (friction=0): "
                         f"fewer can never be in form closure, got {contacts}")
    if friction > 0.0 and contacts < (2 if torsion > 0 else 3):
        raise ValueError(f"{name} must be >= 3 for point contacts with friction "
                         f"(>= 2 with torsion > 0), got {contacts}")


def check_contact_set_sizes(contacts: int, count: int, *, num_edges: int,
                            pool_factor: int) -> tuple[int, int, int, int]:
    """The sizes of :func:`sample_contact_sets`, checked against their lower bounds and
    :mod:`meshgrasp.limits` (``ValueError`` naming the parameter): ``(contacts, count,
    num_edges, pool_factor)``. :class:`meshgrasp.dataset.GenerateOptions` checks a run's
    options with it before the run starts."""
    contacts = check_int("contacts", contacts, minimum=1, maximum=MAX_CONTACTS)
    count = check_int("count", count, minimum=1, maximum=MAX_GRASPS)
    num_edges = check_int("num_edges", num_edges, minimum=3, maximum=MAX_NUM_EDGES)
    pool_factor = check_int("pool_factor", pool_factor, minimum=1, maximum=MAX_POOL_FACTOR)
    check_at_most("count * contacts * pool_factor", count * contacts * pool_factor,
                  MAX_POINTS, what="surface points drawn")
    return contacts, count, num_edges, pool_factor


def sample_contact_sets(obj: GraspObject, contacts: int, count: int, *, friction: float,
                        num_edges: int = 8, torsion: float = 0.0, pool_factor: int = 4,
                        rng: np.random.Generator | int | None = None) -> ContactSets:
    """Random n-finger contact sets, scored, best first.

    Parameters
    ----------
    obj : GraspObject
        The object.
    contacts : int
        Contacts per set: with friction > 0, fingertip grasps (3-5 typical; >= 3, or >= 2
        with torsion > 0); with ``friction=0`` frictionless fixtures, >= 7 (fewer
        frictionless contacts can never be in form closure in 3-D); at most 64.
    count : int
        Number of sets sampled, scored and returned (>= 1, <= 100,000): the result holds
        exactly ``count`` sets, closure or not, sorted by epsilon, largest first.
    friction : float
        Coulomb coefficient, >= 0 (0: frictionless point contacts, form closure).
    num_edges : int
        Edges per linearized friction cone (>= 3, <= 256).
    torsion : float, metres
        Soft-finger torsional coefficient (>= 0; 0: point contacts).
    pool_factor : int
        Each set is chosen from ``pool_factor * contacts`` random surface contacts
        (1 to 64; ``count * contacts * pool_factor`` at most 10 million: the bounds of
        :mod:`meshgrasp.limits`).
    rng : numpy.random.Generator or int or None
        Random generator or seed.

    Notes
    -----
    Uniformly random contact sets rarely close (all contacts on one side of the object,
    normals that do not oppose). Each set is drawn instead from its own pool of
    ``pool_factor * contacts`` area-weighted surface contacts: the first is random,
    each next one is the pool contact whose unit frictionless wrench
    ``[n ; (p - c) x n / rho]`` best cancels the sum of those chosen so far, with a small
    random jitter (see ``_greedy_opposing``): wrenches that sum to zero balance with equal
    positive forces, which is what closure asks for.

    For frictionless sets (``friction=0``) the greedy set is then replaced, where
    possible, by the support of a random vertex of the pool's balance polytope
    ``{x >= 0 : U x = 0, sum(x) = 1}`` (an LP, HiGHS dual simplex): at most 7 contacts
    that balance with strictly positive forces, kept when they span the wrench space
    (form closure), padded to ``contacts`` with greedy picks (``_vertex_sets``).

    Sets are then scored with the same wrench matrix, LP closure test and epsilon as
    everything else (three point contacts through :mod:`meshgrasp.statics.triple_epsilon`, which
    gives the same verdicts and epsilon without a hull). For three frictional point
    contacts, Li et al.'s theorem
    (:func:`meshgrasp.statics.theorems.li_closure`, about the true cones) is a fast path: a set it
    finds not closure is not closure with the inscribed pyramids either, so it gets
    ``False`` and epsilon 0 without an LP or a hull; the others are scored as usual. The
    verdicts are therefore identical to the LP's.

    Examples
    --------
    >>> import trimesh
    >>> from meshgrasp import load_object, sample_contact_sets
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> sets = sample_contact_sets(box, 3, 5, friction=0.5, rng=0)
    >>> len(sets), sets.contacts.shape
    (5, (5, 3, 3))
    """
    from meshgrasp.mesh.objects import GraspObject
    check_instance("obj", obj, GraspObject, "meshgrasp.load_object")
    contacts, count, num_edges, pool_factor = check_contact_set_sizes(
        contacts, count, num_edges=num_edges, pool_factor=pool_factor)
    mu = check_positive("friction", friction, allow_zero=True)
    gamma = check_positive("torsion", torsion, allow_zero=True)
    check_contact_count(contacts, mu, gamma)
    gen = check_rng("rng", rng)
    m = pool_factor * contacts  # pool_factor >= 1, so m >= contacts
    center = np.asarray(obj.center_of_mass)
    length = float(obj.characteristic_length)
    pts, nrm, _ = sample_surface(obj.mesh, count * m, gen)
    pts, nrm = pts.reshape(count, m, 3), nrm.reshape(count, m, 3)
    idx = _greedy_opposing(pts, nrm, contacts, center, length, gen)
    if mu == 0.0:
        idx = _vertex_sets(pts, nrm, contacts, center, length, idx, gen)
    rows = np.arange(count)[:, None]
    points, normals = pts[rows, idx], nrm[rows, idx]

    todo: np.ndarray | None = None  # None: every set goes to the LP
    if contacts == 3 and mu > 0 and gamma == 0:
        todo = _li_candidates(points, normals, mu)
    if todo is None:
        closure, eps = score_contacts(obj, points, normals, friction=mu, num_edges=num_edges,
                              torsion=gamma)
    else:
        closure, eps = np.zeros(count, dtype=bool), np.zeros(count)
        closure[todo], eps[todo] = score_contacts(obj, points[todo], normals[todo], friction=mu,
                                          num_edges=num_edges, torsion=gamma)
    sets = ContactSets(contacts=points, normals=normals, force_closure=closure, epsilon=eps)
    return sets.sorted_best_first()
