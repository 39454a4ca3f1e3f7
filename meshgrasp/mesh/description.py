"""Objects from robot description files: a URDF (:mod:`meshgrasp.mesh.urdf`) or a simple
MJCF (:mod:`meshgrasp.mesh.mjcf`) read into one mesh with the mass the file states.

:func:`meshgrasp.mesh.load_object` reads a ``.urdf`` (or ``.xml`` / ``.mjcf``) file through
:func:`read_description`: the body's geometry (its meshes at their ``scale`` and
primitives), each placed by its origin in the body's frame, which is the object's frame;
its mass and, where they are physically possible for that geometry, its centre of mass and
inertia (:func:`described_mass_properties`).

Which geometry: the collision geometry, the visual geometry only when the body has no
collision geometry (a URDF that shows an object but gives a simulator nothing to collide
with). Grasps are contacts, and the collision geometry is what a simulator (PyBullet,
MuJoCo, Isaac) makes the fingers touch; PyBullet's duck draws ``duck.obj`` and collides
with ``duck_vhacd.obj``, its convex pieces (:func:`meshgrasp.mesh.repair_mesh` unites them).

The object-set listing (:mod:`meshgrasp.dataset.objectsets`) asks
:func:`described_mesh_files` which mesh files a description uses: they are its object's,
not objects of their own.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import pathlib
import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING, Any

from meshgrasp.mesh import mjcf, urdf
from meshgrasp.mesh._described import DescribedShape, ObjectDescription, check_scale

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

__all__ = ["DESCRIPTION_SUFFIXES", "FOLDER_DESCRIPTION_SUFFIXES", "DescribedShape",
           "Described", "ObjectDescription", "check_scale", "described_mass_properties",
           "described_mesh_files", "description_of", "inertia_problem", "is_description",
           "read_description", "root_tag"]

logger = logging.getLogger(__name__)

#: Files ``load_object`` reads as descriptions: URDF, and MJCF as ``.xml`` or ``.mjcf``
#: (an ``.xml`` file is a URDF or MJCF by its root element, ``<robot>`` or ``<mujoco>``).
DESCRIPTION_SUFFIXES = (".urdf", ".xml", ".mjcf")

#: Descriptions that folders and globs of an object set list as objects (``.xml`` is too
#: common a suffix to take every one for an object: name such files one by one).
FOLDER_DESCRIPTION_SUFFIXES = (".urdf",)


@dataclasses.dataclass(frozen=True, eq=False)
class Described:
    """A description read with its geometry: what :func:`read_description` returns.

    Attributes
    ----------
    description : ObjectDescription
    vertices : (n, 3) float64, metres, body frame
        Every shape's vertices, scaled and placed by its origin.
    faces : (m, 3) int64
        Triangles into ``vertices``.
    """

    description: ObjectDescription
    vertices: np.ndarray
    faces: np.ndarray


def root_tag(path: str | pathlib.Path) -> str:
    """The root element of an XML file (``robot`` for URDF, ``mujoco`` for MJCF).

    Raises
    ------
    ValueError
        When the file is not well-formed XML (the message names it and the parser's line).
    """
    try:
        return ET.parse(path).getroot().tag
    except ET.ParseError as exc:
        raise ValueError(f"{path}: not a valid XML description file ({exc})") from None


def is_description(path: str | os.PathLike) -> bool:
    """Whether ``load_object`` reads ``path`` as a description (by its suffix)."""
    return pathlib.Path(path).suffix.lower() in DESCRIPTION_SUFFIXES


def _reader(path: pathlib.Path) -> Any:
    """The module that reads ``path``: :mod:`~meshgrasp.mesh.urdf` or ``mjcf``."""
    tag = root_tag(path)
    if tag == "robot":
        return urdf
    if tag == "mujoco":
        return mjcf
    raise ValueError(f"{path}: a description file's root element must be <robot> (URDF) "
                     f"or <mujoco> (MJCF), got <{tag}>")


def read_description(path: str | os.PathLike) -> Described:
    """Read a URDF or MJCF object: its description and its geometry in metres.

    Parameters
    ----------
    path : str or path-like
        A ``.urdf`` file, or an ``.xml`` / ``.mjcf`` file holding a URDF or an MJCF model.

    Returns
    -------
    Described

    Raises
    ------
    FileNotFoundError
        When ``path``, or a mesh file it names, does not exist (the message names both).
    ValueError
        When the file is not a description meshgrasp reads as one object: malformed
        XML, not URDF or MJCF, no geometry, geometry on more than one link or body
        (articulated objects), a scale that is not positive, or (MJCF) a construct the
        simple reader does not support, named in the message.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp.mesh.description import read_description
    >>> urdf = '''<robot name="brick"><link name="brick">
    ...   <inertial><mass value="0.3"/></inertial>
    ...   <collision><geometry><box size="0.05 0.04 0.1"/></geometry></collision>
    ... </link></robot>'''
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "brick.urdf"
    ...     _ = path.write_text(urdf)
    ...     read = read_description(path)
    >>> import numpy as np
    >>> read.description.mass, read.description.geometry
    (0.3, 'collision')
    >>> np.ptp(read.vertices, axis=0).round(3)
    array([0.05, 0.04, 0.1 ])
    """
    description = description_of(path)
    vertices, faces = _shape_arrays(description)
    return Described(description=description, vertices=vertices, faces=faces)


def description_of(path: str | os.PathLike) -> ObjectDescription:
    """What a description file says (mass, shapes, ...) without reading its meshes; the
    errors of :func:`read_description` for the file itself."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"description file not found: {str(path)!r}")
    description: ObjectDescription = _reader(path).read(path.resolve())
    return description


def described_mesh_files(path: str | os.PathLike) -> tuple[str, ...]:
    """Every mesh file (absolute paths) a description file names, visual ones included.

    An object set lists a folder's ``.urdf`` files as objects and these files as theirs,
    not as objects of their own (PyBullet's duck draws ``duck.obj`` and collides with
    ``duck_vhacd.obj``: neither is an object beside ``duck_vhacd.urdf``). Read from the XML
    alone; a file that cannot be read names none (it fails alone, with its reason, when
    its object is loaded).
    """
    path = pathlib.Path(path)
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        logger.debug("%s: no mesh files listed (%s)", path, exc)
        return ()
    if root.tag == "robot":
        names = [m.get("filename") for m in root.iter("mesh")]
        files = [urdf.resolve_filename(n, path.absolute()) for n in names if n]
    elif root.tag == "mujoco":
        folder = mjcf.mesh_folder(root, path)
        files = [str(folder / str(m.get("file"))) for m in root.iter("mesh") if m.get("file")]
    else:
        return ()
    return tuple(dict.fromkeys(str(pathlib.Path(f).resolve()) for f in files))


def _shape_arrays(description: ObjectDescription) -> tuple[np.ndarray, np.ndarray]:
    """All shapes' (vertices, faces), scaled and placed in the body frame."""
    import numpy as np

    vs, fs, offset = [], [], 0
    for shape in description.shapes:
        v, f = _shape_mesh(shape, description)
        transform = np.asarray(shape.transform, dtype=np.float64)
        v = (v * np.asarray(shape.scale)) @ transform[:3, :3].T + transform[:3, 3]
        vs.append(v)
        fs.append(f + offset)
        offset += len(v)
    return np.vstack(vs), np.vstack(fs)


def _shape_mesh(shape: DescribedShape,
                description: ObjectDescription) -> tuple[np.ndarray, np.ndarray]:
    """A shape's raw (vertices, faces) in its own frame, before its scale."""
    import numpy as np
    import trimesh

    if shape.kind == "box":
        mesh = trimesh.creation.box(extents=shape.size)
    elif shape.kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=shape.size[0])
    elif shape.kind == "cylinder":
        mesh = trimesh.creation.cylinder(radius=shape.size[0], height=shape.size[1],
                                         sections=32)
    elif shape.kind == "capsule":
        mesh = trimesh.creation.capsule(radius=shape.size[0], height=shape.size[1],
                                        count=(32, 32))
    else:
        assert shape.file is not None
        if not pathlib.Path(shape.file).is_file():
            raise FileNotFoundError(f"{description.file}: the {description.geometry} mesh "
                                    f"{shape.file!r} of {description.body!r} is not found")
        try:
            # process=False: load_object's checks see the file's own vertices and faces
            mesh = trimesh.load(shape.file, process=False, force="mesh")
        except Exception as exc:  # trimesh raises many types on unreadable files
            raise ValueError(f"{description.file}: could not read its mesh {shape.file!r} "
                             f"({type(exc).__name__}: {exc})") from exc
        if not isinstance(mesh, trimesh.Trimesh):
            raise ValueError(f"{description.file}: its mesh {shape.file!r} holds no "
                             "triangles")
    return (np.asarray(mesh.vertices, dtype=np.float64),
            np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3))


#: Relative slack of the physical checks on a stated inertia (rounding in the file).
_INERTIA_SLACK = 1e-6


def inertia_problem(mass: float, center: np.ndarray, inertia: np.ndarray,
                    vertices: np.ndarray) -> str | None:
    """Why a stated inertia cannot be that of a body of ``mass`` with these vertices.

    A rigid body's inertia about its centre of mass is symmetric with positive principal
    moments, each at most the sum of the other two (the triangle inequality), and none
    above ``mass * R**2`` where ``R`` is the largest distance from the centre of mass to
    the body (all its mass lies within ``R``); the centre of mass lies inside the body's
    bounding box. PyBullet's random objects state ``ixx = iyy = 1, izz = 0`` kg m^2 for
    0.1 kg objects a few centimetres across: none of that holds.

    Returns
    -------
    str or None
        The first rule broken, in words; None when the inertia is possible.
    """
    import numpy as np

    if not np.all(np.isfinite(inertia)) or not np.allclose(inertia, inertia.T, rtol=0,
                                                           atol=1e-12):
        return "it is not a finite symmetric matrix"
    moments = np.linalg.eigvalsh(inertia)
    scale = max(float(moments.max()), 1e-300)
    if moments.min() <= 0:
        return f"its principal moments {_fmt(moments)} are not all positive"
    if moments[0] + moments[1] < moments[2] * (1 - _INERTIA_SLACK):
        return (f"its principal moments {_fmt(moments)} break the triangle inequality "
                "(each at most the sum of the other two)")
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    span = float((high - low).max())
    if np.any(center < low - _INERTIA_SLACK * span) or np.any(center > high + _INERTIA_SLACK
                                                              * span):
        return f"its centre of mass {_fmt(center)} m lies outside the mesh's bounding box"
    reach = float(np.linalg.norm(vertices - center, axis=1).max())
    bound = mass * reach**2
    if scale > bound * (1 + _INERTIA_SLACK):
        return (f"its largest principal moment {scale:.3g} kg m^2 exceeds mass x reach^2 "
                f"= {bound:.3g} kg m^2, the most a {mass:g} kg body {reach:.3g} m from its "
                "centre of mass to its farthest point can have")
    return None


def _fmt(values: Any) -> str:
    return "(" + ", ".join(f"{float(v):.3g}" for v in values) + ")"


def described_mass_properties(description: ObjectDescription, vertices: np.ndarray,
                              scale: float = 1.0
                              ) -> tuple[float | None, np.ndarray | None, np.ndarray | None]:
    """The mass, centre of mass and inertia an object takes from its description.

    Parameters
    ----------
    description : ObjectDescription
    vertices : (n, 3) float64, metres
        The object's vertices (after ``scale``).
    scale : float
        The factor load_object applied on top of the file's own scales: the stated centre
        of mass scales with it, the inertia with its square (the same mass, larger).

    Returns
    -------
    mass : float or None, kg
        The stated mass (None: none stated).
    center_of_mass : (3,) float64 or None, metres
        The stated centre of mass when the stated inertia is used, else None (the mesh's).
    inertia : (3, 3) float64 or None, kg m^2
        The stated inertia (about ``center_of_mass``, object axes) when it is physically
        possible for the mesh (:func:`inertia_problem`); None otherwise, with a logged
        note: the physics check then takes the mesh's inertia at the stated mass, as
        PyBullet does unless told to use the file's (``URDF_USE_INERTIA_FROM_FILE``).
    """
    import numpy as np

    mass = description.mass
    if mass is None or description.inertia is None:
        return mass, None, None
    center = np.asarray(description.center_of_mass or (0.0, 0.0, 0.0)) * scale
    inertia = np.asarray(description.inertia, dtype=np.float64) * scale**2
    problem = inertia_problem(mass, center, inertia, np.asarray(vertices))
    if problem is not None:
        logger.info("%s: the stated inertia of %r is not used: %s; the physics check takes "
                    "the mesh's inertia at the stated %g kg (as PyBullet does by default)",
                    description.file, description.body, problem, mass)
        return mass, None, None
    return mass, center, inertia
