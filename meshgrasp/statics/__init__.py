"""meshgrasp.statics: the mesh-free grasp statics of chapter 3, on plain arrays.

Wrench matrices of contact models (:mod:`~meshgrasp.statics.wrench`), force closure on
linearized cones (:mod:`~meshgrasp.statics.closure`) and on the true Coulomb cones
(:mod:`~meshgrasp.statics.closure_exact`), the analytic closure theorems
(:mod:`~meshgrasp.statics.theorems`), grasp quality (:mod:`~meshgrasp.statics.quality`)
and its exact structure paths for two soft fingers and three point contacts
(:mod:`~meshgrasp.statics.pair_epsilon`, :mod:`~meshgrasp.statics.triple_epsilon`), the
L-infinity epsilon (:mod:`~meshgrasp.statics.linf`) and the resistance to task wrenches
(:mod:`~meshgrasp.statics.resistance`).
They take contact points and normals (metres, normals INTO the object) or wrench matrices
and import no mesh, collision, viewer or file package: ``import meshgrasp.statics`` and
computing W, closure, epsilon and exact closure load numpy, scipy, HiGHS and Clarabel only.

The API is the union of the modules' ``__all__`` (``METHODS`` is closure's; resistance
has its own, ``meshgrasp.statics.resistance.METHODS``), listed once in ``_EXPORTS`` below and
imported on first use; ``tests/test_package.py`` keeps the ``TYPE_CHECKING`` re-exports
equal to it. The private helpers the modules share are ``_lp`` (the t-problem's
solvers: HiGHS, Clarabel, the chapter's RREF), ``_certify`` (certified verdicts on
batches, and the input handling of wrench matrices), ``_spectrum`` (the SVD and rounding
bounds that check every closure certificate) and ``_facets`` (the decisions the
structure paths share).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from meshgrasp._lazy import attach

#: public name -> module that defines it: the one list of meshgrasp.statics' API
_EXPORTS: dict[str, str] = {
    "wrench_matrix": "meshgrasp.statics.wrench",
    "tangent_basis": "meshgrasp.statics.wrench",
    "cone_edges": "meshgrasp.statics.wrench",
    "validate_contacts": "meshgrasp.statics.wrench",
    "is_force_closure": "meshgrasp.statics.closure",
    "closure_margin": "meshgrasp.statics.closure",
    "reduced_row_echelon": "meshgrasp.statics.closure",
    "balancing_support": "meshgrasp.statics.closure",
    "METHODS": "meshgrasp.statics.closure",
    "is_force_closure_exact": "meshgrasp.statics.closure_exact",
    "exact_cone_margin": "meshgrasp.statics.closure_exact",
    "FALLBACK_EDGES": "meshgrasp.statics.closure_exact",
    "nguyen_closure": "meshgrasp.statics.theorems",
    "li_closure": "meshgrasp.statics.theorems",
    "two_soft_finger_closure": "meshgrasp.statics.theorems",
    "inside_cone": "meshgrasp.statics.theorems",
    "inside_pyramid": "meshgrasp.statics.theorems",
    "epsilon_quality": "meshgrasp.statics.quality",
    "volume_quality": "meshgrasp.statics.quality",
    "hull_distance": "meshgrasp.statics.quality",
    "closure_and_epsilon": "meshgrasp.statics.quality",
    "pair_closure_and_epsilon": "meshgrasp.statics.pair_epsilon",
    "LinfEpsilon": "meshgrasp.statics.linf",
    "linf_epsilon": "meshgrasp.statics.linf",
    "linf_epsilon_direct": "meshgrasp.statics.linf",
    "support_function": "meshgrasp.statics.linf",
    "wrench_resistance": "meshgrasp.statics.resistance",
    "default_directions": "meshgrasp.statics.resistance",
    "pair_facets": "meshgrasp.statics.pair_epsilon",
    "triple_closure_and_epsilon": "meshgrasp.statics.triple_epsilon",
    "triple_facets": "meshgrasp.statics.triple_epsilon",
}

__all__ = sorted(_EXPORTS)

if TYPE_CHECKING:  # pragma: no cover; kept equal to _EXPORTS by tests/test_package.py
    # "name as name": an explicit re-export, for type checkers and linters
    from meshgrasp.statics.closure import METHODS as METHODS
    from meshgrasp.statics.closure import balancing_support as balancing_support
    from meshgrasp.statics.closure import closure_margin as closure_margin
    from meshgrasp.statics.closure import is_force_closure as is_force_closure
    from meshgrasp.statics.closure import reduced_row_echelon as reduced_row_echelon
    from meshgrasp.statics.closure_exact import FALLBACK_EDGES as FALLBACK_EDGES
    from meshgrasp.statics.closure_exact import exact_cone_margin as exact_cone_margin
    from meshgrasp.statics.closure_exact import is_force_closure_exact as is_force_closure_exact
    from meshgrasp.statics.linf import LinfEpsilon as LinfEpsilon
    from meshgrasp.statics.linf import linf_epsilon as linf_epsilon
    from meshgrasp.statics.linf import linf_epsilon_direct as linf_epsilon_direct
    from meshgrasp.statics.linf import support_function as support_function
    from meshgrasp.statics.pair_epsilon import pair_closure_and_epsilon as pair_closure_and_epsilon
    from meshgrasp.statics.pair_epsilon import pair_facets as pair_facets
    from meshgrasp.statics.quality import closure_and_epsilon as closure_and_epsilon
    from meshgrasp.statics.quality import epsilon_quality as epsilon_quality
    from meshgrasp.statics.quality import hull_distance as hull_distance
    from meshgrasp.statics.quality import volume_quality as volume_quality
    from meshgrasp.statics.resistance import default_directions as default_directions
    from meshgrasp.statics.resistance import wrench_resistance as wrench_resistance
    from meshgrasp.statics.theorems import inside_cone as inside_cone
    from meshgrasp.statics.theorems import inside_pyramid as inside_pyramid
    from meshgrasp.statics.theorems import li_closure as li_closure
    from meshgrasp.statics.theorems import nguyen_closure as nguyen_closure
    from meshgrasp.statics.theorems import two_soft_finger_closure as two_soft_finger_closure
    from meshgrasp.statics.triple_epsilon import (
        triple_closure_and_epsilon as triple_closure_and_epsilon,
    )
    from meshgrasp.statics.triple_epsilon import triple_facets as triple_facets
    from meshgrasp.statics.wrench import cone_edges as cone_edges
    from meshgrasp.statics.wrench import tangent_basis as tangent_basis
    from meshgrasp.statics.wrench import validate_contacts as validate_contacts
    from meshgrasp.statics.wrench import wrench_matrix as wrench_matrix

__getattr__, __dir__ = attach(globals(), _EXPORTS)
