"""The two frames of a grasp pose, object-from-BASE and object-from-TCP, and the conversion.

Pose convention (every module reads it from here)
-------------------------------------------------
A grasp pose is the 4x4 transform **object-from-gripper-base**: it maps points given in
the gripper's base frame into the object frame, as ACRONYM (Eppner et al., 2021) and
GraspGen (Murali et al., 2025) store their grasps. In the base frame:

- ``+z`` is the **approach** direction: the hand moves along ``+z`` towards the object; the
  fingers point along ``+z`` and the palm sits behind them (smaller ``z``).
- ``x`` is the **closing** axis: the two fingers sit at ``x = -w/2`` and ``x = +w/2`` (their
  inner faces, ``w`` the opening) and close towards ``x = 0``.
- ``y = z x x`` completes a right-handed frame (the finger pads' width lies along ``y``).
- The **origin is the gripper's base** (for the Franka hand, its flange, ``panda_hand``).
  The **grasp centre** (tool centre point, TCP) lies at ``(0, 0, tcp_offset)``: midway
  between the two inner finger faces, ``contact_depth`` behind the fingertips. A sampled
  grasp puts its two contacts at ``(-w/2, 0, tcp_offset)`` (contact 0) and
  ``(+w/2, 0, tcp_offset)`` (contact 1).

The centred (TCP) frame is ``pose @ translate(0, 0, tcp_offset)``: :func:`tcp_poses` and
:func:`base_poses` convert (``Grasps.tcp_poses`` applies it to sampled grasps). The
gripper's geometry in the base frame (boxes, meshes, the Franka defaults) is
:mod:`meshgrasp.gripper.parallel_jaw`, which re-exports both functions.

Validation
----------
:func:`check_poses` is the one check of a batch of poses that every public entry point
taking poses calls (files read, :func:`meshgrasp.evaluate.poses.evaluate_poses`,
:func:`meshgrasp.physics.simulate.simulate_grasps`): finite ``(n, 4, 4)`` rigid transforms whose
rotation is orthonormal with determinant +1 (within
:data:`meshgrasp.tolerances.POSE_ORTHONORMAL_TOL`); :func:`check_widths` checks jaw
openings. Their errors name the parameter (or file), the pose's index and what is wrong.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from meshgrasp.tolerances import POSE_ORTHONORMAL_TOL, WIDTH_SLACK

__all__ = ["base_poses", "check_poses", "check_widths", "tcp_poses"]


def _rotation_problem(rot: np.ndarray) -> str:
    """What is wrong with a finite 3x3 ``rot`` that is not a rotation, in a few words."""
    scales = np.linalg.svd(rot, compute_uv=False)
    if scales[0] <= POSE_ORTHONORMAL_TOL:
        return "rotation is zero"
    if scales[-1] <= POSE_ORTHONORMAL_TOL * scales[0]:
        return "rotation is singular (it flattens an axis to zero)"
    det = float(np.linalg.det(rot))
    if np.abs(scales - 1.0).max() <= POSE_ORTHONORMAL_TOL:
        return f"rotation is a reflection (determinant {det:.3g}, not +1)"
    reflected = ", and reflected" if det < 0 else ""
    if scales[0] - scales[-1] <= POSE_ORTHONORMAL_TOL * scales[0]:
        return f"rotation is not orthonormal (scaled by {scales[0]:.6g}{reflected})"
    shown = ", ".join(f"{v:.6g}" for v in scales)
    return f"rotation is not orthonormal (its axes are scaled by {shown}{reflected})"


def check_poses(poses: Any, name: str = "poses") -> np.ndarray:
    """``poses`` as ``(n, 4, 4)`` float64 rigid transforms, or a ValueError that says which
    pose is not one and why.

    Parameters
    ----------
    poses : (n, 4, 4) or (4, 4) array_like
        Object-from-base transforms, metres (a single ``(4, 4)`` gives ``n = 1``).
    name : str
        The parameter, or file and dataset, the poses came from: every message starts
        with it.

    Returns
    -------
    (n, 4, 4) float64
        A new array.

    Raises
    ------
    ValueError
        Not numeric, a wrong shape, a pose with NaN or infinity, a last row other than
        ``0 0 0 1``, or a rotation whose ``R^T R`` differs from ``I`` by more than
        :data:`~meshgrasp.tolerances.POSE_ORTHONORMAL_TOL` in an entry (scaled, sheared,
        singular, zero) or whose determinant is negative (a reflection). The message
        names the first such pose: ``"poses must be rigid transforms: pose 3: rotation
        is not orthonormal (scaled by 2)"``.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.frames import check_poses
    >>> check_poses(np.eye(4)).shape
    (1, 4, 4)
    >>> check_poses(np.stack([np.eye(4), np.diag([2.0, 2.0, 2.0, 1.0])]))
    Traceback (most recent call last):
    ...
    ValueError: poses must be rigid transforms: pose 1: rotation is not orthonormal (scaled by 2)
    """
    try:  # iscomplexobj reads the value as an array too (a Grasps fails there)
        complex_values = np.iscomplexobj(poses)  # type: ignore[arg-type]  # anything numpy reads
        arr = None if complex_values else np.array(poses, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a numeric (n, 4, 4) array, got "
                         f"{type(poses).__name__}") from None
    if arr is None:
        raise ValueError(f"{name} must be real, got complex values")
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[1:] != (4, 4):
        raise ValueError(f"{name} must have shape (n, 4, 4), got {np.shape(poses)}")
    finite = np.isfinite(arr).all(axis=(1, 2))
    if not finite.all():
        raise ValueError(f"{name} must be finite: pose {int(np.argmin(finite))} holds NaN "
                         "or infinity")
    row_error = np.abs(arr[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(axis=1, initial=0.0)
    if (row_error > POSE_ORTHONORMAL_TOL).any():
        i = int(np.argmax(row_error))
        row = " ".join(f"{v:.6g}" for v in arr[i, 3])
        raise ValueError(f"{name} must be homogeneous transforms with last row 0 0 0 1: "
                         f"pose {i} has {row}")
    rot = arr[:, :3, :3]
    error = np.abs(np.einsum("nji,njk->nik", rot, rot) - np.eye(3)).max(axis=(1, 2),
                                                                        initial=0.0)
    bad = (error > POSE_ORTHONORMAL_TOL) | (np.linalg.det(rot) < 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"{name} must be rigid transforms: pose {i}: "
                         f"{_rotation_problem(rot[i])}")
    return arr


def check_widths(widths: Any, count: int, name: str = "widths",
                 max_width: float | None = None) -> np.ndarray:
    """``widths`` as ``(count,)`` float64 jaw openings in ``[0, max_width]``, or a
    ValueError naming the pose and the value.

    Parameters
    ----------
    widths : (count,) array_like, metres
        One opening per pose.
    count : int
        The number of poses.
    name : str
        The parameter, or file and dataset, they came from.
    max_width : float, optional
        The gripper's largest opening, metres (widths up to
        :data:`~meshgrasp.tolerances.WIDTH_SLACK` beyond it pass: round-off).

    Returns
    -------
    (count,) float64

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.frames import check_widths
    >>> check_widths([0.02, np.nan], 2)
    Traceback (most recent call last):
    ...
    ValueError: widths must be finite: pose 1 has nan
    """
    try:
        arr = np.array(widths, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers, got {type(widths).__name__}") from None
    if arr.shape != (count,):
        raise ValueError(f"{name} must hold one width per pose ({count},), got shape "
                         f"{arr.shape}")
    finite = np.isfinite(arr)
    if not finite.all():
        i = int(np.argmin(finite))
        raise ValueError(f"{name} must be finite: pose {i} has {arr[i]}")
    if (arr < -WIDTH_SLACK).any():
        i = int(np.argmax(arr < -WIDTH_SLACK))
        raise ValueError(f"{name} must be >= 0 m: pose {i} has {arr[i]:.6g} m")
    if max_width is not None and (arr > max_width + WIDTH_SLACK).any():
        i = int(np.argmax(arr > max_width + WIDTH_SLACK))
        raise ValueError(f"{name} must be at most the gripper's max_width "
                         f"({max_width:.6g} m): pose {i} has {arr[i]:.6g} m")
    return arr


def _offsets(tcp_offset: Any, n: int) -> np.ndarray:
    off = np.asarray(tcp_offset, dtype=np.float64)
    if off.ndim > 1 or (off.ndim == 1 and len(off) != n) or not np.isfinite(off).all():
        raise ValueError(f"tcp_offset must be a finite float or an ({n},) array, got shape "
                         f"{off.shape}")
    return np.broadcast_to(off, (n,))


def tcp_poses(poses: Any, tcp_offset: Any) -> np.ndarray:
    """Object-from-TCP (centred) frames of object-from-base ``poses``.

    ``tcp = pose @ translate(0, 0, tcp_offset)``: same rotation, origin moved by
    ``tcp_offset`` along the pose's ``+z`` (approach) axis, to the grasp centre.

    Parameters
    ----------
    poses : (n, 4, 4) or (4, 4) float64
        Object-from-base transforms, metres.
    tcp_offset : float or (n,) float64, metres
        The gripper's ``tcp_offset`` (one per pose, or one for all).

    Returns
    -------
    (n, 4, 4) or (4, 4) float64
        Object-from-TCP transforms (the shape of ``poses``).

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.frames import tcp_poses
    >>> tcp_poses(np.eye(4), 0.1)[:3, 3]  # the grasp centre, 0.1 m along the approach axis
    array([0. , 0. , 0.1])
    """
    p = np.asarray(poses, dtype=np.float64)
    if p.shape[-2:] != (4, 4) or p.ndim not in (2, 3):
        raise ValueError(f"poses must have shape (n, 4, 4) or (4, 4), got {p.shape}")
    flat = p.reshape(-1, 4, 4)
    off = _offsets(tcp_offset, len(flat))
    out = flat.copy()
    out[:, :3, 3] += off[:, None] * flat[:, :3, 2]
    return out.reshape(p.shape)


def base_poses(tcp: Any, tcp_offset: Any) -> np.ndarray:
    """Object-from-base transforms of object-from-TCP frames ``tcp`` (inverse of
    :func:`tcp_poses`): ``base = tcp @ translate(0, 0, -tcp_offset)``.

    Parameters
    ----------
    tcp : (n, 4, 4) or (4, 4) float64
        Object-from-TCP transforms, metres.
    tcp_offset : float or (n,) float64, metres

    Returns
    -------
    (n, 4, 4) or (4, 4) float64

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.frames import base_poses, tcp_poses
    >>> pose = np.eye(4)
    >>> np.allclose(base_poses(tcp_poses(pose, 0.1034), 0.1034), pose)
    True
    """
    off = np.asarray(tcp_offset, dtype=np.float64)
    if not np.isfinite(off).all():
        raise ValueError("tcp_offset must be finite")
    return tcp_poses(tcp, -off)
