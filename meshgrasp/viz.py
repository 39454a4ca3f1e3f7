"""Visual inspection in rerun: objects, contacts, friction cones and scored grasps.

Every ``log_*`` function takes ``recording=`` (a ``rerun.RecordingStream``; rerun's global
one when omitted) and none starts a viewer: :func:`open_recording` is the one place that chooses
where the data goes (a file, a spawned viewer, a running viewer).

Entity layout (object frame = rerun's ``world``; right-handed, metres, ``+z`` up, declared
once on ``world`` by :func:`log_world`)::

    world                        ViewCoordinates RIGHT_HAND_Z_UP (static)
    world/object                 TransformAxes3D: the object frame's axes
    world/object/mesh            the surface (static)
    world/object/parts/part_NNN  convex parts (static; hidden by the default blueprint)
    world/object/center_of_mass  one point
    world/contacts/...           log_contacts: points, normals, cones, cone_edges
    world/grasps/fingers         box gripper: finger-box outlines of each drawn grasp,
                                 closed to its width (one Boxes3D batch)
    world/grasps/palms           box gripper: palm-box outlines (faint; hidden by default)
    world/grasps/eps_NN          mesh gripper: its mesh at each drawn grasp of epsilon bin NN
    world/grasps/failures        mesh gripper: its mesh at each drawn non-closure grasp
    world/grasps/axes            each drawn grasp's contact axis, in its grasp colour
    world/grasps/contacts        both contacts of each drawn grasp, in its grasp colour
    world/contact_sets/points    (contact sets instead of jaw grasps) their contacts
    world/selected               Transform3D over the ``grasp`` timeline: grasp i
    world/selected/fingers       box gripper: grasp i's fingers (see-through, solid edges)
    world/selected/palm          box gripper: its palm outline (faint)
    world/selected/gripper       mesh gripper: its mesh (colour over ``grasp``)
    world/selected_contacts/...  grasp i's contact axis, contacts, normals, friction cones
    scores/epsilon               Scalars over the ``grasp`` timeline
    summary                      TextDocument (markdown)

The ``grasp`` timeline is a sequence: index ``i`` is the i-th best grasp (epsilon largest
first, a stable sort; failures, epsilon 0, come last). It covers every grasp; the "drawn"
crowd may be limited to the best few (``max_grasps`` of :func:`log_grasp_scene`).

Colormap
--------
Grasps are coloured by epsilon on viridis (dark purple = low, yellow = high), sampled at
the 17 control points listed in :data:`VIRIDIS` and interpolated linearly. Epsilon is
normalised by ``epsilon_max`` (the largest epsilon shown unless given) and binned into
:data:`NUM_BINS` equal bins; every grasp of a bin gets the colour of the bin centre (one
gripper mesh per bin is what lets rerun draw thousands of mesh grippers as instances of
one mesh). Grasps that are not force closure get :data:`FAILURE_COLOR` (red).

Legibility
----------
A Panda-like palm (20 x 6 x 6 cm) is bigger than many objects, so the crowd is drawn as
outlines, not filled meshes: the fingers' boxes closed on the contacts and a contact axis
per grasp, the palms faint and hidden by default. The default camera frames the object's
bounding sphere, not the grippers.
"""

from __future__ import annotations

import logging
import os
import pathlib
import sys
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import as_float_array, check_int, check_positive

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr
    import rerun.blueprint as rrb
    import trimesh

    from meshgrasp.grasps import ContactSets, Grasps
    from meshgrasp.objects import GraspObject

logger = logging.getLogger(__name__)

#: The timeline along which grasps are stepped, best first.
GRASP_TIMELINE = "grasp"

#: viridis (matplotlib's default colormap, by van der Walt and Smith, CC0) at
#: t = 0, 1/16, ..., 1; values read from matplotlib's ``_cm_listed.py``.
VIRIDIS = np.array([
    [0.267004, 0.004874, 0.329415],
    [0.282327, 0.094955, 0.417331],
    [0.278826, 0.175490, 0.483397],
    [0.258965, 0.251537, 0.524736],
    [0.229739, 0.322361, 0.545706],
    [0.199430, 0.387607, 0.554642],
    [0.172719, 0.448791, 0.557885],
    [0.149039, 0.508051, 0.557250],
    [0.127568, 0.566949, 0.550556],
    [0.120638, 0.625828, 0.533488],
    [0.157851, 0.683765, 0.501686],
    [0.246070, 0.738910, 0.452024],
    [0.369214, 0.788888, 0.382914],
    [0.515992, 0.831158, 0.294279],
    [0.678489, 0.863742, 0.189503],
    [0.845561, 0.887322, 0.099702],
    [0.993248, 0.906157, 0.143936],
])

#: Camera distance from the look target, in radii of the framed sphere.
_EYE_DISTANCE = 2.3

#: Number of epsilon colour bins (one gripper mesh entity per bin).
NUM_BINS = 16

#: RGBA colour of grasps that are not force closure.
FAILURE_COLOR = (214, 39, 40, 255)

#: Opacity of the step-through gripper when it is a mesh (``from_mesh`` grippers).
SELECTED_ALPHA = 90

#: Opacity of the step-through gripper's palm outline (its fingers are opaque).
SELECTED_PALM_ALPHA = 110

#: Opacity of the crowd's finger outlines when at most :data:`CROWD_FEW` grasps are drawn
#: (fainter for more, see :func:`crowd_finger_alpha`), and of its palm outlines: the
#: contact axes, opaque, stand out in front of them.
CROWD_FINGER_ALPHA = 120
CROWD_FEW = 20
CROWD_PALM_ALPHA = 60

#: Line widths in UI points (screen space, so thin at any zoom): crowd finger outlines
#: (and the step-through palm's), crowd palm outlines, contact axes, the step-through
#: fingers' outlines.
OUTLINE_WIDTH = 0.6
PALM_WIDTH = 0.5
AXIS_WIDTH = 3.0
SELECTED_OUTLINE_WIDTH = 1.0

OBJECT_COLOR = (190, 190, 200, 255)
CONTACT_COLOR = (255, 140, 0, 255)
CONE_COLOR = (255, 165, 0, 90)
EDGE_COLOR = (255, 210, 120, 255)
_PART_PALETTE = np.array([[31, 119, 180], [255, 127, 14], [44, 160, 44], [148, 103, 189],
                          [140, 86, 75], [227, 119, 194], [188, 189, 34], [23, 190, 207]])


class ViewerUnavailableError(RuntimeError):
    """No viewer can be spawned here (no display, or no ``rerun`` executable)."""


# ---------------------------------------------------------------------------- colours
def colormap(t: Any) -> np.ndarray:
    """Viridis colours for values in [0, 1] (clipped).

    Parameters
    ----------
    t : (n,) float

    Returns
    -------
    (n, 4) uint8 RGBA
    """
    t = np.clip(np.asarray(t, dtype=np.float64), 0.0, 1.0)
    x = np.linspace(0.0, 1.0, len(VIRIDIS))
    rgb = np.stack([np.interp(t, x, VIRIDIS[:, c]) for c in range(3)], axis=-1)
    rgba = np.concatenate([np.round(rgb * 255), np.full(t.shape + (1,), 255.0)], axis=-1)
    return rgba.astype(np.uint8)


def epsilon_bins(epsilon: Any, force_closure: Any, *,
                 epsilon_max: float | None = None) -> np.ndarray:
    """The colour bin of each grasp: 0..NUM_BINS-1, or -1 for a failure.

    Parameters
    ----------
    epsilon : (n,) float
    force_closure : (n,) bool
    epsilon_max : float, optional
        Epsilon that maps to the top of the colormap; default the largest epsilon among the
        force-closure grasps (1 when there is none).
    """
    eps = np.asarray(epsilon, dtype=np.float64)
    fc = np.asarray(force_closure, dtype=bool)
    if epsilon_max is None:
        top = float(eps[fc].max()) if fc.any() else 0.0
        epsilon_max = top if top > 0 else 1.0
    t = np.clip(eps / epsilon_max, 0.0, 1.0)
    bins = np.minimum((t * NUM_BINS).astype(np.int64), NUM_BINS - 1)
    return np.where(fc, bins, -1)


def bin_colors() -> np.ndarray:
    """(NUM_BINS, 4) uint8: the colour of each epsilon bin (the colormap at its centre)."""
    return colormap((np.arange(NUM_BINS) + 0.5) / NUM_BINS)


def epsilon_colors(epsilon: Any, force_closure: Any, *,
                   epsilon_max: float | None = None) -> np.ndarray:
    """(n, 4) uint8 RGBA colour of each grasp, as drawn (binned viridis, failures red).

    Parameters
    ----------
    epsilon : (n,) float
    force_closure : (n,) bool
    epsilon_max : float, optional
        As for :func:`epsilon_bins`.
    """
    bins = epsilon_bins(epsilon, force_closure, epsilon_max=epsilon_max)
    return _color_table()[bins]


def _color_table() -> np.ndarray:
    """(NUM_BINS + 1, 4) uint8: the bins' colours, then the failure colour, so that bin -1
    picks the last row."""
    return np.vstack([bin_colors(), np.asarray(FAILURE_COLOR, dtype=np.uint8)])


# ---------------------------------------------------------------------------- recordings
def _rr() -> Any:
    try:
        import rerun
    except ImportError as exc:  # pragma: no cover - rerun-sdk is a dependency
        raise ImportError("meshgrasp.viz needs rerun-sdk: pip install rerun-sdk") from exc
    return rerun


def has_display() -> bool:
    """Whether a viewer window could open here (a display on Linux; always elsewhere)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def open_recording(*, save: str | os.PathLike[str] | None = None, spawn: bool = False,
                   connect: str | None = None, application_id: str = "meshgrasp",
                   recording_id: str | None = None) -> rr.RecordingStream:
    """A new recording stream sending to a file, a spawned viewer or a running viewer.

    Exactly one of ``save``, ``spawn`` and ``connect`` may be given; with none the stream
    buffers in memory (useful for tests or to call ``.save()`` yourself later).

    Parameters
    ----------
    save : path, optional
        Write an ``.rrd`` file (open it with ``rerun FILE.rrd``).
    spawn : bool
        Start a viewer process and stream to it.
    connect : str, optional
        Stream to a running viewer, e.g. ``rerun+http://127.0.0.1:9876/proxy``.
    application_id : str
        rerun's application id (recordings with one id share blueprints in the viewer).
    recording_id : str, optional
        rerun's recording id (random when None).

    Raises
    ------
    ValueError
        More than one destination, or a malformed ``connect`` URL.
    ViewerUnavailableError
        ``spawn=True`` where no viewer window can open (no display) or no ``rerun``
        executable is found. Checked before spawning, so it never hangs.
    """
    chosen = [name for name, v in (("save", save), ("spawn", spawn), ("connect", connect))
              if v not in (None, False)]
    if len(chosen) > 1:
        raise ValueError(f"give at most one of save, spawn and connect, got {chosen}")
    if connect is not None:
        _check_connect_url(connect)
    if spawn:
        _check_can_spawn()
    rerun = _rr()
    rec = rerun.RecordingStream(application_id, recording_id=recording_id)
    if save is not None:
        path = pathlib.Path(save)
        if not path.parent.is_dir():
            raise ValueError(f"save: folder {str(path.parent)!r} does not exist")
        rec.save(path)
    elif spawn:
        rec.spawn()
    elif connect is not None:
        rec.connect_grpc(str(connect))
    return rec


def _check_connect_url(connect: str) -> None:
    """Raise ``ValueError`` unless ``connect`` is a rerun URL (``rerun://``, ``rerun+http://``
    or ``rerun+https://``)."""
    if not str(connect).startswith(("rerun://", "rerun+http://", "rerun+https://")):
        raise ValueError("connect must be a rerun URL such as "
                         f"rerun+http://127.0.0.1:9876/proxy, got {connect!r}")


def _check_can_spawn() -> None:
    import shutil

    if not has_display():
        raise ViewerUnavailableError(
            "cannot spawn the rerun viewer: no display ($DISPLAY and $WAYLAND_DISPLAY are "
            "unset). Save to a file instead (--save FILE.rrd) and open it where there is a "
            "screen with `rerun FILE.rrd`, or stream to a viewer elsewhere (--connect URL).")
    if shutil.which("rerun") is None:
        # rerun-sdk's spawn looks on PATH only; a virtualenv's bin folder may not be on it.
        here = os.path.dirname(sys.executable)
        hint = (f" (there is one in {here}: activate the virtualenv or add it to PATH)"
                if shutil.which("rerun", path=here) else " (it comes with rerun-sdk)")
        raise ViewerUnavailableError("cannot spawn the rerun viewer: no `rerun` executable "
                                     f"on PATH{hint}")


def _stream(recording: rr.RecordingStream | None) -> Any:
    if recording is not None:
        return recording
    rerun = _rr()
    rec = rerun.get_global_data_recording()
    if rec is None:
        raise ValueError("recording is None and there is no global rerun recording; pass "
                         "recording=meshgrasp.viz.open_recording(...) or call rr.init first")
    return rec


# ---------------------------------------------------------------------------- geometry
def _tangents(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents per unit normal: the statics code's own basis, so that drawn
    pyramid edges are the ones the wrench matrix uses."""
    from meshgrasp.wrench import tangent_basis

    return tangent_basis(normals)


def cone_meshes(points: np.ndarray, normals: np.ndarray, friction: float, height: float,
                *, segments: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of the true Coulomb cones, drawn outside the surface.

    Cone k has its apex at ``points[k]``, its axis along ``-normals[k]`` (out of the
    object) and half-angle ``atan(friction)``: the lines of action of every force a finger
    may push with (a force pushes from inside the cone towards the apex).

    Parameters
    ----------
    points : (k, 3) float64, metres
        Contact points.
    normals : (k, 3) float64
        Unit normals pointing INTO the object.
    friction : float
        Coulomb coefficient mu (>= 0).
    height : float, metres
        Distance from apex to rim along the axis.
    segments : int
        Triangles per cone.

    Returns
    -------
    vertices : (k * (segments + 1), 3) float64, metres
    triangles : (k * segments, 3) uint32
    """
    k = len(points)
    t1, t2 = _tangents(normals)
    theta = 2 * np.pi * np.arange(segments) / segments
    ring = (np.cos(theta)[None, :, None] * t1[:, None, :]
            + np.sin(theta)[None, :, None] * t2[:, None, :])
    rim = (points - height * normals)[:, None, :] + friction * height * ring
    vertices = np.concatenate([points[:, None, :], rim], axis=1).reshape(-1, 3)
    base = (np.arange(k) * (segments + 1))[:, None]
    j = np.arange(segments)[None, :]
    tri = np.stack([np.broadcast_to(base, (k, segments)), base + 1 + j,
                    base + 1 + (j + 1) % segments], axis=-1)
    return vertices, tri.reshape(-1, 3).astype(np.uint32)


def cone_edges(points: np.ndarray, normals: np.ndarray, friction: float, height: float,
               num_edges: int) -> np.ndarray:
    """Line segments along the linearized cone edges, (k * num_edges, 2, 3), metres.

    Edge j is :func:`meshgrasp.wrench.cone_edges`'s
    ``d_j = n + mu (cos(2 pi j/m) t1 + sin(2 pi j/m) t2)`` (the edges the wrench matrix
    uses), drawn from ``p - height * d_j`` (on the true cone's rim: the pyramid is
    inscribed) to the contact ``p``.

    Parameters
    ----------
    points : (k, 3) float64, metres
        Contact points.
    normals : (k, 3) float64
        Unit normals pointing INTO the object.
    friction : float
        Coulomb coefficient mu (>= 0).
    height : float, metres
        Length scale of the drawn edges (the true cone's height).
    num_edges : int
        Edges m of each linearized cone (>= 3).
    """
    from meshgrasp.wrench import cone_edges as edge_directions

    d = edge_directions(normals, np.full(len(normals), friction), num_edges)
    start = points[:, None, :] - height * d
    end = np.broadcast_to(points[:, None, :], start.shape)
    return np.stack([start, end], axis=2).reshape(-1, 2, 3)


def _quaternions_xyzw(rotations: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(rotations).as_quat()  # scipy's order is xyzw, as rerun's


def _mesh3d(rerun: Any, mesh: trimesh.Trimesh, color: Any = None) -> Any:
    return rerun.Mesh3D(vertex_positions=np.asarray(mesh.vertices, dtype=np.float32),
                        triangle_indices=np.asarray(mesh.faces, dtype=np.uint32),
                        vertex_normals=np.asarray(mesh.vertex_normals, dtype=np.float32),
                        albedo_factor=color)


# ---------------------------------------------------------------------------- logging
def log_world(*, recording: rr.RecordingStream | None = None, entity: str = "world") -> None:
    """Declare the world frame once: right-handed, metres, ``+z`` up (static)."""
    rerun = _rr()
    _stream(recording).log(entity, rerun.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)


def log_object(obj: GraspObject, *, recording: rr.RecordingStream | None = None,
               entity: str = "world/object") -> None:
    """Log an object: its mesh, convex parts, centre of mass and axes (all static).

    Parameters
    ----------
    obj : GraspObject
        As returned by :func:`meshgrasp.load_object`.
    recording : rerun.RecordingStream, optional
    entity : str
        Root entity path; children are ``mesh``, ``parts/part_NNN``, ``center_of_mass``.
    """
    rerun = _rr()
    rec = _stream(recording)
    length = float(obj.characteristic_length)
    rec.log(entity, rerun.TransformAxes3D(axis_length=0.5 * length), static=True)
    rec.log(f"{entity}/mesh", _mesh3d(rerun, obj.mesh, OBJECT_COLOR), static=True)
    for i, part in enumerate(obj.parts):
        rgb = _PART_PALETTE[i % len(_PART_PALETTE)]
        rec.log(f"{entity}/parts/part_{i:03d}", _mesh3d(rerun, part, (*rgb, 110)),
                static=True)
    rec.log(f"{entity}/center_of_mass",
            rerun.Points3D([obj.center_of_mass], radii=0.02 * length,
                           colors=[(20, 20, 20)], labels=["centre of mass"],
                           show_labels=False), static=True)


def log_contacts(points: Any, normals: Any, *, friction: float | None = None,
                 num_edges: int | None = None, length: float = 0.02,
                 recording: rr.RecordingStream | None = None,
                 entity: str = "world/contacts") -> None:
    """Log contact points, inward normals and friction cones (static).

    Parameters
    ----------
    points : (k, 3) float, metres
    normals : (k, 3) float
        Unit normals pointing INTO the object; drawn as arrows that end at the contact.
    friction : float, optional
        Coulomb coefficient mu; when given, the true cones (half-angle atan(mu)) are drawn
        as translucent meshes at ``entity/cones``.
    num_edges : int, optional
        With ``friction``: also draw the linearized cone's edges (``entity/cone_edges``).
    length : float, metres
        Arrow length and cone height.
    recording : rerun.RecordingStream, optional
    entity : str
    """
    p = as_float_array("points", points, ndim=(2,), last=(3,))
    n = as_float_array("normals", normals, ndim=(2,), last=(3,))
    if p.shape != n.shape:
        raise ValueError(f"points and normals must have the same shape, got {p.shape} "
                         f"and {n.shape}")
    length = check_positive("length", length)
    if friction is not None:
        friction = check_positive("friction", friction, allow_zero=True)
    if num_edges is not None:
        num_edges = check_int("num_edges", num_edges, minimum=3)
    norms = np.linalg.norm(n, axis=1, keepdims=True)
    if np.any(norms == 0):
        raise ValueError("normals must be non-zero")
    n = n / norms
    _log_contact_geometry(_rr(), _stream(recording), entity, p, n, friction=friction,
                          num_edges=num_edges, length=length, static=True)


def _log_contact_geometry(rerun: Any, rec: Any, entity: str, p: np.ndarray, n: np.ndarray,
                          *, friction: float | None, num_edges: int | None, length: float,
                          static: bool) -> None:
    rec.log(f"{entity}/points", rerun.Points3D(p, radii=0.08 * length, colors=CONTACT_COLOR),
            static=static)
    rec.log(f"{entity}/normals",
            rerun.Arrows3D(origins=p - length * n, vectors=length * n, colors=CONTACT_COLOR,
                           radii=0.03 * length), static=static)
    if friction is not None:
        vertices, triangles = cone_meshes(p, n, friction, length)
        rec.log(f"{entity}/cones",
                rerun.Mesh3D(vertex_positions=vertices, triangle_indices=triangles,
                             albedo_factor=CONE_COLOR), static=static)
        if num_edges is not None:
            rec.log(f"{entity}/cone_edges",
                    rerun.LineStrips3D(cone_edges(p, n, friction, length, num_edges),
                                       colors=EDGE_COLOR, radii=0.01 * length),
                    static=static)


def _check_grasps(grasps: Any, *, sets: bool = False) -> None:
    from meshgrasp.grasps import ContactSets, Grasps

    kinds = (Grasps, ContactSets) if sets else (Grasps,)
    if not isinstance(grasps, kinds):
        names = " or ".join(f"meshgrasp.{k.__name__}" for k in kinds)
        raise ValueError(f"grasps must be a {names}, got {type(grasps).__name__}")


def gripper_boxes(gripper: Any, widths: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """The boxes a gripper is made of, closed to each grasp's width, or None when the
    gripper is not made of boxes.

    A :class:`~meshgrasp.grippers.ParallelJawGripper` with the default box geometry gives
    its own ``boxes(w)`` (finger at -x, finger at +x, palm) at ``w = width`` clipped to its
    opening range. One built with ``from_mesh`` gives None (its ``boxes()`` are only the
    bounding boxes of its meshes, not its geometry): it is drawn as its mesh, fully open.
    So does a duck-typed gripper with ``mesh()`` only.

    Parameters
    ----------
    gripper : ParallelJawGripper
    widths : (n,) float, metres

    Returns
    -------
    extents : (m, 3) float64, metres
    transforms : (n, m, 4, 4) float64
        Gripper-from-box transforms of each grasp's boxes.
    """
    boxes = getattr(gripper, "boxes", None)
    to_dict = getattr(gripper, "to_dict", None)
    lo, hi = getattr(gripper, "min_width", None), getattr(gripper, "max_width", None)
    if boxes is None or lo is None or hi is None or (
            to_dict is not None and "finger_mesh" in to_dict()):
        return None
    # Box fingers translate along x with the opening and the palm stays: every box
    # transform is affine in the width, so two calls give them all (no call per grasp).
    extents, t_lo = boxes(lo)
    _, t_hi = boxes(hi)
    w = np.clip(np.asarray(widths, dtype=np.float64), lo, hi)
    s = ((w - lo) / (hi - lo))[:, None, None, None]
    transforms = (1.0 - s) * np.asarray(t_lo)[None] + s * np.asarray(t_hi)[None]
    return np.asarray(extents, dtype=np.float64), transforms


def _posed_boxes(poses: np.ndarray, quats: np.ndarray, extents: np.ndarray,
                 transforms: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres, xyzw quaternions and half sizes, (n * m, .), of m boxes given per grasp by
    base-from-box ``transforms`` (n, m, 4, 4) at object-from-gripper-base ``poses`` (whose
    xyzw quaternions are ``quats``, (n, 4))."""
    m = transforms.shape[1]
    centers = (np.einsum("nij,nmj->nmi", poses[:, :3, :3], transforms[:, :, :3, 3])
               + poses[:, None, :3, 3]).reshape(-1, 3)
    if np.allclose(transforms[:, :, :3, :3], np.eye(3)):
        box_quats = np.repeat(quats, m, axis=0)  # axis-aligned boxes: the grasp's rotation
    else:
        box_quats = _quaternions_xyzw((poses[:, None, :3, :3] @ transforms[:, :, :3, :3])
                                      .reshape(-1, 3, 3))
    half = np.tile(0.5 * extents, (len(poses), 1))
    return centers, box_quats, half


def crowd_finger_alpha(drawn: int) -> int:
    """Opacity of the crowd's finger outlines for ``drawn`` grasps drawn together:
    :data:`CROWD_FINGER_ALPHA` up to :data:`CROWD_FEW` grasps, then falling as
    ``1 / sqrt(drawn)`` (a crowd twice as dense is about as bright), never below 30."""
    scale = np.sqrt(CROWD_FEW / max(int(drawn), CROWD_FEW))
    return int(max(30, round(CROWD_FINGER_ALPHA * scale)))


def contact_axes(contacts: np.ndarray, overhang: float) -> np.ndarray:
    """Each grasp's contact axis: the segment from contact 0 to contact 1, extended by
    ``overhang`` metres beyond each contact (so that it shows outside an opaque object).

    Parameters
    ----------
    contacts : (n, 2, 3) float, metres
    overhang : float, metres

    Returns
    -------
    (n, 2, 3) float64, metres
    """
    c = np.asarray(contacts, dtype=np.float64)
    axis = c[:, 1] - c[:, 0]
    u = axis / np.maximum(np.linalg.norm(axis, axis=1, keepdims=True), 1e-300)
    return np.stack([c[:, 0] - overhang * u, c[:, 1] + overhang * u], axis=1)


def log_grasps(grasps: Grasps, gripper: Any, *, friction: float | None = None,
               epsilon_max: float | None = None, length: float = 0.02, crowd_alpha: int = 20,
               max_drawn: int | None = None, recording: rr.RecordingStream | None = None,
               entity: str = "world") -> None:
    """Log the gripper at the grasp poses, coloured by epsilon, and step through them.

    The crowd (the best ``max_drawn`` grasps, all when None; static):

    - a gripper made of boxes (:func:`gripper_boxes`) is drawn as the wireframe outlines of
      its own boxes, closed to each grasp's width (its pads on the contacts): one
      ``Boxes3D`` batch for the fingers (``world/grasps/fingers``, 2 boxes per grasp,
      best first) and one, faint and hidden by the default blueprint, for the rest of the
      hand (``world/grasps/palms``). A gripper made of meshes (``from_mesh``) is drawn as
      its mesh, fully open and nearly transparent (``crowd_alpha``): one mesh per colour
      bin (``world/grasps/eps_NN``, ``world/grasps/failures``) at its grasps' poses
      through ``InstancePoses3D``.
    - ``world/grasps/axes``: each grasp's contact axis, a line through its two contacts
      (:func:`contact_axes`), in its colour.
    - ``world/grasps/contacts``: both contacts of each grasp, in its colour.

    The step-through (every grasp, on the ``grasp`` timeline, best first):
    ``world/selected`` carries grasp i's pose; a box gripper's fingers
    (``world/selected/fingers``, filled see-through, closed to grasp i's width) and the
    rest of its hand (``world/selected/palm``, outlines) are drawn in grasp i's colour, a
    mesh gripper as its mesh (``world/selected/gripper``); ``world/selected_contacts``
    holds its contact axis, two contacts, inward normals and friction cones.

    Parameters
    ----------
    grasps : Grasps
        Any order; drawn sorted best first.
    gripper : ParallelJawGripper
        Anything with ``.mesh(width=None) -> trimesh.Trimesh`` in the base frame (the
        pose convention of :mod:`meshgrasp.grippers`: poses are object-from-base).
    friction : float, optional
        Draw the selected grasp's friction cones with this coefficient.
    epsilon_max : float, optional
        Epsilon at the top of the colormap (default: the largest epsilon shown).
    length : float, metres
        Arrow length / cone height of the selected contacts, contact point size, and twice
        the contact axes' overhang beyond the contacts.
    crowd_alpha : int
        Opacity 0-255 of the crowd of gripper meshes (mesh grippers only; box grippers are
        drawn as outlines).
    max_drawn : int, optional
        Draw only the best ``max_drawn`` grasps together (the step-through has them all).
    recording : rr.RecordingStream, optional
    entity : str
        The world entity under which ``grasps``, ``selected`` and ``selected_contacts`` go.
    """
    _check_grasps(grasps)
    length = check_positive("length", length)
    crowd_alpha = check_int("crowd_alpha", crowd_alpha, minimum=0)
    if crowd_alpha > 255:
        raise ValueError(f"crowd_alpha must be <= 255, got {crowd_alpha}")
    if max_drawn is not None:
        max_drawn = check_int("max_drawn", max_drawn, minimum=0)
    if friction is not None:
        friction = check_positive("friction", friction, allow_zero=True)
    rerun = _rr()
    rec = _stream(recording)
    g = grasps.sorted_best_first()
    count = len(g)
    poses = np.asarray(g.poses, dtype=np.float64)
    translations = poses[:, :3, 3]
    quats = _quaternions_xyzw(poses[:, :3, :3]) if count else np.zeros((0, 4))
    bins = epsilon_bins(g.epsilon, g.force_closure, epsilon_max=epsilon_max)
    table = _color_table()
    colors = table[bins]
    boxes = gripper_boxes(gripper, g.widths)
    mesh = gripper.mesh() if boxes is None else None

    drawn = count if max_drawn is None else min(count, max_drawn)
    if drawn and boxes is not None:
        # Fingers (the first two boxes) apart from the rest of the hand: palms are big next
        # to most objects, so they are drawn faint and start hidden.
        extents, transforms = boxes
        for path, pick, alpha, width in (
                (f"{entity}/grasps/fingers", slice(0, 2), crowd_finger_alpha(drawn),
                 OUTLINE_WIDTH),
                (f"{entity}/grasps/palms", slice(2, None), CROWD_PALM_ALPHA, PALM_WIDTH)):
            m = len(extents[pick])
            if m == 0:
                continue
            centers, box_quats, half = _posed_boxes(poses[:drawn], quats[:drawn],
                                                    extents[pick], transforms[:drawn, pick])
            box_colors = np.repeat(colors[:drawn], m, axis=0)
            box_colors[:, 3] = alpha
            rec.log(path, rerun.Boxes3D(centers=centers, half_sizes=half,
                                        quaternions=box_quats, colors=box_colors,
                                        radii=rerun.Radius.ui_points(width),
                                        fill_mode="MajorWireframe"), static=True)
    elif drawn:
        # A mesh gripper: the mesh logged once per bin (its colour is the mesh's albedo),
        # the poses of the bin's grasps its instances.
        for b in range(-1, NUM_BINS):
            sel = np.flatnonzero(bins[:drawn] == b)
            if len(sel) == 0:
                continue
            path = f"{entity}/grasps/failures" if b < 0 else f"{entity}/grasps/eps_{b:02d}"
            color = table[b].copy()
            color[3] = crowd_alpha
            assert mesh is not None  # no boxes: a gripper built from meshes
            rec.log(path, _mesh3d(rerun, mesh, color), static=True)
            rec.log(path, rerun.InstancePoses3D(translations=translations[sel],
                                                quaternions=quats[sel]), static=True)
    if drawn:
        rec.log(f"{entity}/grasps/axes",
                rerun.LineStrips3D(contact_axes(g.contacts[:drawn], 0.5 * length),
                                   colors=colors[:drawn],
                                   radii=rerun.Radius.ui_points(AXIS_WIDTH)), static=True)
        rec.log(f"{entity}/grasps/contacts",
                rerun.Points3D(g.contacts[:drawn].reshape(-1, 3),
                               colors=np.repeat(colors[:drawn], 2, axis=0),
                               radii=0.12 * length), static=True)
    if count == 0:
        return

    # The step-through, one row per grasp on the grasp timeline (columns, not a loop).
    # No static colours on these entities: a static component would hide the per-grasp ones.
    index = [rerun.TimeColumn(GRASP_TIMELINE, sequence=np.arange(count))]
    rec.send_columns(f"{entity}/selected", indexes=index,
                     columns=rerun.Transform3D.columns(translation=translations,
                                                       quaternion=quats))
    if boxes is not None:
        extents, transforms = boxes
        for path, pick, fill, alpha, width in (
                (f"{entity}/selected/fingers", slice(0, 2), "TransparentFillMajorWireframe",
                 255, SELECTED_OUTLINE_WIDTH),
                (f"{entity}/selected/palm", slice(2, None), "MajorWireframe",
                 SELECTED_PALM_ALPHA, OUTLINE_WIDTH)):
            m = len(extents[pick])
            if m == 0:
                continue
            t = transforms[:, pick]
            rec.log(path, rerun.Boxes3D.from_fields(
                half_sizes=0.5 * extents[pick],
                quaternions=_quaternions_xyzw(t[0, :, :3, :3]),
                radii=rerun.Radius.ui_points(width), fill_mode=fill),
                static=True)
            box_colors = np.repeat(colors, m, axis=0)
            box_colors[:, 3] = alpha
            rec.send_columns(path, indexes=index, columns=rerun.Boxes3D.columns(
                centers=t[:, :, :3, 3].reshape(-1, 3),
                colors=box_colors).partition(np.full(count, m)))
    else:
        assert mesh is not None  # no boxes: a gripper built from meshes
        rec.log(f"{entity}/selected/gripper", _mesh3d(rerun, mesh), static=True)
        selected = colors.copy()
        selected[:, 3] = SELECTED_ALPHA  # see-through enough to show the contacts and cones
        rec.send_columns(f"{entity}/selected/gripper", indexes=index,
                         columns=rerun.Mesh3D.columns(albedo_factor=selected))
    rec.send_columns(f"{entity}/selected_contacts/axis", indexes=index,
                     columns=rerun.LineStrips3D.columns(
                         strips=contact_axes(g.contacts, 0.5 * length)).partition(
                             np.ones(count, dtype=np.int64)))
    rec.log(f"{entity}/selected_contacts/axis",
            rerun.LineStrips3D.from_fields(colors=CONTACT_COLOR,
                                           radii=rerun.Radius.ui_points(AXIS_WIDTH)),
            static=True)
    _log_selected_contacts(rerun, rec, f"{entity}/selected_contacts", index, g.contacts,
                           g.normals, friction=friction, length=length)


def log_fork_markers(poses: Any, gripper: Any, *, colors: Any = None,
                     width: float = AXIS_WIDTH, recording: rr.RecordingStream | None = None,
                     entity: str = "world/markers") -> None:
    """Log ACRONYM-style fork markers (:func:`meshgrasp.grippers.fork_marker`) at
    object-from-gripper-base ``poses``: one ``LineStrips3D`` batch, 2 strips per pose
    (the stem, and the crossbar with both fingers as one U), static.

    Parameters
    ----------
    poses : (n, 4, 4) float64
        Object-from-gripper-base transforms (``Grasps.poses``, ``grasps/transforms``).
    gripper : ParallelJawGripper
    colors : (n, 4) uint8, optional
        One RGBA colour per pose.
    width : float
        Line width, UI points.
    recording : rr.RecordingStream, optional
    entity : str
    """
    from meshgrasp.grippers import fork_marker

    rerun = _rr()
    rec = _stream(recording)
    p = as_float_array("poses", poses, ndim=(3,))
    if p.shape[1:] != (4, 4):
        raise ValueError(f"poses must have shape (n, 4, 4), got {p.shape}")
    seg = fork_marker(gripper)
    stem = seg[0]
    fork = np.stack([seg[2, 1], seg[2, 0], seg[3, 0], seg[3, 1]])  # finger, bar, finger
    local = [stem, fork]
    strips = [np.einsum("nij,kj->nki", p[:, :3, :3], pts) + p[:, None, :3, 3] for pts in local]
    flat = [s for i in range(len(p)) for s in (strips[0][i], strips[1][i])]
    kwargs: dict[str, Any] = {"radii": rerun.Radius.ui_points(width)}
    if colors is not None:
        kwargs["colors"] = np.repeat(np.asarray(colors, dtype=np.uint8), 2, axis=0)
    rec.log(entity, rerun.LineStrips3D(flat, **kwargs), static=True)


def _log_selected_contacts(rerun: Any, rec: Any, base: str, index: list[Any],
                           contacts: np.ndarray, normals: np.ndarray, *,
                           friction: float | None, length: float) -> None:
    """Grasp i's k contacts, normals and cones as row i of columns on the grasp timeline."""
    count, k = contacts.shape[:2]
    p = contacts.reshape(-1, 3)
    n = normals.reshape(-1, 3)
    n = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    per_row = np.full(count, k)
    rec.send_columns(f"{base}/points", indexes=index,
                     columns=rerun.Points3D.columns(positions=p).partition(per_row))
    rec.log(f"{base}/points", rerun.Points3D.from_fields(radii=0.1 * length,
                                                         colors=CONTACT_COLOR), static=True)
    rec.send_columns(f"{base}/normals", indexes=index,
                     columns=rerun.Arrows3D.columns(origins=p - length * n,
                                                    vectors=length * n).partition(per_row))
    rec.log(f"{base}/normals", rerun.Arrows3D.from_fields(colors=CONTACT_COLOR,
                                                          radii=0.03 * length), static=True)
    if friction is not None:
        vertices, triangles = cone_meshes(p, n, friction, length)
        per_v, per_t = k * (len(vertices) // len(p)), k * (len(triangles) // len(p))
        # Triangle indices are per row: row i indexes its own vertices from 0.
        local = triangles.reshape(count, per_t, 3) - (np.arange(count) * per_v)[:, None, None]
        cols = [*rerun.Mesh3D.columns(vertex_positions=vertices).partition(
                    np.full(count, per_v)),
                *rerun.Mesh3D.columns(triangle_indices=local.reshape(-1, 3).astype(
                    np.uint32)).partition(np.full(count, per_t))]
        rec.send_columns(f"{base}/cones", indexes=index, columns=cols)
        rec.log(f"{base}/cones", rerun.Mesh3D.from_fields(albedo_factor=CONE_COLOR),
                static=True)


def log_contact_sets(sets: ContactSets, *, friction: float | None = None,
                     epsilon_max: float | None = None, length: float = 0.02,
                     max_drawn: int | None = None, recording: rr.RecordingStream | None = None,
                     entity: str = "world") -> None:
    """Log n-finger contact sets: the sets' contacts, and a step-through, best first.

    ``world/contact_sets/points`` holds the contacts of the best ``max_drawn`` sets in
    their epsilon colours (static); ``world/selected_contacts`` holds set i's contacts,
    normals and cones on the ``grasp`` timeline for every set, as :func:`log_grasps` does
    for jaw grasps.

    Parameters
    ----------
    sets : ContactSets
    friction, epsilon_max, length, max_drawn, recording, entity
        As for :func:`log_grasps`.
    """
    from meshgrasp.grasps import ContactSets

    if not isinstance(sets, ContactSets):
        raise ValueError(f"sets must be a meshgrasp.ContactSets, got {type(sets).__name__}")
    length = check_positive("length", length)
    if friction is not None:
        friction = check_positive("friction", friction, allow_zero=True)
    if max_drawn is not None:
        max_drawn = check_int("max_drawn", max_drawn, minimum=0)
    rerun = _rr()
    rec = _stream(recording)
    g = sets.sorted_best_first()
    if len(g) == 0:
        return
    k = g.contacts.shape[1]
    colors = epsilon_colors(g.epsilon, g.force_closure, epsilon_max=epsilon_max)
    drawn = g if max_drawn is None else g[:max_drawn]
    if len(drawn):
        rec.log(f"{entity}/contact_sets/points",
                rerun.Points3D(drawn.contacts.reshape(-1, 3),
                               colors=np.repeat(colors[:len(drawn)], k, axis=0),
                               radii=0.12 * length), static=True)
    index = [rerun.TimeColumn(GRASP_TIMELINE, sequence=np.arange(len(g)))]
    _log_selected_contacts(rerun, rec, f"{entity}/selected_contacts", index, g.contacts,
                           g.normals, friction=friction, length=length)


def summary_markdown(grasps: Grasps | ContactSets, summary: Mapping[str, Any] | None = None, *,
                     drawn: int | None = None) -> str:
    """The summary panel's markdown: parameters, counts and epsilon quantiles."""
    eps = np.asarray(grasps.epsilon, dtype=np.float64)
    fc = np.asarray(grasps.force_closure, dtype=bool)
    lines = ["# meshgrasp grasps", ""]
    if summary:
        lines += ["| parameter | value |", "|---|---|"]
        lines += [f"| {k} | {_fmt(v)} |" for k, v in summary.items()]
        lines.append("")
    n = len(grasps)
    lines += ["## Counts", "", f"- grasps: {n}",
              f"- force closure: {int(fc.sum())} ({100.0 * fc.mean() if n else 0.0:.1f} %)",
              f"- not force closure: {int(n - fc.sum())}"]
    if drawn is not None and drawn < n:
        lines.append(f"- drawn together: the best {drawn} (the `grasp` timeline has all)")
    lines.append("")
    if fc.any():
        q = np.quantile(eps[fc], [0.0, 0.25, 0.5, 0.75, 1.0])
        lines += ["## Epsilon (force-closure grasps)", "",
                  "| min | 25 % | median | 75 % | max |", "|---|---|---|---|---|",
                  "| " + " | ".join(f"{v:.4g}" for v in q) + " |", ""]
    lines += ["Colours: viridis by epsilon (purple low, yellow high); red: not force closure.",
              "Step through grasps best first on the `grasp` timeline."]
    return "\n".join(lines)


def _fmt(value: Any) -> str:
    if isinstance(value, float | np.floating):
        return f"{float(value):.6g}"
    if isinstance(value, np.ndarray):
        return np.array2string(value, precision=4, separator=", ")
    return str(value).replace("|", "\\|").replace("\n", " ")


def log_scores(grasps: Grasps | ContactSets, summary: Mapping[str, Any] | None = None, *,
               recording: rr.RecordingStream | None = None, drawn: int | None = None,
               entity: str = "scores", summary_entity: str = "summary") -> None:
    """Log epsilon over the ``grasp`` timeline (best first) and the summary text.

    Parameters
    ----------
    grasps : Grasps or ContactSets
        Any order; sorted best first (stable) so that row i of ``scores/epsilon`` is the
        grasp drawn at ``world/selected`` at index i.
    summary : mapping, optional
        Parameters to list in the summary panel (object, sampler settings, ...).
    recording : rerun.RecordingStream, optional
    drawn : int, optional
        How many of the best grasps the 3D view draws together (noted in the summary).
    """
    _check_grasps(grasps, sets=True)
    rerun = _rr()
    rec = _stream(recording)
    g = grasps.sorted_best_first()
    plotted = g
    rec.log(f"{entity}/epsilon",
            rerun.SeriesLines(names="epsilon", colors=(255, 190, 60), widths=2.0), static=True)
    if len(plotted):
        eps = np.asarray(plotted.epsilon, dtype=np.float64)
        rec.send_columns(f"{entity}/epsilon",
                         indexes=[rerun.TimeColumn(GRASP_TIMELINE, sequence=np.arange(len(eps)))],
                         columns=rerun.Scalars.columns(scalars=eps))
    rec.log(summary_entity, rerun.TextDocument(summary_markdown(g, summary, drawn=drawn),
                                               media_type=rerun.MediaType.MARKDOWN),
            static=True)


def default_blueprint(center: Any = None, radius: float | None = None, *,
                      num_grasps: int | None = None,
                      epsilon_max: float | None = None) -> rrb.Blueprint:
    """The default layout: the 3D world, the epsilon plot, the summary; panels collapsed.

    Parameters
    ----------
    center : (3,) float, metres, optional
        Where the 3D camera looks (:func:`log_grasp_scene`: the object's bounding-box
        centre).
    radius : float, metres, optional
        Radius of the sphere around ``center`` to frame (:func:`log_grasp_scene`: the
        object's bounding sphere, so that the object fills most of the view).
    num_grasps : int, optional
        Length of the ``grasp`` timeline: the plot's x range (else rerun's automatic one).
    epsilon_max : float, optional
        Top of the plot's y range (from 0; else rerun's automatic one).

    The convex parts and the crowd's palms start hidden (toggle ``world/object/parts`` and
    ``world/grasps/palms`` in the blueprint panel).
    """
    import rerun.blueprint as rrb

    eye = None
    if center is not None and radius is not None:
        c = np.asarray(center, dtype=np.float64)
        # Orbit eye in front, to the side and above, far enough to see the whole sphere.
        direction = np.array([0.55, -0.7, 0.45])
        eye = rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital,
                                position=c + _EYE_DISTANCE * radius * direction
                                / np.linalg.norm(direction),
                                look_target=c, eye_up=(0.0, 0.0, 1.0))
    plot: dict[str, Any] = {}
    if num_grasps:
        plot["axis_x"] = rrb.TimeAxis(view_range=_rr().TimeRange(
            start=_rr().TimeRangeBoundary.absolute(seq=0),
            end=_rr().TimeRangeBoundary.absolute(seq=max(num_grasps - 1, 1))))
    if epsilon_max is not None and epsilon_max > 0:
        plot["axis_y"] = rrb.ScalarAxis(range=(0.0, 1.05 * float(epsilon_max)))
    hidden = rrb.EntityBehavior(visible=False)
    view3d = rrb.Spatial3DView(origin="world", name="grasps", eye_controls=eye,
                               overrides={"world/object/parts": hidden,
                                          "world/grasps/palms": hidden})
    return rrb.Blueprint(
        rrb.Horizontal(
            view3d,
            rrb.Vertical(rrb.TextDocumentView(origin="summary", name="summary"),
                         rrb.TimeSeriesView(origin="scores", name="epsilon, best first", **plot),
                         row_shares=[1, 1]),
            column_shares=[3, 1]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=GRASP_TIMELINE, state="collapsed", play_state="paused"))


def _object_frame(obj: GraspObject) -> tuple[np.ndarray, float]:
    """Centre and radius of the object's bounding sphere (about its bounding-box centre):
    what the default camera frames. The grippers reach out past it; the object is what
    the grasps are read against."""
    vertices = np.asarray(obj.mesh.vertices, dtype=np.float64)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    c = 0.5 * (lo + hi)
    return c, float(np.linalg.norm(vertices - c, axis=1).max())


def log_grasp_scene(obj: GraspObject, grasps: Grasps | ContactSets, gripper: Any, *,
                    summary: Mapping[str, Any] | None = None, max_grasps: int | None = None,
                    friction: float | None = None, epsilon_max: float | None = None,
                    recording: rr.RecordingStream | None = None,
                    blueprint: bool = True) -> None:
    """Log everything about one object's grasps, with the default blueprint.

    Parameters
    ----------
    obj : GraspObject
    grasps : Grasps or ContactSets
        Jaw grasps (drawn with the gripper) or n-finger contact sets (contacts only).
    gripper : ParallelJawGripper or None
        The gripper of jaw grasps (unused for contact sets).
    summary : mapping, optional
        Extra parameters for the summary panel (sampler settings, ...); the object's name,
        source, scale and size are added.
    max_grasps : int, optional
        Draw only the best ``max_grasps`` grasps together in the 3D view (all when None);
        the ``grasp`` timeline, the plot and the summary cover every grasp.
    friction : float, optional
        Friction coefficient for the selected grasp's cones (none drawn when None).
    epsilon_max : float, optional
        Epsilon at the top of the colormap (default: the largest shown).
    recording : rerun.RecordingStream, optional
    blueprint : bool
        Send :func:`default_blueprint` (made the default and active one).
    """
    _check_grasps(grasps, sets=True)
    from meshgrasp.grasps import ContactSets

    if not isinstance(grasps, ContactSets) and gripper is None:
        raise ValueError("gripper is required to draw parallel-jaw grasps")
    if max_grasps is not None:
        max_grasps = check_int("max_grasps", max_grasps, minimum=0)
    rec = _stream(recording)
    info: dict[str, Any] = {"object": obj.name, "source": obj.source, "scale": obj.scale,
                            "watertight": obj.watertight,
                            "characteristic length (m)": float(obj.characteristic_length),
                            "centre of mass (m)": np.asarray(obj.center_of_mass)}
    if friction is not None:
        info["friction"] = friction
    info.update(summary or {})
    g = grasps.sorted_best_first()
    shown = g if max_grasps is None else g[:max_grasps]  # drawn together
    length = 0.3 * float(obj.characteristic_length)
    if blueprint:
        center, radius = _object_frame(obj)
        top = epsilon_max if epsilon_max is not None else (
            float(np.max(g.epsilon)) if len(g) else None)
        rec.send_blueprint(default_blueprint(center, radius,
                                             num_grasps=len(g), epsilon_max=top),
                           make_active=True, make_default=True)
    log_world(recording=rec)
    log_object(obj, recording=rec)
    if isinstance(g, ContactSets):
        log_contact_sets(g, friction=friction, epsilon_max=epsilon_max, length=length,
                         max_drawn=max_grasps, recording=rec)
    else:
        log_grasps(g, gripper, friction=friction, epsilon_max=epsilon_max, length=length,
                   max_drawn=max_grasps, recording=rec)
    log_scores(g, info, recording=rec, drawn=None if max_grasps is None else len(shown))
    if max_grasps is not None and len(g) > len(shown):
        logger.info("drawing the best %d of %d grasps together", len(shown), len(g))
