"""Graspable objects: a validated, repaired mesh in metres with its mass properties.

``load_object`` turns a mesh file or a ``trimesh.Trimesh`` into a :class:`GraspObject`:
it reads the source, validates it, scales it, has :func:`meshgrasp.mesh.repair.repair_mesh`
repair it, and computes the centre of mass and characteristic length. The convex parts
(the hull, unless decomposed) and the collision geometry are made on first use: a
million-face scan then loads in about the time trimesh takes to read it and check it is
watertight (benchmarks/load.py).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import logging
import os
import pathlib
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import check_positive
from meshgrasp.mesh._scene_check import check_not_a_scene
from meshgrasp.mesh.collision import ObjectCollision
from meshgrasp.mesh.convex_parts import decompose as run_decompose
from meshgrasp.mesh.description import (
    Described,
    ObjectDescription,
    described_mass_properties,
    is_description,
    read_description,
)
from meshgrasp.mesh.repair import check_face_sizes, repair_with_findings
from meshgrasp.mesh.sizes import size_hint

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

__all__ = ["GraspObject", "load_object"]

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
        Volume centroid for a watertight mesh, area centroid of the surface otherwise; the
        centre of mass a description file states, when its inertia is used (``inertia``).
    characteristic_length : float, metres
        Largest distance from ``center_of_mass`` to a mesh vertex (GraspIt!'s convention);
        torques in wrench matrices are divided by it.
    parts : tuple of trimesh.Trimesh
        Convex parts (CoACD output when decomposed, else the convex hull; empty, with a
        logged warning, when the hull is flat). The hull is computed on first access
        (seconds for a million faces) and kept.
    collision : ObjectCollision
        python-fcl geometry of the surface (and, for an open mesh, of the parts), made on
        first access and kept; its fcl BVH is built by the first query. A watertight mesh
        decides "inside" by ray parity (``solid="contains"``), so its collision geometry
        holds no parts and needs no hull.
    scale : float
        Factor applied to the source's coordinates at load time (source units to metres).
    source : str or None
        Where the mesh came from (a path), None for an in-memory mesh.
    name : str
        A short name (file stem, or ``"mesh"``).
    watertight : bool
        Whether ``mesh`` is a closed manifold; False means the centre of mass is the
        surface (area) centroid.
    center_of_mass_method : {"volume", "surface", "file"}
        How ``center_of_mass`` was computed (``"file"``: stated by the description file).
    repairs : tuple of str
        What load_object changed, in order (see :mod:`meshgrasp.mesh.repair`):
        ``"merged_vertices"`` (seams), ``"dropped_degenerate_faces"``,
        ``"dropped_duplicate_faces"`` (repeated faces, before pieces are looked for),
        ``"closed_open_pieces"`` (open convex pieces replaced by their hulls),
        ``"united_pieces"`` (manifold3d union),
        ``"closed_gaps"`` (slits narrower than ``tolerances.INTERNAL_FACE_PROBE`` between
        pieces closed by growing the convex pieces by half of it),
        ``"removed_internal_faces"`` (the union was impossible: the parts of faces inside
        other pieces cut away, the mesh left open), ``"dropped_duplicate_faces"``,
        ``"fixed_winding"``. Empty for a clean mesh.
    decomposition : tuple of trimesh.Trimesh or None
        The CoACD parts when the object was decomposed (``load_object(decompose=True)``),
        else None (the parts are then the convex hull).
    description : ObjectDescription or None
        What the URDF or MJCF file the object was read from says
        (:mod:`meshgrasp.mesh.description`: the file, link, geometry used, mesh files and
        their scales); None for a mesh file or an in-memory mesh.
    mass : float or None, kg
        The mass the description states (the physics check's default mass); None without.
    inertia : (3, 3) float64 or None, kg m^2
        The inertia the description states, about ``center_of_mass``, object-frame axes,
        when it is physically possible for the mesh
        (:func:`meshgrasp.mesh.description.inertia_problem`); None otherwise (the physics
        check then takes the mesh's at ``mass``).

    Examples
    --------
    Made by :func:`meshgrasp.load_object` (which validates and repairs the mesh), not by
    hand:

    >>> import trimesh
    >>> from meshgrasp import load_object
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> box.name, box.scale, box.center_of_mass.shape, bool(box.mesh.is_watertight)
    ('mesh', 1.0, (3,), True)
    """

    mesh: trimesh.Trimesh
    center_of_mass: np.ndarray
    characteristic_length: float
    scale: float = 1.0
    source: str | None = None
    name: str = "mesh"
    watertight: bool = True
    center_of_mass_method: str = "volume"
    repairs: tuple[str, ...] = ()
    decomposition: tuple[trimesh.Trimesh, ...] | None = dataclasses.field(default=None,
                                                                           repr=False)
    description: ObjectDescription | None = dataclasses.field(default=None, repr=False)
    mass: float | None = None
    inertia: np.ndarray | None = dataclasses.field(default=None, repr=False)

    @functools.cached_property
    def parts(self) -> tuple[trimesh.Trimesh, ...]:
        """Convex parts: ``decomposition`` when given, else the convex hull (see above)."""
        if self.decomposition is not None:
            return tuple(self.decomposition)
        return hull_parts(self.mesh)

    @functools.cached_property
    def collision(self) -> ObjectCollision:
        """python-fcl geometry of the object (see above)."""
        if self.watertight:
            return ObjectCollision(self.mesh, (), solid="contains")
        return ObjectCollision(self.mesh, self.parts, solid="parts")


def load_object(source: Any, *, scale: float = 1.0, decompose: bool = False,
                cache_dir: Any = None, decompose_options: dict[str, Any] | None = None,
                name: str | None = None, gripper_width: float | None = None) -> GraspObject:
    """Load, validate and repair a mesh, and build what grasp sampling needs.

    Parameters
    ----------
    source : str, os.PathLike, trimesh.Trimesh or trimesh.Scene
        A mesh file in any format trimesh reads (OBJ, STL, PLY, OFF, GLB/glTF, COLLADA
        .dae, 3MF, ...; a scene is concatenated into one mesh), a robot description
        file (``.urdf``, or a simple MJCF model as ``.xml``/``.mjcf``: its collision mesh
        at the file's mesh scale and origins, its mass and inertia;
        :func:`meshgrasp.mesh.description.read_description`), or an in-memory mesh
        (never modified: it is copied).
    scale : float
        Factor from the source's units to metres, applied to the vertices at load. A
        description file is in metres already (its mesh scales applied): ``scale``
        multiplies the result, and the stated centre of mass and inertia with it.
    decompose : bool
        Decompose into convex parts with CoACD (:func:`meshgrasp.mesh.convex_parts.decompose`,
        cached on disk); otherwise the convex hull is the single part.
    cache_dir : str or os.PathLike, optional
        Where decompositions are cached (see :func:`meshgrasp.mesh.convex_parts.decompose`).
    decompose_options : dict, optional
        Keyword arguments passed to :func:`meshgrasp.mesh.convex_parts.decompose` (``seed``,
        ``threshold``, ...).
    name : str, optional
        A short name; defaults to the file stem, or ``"mesh"``.
    gripper_width : float, metres, optional
        Largest opening of the gripper the object is meant for, used only by the size
        warning (:func:`meshgrasp.mesh.sizes.size_hint`); default the default
        ``ParallelJawGripper``'s (0.08).

    Returns
    -------
    GraspObject

    Raises
    ------
    FileNotFoundError
        When ``source`` is a path that does not exist.
    ValueError
        When the file cannot be read as a mesh, or the mesh is empty, has non-finite
        vertices, out-of-range face indices, or no surface area (for a file, the message
        starts with its path). Checked before any native library (manifold, CoACD, fcl)
        sees the mesh. Also when trimesh's absolute
        tolerances cannot handle it at ``scale`` (coordinates beyond ~1e10 m; triangles
        under 5e-14 m^2, which trimesh gives no normal, over more than
        ``tolerances.NORMALLESS_AREA_MAX`` of the area), when CoACD fails on it
        (:class:`meshgrasp.mesh.convex_parts.DecompositionError`), and, before the repair, for a
        scene: more than 100 times the gripper's opening across and of more than 256
        bodies (:data:`meshgrasp.limits.MAX_EXTENT_RATIO`; uniting them would take very
        long).

    Notes
    -----
    The scaled mesh is repaired by :func:`meshgrasp.mesh.repair.repair_mesh` (each repair that
    changes it is named in ``repairs``): seams merged and degenerate faces dropped;
    overlapping or touching pieces (VHACD output, PyBullet's random URDF objects) united
    with manifold3d so that no internal face remains, slits narrower than
    ``tolerances.INTERNAL_FACE_PROBE`` between them closed; where a union is impossible the
    parts of faces inside other pieces cut away instead, with a warning (the mesh is then
    open, never silently left with internal faces); duplicate faces dropped and the winding
    made consistent and outward. An open mesh is kept with a logged warning; its centre of
    mass is then the area centroid of the surface (``center_of_mass_method="surface"``).
    A mesh that is already clean skips those steps (the repair's fast path), and its volume
    and centre of mass come from that check. An object whose size does not suit a
    parallel-jaw gripper of opening ``gripper_width`` gets a logged warning naming the
    scale to use (:func:`meshgrasp.mesh.sizes.size_hint`).

    Examples
    --------
    A 5 x 4 x 10 cm box made with trimesh (a file path, an open file or vertex and face
    arrays work the same way):

    >>> import trimesh
    >>> from meshgrasp import load_object
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> box.watertight, box.repairs, round(box.characteristic_length, 4)
    (True, (), 0.0594)

    The same box modelled in millimetres, loaded at ``scale=0.001``:

    >>> mm = trimesh.creation.box(extents=(50.0, 40.0, 100.0))
    >>> round(load_object(mm, scale=0.001).characteristic_length, 4)
    0.0594
    """
    scale = check_positive("scale", scale)
    if gripper_width is not None:
        gripper_width = check_positive("gripper_width", gripper_width, unit="metres")
    if decompose_options is not None and not isinstance(decompose_options, dict):
        raise ValueError("decompose_options must be a dict of keyword arguments, got "
                         f"{type(decompose_options).__name__}")
    if decompose_options and not decompose:
        raise ValueError("decompose_options given but decompose=False")
    described = _described(source)
    src: str | None
    declared = None  # the units a mesh file states (named by the size warning)
    if described is not None:
        vertices, faces = described.vertices, described.faces
        src, default_name = os.fspath(source), pathlib.Path(source).stem
    else:
        vertices, faces, src, default_name, declared = _read_source(source)
    with _naming_the_file(src):
        vertices, faces = _validate(vertices, faces, scale=scale)
    check_not_a_scene(vertices * scale, faces, name=default_name, scale=scale,
                      gripper_width=gripper_width)
    with _naming_the_file(src):
        mesh, repairs, clean = repair_with_findings(vertices * scale if scale != 1.0 else vertices,
                                                     faces)
    if clean is not None:  # the fast path found the volume and centre of mass already
        watertight, com, method = True, clean.center_of_mass, "volume"
    elif (watertight := bool(mesh.is_watertight)) and mesh.volume > 0:
        com = np.asarray(mesh.center_mass, dtype=np.float64)
        method = "volume"
    else:
        if watertight:
            logger.warning("mesh %s is closed but encloses no volume; using the surface "
                           "centroid as its centre of mass", default_name)
        else:
            logger.warning("mesh %s is not watertight (open or non-manifold): the centre of "
                           "mass is the surface centroid, and collision treats the convex "
                           "parts as its solid", default_name)
        watertight = False
        com = _surface_centroid(mesh)
        method = "surface"
    mass = inertia = None
    if described is not None:
        mass, stated_com, inertia = described_mass_properties(described.description,
                                                              mesh.vertices, scale)
        if stated_com is not None:
            com, method = stated_com, "file"
    length = float(np.max(np.linalg.norm(mesh.vertices - com, axis=1)))
    hint = size_hint(mesh.vertices, scale=scale, gripper_width=gripper_width,
                     declared=declared)
    if hint is not None and described is not None:
        # a scale it names multiplies the file's own (the one to check first)
        stated = described.description.mesh_scale
        hint += (f" (scale multiplies the mesh scale {' '.join(f'{v:g}' for v in stated)} "
                 f"that {pathlib.Path(src or '').name} states)" if stated is not None else
                 f" (the size {pathlib.Path(src or '').name} gives it)")
    if hint is not None:
        logger.warning("mesh %s is %s", default_name, hint)
    decomposition = None
    if decompose:
        decomposition = run_decompose(mesh, cache_dir=cache_dir, **(decompose_options or {}))
    return GraspObject(mesh=mesh, center_of_mass=com, characteristic_length=length,
                       scale=scale, source=src,
                       name=name if name is not None else default_name,
                       watertight=watertight, center_of_mass_method=method,
                       repairs=repairs, decomposition=decomposition,
                       description=None if described is None else described.description,
                       mass=mass, inertia=inertia)


def _described(source: Any) -> Described | None:
    """The description file ``source`` names, read (None: ``source`` is no description)."""
    if not isinstance(source, str | os.PathLike) or not is_description(source):
        return None
    if not pathlib.Path(source).is_file():
        raise FileNotFoundError(f"description file not found: {str(source)!r}")
    return read_description(source)


@contextlib.contextmanager
def _naming_the_file(path: str | None) -> Iterator[None]:
    """A ValueError about a mesh read from ``path`` names the file first (the checks
    speak of "the mesh"; a command line may have loaded several)."""
    try:
        yield
    except ValueError as exc:
        if path is None:
            raise
        raise ValueError(f"mesh file {path!r}: {exc}") from exc


def _read_source(source: Any) -> tuple[np.ndarray, np.ndarray, str | None, str,
                                       tuple[float, str] | None]:
    """Raw (vertices, faces) of the source, unprocessed, plus its path, its name and the
    units its file states (:func:`_declared_units`)."""
    import trimesh

    if isinstance(source, trimesh.Trimesh):
        return (np.array(source.vertices, dtype=np.float64),
                np.array(source.faces, dtype=np.int64), None, "mesh", None)
    if isinstance(source, trimesh.Scene):
        return (*_scene_arrays(source), None, "mesh", None)
    if not isinstance(source, str | os.PathLike):
        raise ValueError("source must be a path or a trimesh.Trimesh / trimesh.Scene, got "
                         f"{type(source).__name__}")
    path = pathlib.Path(source)
    if not path.is_file():
        raise FileNotFoundError(f"mesh file not found: {str(path)!r}")
    try:
        # process=False keeps NaN vertices and broken faces for _validate to report.
        loaded = trimesh.load(str(path), process=False)
    except Exception as exc:  # trimesh raises many types on unreadable files
        raise ValueError(f"could not read {str(path)!r} as a mesh: "
                         f"{_load_failure(exc, path.suffix)}{_misnamed(path)}") from exc
    if isinstance(loaded, trimesh.Scene):
        vertices, faces = _scene_arrays(loaded)
    elif isinstance(loaded, trimesh.Trimesh):
        # the arrays of a mesh read here are ours: no copy (a large scan holds enough)
        vertices = np.asarray(loaded.vertices, dtype=np.float64)
        faces = np.asarray(loaded.faces, dtype=np.int64)
    else:
        raise ValueError(f"{str(path)!r} holds a {type(loaded).__name__}, not a triangle mesh")
    if len(vertices) == 0 and len(faces) == 0 and path.stat().st_size > 0:
        # bytes that are no mesh read as an empty one once trimesh can decode them as text
        # (charset_normalizer installed): the same words as a file trimesh refuses
        kind = path.suffix.lstrip(".").upper() or "mesh"
        raise ValueError(f"could not read {str(path)!r} as a mesh: no {kind} vertices or "
                         f"faces in it{_misnamed(path)}")
    return vertices, faces, str(path), path.stem, _declared_units(loaded)


def _declared_units(loaded: Any) -> tuple[float, str] | None:
    """``(metres per unit, name)`` of the units a loaded file states for its coordinates
    (trimesh's ``units``: COLLADA's ``<unit meter="0.0254" name="inch"/>``, 3MF's
    ``unit``), or None when it states none, states metres or states what trimesh cannot
    convert. Named by the size warning, never applied: a mesh is in metres unless
    ``scale`` says otherwise."""
    units = getattr(loaded, "units", None)
    if not isinstance(units, str) or not units.strip():
        return None
    from trimesh.units import unit_conversion

    try:
        factor = float(unit_conversion(units, "meters"))
    except (ValueError, KeyError, TypeError):
        return None
    if not np.isfinite(factor) or factor <= 0 or np.isclose(factor, 1.0, rtol=1e-9):
        return None
    name = units.strip()
    if name.endswith("* meters"):  # trimesh's words for COLLADA's bare factor
        name = _UNIT_NAMES.get(round(factor, 12), "units")
    return factor, name


# Names for the factors COLLADA states bare (<unit meter="0.0254" name="inch"/> reads as
# "0.0254 * meters" in trimesh).
_UNIT_NAMES = {0.001: "millimetres", 0.01: "centimetres", 0.0254: "inches", 0.3048: "feet"}


def _misnamed(path: pathlib.Path) -> str:
    """``"; its bytes are a binary STL file: name it x.stl"`` when the file that trimesh
    could not read under its suffix holds another format (one its first bytes show), else
    ``""``. trimesh picks the reader by the suffix alone."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(512)
        size = path.stat().st_size
    except OSError:
        return ""
    text = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    kind: tuple[str, str] | None = None
    if head.startswith(b"glTF"):
        kind = ("a GLB (binary glTF) file", ".glb")
    elif text.startswith(b"ply"):
        kind = ("a PLY file", ".ply")
    elif text.startswith(b"OFF"):
        kind = ("an OFF file", ".off")
    elif head.startswith(b"\x89HDF"):
        kind = ("an HDF5 file (a grasp file? view or evaluate --poses reads those)", "")
    elif head.startswith((b"\x89PNG", b"\xff\xd8\xff", b"GIF8")):
        kind = ("an image", "")
    elif text.startswith(b"solid") and b"facet" in head:
        kind = ("an ASCII STL file", ".stl")
    elif len(head) >= 84 and size == 84 + 50 * int.from_bytes(head[80:84], "little"):
        kind = ("a binary STL file", ".stl")
    elif b"<COLLADA" in head:
        kind = ("a COLLADA file", ".dae")
    elif text.startswith(b"{") and b'"asset"' in head:
        kind = ("a glTF file", ".gltf")
    elif any(line.startswith((b"v ", b"f ")) for line in text.splitlines()[:40]):
        kind = ("an OBJ file", ".obj")
    if kind is None or (kind[1] and path.suffix.lower() == kind[1]):
        return ""
    what, suffix = kind
    return (f"; its bytes are {what}" + (f": name it {path.stem}{suffix}" if suffix else ""))


def _load_failure(exc: Exception, suffix: str) -> str:
    """Why trimesh could not load a file, in words (its exceptions name its internals)."""
    import re

    kind = suffix.lstrip(".").upper() if suffix else "mesh"
    text = str(exc).strip()
    if isinstance(exc, ImportError):
        found = (re.search(r"No module named '([\w.]+)'", text)
                 or re.search(r"pip install ([\w.-]+)", text))
        name = exc.name or (found.group(1) if found else None)
        # trimesh asks charset_normalizer (or chardet) for the encoding of text that is not
        # UTF-8: bytes that are no text at all end there
        if name in ("charset_normalizer", "chardet"):
            return f"its bytes are neither UTF-8 text nor {kind} data trimesh can parse"
        if name:
            return f"reading {kind} files needs the Python package {name!r} (pip install {name})"
    if "not supported" in text:
        return f"trimesh does not read {suffix or 'files without a suffix'}"
    return f"it is not a valid {kind} file ({type(exc).__name__}{': ' + text if text else ''})"


def _scene_arrays(scene: Any) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate a scene's triangle meshes, each placed by its scene-graph transform."""
    import trimesh

    vs, fs, offset = [], [], 0
    for node in scene.graph.nodes_geometry:
        transform, geom_name = scene.graph[node]
        geom = scene.geometry[geom_name]
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        v = np.asarray(geom.vertices, dtype=np.float64)
        v = v @ np.asarray(transform[:3, :3]).T + np.asarray(transform[:3, 3])
        vs.append(v)
        fs.append(np.asarray(geom.faces, dtype=np.int64) + offset)
        offset += len(v)
    if not vs:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    return np.vstack(vs), np.vstack(fs)


#: Faces per block in _validate's area check (bounds its temporaries to a few MB).
_FACE_BLOCK = 1 << 16


def _validate(vertices: np.ndarray, faces: np.ndarray,
              scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Raise ValueError for input no native library may see, or that trimesh's absolute
    tolerances cannot handle at ``scale``; return float64/int64 arrays."""
    from trimesh.constants import tol

    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(faces, dtype=np.int64)
    if len(faces) == 0 or len(vertices) == 0:
        raise ValueError(f"the mesh is empty: {len(vertices)} vertices, {len(faces)} faces")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"faces must be triangles (n, 3), got shape {faces.shape}")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ValueError(f"face indices must lie in [0, {len(vertices)}), got "
                         f"[{faces.min()}, {faces.max()}]")
    used = np.zeros(len(vertices), dtype=bool)
    used[faces] = True  # a mask, not np.unique: no sort of every index
    finite = np.asarray(np.isfinite(vertices).all(axis=1))
    if not finite[used].all():
        raise ValueError(f"the mesh has {int((used & ~finite).sum())} vertices with NaN or "
                         "infinite coordinates")
    if not finite.all():  # unused NaN vertices: dropped, so that no later step sees them
        keep = np.flatnonzero(used)
        vertices, faces = vertices[keep], np.searchsorted(keep, faces)
        used = np.ones(len(vertices), dtype=bool)
    # trimesh merges vertices on a tol.merge grid of int64 (overflow past ~9e10 m)
    largest = float(np.abs(vertices[used]).max()) * scale
    limit = 0.1 * float(np.iinfo(np.int64).max) * tol.merge
    if not largest < limit:
        raise ValueError(f"the mesh's coordinates are too large: up to {largest:.3g} m after "
                         f"scale={scale:g}, beyond the {limit:.2g} m trimesh can merge "
                         "vertices at; if its units are not metres, give the scale that "
                         "converts them")
    cross = np.empty(len(faces))
    for start in range(0, len(faces), _FACE_BLOCK):  # blocks: no (f, 3, 3) temporaries
        tri = vertices[faces[start:start + _FACE_BLOCK]]
        cross[start:start + len(tri)] = np.linalg.norm(
            np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    if not 0.5 * float(cross.sum()) > 0:
        raise ValueError(f"the mesh has no surface area (all {len(faces)} faces are "
                         "degenerate)")
    size = float(np.ptp(vertices[used], axis=0).max()) * scale
    with np.errstate(over="ignore", under="ignore"):
        check_face_sizes(cross * scale**2, size, f"after scale={scale:g}")
    return vertices, faces


def _surface_centroid(mesh: trimesh.Trimesh) -> np.ndarray:
    """Area-weighted centroid of the triangles, (3,) metres."""
    area = mesh.area_faces
    return np.asarray((mesh.triangles_center * area[:, None]).sum(axis=0) / area.sum(),
                      dtype=np.float64)


def hull_parts(mesh: trimesh.Trimesh) -> tuple[trimesh.Trimesh, ...]:
    """The convex hull as the only part (none, with a warning, when it is flat)."""
    # trimesh divides by the zero volume of a flat hull (a RuntimeWarning): that is the
    # answer "flat" here, not a warning for the user
    with np.errstate(divide="ignore", invalid="ignore"):
        try:
            hull = mesh.convex_hull
            flat = len(hull.faces) == 0 or not hull.volume > 0
        except Exception as exc:  # qhull fails on flat input
            logger.debug("no convex hull: %s", exc)
            flat = True
    if flat:
        logger.warning("the mesh is flat (its convex hull has no volume): it has no convex "
                       "parts, so collision checks see only its surface, and antipodal "
                       "grasps, which need two opposite faces, cannot be found on it")
        return ()
    return (hull,)
