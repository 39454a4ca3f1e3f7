"""URDF objects, read with yourdfpy: one link's geometry, mesh scales, origins and inertial.

:func:`read` turns a URDF file into an :class:`~meshgrasp.mesh.description.ObjectDescription`
(what :func:`meshgrasp.mesh.description.read_description` and so ``load_object`` use):

- the link: the one link with geometry (a URDF of several links with geometry is an
  articulated object, refused by name);
- its collision elements, or its visual elements when it has none
  (:mod:`meshgrasp.mesh.description` says why), each a ``<mesh filename scale>``, ``<box>``,
  ``<sphere>`` or ``<cylinder>`` at its ``<origin xyz rpy>``;
- its ``<inertial>``: ``<mass>``, the ``<origin>`` (centre of mass and the inertia's axes)
  and ``<inertia>``, rotated into the link's axes.

Mesh file names are resolved as ROS and PyBullet do: relative to the URDF's folder,
``package://PKG/PATH`` as ``PKG/PATH`` in the URDF's folder or a folder above it (else
``PATH`` beside the URDF), ``file://PATH`` as ``PATH``.
"""

from __future__ import annotations

import io
import logging
import pathlib
import re
from typing import Any

from meshgrasp.mesh._described import DescribedShape, ObjectDescription, check_scale

__all__ = ["read", "resolve_filename"]

logger = logging.getLogger(__name__)


def resolve_filename(name: str, urdf: pathlib.Path) -> str:
    """The absolute path of mesh file ``name`` of the URDF file ``urdf`` (see the module
    docstring); the first candidate when none exists (its reader then names it)."""
    folder = urdf.parent
    if name.startswith("file://"):
        candidates = [pathlib.Path(name[len("file://"):])]
    elif name.startswith("package://"):
        rest = pathlib.Path(name[len("package://"):])
        candidates = [parent / rest for parent in (folder, *folder.parents)]
        candidates.append(folder / pathlib.Path(*rest.parts[1:]))
    else:
        candidates = [folder / name]
    for candidate in candidates:
        if candidate.is_file():
            return str(candidate.resolve())
    return str(candidates[0].absolute())


def _load(path: pathlib.Path) -> Any:
    """The yourdfpy model of ``path``, without meshes or scene graphs."""
    try:
        import yourdfpy
    except ImportError as exc:  # pragma: no cover - a dependency of meshgrasp
        raise ImportError("reading URDF objects needs yourdfpy: pip install yourdfpy") \
            from exc
    # PyBullet's URDFs declare <?xml version="0.0" ?>, which lxml refuses (yourdfpy then
    # logs an error and parses again, leniently): the declaration says nothing we need
    data = re.sub(rb"^\s*<\?xml[^>]*\?>", b"", path.read_bytes(), count=1)
    try:
        return yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False,
                                  build_collision_scene_graph=False, load_meshes=False,
                                  load_collision_meshes=False, mesh_dir=str(path.parent))
    except Exception as exc:  # yourdfpy raises KeyError, TypeError, ... on bad elements
        raise ValueError(f"{path}: not a URDF yourdfpy can read ({type(exc).__name__}: "
                         f"{exc})") from exc


def _shape(element: Any, path: pathlib.Path, where: str) -> DescribedShape:
    """One ``<visual>`` or ``<collision>`` element as a shape."""
    import numpy as np

    origin = element.origin
    transform = np.eye(4) if origin is None else np.asarray(origin, dtype=np.float64)
    rows = tuple(tuple(float(v) for v in row) for row in transform)
    geometry = element.geometry
    if geometry is None:
        raise ValueError(f"{path}: {where} has no <geometry>")
    if geometry.mesh is not None:
        scale = geometry.mesh.scale
        scale = (1.0,) if scale is None else np.atleast_1d(scale).tolist()
        return DescribedShape("mesh", resolve_filename(geometry.mesh.filename, path),
                              scale=check_scale(scale, f"{path}: {where}'s mesh"),
                              transform=rows)
    if geometry.box is not None:
        size = tuple(float(v) for v in np.atleast_1d(geometry.box.size))
        kind = "box"
    elif geometry.sphere is not None:
        size, kind = (float(geometry.sphere.radius),), "sphere"
    elif geometry.cylinder is not None:
        size = (float(geometry.cylinder.radius), float(geometry.cylinder.length))
        kind = "cylinder"
    else:
        raise ValueError(f"{path}: {where} has no geometry meshgrasp reads (mesh, box, "
                         "sphere, cylinder)")
    if len(size) != (3 if kind == "box" else len(size)) or not all(
            np.isfinite(v) and v > 0 for v in size):
        raise ValueError(f"{path}: {where}'s {kind} must have finite dimensions > 0, got "
                         f"{size}")
    return DescribedShape(kind, None, size=size, transform=rows)


def read(path: pathlib.Path) -> ObjectDescription:
    """The object a URDF file describes (see the module docstring).

    Parameters
    ----------
    path : pathlib.Path
        An existing URDF file (absolute).

    Returns
    -------
    ObjectDescription

    Raises
    ------
    ValueError
        When yourdfpy cannot read it, no link or several links have geometry, or an
        element is malformed (a scale or size not > 0, geometry of no kind read here).
    """
    import numpy as np

    robot = _load(path).robot
    with_geometry = [link for link in robot.links if link.collisions or link.visuals]
    if not with_geometry:
        raise ValueError(f"{path}: no link has geometry (<collision> or <visual>)")
    if len(with_geometry) > 1:
        names = ", ".join(repr(link.name) for link in with_geometry)
        raise ValueError(f"{path}: links {names} all have geometry; an object is one rigid "
                         "link (articulated objects are not supported)")
    link = with_geometry[0]
    geometry = "collision" if link.collisions else "visual"
    if geometry == "visual":
        logger.info("%s: link %r has no collision geometry; its visual geometry is the "
                    "object", path, link.name)
    elements = link.collisions if link.collisions else link.visuals
    shapes = tuple(_shape(e, path, f"link {link.name!r} {geometry} {i + 1}")
                   for i, e in enumerate(elements))
    mass: float | None = None
    center: tuple[float, float, float] | None = None
    inertia: tuple[tuple[float, float, float], ...] | None = None
    inertial = link.inertial
    if inertial is not None and inertial.mass is not None:
        mass = float(inertial.mass)
        if not (np.isfinite(mass) and mass >= 0):
            raise ValueError(f"{path}: link {link.name!r} has mass {inertial.mass!r}; it "
                             "must be finite and >= 0")
        if mass == 0:  # a static body: the physics check takes its default mass
            mass = None
        frame = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin)
        x, y, z = (float(v) for v in frame[:3, 3])
        center = (x, y, z)
        if inertial.inertia is not None:
            rotation = frame[:3, :3]
            tensor = rotation @ np.asarray(inertial.inertia, dtype=np.float64) @ rotation.T
            inertia = tuple((float(a), float(b), float(c)) for a, b, c in tensor)
    return ObjectDescription(file=str(path), format="urdf", body=str(link.name),
                             geometry=geometry, shapes=shapes, mass=mass,
                             center_of_mass=center if mass is not None else None,
                             inertia=inertia if mass is not None else None)
