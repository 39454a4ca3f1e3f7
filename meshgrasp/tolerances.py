"""Every numerical tolerance of meshgrasp, in one place.

Library code and tests use these names; nobody writes a bare ``1e-9`` elsewhere. Each
comment says what the value decides and why it is safe. Wrench matrices are dimensionless
after torques are divided by the characteristic length, so the statics tolerances are
relative to unit-scale columns; the mesh tolerances say what they are relative to.
"""

import numpy as np

__all__ = ["RANK_TOL", "CLOSURE_MARGIN", "EPSILON_TOL", "FACET_RANK_TOL", "FACET_ERROR_FACTOR",
           "FACET_RELIABLE_TOL", "FACET_LP_SAFE_MARGIN", "RREF_PIVOT_TOL", "EXACT_CONE_MARGIN",
           "EXACT_REFUTED_MARGIN", "SURFACE_TOL", "NORMAL_ZERO_TOL", "POSE_ORTHONORMAL_TOL",
           "WIDTH_SLACK", "CONVEX_PIECE_TOL", "OPEN_PIECE_MIN_COVERAGE", "NORMALLESS_AREA_MAX",
           "INTERNAL_FACE_PROBE", "UNION_SLIVER_TOL", "CLEAN_BODY_MIN_VOLUME",
           "VERTEX_SUPPORT_TOL", "GRIPPER_MESH_SLACK", "SLIT_PROBE_MARGIN", "UNION_VOLUME_SLACK",
           "WIDTH_SCREEN_MARGIN"]

#: Singular values below ``RANK_TOL * largest singular value`` count as zero when deciding
#: the rank of a wrench matrix (rank < wrench dimension: not force closure). Relative, so
#: W and c W get the same verdict.
RANK_TOL = 1e-9

#: The LP for a strictly positive null combination maximises the smallest weight ``t``
#: with the weights normalised to sum to one; the grasp is force closure when
#: ``t > CLOSURE_MARGIN``. A positive margin keeps round-off from ever claiming closure.
CLOSURE_MARGIN = 1e-9

#: Facets whose offset (distance from the origin to the facet hyperplane) is below this
#: count as passing through the origin: the origin is on the hull boundary, not inside.
EPSILON_TOL = 1e-9

#: A facet candidate of the structure paths (pair_epsilon) whose
#: conditioning (cross product over the product of its factors' lengths) is below this
#: spans only 4-D within rounding: not a facet. Parallel torsion axes make m^2 so at ~1e-16.
FACET_RANK_TOL = 1e-12

#: A candidate's error bound is this many machine epsilons times the
#: coordinate scale over its conditioning (calibrated against qhull in the tests).
FACET_ERROR_FACTOR = 32.0

#: Candidates whose error bound is above this (relative to the
#: coordinate scale) are not trusted for the answer; one that might undercut it sends the
#: grasp to qhull.
FACET_RELIABLE_TOL = 1e-11

#: The fast path states closure itself only when the inscribed ball
#: proves an LP margin t* of at least this (1000x CLOSURE_MARGIN, 10x the solvers'
#: feasibility tolerance); nearer the boundary closure.decide gives the verdict.
FACET_LP_SAFE_MARGIN = 1e-6

#: Pivots below this magnitude are zero in the chapter's reduced row echelon form.
RREF_PIVOT_TOL = 1e-10

#: Second-order-cone margin: contact forces must lie this far inside each true Coulomb
#: cone (relative to their normal component) for the exact test to claim closure. The
#: margin is certified (rounding included), so it needs no more room than CLOSURE_MARGIN;
#: it must not exceed 3 CLOSURE_MARGIN, since a linearized LP margin t* proves s* >= 3 t*
#: and linearized closure must imply exact closure.
EXACT_CONE_MARGIN = 1e-9

#: The exact test tries a second proof (inscribed pyramids) unless the SOCP
#: solver's own optimum is below minus this: its tolerances are 1e-10 on a well-scaled
#: problem, so such a grasp is clearly not closure.
EXACT_REFUTED_MARGIN = 1e-5

#: A contact counts as on the surface when it is this close, relative to the object's
#: characteristic length.
SURFACE_TOL = 1e-6

#: A hit of trimesh's numpy ray engine this far behind the ray's origin (relative to the
#: largest coordinate) is at the origin: the float64 round-off of its recomputed distance.
#: Farther behind it is dropped (that engine reports faces up to 1e-6 m behind).
RAY_ORIGIN_TOL = 1e-12

#: Normals whose largest component is below this are zero (invalid input). Normals are
#: normalised scale-free (largest component first), so any normal float length works;
#: this only refuses zero and subnormal vectors, whose direction is not accurate.
NORMAL_ZERO_TOL = float(np.finfo(np.float64).tiny)

#: A pose's rotation counts as orthonormal when every entry
#: of ``R^T R - I`` is below this; collision checks invert poses by transposing.
POSE_ORTHONORMAL_TOL = 1e-6

#: A jaw opening read or given with poses may lie this far (metres) below 0 or beyond
#: the gripper's ``max_width`` (float64 round-off of a width written in metres); farther
#: is refused (:func:`meshgrasp.frames.check_widths`).
WIDTH_SLACK = 1e-9

#: A mesh piece counts as convex when every vertex and face centroid
#: lies within this distance of its convex hull's boundary, relative to the piece's largest
#: extent; load_object then replaces it by its hull (the same solid, always a valid
#: manifold) before uniting pieces. OBJ files written with six significant digits deviate by
#: about 1e-6: PyBullet's random_urdfs reach 6e-7 over their 9,602 VHACD pieces.
CONVEX_PIECE_TOL = 1e-5

#: An open convex piece is closed by its hull only when its area is at
#: least this fraction of the hull's: a convex solid with a few missing or degenerate faces,
#: not a patch of an open surface (a hemisphere covers 2/3 of its hull).
OPEN_PIECE_MIN_COVERAGE = 0.9

#: load_object refuses a mesh when faces that trimesh gives no normal
#: (edge cross product under its absolute ``tol.zero``, 1e-13: triangles under 5e-14 m^2,
#: as on finely tessellated micrometre meshes) carry more than this fraction of its area:
#: rays and inside tests pass through them. A few slivers on a real object carry ~1e-9.
NORMALLESS_AREA_MAX = 1e-6

#: A face is internal when points this far on both sides of its centroid
#: (relative to the mesh's largest extent) lie inside the pieces' solid; slits narrower than
#: this between united pieces are closed by growing the convex pieces by half of it. VHACD
#: pieces lie a little apart: in PyBullet's random_urdfs, slits under 1e-4 cover 12 % of
#: the plain union's area on average, slits between 1e-4 and 1e-3 only 0.2 % more.
INTERNAL_FACE_PROBE = 1e-4

#: A union whose faces include slivers by trimesh's absolute tolerances
#: (height under 1e-8 m, or no normal) is simplified by manifold3d, moving its surfaces by
#: at most this fraction of its largest extent (1 % and 10 % of it are tried first; the
#: slit closing grows pieces by 5e-5): two bars jittered by 1e-7 left up to 36 slivers on
#: a 6 cm L, and loading its mesh again opened it.
UNION_SLIVER_TOL = 1e-5

#: repair_mesh's fast path takes a closed, consistently wound mesh as
#: clean only when each body's volume exceeds this fraction of its largest extent cubed; a
#: smaller volume's sign could be round-off (trimesh sums it in another order), so such a
#: mesh takes the full repair instead. A 1 m rod 1 mm thick has 8e-7.
CLEAN_BODY_MIN_VOLUME = 1e-9

#: Weights below this fraction of the largest are zero when reading the support of an LP
#: vertex: dual simplex leaves exact zeros up to round-off (closure.balancing_support).
VERTEX_SUPPORT_TOL = 1e-9

#: linf_epsilon's default stop: the L-infinity bracket is exact when
#: ``upper - lower <= LINF_EXACT_RTOL * upper`` (qhull's facet offsets carry ~1e-14 error).
LINF_EXACT_RTOL = 1e-9

#: wrench_resistance reports alpha below this fraction of
#: ``max_force / |w_k|`` (one finger's limit over the task) as 0: Clarabel's interior point
#: approaches an optimum of 0 only to its own tolerance.
RESISTANCE_ZERO_TOL = 1e-7

#: A mesh gripper's finger may reach this far (metres) past its pad plane ``x = 0`` (the
#: round-off of a mesh file written in metres), and each of its meshes' bounding boxes is
#: at least this large along every axis (a flat pad has extent zero across it).
GRIPPER_MESH_SLACK = 1e-9

#: A probe point of a face counts as outside the other pieces when it is more than this
#: fraction of the probe step outside them (a hair beyond round-off): that face is the
#: wall of a slit between the pieces, closed before they are united.
SLIT_PROBE_MARGIN = 1e-9

#: A union of pieces must have a volume between the largest piece's and the sum of all,
#: within this relative slack (manifold3d's double-precision round-off); outside, the union
#: failed.
UNION_VOLUME_SLACK = 1e-6

#: narrowest_width leaves out of qhull a pairwise difference only when it lies deeper than
#: this fraction of the inner polytope's largest offset inside that polytope (built from
#: extreme differences, in whitened coordinates of condition <= 1e4): far above the
#: round-off of those coordinates (~1e-12), so no corner or facet point of the difference
#: body is ever dropped.
WIDTH_SCREEN_MARGIN = 1e-9
