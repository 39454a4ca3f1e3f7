"""One contact grasp scored from its points and normals: what ``meshgrasp evaluate FILE``
reports (force closure, Ferrari–Canny epsilon, its signed form, the hull volume and, with
friction in 3-D, the verdict on the true Coulomb cones)."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["contact_report"]


def contact_report(points: Any, normals: Any, *, friction: Any = 0.0, torsion: float = 0.0,
                   num_edges: int = 8, center: Any = None,
                   characteristic_length: float = 1.0) -> dict[str, Any]:
    """The statics of one contact set, as plain numbers.

    Parameters
    ----------
    points : (m, 3) or (m, 2) float64, metres
        Contact points.
    normals : (m, 3) or (m, 2) float64
        Contact normals, pointing into the object.
    friction : float or (m,) float64
        Coulomb coefficients (0: frictionless).
    torsion : float, metres
        Soft-finger torsion coefficient (3-D only).
    num_edges : int
        Edges of each linearized friction cone.
    center : (3,) or (2,) float64, metres, optional
        Torque reference point (the centre of mass); default the origin, as
        :func:`meshgrasp.wrench_matrix` takes it.
    characteristic_length : float, metres
        Divides torques so that forces and torques compare.

    Returns
    -------
    dict
        ``contacts``, ``wrench_matrix_shape``, ``force_closure``, ``epsilon``,
        ``signed_epsilon``, ``volume``, ``friction``, ``torsion``, ``num_edges`` and, with
        friction in 3-D, ``force_closure_exact_cones``. JSON-ready (Python scalars).

    Examples
    --------
    >>> r = contact_report([[1.0, 0, 0], [-1.0, 0, 0]], [[-1.0, 0, 0], [1.0, 0, 0]],
    ...                    friction=0.5, torsion=0.1)
    >>> r["force_closure"], r["force_closure_exact_cones"], r["wrench_matrix_shape"]
    (True, True, [6, 32])
    """
    from meshgrasp.statics.closure import is_force_closure
    from meshgrasp.statics.closure_exact import is_force_closure_exact
    from meshgrasp.statics.quality import epsilon_quality, volume_quality
    from meshgrasp.statics.wrench import wrench_matrix

    points, normals = np.asarray(points, float), np.asarray(normals, float)
    options = {"friction": friction, "torsion": torsion, "num_edges": num_edges}
    frame = {"center": center, "characteristic_length": characteristic_length}
    W = wrench_matrix(points, normals, **options, **frame)
    result: dict[str, Any] = {
        "contacts": len(points),
        "wrench_matrix_shape": list(W.shape),
        "force_closure": bool(is_force_closure(W)),
        "epsilon": float(epsilon_quality(W)),
        "signed_epsilon": float(epsilon_quality(W, signed=True)),
        "volume": float(volume_quality(W)),
        **options,
    }
    if points.shape[-1] == 3 and np.any(np.asarray(friction) > 0):
        result["force_closure_exact_cones"] = bool(is_force_closure_exact(
            points, normals, friction=friction, torsion=torsion, **frame))
    return result
