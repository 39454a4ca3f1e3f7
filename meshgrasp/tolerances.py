"""Every numerical tolerance of meshgrasp, in one place.

Library code and tests import these names; nobody writes a bare ``1e-9`` elsewhere.
Wrench matrices are dimensionless after torques are divided by the characteristic length,
so these tolerances are relative to unit-scale columns.
"""

#: Singular values below ``RANK_TOL * max(1, largest singular value)`` count as zero when
#: deciding the rank of a wrench matrix (rank < wrench dimension: not force closure).
RANK_TOL = 1e-9

#: The LP for a strictly positive null combination maximises the smallest weight ``t``
#: with the weights normalised to sum to one; the grasp is force closure when
#: ``t > CLOSURE_MARGIN``. A positive margin keeps round-off from ever claiming closure.
CLOSURE_MARGIN = 1e-9

#: Facets whose offset (distance from the origin to the facet hyperplane) is below this
#: count as passing through the origin: the origin is on the hull boundary, not inside.
EPSILON_TOL = 1e-9

#: Pivots below this magnitude are zero in the chapter's reduced row echelon form.
RREF_PIVOT_TOL = 1e-10

#: Second-order-cone margin: contact forces must lie this far inside each true Coulomb
#: cone (relative to their normal component) for the exact test to claim closure.
EXACT_CONE_MARGIN = 1e-7

#: A contact counts as on the surface when it is this close, relative to the object's
#: characteristic length.
SURFACE_TOL = 1e-6

#: Normals shorter than this are zero (invalid input).
NORMAL_ZERO_TOL = 1e-12

#: (added by objects/collision) A pose's rotation counts as orthonormal when every entry
#: of ``R^T R - I`` is below this; collision checks invert poses by transposing.
POSE_ORTHONORMAL_TOL = 1e-6
