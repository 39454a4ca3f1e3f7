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
:mod:`meshgrasp.grippers`, which re-exports both functions.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["base_poses", "tcp_poses"]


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
    >>> from meshgrasp.poseframes import tcp_poses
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
    >>> from meshgrasp.poseframes import base_poses, tcp_poses
    >>> pose = np.eye(4)
    >>> np.allclose(base_poses(tcp_poses(pose, 0.1034), 0.1034), pose)
    True
    """
    off = np.asarray(tcp_offset, dtype=np.float64)
    if not np.isfinite(off).all():
        raise ValueError("tcp_offset must be finite")
    return tcp_poses(tcp, -off)
