"""The ``log_*`` writers: object, contacts, jaw grasps, fork markers and contact sets.

Every writer takes ``recording=`` (a ``rerun.RecordingStream``; rerun's global one when
omitted) and logs under the entity paths listed in :mod:`meshgrasp.viz`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import as_float_array, check_int, check_positive
from meshgrasp.grasps import ContactSets, Grasps
from meshgrasp.grippers import fork_marker
from meshgrasp.viz.colors import (
    AXIS_WIDTH,
    CONE_COLOR,
    CONTACT_COLOR,
    CROWD_PALM_ALPHA,
    EDGE_COLOR,
    NUM_BINS,
    OBJECT_COLOR,
    OUTLINE_WIDTH,
    PALM_WIDTH,
    PART_PALETTE,
    SELECTED_ALPHA,
    SELECTED_OUTLINE_WIDTH,
    SELECTED_PALM_ALPHA,
    color_table,
    crowd_finger_alpha,
    epsilon_bins,
    epsilon_colors,
)
from meshgrasp.viz.geometry import (
    cone_edge_segments,
    cone_meshes,
    contact_axes,
    gripper_boxes,
    posed_boxes,
    quaternions_xyzw,
)
from meshgrasp.viz.recording import GRASP_TIMELINE, rerun_sdk, stream

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr
    import trimesh

    from meshgrasp.objects import GraspObject

__all__ = [
    "check_grasps", "mesh3d", "log_world", "log_object", "log_contacts", "log_grasps",
    "log_fork_markers", "log_contact_sets",
]


def mesh3d(rerun: Any, mesh: trimesh.Trimesh, color: Any = None) -> Any:
    return rerun.Mesh3D(vertex_positions=np.asarray(mesh.vertices, dtype=np.float32),
                        triangle_indices=np.asarray(mesh.faces, dtype=np.uint32),
                        vertex_normals=np.asarray(mesh.vertex_normals, dtype=np.float32),
                        albedo_factor=color)


def log_world(*, recording: rr.RecordingStream | None = None, entity: str = "world") -> None:
    """Declare the world frame once: right-handed, metres, ``+z`` up (static)."""
    rerun = rerun_sdk()
    stream(recording).log(entity, rerun.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)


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
    rerun = rerun_sdk()
    rec = stream(recording)
    length = float(obj.characteristic_length)
    rec.log(entity, rerun.TransformAxes3D(axis_length=0.5 * length), static=True)
    rec.log(f"{entity}/mesh", mesh3d(rerun, obj.mesh, OBJECT_COLOR), static=True)
    for i, part in enumerate(obj.parts):
        rgb = PART_PALETTE[i % len(PART_PALETTE)]
        rec.log(f"{entity}/parts/part_{i:03d}", mesh3d(rerun, part, (*rgb, 110)),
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
    _log_contact_geometry(rerun_sdk(), stream(recording), entity, p, n, friction=friction,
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
                    rerun.LineStrips3D(cone_edge_segments(p, n, friction, length, num_edges),
                                       colors=EDGE_COLOR, radii=0.01 * length),
                    static=static)


def check_grasps(grasps: Any, *, sets: bool = False) -> None:
    kinds = (Grasps, ContactSets) if sets else (Grasps,)
    if not isinstance(grasps, kinds):
        names = " or ".join(f"meshgrasp.{k.__name__}" for k in kinds)
        raise ValueError(f"grasps must be a {names}, got {type(grasps).__name__}")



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
    check_grasps(grasps)
    length = check_positive("length", length)
    crowd_alpha = check_int("crowd_alpha", crowd_alpha, minimum=0)
    if crowd_alpha > 255:
        raise ValueError(f"crowd_alpha must be <= 255, got {crowd_alpha}")
    if max_drawn is not None:
        max_drawn = check_int("max_drawn", max_drawn, minimum=0)
    if friction is not None:
        friction = check_positive("friction", friction, allow_zero=True)
    rerun = rerun_sdk()
    rec = stream(recording)
    g = grasps.sorted_best_first()
    count = len(g)
    poses = np.asarray(g.poses, dtype=np.float64)
    translations = poses[:, :3, 3]
    quats = quaternions_xyzw(poses[:, :3, :3]) if count else np.zeros((0, 4))
    bins = epsilon_bins(g.epsilon, g.force_closure, epsilon_max=epsilon_max)
    table = color_table()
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
            centers, box_quats, half = posed_boxes(poses[:drawn], quats[:drawn],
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
            rec.log(path, mesh3d(rerun, mesh, color), static=True)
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
                quaternions=quaternions_xyzw(t[0, :, :3, :3]),
                radii=rerun.Radius.ui_points(width), fill_mode=fill),
                static=True)
            box_colors = np.repeat(colors, m, axis=0)
            box_colors[:, 3] = alpha
            rec.send_columns(path, indexes=index, columns=rerun.Boxes3D.columns(
                centers=t[:, :, :3, 3].reshape(-1, 3),
                colors=box_colors).partition(np.full(count, m)))
    else:
        assert mesh is not None  # no boxes: a gripper built from meshes
        rec.log(f"{entity}/selected/gripper", mesh3d(rerun, mesh), static=True)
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
    rerun = rerun_sdk()
    rec = stream(recording)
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
    if not isinstance(sets, ContactSets):
        raise ValueError(f"sets must be a meshgrasp.ContactSets, got {type(sets).__name__}")
    length = check_positive("length", length)
    if friction is not None:
        friction = check_positive("friction", friction, allow_zero=True)
    if max_drawn is not None:
        max_drawn = check_int("max_drawn", max_drawn, minimum=0)
    rerun = rerun_sdk()
    rec = stream(recording)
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


