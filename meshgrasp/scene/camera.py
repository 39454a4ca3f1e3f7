"""Pinhole cameras looking at a scene: intrinsics, poses on a hemisphere, projection.

Frames
------
A camera frame follows OpenCV: ``x`` to the right of the image, ``y`` down, ``z``
forward along the optical axis. A camera's ``pose`` is the world-from-camera ``(4, 4)``
rigid transform in that convention (its columns are the camera axes and its centre in
world coordinates, metres); ``points_world = pose @ points_camera``.

Pixel ``(u, v)`` is column ``u``, row ``v`` of an image of shape ``(height, width)``;
pixel centres lie on integer coordinates, so pixel ``(u, v)`` looks along
``((u - cx) / fx, (v - cy) / fy, 1)`` in the camera frame, as OpenCV's and
Contact-GraspNet's ``depth2pc`` read a depth image. Depth is z-depth (the ``z``
coordinate of the point in the camera frame, metres), not the distance along the ray.

Contact-GraspNet's ``camera_pose`` (its ``data.py``: the pose its pyrender scene is
rendered from, stored beside ``pc_cam``) is the world-from-camera transform in OpenGL's
convention (``x`` right, ``y`` up, ``z`` backward): :func:`opengl_pose` gives it,
``pose @ diag(1, -1, -1, 1)``. Its training code (``center_pc_convert_cam``) negates the
``y`` and ``z`` columns again and inverts, which is ``inverse(pose)`` here, the
camera-from-world transform it applies to grasps. Its ``pc_cam`` is in the OpenCV camera
frame, as :func:`depth_to_points` returns it.

Default intrinsics
------------------
:data:`REALSENSE_D435`: 640 x 480 with ``fx = 616.365``, ``fy = 616.203``,
``cx = 310.259``, ``cy = 236.600`` pixels, the ``realsense`` intrinsics of
Contact-GraspNet's ``scene_renderer.py`` (a D435 colour camera, the frame a depth image
aligned to colour is in). Its vertical field of view, ``2 atan(240 / fy) = 42.6``
degrees, is the D435 datasheet's colour field of view (69.4 x 42.5 degrees, +-3, at 16:9:
Intel's D400-series datasheet and support article 000030385); at 4:3 the horizontal one
is 54.9 degrees. (The D435's own depth imagers see wider, 87 x 58 degrees.)
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from meshgrasp._checks import as_float_array, check_int, check_positive, check_rng
from meshgrasp.frames import check_poses

__all__ = ["Intrinsics", "Camera", "REALSENSE_D435", "look_at", "hemisphere_cameras",
           "opengl_pose", "world_to_camera", "project", "depth_to_points",
           "pixel_rays", "PixelRays", "DISTANCE_RANGE", "ELEVATION_RANGE"]

#: Distances from a camera to its look target, metres, that :func:`hemisphere_cameras`
#: draws from by default (Contact-GraspNet's ``distance_range`` to the table centre).
DISTANCE_RANGE = (0.9, 1.3)

#: Elevations of a camera above the support plane, degrees, that
#: :func:`hemisphere_cameras` draws from by default (90 looks straight down).
ELEVATION_RANGE = (30.0, 80.0)

# Largest image side: a 16-bit segmentation and int32 pixel indices stay far from limits.
_MAX_SIDE = 16384


@dataclasses.dataclass(frozen=True)
class Intrinsics:
    """A pinhole camera's image size and intrinsic matrix, no distortion.

    Attributes
    ----------
    width, height : int
        Image size, pixels.
    fx, fy : float
        Focal lengths, pixels.
    cx, cy : float
        Principal point, pixels (pixel centres on integer coordinates).

    Examples
    --------
    >>> from meshgrasp.scene.camera import REALSENSE_D435
    >>> [round(a, 1) for a in REALSENSE_D435.fov]
    [54.9, 42.6]
    """

    width: int = 640
    height: int = 480
    fx: float = 616.36529541
    fy: float = 616.20294189
    cx: float = 310.25881958
    cy: float = 236.59980774

    def __post_init__(self) -> None:
        check_int("width", self.width, minimum=1, maximum=_MAX_SIDE)
        check_int("height", self.height, minimum=1, maximum=_MAX_SIDE)
        check_positive("fx", self.fx, unit="pixels")
        check_positive("fy", self.fy, unit="pixels")
        for name in ("cx", "cy"):
            value = getattr(self, name)
            numeric = isinstance(value, int | float | np.integer | np.floating)
            if isinstance(value, bool) or not numeric or not math.isfinite(value):
                raise ValueError(f"{name} must be a finite number of pixels, got {value!r}")

    @classmethod
    def from_fov(cls, width: int = 640, height: int = 480,
                 vertical_fov: float = 42.5) -> Intrinsics:
        """Square pixels, the principal point at the image centre and the given vertical
        field of view, degrees."""
        fov = check_positive("vertical_fov", vertical_fov, unit="degrees")
        if fov >= 180.0:
            raise ValueError(f"vertical_fov must be below 180 degrees, got {vertical_fov!r}")
        check_int("height", height, minimum=1, maximum=_MAX_SIDE)
        f = 0.5 * height / math.tan(math.radians(fov) / 2.0)
        return cls(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def matrix(self) -> np.ndarray:
        """The ``(3, 3)`` float64 intrinsic matrix ``K`` (Contact-GraspNet's ``K``)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def fov(self) -> tuple[float, float]:
        """Horizontal and vertical field of view through the image edges, degrees."""
        return (math.degrees(2.0 * math.atan(self.width / 2.0 / self.fx)),
                math.degrees(2.0 * math.atan(self.height / 2.0 / self.fy)))

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)``: the shape of its images."""
        return (self.height, self.width)


#: A RealSense D435 colour camera at 640 x 480 (module docstring).
REALSENSE_D435 = Intrinsics()


class PixelRays(NamedTuple):
    """The rays through every pixel centre of an image, row-major, camera frame
    (read-only arrays, cached per intrinsics by :func:`pixel_rays`)."""

    #: (h * w, 3) float64: unit vectors along ``((u - cx) / fx, (v - cy) / fy, 1)``.
    unit: np.ndarray
    #: (h * w, 3) float32: ``unit`` in float32 (what embree casts).
    unit32: np.ndarray


@functools.lru_cache(maxsize=8)
def pixel_rays(intrinsics: Intrinsics) -> PixelRays:
    """The :class:`PixelRays` of ``intrinsics`` (cached: the same arrays each call)."""
    u = (np.arange(intrinsics.width, dtype=np.float64) - intrinsics.cx) / intrinsics.fx
    v = (np.arange(intrinsics.height, dtype=np.float64) - intrinsics.cy) / intrinsics.fy
    grid = np.empty((intrinsics.height, intrinsics.width, 3))
    grid[..., 0] = u[None, :]
    grid[..., 1] = v[:, None]
    grid[..., 2] = 1.0
    raw = grid.reshape(-1, 3)
    unit = raw / np.linalg.norm(raw, axis=1, keepdims=True)
    unit32 = unit.astype(np.float32)
    for arr in (unit, unit32):
        arr.setflags(write=False)
    return PixelRays(unit, unit32)


@dataclasses.dataclass(frozen=True, eq=False)
class Camera:
    """A posed pinhole camera.

    Attributes
    ----------
    pose : (4, 4) float64
        World-from-camera rigid transform, OpenCV camera axes (module docstring), metres.
    intrinsics : Intrinsics
    """

    pose: np.ndarray
    intrinsics: Intrinsics = REALSENSE_D435

    def __post_init__(self) -> None:
        pose = check_poses(self.pose, "pose")
        if len(pose) != 1:
            raise ValueError(f"pose must be one (4, 4) transform, got shape "
                             f"{np.shape(self.pose)}")
        pose = pose[0]
        pose.setflags(write=False)
        object.__setattr__(self, "pose", pose)
        if not isinstance(self.intrinsics, Intrinsics):
            raise ValueError(f"intrinsics must be an Intrinsics, got "
                             f"{type(self.intrinsics).__name__}")

    @property
    def position(self) -> np.ndarray:
        """The camera centre ``(3,)`` in world coordinates, metres."""
        return self.pose[:3, 3].copy()

    def rays(self) -> tuple[np.ndarray, np.ndarray]:
        """Origins ``(h * w, 3)`` and unit directions ``(h * w, 3)`` (float64, world
        frame) of the rays through every pixel centre, row-major."""
        directions = pixel_rays(self.intrinsics).unit @ self.pose[:3, :3].T
        origins = np.broadcast_to(self.pose[:3, 3], directions.shape).copy()
        return origins, directions


def look_at(eye: Any, target: Any, up: Any = (0.0, 0.0, 1.0)) -> np.ndarray:
    """The world-from-camera pose ``(4, 4)`` of a camera at ``eye`` looking at ``target``.

    Its ``z`` axis points from ``eye`` to ``target``, its ``x`` axis (image right) is
    horizontal, perpendicular to ``up``, and its ``y`` axis (image down) has a negative
    component along ``up``: the image is upright. Looking along ``up`` (straight down or
    up) the image's ``y`` axis is taken along the world axis least aligned with ``up``.

    Parameters
    ----------
    eye, target : (3,) array_like, metres
    up : (3,) array_like
        The world's up direction (the support's normal), any length.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.scene.camera import look_at
    >>> pose = look_at([1.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    >>> pose[:3, 2].tolist(), (pose[:3, 1] + 0.0).tolist()  # forward -x, image down -z
    ([-1.0, 0.0, 0.0], [0.0, 0.0, -1.0])
    """
    eye = as_float_array("eye", eye, ndim=[1], last=[3])
    target = as_float_array("target", target, ndim=[1], last=[3])
    up = as_float_array("up", up, ndim=[1], last=[3])
    forward = target - eye
    distance = float(np.linalg.norm(forward))
    if distance == 0.0:
        raise ValueError("eye and target must differ: the camera would look nowhere")
    scale = float(np.linalg.norm(up))
    if scale == 0.0:
        raise ValueError("up must be a non-zero vector")
    z = forward / distance
    up = up / scale
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:  # looking along up: any horizontal image axis will do
        axis = np.zeros(3)
        axis[int(np.argmin(np.abs(up)))] = 1.0
        x = np.cross(z, axis)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, 0] = x
    pose[:3, 1] = np.cross(z, x)
    pose[:3, 2] = z
    pose[:3, 3] = eye
    return pose


def hemisphere_cameras(count: int, target: Any = (0.0, 0.0, 0.0), *,
                       distance: Sequence[float] = DISTANCE_RANGE,
                       elevation: Sequence[float] = ELEVATION_RANGE,
                       intrinsics: Intrinsics = REALSENSE_D435,
                       rng: np.random.Generator | int | None = None) -> list[Camera]:
    """``count`` cameras on the hemisphere above ``target``, each looking at it.

    Each camera's azimuth is uniform in [0, 360) degrees, its elevation above the plane
    ``z = target_z`` (the world's ``z`` is up) uniform in solid angle between the two
    bounds of ``elevation`` (so cameras spread evenly over the spherical band), its
    distance to ``target`` uniform between the bounds of ``distance``; :func:`look_at`
    orients it, the image upright.

    Parameters
    ----------
    count : int
        Number of cameras, >= 0.
    target : (3,) array_like, metres
        The point every camera looks at (the centre of the table top).
    distance : (2,) float, metres
        Smallest and largest distance to ``target`` (equal bounds: a fixed distance).
    elevation : (2,) float, degrees
        Smallest and largest elevation above the horizontal, within (0, 90].
    intrinsics : Intrinsics
    rng : numpy.random.Generator, int or None
        Same seed, same cameras.

    Returns
    -------
    list of Camera
    """
    count = check_int("count", count, minimum=0)
    target = as_float_array("target", target, ndim=[1], last=[3])
    near, far = _bounds("distance", distance)
    if near <= 0.0:
        raise ValueError(f"distance must be > 0 metres, got {tuple(distance)}")
    low, high = _bounds("elevation", elevation)
    if low <= 0.0 or high > 90.0:
        raise ValueError(f"elevation must lie in (0, 90] degrees, got {tuple(elevation)}")
    if not isinstance(intrinsics, Intrinsics):
        raise ValueError(f"intrinsics must be an Intrinsics, got {type(intrinsics).__name__}")
    rng = check_rng("rng", rng)
    draws = rng.random((count, 3))
    azimuth = 2.0 * math.pi * draws[:, 0]
    s_low, s_high = math.sin(math.radians(low)), math.sin(math.radians(high))
    elev = np.arcsin(s_low + (s_high - s_low) * draws[:, 1])
    dist = near + (far - near) * draws[:, 2]
    offsets = np.stack([np.cos(elev) * np.cos(azimuth), np.cos(elev) * np.sin(azimuth),
                        np.sin(elev)], axis=1) * dist[:, None]
    return [Camera(look_at(target + offset, target), intrinsics) for offset in offsets]


def _bounds(name: str, value: Sequence[float]) -> tuple[float, float]:
    arr = as_float_array(name, value, ndim=[1], last=[2])
    if arr[0] > arr[1]:
        raise ValueError(f"{name} must be (low, high) with low <= high, got {tuple(arr)}")
    return float(arr[0]), float(arr[1])


def opengl_pose(pose: Any) -> np.ndarray:
    """Contact-GraspNet's ``camera_pose``: the world-from-camera transform with OpenGL
    camera axes (``x`` right, ``y`` up, ``z`` backward), ``pose @ diag(1, -1, -1, 1)``.

    Parameters
    ----------
    pose : (4, 4) or (n, 4, 4) array_like
        World-from-camera poses, OpenCV axes (module docstring).

    Returns
    -------
    float64, the shape of ``pose``
        The map is its own inverse: ``opengl_pose(opengl_pose(p)) == p``.
    """
    arr = check_poses(pose, "pose")
    arr[:, :3, 1:3] *= -1.0
    return arr[0] if np.ndim(pose) == 2 else arr


def world_to_camera(points: Any, pose: Any) -> np.ndarray:
    """``points (..., 3)`` in world coordinates expressed in the camera frame of ``pose``
    (world-from-camera, ``(4, 4)``), float64, metres."""
    p = as_float_array("points", points, last=[3])
    camera = check_poses(pose, "pose")[0]
    return (p - camera[:3, 3]) @ camera[:3, :3]


def project(points: Any, intrinsics: Intrinsics) -> np.ndarray:
    """Pixel coordinates ``(..., 2)`` float64 ``(u, v)`` of ``points (..., 3)`` in the
    camera frame (NaN for points at ``z <= 0``, behind the camera)."""
    p = as_float_array("points", points, last=[3])
    z = p[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = np.stack([intrinsics.fx * p[..., 0] / z + intrinsics.cx,
                       intrinsics.fy * p[..., 1] / z + intrinsics.cy], axis=-1)
    uv[z <= 0] = np.nan
    return uv


def depth_to_points(depth: np.ndarray, intrinsics: Intrinsics) -> tuple[np.ndarray,
                                                                         np.ndarray]:
    """Back-project a depth image: the camera-frame point of every pixel with a depth.

    Parameters
    ----------
    depth : (height, width) float
        z-depth, metres; 0 (or NaN) where the pixel sees nothing.
    intrinsics : Intrinsics

    Returns
    -------
    points : (m, 3), the dtype of ``depth`` (float32 or float64), metres
        ``(depth (u - cx) / fx, depth (v - cy) / fy, depth)`` (Contact-GraspNet's
        ``depth2pc``), in row-major pixel order.
    pixels : (m,) int64
        Flat (row-major) index of each point's pixel: ``v * width + u``.
    """
    arr = np.asarray(depth)
    if arr.shape != intrinsics.shape:
        raise ValueError(f"depth must have shape {intrinsics.shape} (height, width), got "
                         f"{arr.shape}")
    if arr.dtype not in (np.float32, np.float64):
        arr = arr.astype(np.float64)
    flat = arr.reshape(-1)
    with np.errstate(invalid="ignore"):
        pixels = np.flatnonzero(flat > 0)
    z = flat[pixels]
    v, u = np.divmod(pixels, intrinsics.width)
    points = np.empty((len(pixels), 3), dtype=arr.dtype)
    points[:, 0] = (u - intrinsics.cx) * z / intrinsics.fx
    points[:, 1] = (v - intrinsics.cy) * z / intrinsics.fy
    points[:, 2] = z
    return points, pixels
