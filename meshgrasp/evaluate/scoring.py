"""How the samplers score contacts (private): the default soft-finger torsion of a pad and
the force-closure verdict and epsilon of a batch of contact sets, shared by
:mod:`meshgrasp.sampling.antipodal`, :mod:`meshgrasp.sampling.contact_sets`,
:mod:`meshgrasp.sampling.negatives` and
:mod:`meshgrasp.evaluate.poses`. Two soft fingers and three point contacts take the statics'
structure paths (no hull); other sets the general one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from meshgrasp.statics.pair_epsilon import pair_closure_and_epsilon
from meshgrasp.statics.quality import closure_and_epsilon
from meshgrasp.statics.triple_epsilon import triple_closure_and_epsilon
from meshgrasp.statics.wrench import wrench_matrix

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import GraspObject

__all__ = ["PATCH_RADIUS_FRACTION", "default_torsion"]


#: Radius of the assumed pad contact patch, as a fraction of the finger (pad) width, for the
#: default torsion (see :func:`default_torsion`).
PATCH_RADIUS_FRACTION = 0.25


def default_torsion(gripper: ParallelJawGripper, friction: float) -> float:
    """Default torsional coefficient gamma (metres) of a soft finger pad.

    A circular patch of radius ``a`` under uniform pressure resists a twisting moment of at
    most ``(2/3) * mu * a * f_n`` before it slips (Howe & Cutkosky, "Practical force-motion
    models for sliding manipulation", IJRR 1996), so ``gamma = (2/3) * mu * a``. The patch
    radius is taken as ``PATCH_RADIUS_FRACTION * finger_width`` (a quarter of the pad width:
    5.25 mm for the default 21 mm pad, giving gamma = 1.75 mm at mu = 0.5).

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> from meshgrasp.sampling.antipodal import default_torsion  # re-exported there
    >>> round(default_torsion(ParallelJawGripper(), 0.5), 5)  # metres
    0.00175
    """
    return (2.0 / 3.0) * friction * PATCH_RADIUS_FRACTION * gripper.finger_width


def score_contacts(obj: GraspObject, contacts: np.ndarray, normals: np.ndarray, *, friction: float,
           num_edges: int, torsion: float) -> tuple[np.ndarray, np.ndarray]:
    """Force-closure verdicts and epsilon for a batch of contact sets ``(b, k, 3)``."""
    if len(contacts) == 0:
        return np.zeros(0, dtype=bool), np.zeros(0)
    # Two soft fingers, three point contacts: the facets read from the wrench set's
    # structure, the same verdicts and epsilon as the hull below (which they use where
    # they cannot settle a grasp).
    if contacts.shape[1] == 2:
        return pair_closure_and_epsilon(contacts, normals, friction=friction,
                                        num_edges=num_edges, torsion=torsion,
                                        center=obj.center_of_mass,
                                        characteristic_length=obj.characteristic_length)
    if contacts.shape[1] == 3 and torsion == 0:
        return triple_closure_and_epsilon(contacts, normals, friction=friction,
                                          num_edges=num_edges, center=obj.center_of_mass,
                                          characteristic_length=obj.characteristic_length)
    w = wrench_matrix(contacts, normals, friction=friction, num_edges=num_edges,
                      torsion=torsion, center=obj.center_of_mass,
                      characteristic_length=obj.characteristic_length)
    return closure_and_epsilon(w)
