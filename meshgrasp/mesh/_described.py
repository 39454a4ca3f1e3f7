"""The records of a robot description file (private; public in
:mod:`meshgrasp.mesh.description`): what :mod:`meshgrasp.mesh.urdf` and
:mod:`meshgrasp.mesh.mjcf` read a file into."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

__all__ = ["DescribedShape", "ObjectDescription", "check_scale"]


@dataclasses.dataclass(frozen=True)
class DescribedShape:
    """One piece of a body's geometry, as the file states it.

    Attributes
    ----------
    kind : {"mesh", "box", "sphere", "cylinder", "capsule"}
    file : str or None
        Absolute path of the mesh file (``kind="mesh"``), as the description resolves it.
    scale : (3,) tuple of float
        The mesh's scale attribute (1 1 1 when none), per axis.
    size : tuple of float
        A primitive's dimensions in metres: box full extents (3), sphere radius (1),
        cylinder and capsule radius and length of the axis (2, the capsule's without its
        caps); empty for a mesh.
    transform : (4, 4) tuple of tuples
        The piece's origin: body-from-piece, metres.
    """

    kind: str
    file: str | None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    size: tuple[float, ...] = ()
    transform: tuple[tuple[float, ...], ...] = ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0),
                                                (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))


@dataclasses.dataclass(frozen=True)
class ObjectDescription:
    """What a description file says about an object (before its mesh is read).

    Attributes
    ----------
    file : str
        Absolute path of the description file.
    format : {"urdf", "mjcf"}
    body : str
        The link (URDF) or body (MJCF) the object is.
    geometry : {"collision", "visual"}
        Which of the body's geometry the mesh is (see the module docstring).
    shapes : tuple of DescribedShape
        The pieces, in the file's order.
    mass : float or None, kg
        The stated mass; None when the file states none (or zero: a static body).
    center_of_mass : (3,) tuple of float or None, metres
        The stated centre of mass in the body frame (the inertial origin).
    inertia : (3, 3) tuple of tuples or None, kg m^2
        The stated inertia about ``center_of_mass``, body-frame axes (the inertial frame's
        rotation applied).
    """

    file: str
    format: str
    body: str
    geometry: str
    shapes: tuple[DescribedShape, ...]
    mass: float | None = None
    center_of_mass: tuple[float, float, float] | None = None
    inertia: tuple[tuple[float, float, float], ...] | None = None

    @property
    def mesh_files(self) -> tuple[str, ...]:
        """The mesh files of its shapes (absolute), in order, each once."""
        return tuple(dict.fromkeys(s.file for s in self.shapes if s.file is not None))

    @property
    def mesh_scale(self) -> tuple[float, float, float] | None:
        """The scale all its meshes share, None when they differ or there is no mesh."""
        scales = {s.scale for s in self.shapes if s.kind == "mesh"}
        return scales.pop() if len(scales) == 1 else None


def check_scale(values: Any, where: str) -> tuple[float, float, float]:
    """A mesh scale attribute (one value or three) as three positive floats."""
    try:
        scale = [float(v) for v in values]
    except (TypeError, ValueError):
        raise ValueError(f"{where}: scale must be one or three numbers, got {values!r}") \
            from None
    if len(scale) == 1:
        scale = scale * 3
    if len(scale) != 3 or not all(math.isfinite(v) and v > 0 for v in scale):
        raise ValueError(f"{where}: scale must be one or three finite numbers > 0, got "
                         f"{values!r}")
    return (scale[0], scale[1], scale[2])
