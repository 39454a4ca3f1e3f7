"""What a camera sees: depth, instance segmentation and point cloud, by ray casting.

A :class:`RenderScene` holds a scene's posed meshes (the support and the objects) as one
triangle soup in the world frame with a face-to-instance map, built once;
:func:`render_view` casts one ray through every pixel centre of a camera, all in one
batched call of meshgrasp's ray engine (:func:`meshgrasp.mesh.surface.first_faces`:
embree, float32), and recomputes each hit's distance in float64 on the plane of the face
it hit, so depth is exact to float64 round-off whatever embree's precision.

What a view holds (:class:`View`):

- ``depth`` ``(h, w)`` float32: z-depth in the camera frame, metres (the ``z`` coordinate
  of the point seen, not its distance along the ray); **0 where the pixel sees
  nothing**, as depth cameras and Contact-GraspNet's ``depth2pc`` (``depth > 0``) read it.
- ``segmentation`` ``(h, w)`` uint16: which instance each pixel sees,
  :data:`BACKGROUND_ID` (0) for nothing, :data:`SUPPORT_ID` (1) for the table, and
  ``FIRST_OBJECT_ID + i`` (2, 3, ...) for the scene's object ``i`` (Contact-GraspNet's
  ``segmap`` labels object ``i`` as ``i + 1`` and the table as 0: ``segmap =
  max(segmentation - 1, 0)``). It is the true instance even where depth noise drops a
  pixel.
- ``points()``: the point cloud in the camera frame (Contact-GraspNet's ``pc_cam``), the
  back-projection of ``depth`` (:func:`meshgrasp.scene.camera.depth_to_points`), one
  point per pixel with depth > 0, row-major; ``point_ids()`` gives its instances.

Camera and pixel conventions are those of :mod:`meshgrasp.scene.camera` (OpenCV axes).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import as_float_array, check_positive, check_rng
from meshgrasp.frames import check_poses
from meshgrasp.mesh.surface import first_faces
from meshgrasp.scene.camera import Camera, depth_to_points, pixel_rays, project
from meshgrasp.scene.noise import DepthNoise, apply_depth_noise

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

__all__ = ["RenderScene", "View", "render_view", "render_views", "visible_contacts",
           "BACKGROUND_ID", "SUPPORT_ID", "FIRST_OBJECT_ID", "VISIBLE_DEPTH_TOL"]

logger = logging.getLogger(__name__)

#: Segmentation id of a pixel that sees nothing.
BACKGROUND_ID = 0
#: Segmentation id of the support (the table).
SUPPORT_ID = 1
#: Segmentation id of a scene's first object; object ``i`` is ``FIRST_OBJECT_ID + i``.
FIRST_OBJECT_ID = 2

#: A contact is visible in a view when the depth its pixel sees is within this of the
#: contact's own depth, metres. A pixel's ray passes up to half a pixel beside the contact
#: (0.8 mm at 1 m for the D435's 616-pixel focal length), so on a surface seen at 80
#: degrees from its normal the depths differ by up to ~4.6 mm; nearer things in front of
#: the contact (another object, a finger-sized step) are farther than that.
VISIBLE_DEPTH_TOL = 0.005

_MAX_ID = int(np.iinfo(np.uint16).max)


class RenderScene:
    """A scene's posed meshes, concatenated once for any number of views.

    Parameters
    ----------
    meshes : sequence of trimesh.Trimesh
        Each in its own frame, metres.
    ids : sequence of int
        Segmentation id of each mesh, in [1, 65535] (0 is the background): by convention
        :data:`SUPPORT_ID` for the table and ``FIRST_OBJECT_ID + i`` for object ``i``.
        Several meshes may share an id (an object's parts).
    transforms : (k, 4, 4) array_like, optional
        World-from-mesh rigid transforms (default: the meshes are in the world frame).

    Attributes
    ----------
    mesh : trimesh.Trimesh
        All faces in the world frame (not processed: the faces keep their order).
    face_ids : (f,) uint16
        Segmentation id of each face of ``mesh``.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> from meshgrasp.scene.camera import Camera, Intrinsics, look_at
    >>> from meshgrasp.scene.render import RenderScene, render_view
    >>> box = trimesh.creation.box(extents=(0.2, 0.2, 0.2))
    >>> scene = RenderScene([box], [2])
    >>> small = Intrinsics.from_fov(64, 48)  # a thumbnail: the default is 640 x 480
    >>> view = render_view(scene, Camera(look_at([0, 0, 1.0], [0, 0, 0], up=[0, 1, 0]), small))
    >>> round(float(view.depth.max()), 6), np.unique(view.segmentation).tolist()
    (0.9, [0, 2])
    """

    def __init__(self, meshes: Sequence[trimesh.Trimesh], ids: Sequence[int],
                 transforms: Any = None) -> None:
        import trimesh

        meshes = list(meshes)
        if not meshes:
            raise ValueError("meshes must hold at least one mesh")
        id_list = list(ids)
        if len(id_list) != len(meshes):
            raise ValueError(f"ids must give one id per mesh: {len(meshes)} meshes, "
                             f"{len(id_list)} ids")
        for i, value in enumerate(id_list):
            if (isinstance(value, bool) or not isinstance(value, int | np.integer)
                    or not 1 <= value <= _MAX_ID):
                raise ValueError(f"ids[{i}] must be an integer in [1, {_MAX_ID}] (0 is the "
                                 f"background), got {value!r}")
        if transforms is None:
            poses = np.broadcast_to(np.eye(4), (len(meshes), 4, 4))
        else:
            poses = check_poses(transforms, "transforms")
            if len(poses) != len(meshes):
                raise ValueError(f"transforms must give one pose per mesh: {len(meshes)} "
                                 f"meshes, {len(poses)} transforms")
        vertices, faces, face_ids = [], [], []
        offset = 0
        for i, (mesh, pose) in enumerate(zip(meshes, poses, strict=True)):
            if not isinstance(mesh, trimesh.Trimesh):
                raise ValueError(f"meshes[{i}] must be a trimesh.Trimesh, got "
                                 f"{type(mesh).__name__}")
            v = np.asarray(mesh.vertices, dtype=np.float64)
            vertices.append(v @ pose[:3, :3].T + pose[:3, 3])
            faces.append(np.asarray(mesh.faces, dtype=np.int64) + offset)
            face_ids.append(np.full(len(mesh.faces), id_list[i], dtype=np.uint16))
            offset += len(v)
        self.mesh = trimesh.Trimesh(np.concatenate(vertices), np.concatenate(faces),
                                    process=False, validate=False)
        self.face_ids = np.concatenate(face_ids)
        tri = self.mesh.triangles
        # face planes n . x = offset, n not normalised (distances along a ray are
        # ratios of two such products); a zero-area face gives 0 / 0 = NaN: no hit
        self._normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        self._corners = np.ascontiguousarray(tri[:, 0])

    def __len__(self) -> int:
        return len(self.face_ids)


@dataclasses.dataclass(frozen=True, eq=False)
class View:
    """One camera's images of a scene (module docstring).

    Attributes
    ----------
    camera : Camera
    depth : (h, w) float32
        z-depth, metres; 0 where nothing is seen (or a noisy pixel was lost).
    segmentation : (h, w) uint16
        Instance seen by each pixel (:data:`BACKGROUND_ID`, :data:`SUPPORT_ID`,
        ``FIRST_OBJECT_ID + i``).
    noise : dict or None
        The :class:`~meshgrasp.scene.noise.DepthNoise` parameters applied, None for
        exact depth.
    """

    camera: Camera
    depth: np.ndarray
    segmentation: np.ndarray
    noise: dict[str, float] | None = None

    def points(self) -> np.ndarray:
        """The point cloud ``(m, 3)`` float32 in the camera frame (``pc_cam``), metres: one
        point per pixel with depth > 0, row-major."""
        return depth_to_points(self.depth, self.camera.intrinsics)[0]

    def point_ids(self) -> np.ndarray:
        """``(m,)`` uint16: the segmentation id of each of :meth:`points`."""
        return self.segmentation.reshape(-1)[self.depth.reshape(-1) > 0]

    def world_points(self) -> np.ndarray:
        """:meth:`points` in the world frame, ``(m, 3)`` float64, metres."""
        pose = self.camera.pose
        return self.points().astype(np.float64) @ pose[:3, :3].T + pose[:3, 3]


def render_view(scene: RenderScene, camera: Camera, *, noise: DepthNoise | None = None,
                rng: np.random.Generator | int | None = None) -> View:
    """Render one view of ``scene`` from ``camera``: one batched ray cast.

    Parameters
    ----------
    scene : RenderScene
    camera : Camera
    noise : DepthNoise, optional
        Depth noise (:mod:`meshgrasp.scene.noise`); None (default): exact depth.
    rng : numpy.random.Generator, int or None
        Draws the noise (unused without it).

    Returns
    -------
    View
    """
    if not isinstance(scene, RenderScene):
        raise ValueError(f"scene must be a RenderScene, got {type(scene).__name__}")
    if not isinstance(camera, Camera):
        raise ValueError(f"camera must be a Camera, got {type(camera).__name__}")
    if noise is not None and not isinstance(noise, DepthNoise):
        raise ValueError(f"noise must be a DepthNoise or None, got {type(noise).__name__}")
    return _render(scene, camera, noise, rng)


def render_views(scene: RenderScene, cameras: Sequence[Camera], *,
                 noise: DepthNoise | None = None,
                 rng: np.random.Generator | int | None = None) -> list[View]:
    """:func:`render_view` for each of ``cameras``; the noise of every view drawn from one
    generator made from ``rng``, in order (same seed, same views)."""
    if not isinstance(scene, RenderScene):
        raise ValueError(f"scene must be a RenderScene, got {type(scene).__name__}")
    cameras = list(cameras)
    for i, camera in enumerate(cameras):
        if not isinstance(camera, Camera):
            raise ValueError(f"cameras[{i}] must be a Camera, got {type(camera).__name__}")
    if noise is not None and not isinstance(noise, DepthNoise):
        raise ValueError(f"noise must be a DepthNoise or None, got {type(noise).__name__}")
    generator = check_rng("rng", rng)
    return [_render(scene, camera, noise, generator) for camera in cameras]


def _render(scene: RenderScene, camera: Camera, noise: DepthNoise | None,
            rng: np.random.Generator | int | None) -> View:
    intrinsics = camera.intrinsics
    rotation, eye = camera.pose[:3, :3], camera.pose[:3, 3]
    directions = pixel_rays(intrinsics).unit32 @ rotation.T.astype(np.float32)
    origins = np.empty_like(directions)
    origins[:] = eye
    faces = first_faces(scene.mesh, origins, directions).reshape(intrinsics.shape)
    hit = faces >= 0
    face = np.where(hit, faces, 0)
    # the hit on face f's plane n . (x - corner) = 0 along eye + s R raw (z-depth s), in
    # float64: s = n . (corner - eye) / ((R^T n) . raw), raw = ((u - cx) / fx,
    # (v - cy) / fy, 1); the face terms once per face, then one gather per term
    reach = np.einsum("ij,ij->i", scene._corners - eye, scene._normals)
    tx, ty, tz = np.ascontiguousarray((scene._normals @ rotation).T)
    x = (np.arange(intrinsics.width) - intrinsics.cx) / intrinsics.fx
    y = (np.arange(intrinsics.height) - intrinsics.cy) / intrinsics.fy
    with np.errstate(divide="ignore", invalid="ignore"):
        z = reach[face] / (tx[face] * x[None, :] + ty[face] * y[:, None] + tz[face])
        good = hit & np.isfinite(z) & (z > 0)
    depth = np.where(good, z, 0.0).astype(np.float32)
    segmentation = np.where(good, scene.face_ids[face], BACKGROUND_ID).astype(np.uint16)
    params = None
    if noise is not None:
        depth = apply_depth_noise(depth, noise, rng)
        params = noise.as_dict()
    return View(camera, depth, segmentation, params)


def visible_contacts(contacts: Any, view: View, *, tolerance: float = VISIBLE_DEPTH_TOL,
                     ids: Any = None) -> np.ndarray:
    """Which contacts a view sees: the depth at a contact's pixel is within ``tolerance``
    of the contact's own depth.

    A contact is projected into the view's camera and rounded to the nearest pixel
    centre; it is visible when it lies in front of the camera and inside the image, the
    pixel sees something (depth > 0) and ``|depth - z| <= tolerance``, ``z`` the
    contact's z-depth; with ``ids`` the pixel must also see that instance.

    Parameters
    ----------
    contacts : (n, 2, 3) array_like, metres
        Contact points of ``n`` grasps in the world frame (any ``(..., 3)`` works: the
        result has the leading shape).
    view : View
    tolerance : float, metres
        Default :data:`VISIBLE_DEPTH_TOL`.
    ids : (n,) array_like of int, optional
        The segmentation id of each grasp's object.

    Returns
    -------
    (n, 2) bool
        ``visible[i, j]``: contact ``j`` of grasp ``i`` is seen;
        ``visible.all(axis=1)``: both contacts of a grasp are.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> from meshgrasp.scene.camera import Camera, Intrinsics, look_at
    >>> from meshgrasp.scene.render import RenderScene, render_view, visible_contacts
    >>> box = trimesh.creation.box(extents=(0.2, 0.2, 0.2))
    >>> view = render_view(RenderScene([box], [2]),
    ...                    Camera(look_at([0, 0, 1.0], [0, 0, 0], up=[0, 1, 0]),
    ...                           Intrinsics.from_fov(64, 48)))
    >>> visible_contacts([[[0, 0, 0.1], [0, 0, -0.1]]], view).tolist()  # top, bottom
    [[True, False]]
    """
    if not isinstance(view, View):
        raise ValueError(f"view must be a View, got {type(view).__name__}")
    points = as_float_array("contacts", contacts, last=[3])
    tol = check_positive("tolerance", tolerance, allow_zero=True, unit="metres")
    intrinsics = view.camera.intrinsics
    shape = points.shape[:-1]
    if ids is not None:
        arr = np.asarray(ids)
        if arr.shape != shape[:1] or not np.issubdtype(arr.dtype, np.integer):
            raise ValueError(f"ids must be {shape[:1]} integers, one per grasp, got "
                             f"{arr.dtype} of shape {arr.shape}")
    pose = view.camera.pose
    local = (points.reshape(-1, 3) - pose[:3, 3]) @ pose[:3, :3]
    uv = project(local, intrinsics)
    with np.errstate(invalid="ignore"):
        col = np.rint(uv[:, 0])
        row = np.rint(uv[:, 1])
        inside = ((col >= 0) & (col < intrinsics.width) & (row >= 0)
                  & (row < intrinsics.height))
    pixel = np.where(inside, row * intrinsics.width + col, 0).astype(np.int64)
    seen = view.depth.reshape(-1)[pixel].astype(np.float64)
    visible = inside & (seen > 0) & (np.abs(seen - local[:, 2]) <= tol)
    if ids is not None:
        owner = np.broadcast_to(np.asarray(ids).reshape(shape[:1] + (1,) * (len(shape) - 1)),
                                shape).reshape(-1)
        visible &= view.segmentation.reshape(-1)[pixel] == owner
    return visible.reshape(shape)
