"""Graspable objects: a validated, repaired mesh in metres with its mass properties.

``load_object`` turns a mesh file or a ``trimesh.Trimesh`` into a :class:`GraspObject`.
"""

from __future__ import annotations

import dataclasses
import logging
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

    from meshgrasp.collision import ObjectCollision

logger = logging.getLogger(__name__)


@dataclasses.dataclass(frozen=True, eq=False)
class GraspObject:
    """A rigid object ready for grasp sampling.

    Attributes
    ----------
    mesh : trimesh.Trimesh
        The repaired outer surface, metres, object frame (merged seams, consistent
        outward winding, overlapping pieces united).
    center_of_mass : (3,) float64, metres
        Volume centroid for a watertight mesh, area centroid of the surface otherwise.
    characteristic_length : float, metres
        Largest distance from ``center_of_mass`` to a mesh vertex (GraspIt!'s convention);
        torques in wrench matrices are divided by it.
    parts : tuple of trimesh.Trimesh
        Convex parts (CoACD output when decomposed, else the convex hull).
    collision : ObjectCollision
        python-fcl geometry of the surface and the parts, built once.
    scale : float
        Factor applied to the source's coordinates at load time (source units to metres).
    source : str or None
        Where the mesh came from (a path), None for an in-memory mesh.
    name : str
        A short name (file stem, or ``"mesh"``).
    watertight : bool
        Whether ``mesh`` is a closed manifold; False means the centre of mass is the
        surface (area) centroid.
    center_of_mass_method : {"volume", "surface"}
        How ``center_of_mass`` was computed.
    """

    mesh: trimesh.Trimesh
    center_of_mass: np.ndarray
    characteristic_length: float
    parts: tuple[trimesh.Trimesh, ...]
    collision: ObjectCollision
    scale: float = 1.0
    source: str | None = None
    name: str = "mesh"
    watertight: bool = True
    center_of_mass_method: str = "volume"


def load_object(source: Any, *, scale: float = 1.0, decompose: bool = False,
                cache_dir: Any = None, **decompose_options: Any) -> GraspObject:
    """Load, validate and repair a mesh; see the objects issue for the full contract."""
    raise NotImplementedError("load_object is being written")
