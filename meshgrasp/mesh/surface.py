"""Surface points and rays on a triangle mesh: what the samplers and the jaws share.

The ray engine meshgrasp shares (samplers, jaws, depth rendering): area-weighted surface
samples with inward face normals, directions in a cone, and exit rays. Rays go to embree:
through trimesh where embreex is installed (x86_64, Apple silicon on macOS 13+), else
through pyemblite (its own Embree 4 build, with wheels for Linux aarch64 and older
Apple-silicon macOS), else trimesh's numpy engine; all three give the same first hits
(:func:`first_hits`). Used by :mod:`meshgrasp.sampling.antipodal`,
:mod:`meshgrasp.gripper.jaws` and :mod:`meshgrasp.sampling.negatives`.
"""

from __future__ import annotations

import importlib.util
import math
import weakref
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp.tolerances import RAY_ORIGIN_TOL

if TYPE_CHECKING:  # pragma: no cover
    import trimesh


__all__ = ["cast_exit_rays", "cone_directions", "first_faces", "first_hits", "perpendicular",
           "ray_engine_name", "sample_surface"]


# ---------------------------------------------------------------------------- helpers
def perpendicular(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors ``u, w`` with ``(u, w, v)`` right-handed, for unit rows ``v (n, 3)``.

    A deterministic function of ``v`` (picks the world axis least aligned with it).
    """
    axis = np.zeros_like(v)
    axis[np.arange(len(v)), np.argmin(np.abs(v), axis=1)] = 1.0
    u = np.cross(axis, v)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(v, u)
    return u, w


def _face_normals(mesh: trimesh.Trimesh, faces: np.ndarray) -> np.ndarray:
    """Outward unit normals ``(k, 3)`` of the faces with indices ``faces (k,)``.

    Computed scale-free: trimesh zeroes a face normal whose edge cross product is below
    1e-13 (triangles under ~5e-14 m^2, as on micrometre meshes), so the edges are divided
    by their largest component before the cross product here. A zero-area face gives NaN
    (it is never sampled, its weight being zero, and a NaN ray hit counts as no exit).
    """
    tri = np.asarray(mesh.triangles[faces], dtype=np.float64)
    e1 = tri[:, 1] - tri[:, 0]
    e2 = tri[:, 2] - tri[:, 0]
    size = np.maximum(np.abs(e1).max(axis=1), np.abs(e2).max(axis=1))[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = np.cross(e1 / size, e2 / size)
        return cross / np.linalg.norm(cross, axis=1, keepdims=True)


# outward unit normals of every face by mesh, as _SCENES caches scenes (below): made
# once when a call asks for many of a mesh's faces, dropped with the mesh
_NORMALS: dict[int, tuple[weakref.ref, int, np.ndarray]] = {}


def _normals_of(mesh: trimesh.Trimesh, faces: np.ndarray) -> np.ndarray:
    """:func:`_face_normals` of ``faces (k,)``, the same floats (each row is computed from
    its own face only; tested), gathered from every face's normal computed once per mesh
    and content when a call asks for at least a quarter as many faces as the mesh has
    (the samplers' rounds), else computed for these faces."""
    key, content = id(mesh), hash(mesh)
    cached = _NORMALS.get(key)
    if cached is not None and cached[0]() is mesh and cached[1] == content:
        return cached[2][faces]
    count = len(mesh.faces)
    if 4 * len(faces) < count:
        return _face_normals(mesh, faces)
    every = _face_normals(mesh, np.arange(count))
    if cached is None:
        weakref.finalize(mesh, _NORMALS.pop, key, None)
    _NORMALS[key] = (weakref.ref(mesh), content, every)
    return every[faces]


def sample_surface(mesh: trimesh.Trimesh, count: int,
                    rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Area-weighted surface points ``(count, 3)`` metres, inward unit face normals
    ``(count, 3)`` and face indices ``(count,)``."""
    areas = mesh.area_faces
    cdf = np.cumsum(areas)
    faces = np.searchsorted(cdf, rng.random(count) * cdf[-1], side="right")
    faces = np.minimum(faces, len(areas) - 1)
    uv = rng.random((count, 2))
    flip = uv.sum(axis=1) > 1.0
    uv[flip] = 1.0 - uv[flip]
    tri = mesh.triangles[faces]
    points = tri[:, 0] + uv[:, :1] * (tri[:, 1] - tri[:, 0]) + uv[:, 1:] * (tri[:, 2] - tri[:, 0])
    normals = -_normals_of(mesh, faces)
    return points, normals, faces


def cone_directions(normals: np.ndarray, half_angle: float, per: int,
                     rng: np.random.Generator) -> np.ndarray:
    """``(n, per, 3)`` unit directions, ``per`` per normal of ``normals (n, 3)``, uniform in
    solid angle within the cone of ``half_angle`` radians about it."""
    n = len(normals)
    cos_t = 1.0 - rng.random((n, per)) * (1.0 - math.cos(half_angle))
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t**2))
    phi = rng.random((n, per)) * (2.0 * math.pi)
    u, w = perpendicular(normals)
    return (cos_t[..., None] * normals[:, None, :]
            + (sin_t * np.cos(phi))[..., None] * u[:, None, :]
            + (sin_t * np.sin(phi))[..., None] * w[:, None, :])


def _ray_intersector(mesh: trimesh.Trimesh) -> Any:
    """trimesh's ray intersector of ``mesh``: embree (``ray_pyembree``) when embreex is
    importable (wheels for x86_64, and for Apple silicon on macOS 13+), else the pure-numpy
    ``ray_triangle``. Cached on the mesh, so the acceleration structure is built once per
    object."""
    return mesh.ray


#: Use pyemblite where trimesh has only its numpy engine (tests switch it off to check
#: the numpy engine itself).
USE_PYEMBLITE = importlib.util.find_spec("pyemblite") is not None

# embree scenes by library ("pyemblite", "embreex") and mesh: built once per mesh and its
# content (trimesh's hash, cached until the mesh changes), dropped with it; a scene cannot
# be pickled, so it is not stored on the mesh, which may travel to a worker
_SCENES: dict[tuple[str, int], tuple[weakref.ref, int, Any]] = {}


def _cached_scene(library: str, mesh: trimesh.Trimesh) -> Any:
    """An embree scene of ``mesh``'s triangles (float32, the mesh's own coordinates) from
    ``library`` ("pyemblite" or "embreex": the same API), built once per mesh and content."""
    key, content = (library, id(mesh)), hash(mesh)
    cached = _SCENES.get(key)
    if cached is not None and cached[0]() is mesh and cached[1] == content:
        return cached[2]
    rtcore_scene = importlib.import_module(f"{library}.rtcore_scene")
    construction = importlib.import_module(f"{library}.mesh_construction")
    scene = rtcore_scene.EmbreeScene()
    construction.TriangleMesh(scene=scene,
                              vertices=np.ascontiguousarray(mesh.triangles, dtype=np.float32))
    if cached is None:
        weakref.finalize(mesh, _SCENES.pop, key, None)
    _SCENES[key] = (weakref.ref(mesh), content, scene)
    return scene


def _emblite_scene(mesh: trimesh.Trimesh) -> Any | None:
    """A pyemblite scene of ``mesh``'s triangles when trimesh would use its numpy engine
    and pyemblite is installed; None otherwise."""
    if not USE_PYEMBLITE or not _is_numpy_engine(_ray_intersector(mesh)):
        return None
    return _cached_scene("pyemblite", mesh)


def _is_numpy_engine(intersector: Any) -> bool:
    return type(intersector).__module__.endswith("ray_triangle")


def ray_engine_name(mesh: trimesh.Trimesh) -> str:
    """The ray engine used for ``mesh``: ``ray_pyembree`` (embreex through trimesh),
    ``pyemblite`` or ``ray_triangle`` (trimesh's numpy engine)."""
    if _emblite_scene(mesh) is not None:
        return "pyemblite"
    return type(_ray_intersector(mesh)).__module__.rsplit(".", 1)[-1]


def first_hits(mesh: trimesh.Trimesh, origins: np.ndarray, directions: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The first face each ray meets ahead of its origin, whichever trimesh engine runs.

    Embree (through embreex or pyemblite) reports the first hit with ``t > 0`` in float32
    (so a face within float32 round-off behind the origin may come first). trimesh's numpy
    engine, asked for one hit,
    returns the nearest with ``t > -1e-6`` metres (its absolute tolerance), which on a ray
    started just inside the surface is the starting face behind it: so every hit is taken
    from it and the nearest at ``t >= 0`` kept (``t`` in float64, within
    ``tolerances.RAY_ORIGIN_TOL`` of the origin counting as 0), which is embree's answer up
    to float32 round-off. Nothing else (back faces, exits) is decided here.

    Parameters
    ----------
    mesh : trimesh.Trimesh
    origins : (r, 3) float64, metres
    directions : (r, 3) float64, unit

    Returns
    -------
    tri, ray : (h,) int64
        Hit face and ray indices, at most one hit per ray.
    t : (h,) float64, metres
        Distance along the ray, recomputed in float64 on the hit face's plane (not finite
        for a face edge-on to the ray; a hair below 0 for an embree hit at the origin).
    out : (h, 3) float64
        Outward unit normal of the hit face (:func:`_face_normals`).
    """
    scene = _emblite_scene(mesh)
    every = False
    if scene is not None:  # embree's first hit with t > 0, as through embreex
        hit = scene.run(np.ascontiguousarray(origins, dtype=np.float32),
                        np.ascontiguousarray(directions, dtype=np.float32), output=1)
        prim = np.asarray(hit["primID"], dtype=np.int64)
        ray = np.flatnonzero(np.asarray(hit["geomID"]) != -1)
        tri = prim[ray]
    else:
        intersector = _ray_intersector(mesh)
        every = _is_numpy_engine(intersector)
        tri, ray = intersector.intersects_id(origins, directions, multiple_hits=every,
                                             return_locations=False)[:2]
        tri = np.asarray(tri, dtype=np.int64)
        ray = np.asarray(ray, dtype=np.int64)
    out = _normals_of(mesh, tri)
    d = directions[ray]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (np.einsum("ij,ij->i", mesh.triangles[tri, 0] - origins[ray], out)
             / np.einsum("ij,ij->i", d, out))
    if every and len(tri):
        at_origin = RAY_ORIGIN_TOL * max(float(np.abs(origins).max()),
                                         float(np.abs(mesh.bounds).max()))
        ahead = np.flatnonzero(np.isfinite(t) & (t >= -at_origin))
        ahead = ahead[np.lexsort((tri[ahead], t[ahead], ray[ahead]))]
        first = np.ones(len(ahead), dtype=bool)
        first[1:] = ray[ahead][1:] != ray[ahead][:-1]
        keep = ahead[first]
        tri, ray, t, out = tri[keep], ray[keep], t[keep], out[keep]
    return tri, ray, t, out


def cast_exit_rays(mesh: trimesh.Trimesh, origins: np.ndarray, directions: np.ndarray,
                    min_distance: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First hit of each ray and whether the ray leaves the object there.

    Returns
    -------
    ok : (r,) bool
        The ray's first hit (:func:`first_hits`) is a face seen from inside (an exit),
        beyond ``min_distance``. A first hit that enters (inner or overlapping faces) or
        lies nearer is no exit: a later face would not be the object's surface.
    points : (r, 3) float64
        The hit, recomputed in float64 on the hit face's plane (embree works in float32).
    normals : (r, 3) float64
        Inward unit normal of the hit face.
    """
    r = len(origins)
    ok = np.zeros(r, dtype=bool)
    points = np.zeros((r, 3))
    normals = np.zeros((r, 3))
    tri, ray, t, out = first_hits(mesh, origins, directions)
    if len(tri) == 0:
        return ok, points, normals
    d = directions[ray]
    exiting = np.einsum("ij,ij->i", d, out) > 0.0
    good = exiting & np.isfinite(t) & (t > min_distance)
    ray, t, out, d = ray[good], t[good], out[good], d[good]
    ok[ray] = True
    points[ray] = origins[ray] + t[:, None] * d
    normals[ray] = -out
    return ok, points, normals


def first_faces(mesh: trimesh.Trimesh, origins: np.ndarray, directions: np.ndarray
                ) -> np.ndarray:
    """The face each ray meets first ahead of its origin, -1 where it meets none: one
    embree call for a whole batch (a camera image's rays).

    The engine of :func:`ray_engine_name`, with embree called on its own scene of the
    mesh (embreex's, the library trimesh's ``ray_pyembree`` wraps, or pyemblite's), built
    once per mesh: trimesh's wrapper copies, re-normalises and rescales every batch, about
    half its time on a 640 x 480 image's rays (``benchmarks/scenes.py``). Embree decides in
    float32 (a ray through an edge that two faces share meets either); distances are the
    caller's to recompute in float64 on the face's plane. Without embree, the first hits
    of :func:`first_hits` through trimesh's numpy engine.

    Parameters
    ----------
    mesh, origins, directions
        As for :func:`first_hits` (any float dtype: embree casts in float32).

    Returns
    -------
    (r,) int64
        Face index, or -1.
    """
    if not _is_numpy_engine(_ray_intersector(mesh)):
        scene = _cached_scene("embreex", mesh)
        hit = scene.run(np.ascontiguousarray(origins, dtype=np.float32),
                        np.ascontiguousarray(directions, dtype=np.float32))
        return np.asarray(hit, dtype=np.int64)
    scene = _emblite_scene(mesh)
    if scene is not None:
        found = scene.run(np.ascontiguousarray(origins, dtype=np.float32),
                          np.ascontiguousarray(directions, dtype=np.float32), output=1)
        return np.where(np.asarray(found["geomID"]) != -1,
                        np.asarray(found["primID"], dtype=np.int64), -1)
    tri, ray, _, _ = first_hits(mesh, np.asarray(origins, dtype=np.float64),
                                np.asarray(directions, dtype=np.float64))
    faces = np.full(len(origins), -1, dtype=np.int64)
    faces[ray] = tri
    return faces
