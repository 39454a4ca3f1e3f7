"""Simple MJCF objects: one body's geoms, its mesh assets' scales and its inertial.

:func:`read` turns a MuJoCo model file into an
:class:`~meshgrasp.mesh.description.ObjectDescription`. "Simple" means what an object file
usually holds, read here without MuJoCo:

- one ``<body>`` with geoms (the object; its frame is the object's frame, its own
  ``pos``/``quat`` in the world ignored), or, when no body has any, the geoms of
  ``<worldbody>``;
- geoms of ``type`` mesh (``mesh=`` names a ``<mesh file scale>`` asset, its file relative
  to ``<compiler meshdir>``, else ``assetdir``, else the model's folder), box, sphere,
  cylinder or capsule, each at ``pos`` with ``quat`` (w x y z) or ``euler`` (``<compiler
  angle eulerseq>`` honoured);
- the collision geoms (not ``contype="0" conaffinity="0"``), the others only when none
  collides;
- ``<inertial pos quat mass diaginertia|fullinertia>``.

Anything else that would change the geometry (``<include>``, defaults or classes for geoms
or meshes, ``fromto``, ``axisangle``/``xyaxes``/``zaxis``, meshes given inline, several
bodies with geoms) is refused with a message naming it: load such a model's mesh directly.
"""

from __future__ import annotations

import math
import pathlib
import xml.etree.ElementTree as ET
from typing import Any

from meshgrasp.mesh._described import DescribedShape, ObjectDescription, check_scale

__all__ = ["mesh_folder", "read"]

_ORIENTATIONS_REFUSED = ("axisangle", "xyaxes", "zaxis")


def _numbers(element: ET.Element, name: str, count: int | None, path: pathlib.Path,
             default: tuple[float, ...] | None = None) -> tuple[float, ...]:
    text = element.get(name)
    if text is None:
        if default is None:
            raise ValueError(f"{path}: <{element.tag}> needs a {name!r} attribute")
        return default
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        raise ValueError(f"{path}: <{element.tag}> {name}={text!r} is not numbers") from None
    if (count is not None and len(values) != count) or not all(map(math.isfinite, values)):
        raise ValueError(f"{path}: <{element.tag}> {name}={text!r} must be "
                         f"{count or 'some'} finite numbers")
    return values


def _refuse_unsupported(root: ET.Element, path: pathlib.Path) -> None:
    if root.find(".//include") is not None:
        raise ValueError(f"{path}: <include> is not supported by meshgrasp's simple MJCF "
                         "reader; load the object's mesh file instead")
    for default in root.iter("default"):
        for child in default:
            if child.tag in ("geom", "mesh"):
                raise ValueError(f"{path}: <default> settings for <{child.tag}> are not "
                                 "supported by meshgrasp's simple MJCF reader; write them "
                                 "on each element")
    for element in root.iter():
        if element.get("class") is not None or element.get("childclass") is not None:
            if element.tag in ("geom", "mesh", "body"):
                raise ValueError(f"{path}: classes (<{element.tag} class=...>) are not "
                                 "supported by meshgrasp's simple MJCF reader")


def _rotation(element: ET.Element, compiler: ET.Element | None,
              path: pathlib.Path) -> Any:
    """The (3, 3) rotation of ``element``'s ``quat`` or ``euler`` (identity without)."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    for name in _ORIENTATIONS_REFUSED:
        if element.get(name) is not None:
            raise ValueError(f"{path}: <{element.tag}> {name}= is not supported by "
                             "meshgrasp's simple MJCF reader (use quat or euler)")
    if element.get("quat") is not None:
        w, x, y, z = _numbers(element, "quat", 4, path)
        if not math.hypot(w, x, y, z) > 0:
            raise ValueError(f"{path}: <{element.tag}> quat must not be zero")
        return Rotation.from_quat([x, y, z, w]).as_matrix()
    if element.get("euler") is not None:
        angles = np.asarray(_numbers(element, "euler", 3, path))
        angle = "degree" if compiler is None else compiler.get("angle", "degree")
        if angle == "degree":
            angles = np.radians(angles)
        seq = "xyz" if compiler is None else compiler.get("eulerseq", "xyz")
        # MuJoCo: lower case rotates with the frame (intrinsic); scipy: upper case does
        return Rotation.from_euler(seq.swapcase(), angles).as_matrix()
    return np.eye(3)


def _transform(element: ET.Element, compiler: ET.Element | None,
               path: pathlib.Path) -> tuple[tuple[float, ...], ...]:
    import numpy as np

    matrix = np.eye(4)
    matrix[:3, :3] = _rotation(element, compiler, path)
    matrix[:3, 3] = _numbers(element, "pos", 3, path, default=(0.0, 0.0, 0.0))
    return tuple(tuple(float(v) for v in row) for row in matrix)


def mesh_folder(root: ET.Element, path: pathlib.Path) -> pathlib.Path:
    """The folder the mesh assets of model ``root`` (read from ``path``) are relative to:
    ``<compiler meshdir>``, else ``assetdir``, else the model's own folder."""
    folder = path.absolute().parent
    compiler = root.find("compiler")
    sub = None if compiler is None else (compiler.get("meshdir") or compiler.get("assetdir"))
    return folder / sub if sub else folder


def _mesh_assets(root: ET.Element, compiler: ET.Element | None,
                 path: pathlib.Path) -> dict[str, tuple[str, tuple[float, float, float]]]:
    """``{name: (absolute file, scale)}`` of the model's ``<mesh>`` assets."""
    folder = mesh_folder(root, path)
    assets = {}
    for asset in root.iter("asset"):
        for mesh in asset.iter("mesh"):
            file = mesh.get("file")
            if file is None:
                raise ValueError(f"{path}: <mesh name={mesh.get('name')!r}> has no file "
                                 "(meshes given inline are not supported)")
            name = mesh.get("name") or pathlib.Path(file).stem
            scale = check_scale(_numbers(mesh, "scale", None, path, default=(1.0,)),
                                f"{path}: <mesh name={name!r}>")
            assets[name] = (str((folder / file).absolute()), scale)
    return assets


def _shape(geom: ET.Element, assets: dict[str, tuple[str, tuple[float, float, float]]],
           compiler: ET.Element | None, path: pathlib.Path) -> DescribedShape:
    if geom.get("fromto") is not None:
        raise ValueError(f"{path}: <geom fromto=...> is not supported by meshgrasp's simple "
                         "MJCF reader (use pos and quat)")
    kind = geom.get("type") or ("mesh" if geom.get("mesh") is not None else "sphere")
    transform = _transform(geom, compiler, path)
    if kind == "mesh":
        name = geom.get("mesh")
        if name not in assets:
            raise ValueError(f"{path}: <geom mesh={name!r}> names no <mesh> asset")
        file, scale = assets[name]
        return DescribedShape("mesh", file, scale=scale, transform=transform)
    counts = {"box": 3, "sphere": 1, "cylinder": 2, "capsule": 2}
    if kind not in counts:
        raise ValueError(f"{path}: <geom type={kind!r}> is not read by meshgrasp (mesh, box, "
                         "sphere, cylinder, capsule)")
    size = _numbers(geom, "size", None, path)[:counts[kind]]
    if len(size) != counts[kind] or not all(v > 0 for v in size):
        raise ValueError(f"{path}: <geom type={kind!r}> size must be {counts[kind]} numbers "
                         f"> 0, got {geom.get('size')!r}")
    # MJCF sizes are half extents and half lengths
    dims = {"box": tuple(2 * v for v in size), "sphere": size,
            "cylinder": (size[0], 2 * size[1]), "capsule": (size[0], 2 * size[1])}[kind]
    return DescribedShape(kind, None, size=dims, transform=transform)


def _collides(geom: ET.Element) -> bool:
    return not (geom.get("contype") == "0" and geom.get("conaffinity") == "0")


def _inertial(body: ET.Element, compiler: ET.Element | None, path: pathlib.Path
              ) -> tuple[float | None, tuple[float, float, float] | None,
                         tuple[tuple[float, float, float], ...] | None]:
    """(mass, centre of mass, inertia in body axes) of ``body``'s ``<inertial>``."""
    import numpy as np

    inertial = body.find("inertial")
    if inertial is None:
        return None, None, None
    (mass,) = _numbers(inertial, "mass", 1, path)
    if mass < 0:
        raise ValueError(f"{path}: <inertial> mass must be >= 0, got {mass:g}")
    if mass == 0:
        return None, None, None
    transform = np.asarray(_transform(inertial, compiler, path))
    x, y, z = (float(v) for v in transform[:3, 3])
    if inertial.get("fullinertia") is not None:
        xx, yy, zz, xy, xz, yz = _numbers(inertial, "fullinertia", 6, path)
        tensor = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    elif inertial.get("diaginertia") is not None:
        tensor = np.diag(_numbers(inertial, "diaginertia", 3, path))
    else:
        return float(mass), (x, y, z), None
    rotation = transform[:3, :3]
    tensor = rotation @ tensor @ rotation.T
    return float(mass), (x, y, z), tuple((float(a), float(b), float(c)) for a, b, c in tensor)


def read(path: pathlib.Path) -> ObjectDescription:
    """The object a simple MJCF file describes (see the module docstring).

    Parameters
    ----------
    path : pathlib.Path
        An existing MJCF file (absolute) whose root element is ``<mujoco>``.

    Returns
    -------
    ObjectDescription

    Raises
    ------
    ValueError
        When the model is not simple (see the module docstring) or an element is
        malformed; the message names the file and the element.
    """
    root = ET.parse(path).getroot()
    _refuse_unsupported(root, path)
    compiler = root.find("compiler")
    world = root.find("worldbody")
    if world is None:
        raise ValueError(f"{path}: the model has no <worldbody>")
    bodies = [b for b in world.iter("body") if b.findall("geom")]
    if len(bodies) > 1:
        names = ", ".join(repr(b.get("name", "?")) for b in bodies)
        raise ValueError(f"{path}: bodies {names} all have geoms; an object is one rigid "
                         "body (several are not supported)")
    body = bodies[0] if bodies else world
    geoms = body.findall("geom")
    if not geoms:
        raise ValueError(f"{path}: no body has geoms")
    colliding = [g for g in geoms if _collides(g)]
    geometry = "collision" if colliding else "visual"
    assets = _mesh_assets(root, compiler, path)
    shapes = tuple(_shape(g, assets, compiler, path) for g in (colliding or geoms))
    mass, center, inertia = _inertial(body, compiler, path)
    return ObjectDescription(file=str(path), format="mjcf",
                             body=body.get("name", "world" if body is world else "body"),
                             geometry=geometry, shapes=shapes, mass=mass,
                             center_of_mass=center, inertia=inertia)
