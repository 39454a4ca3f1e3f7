"""Parallel-jaw grasps in rerun: the crowd as fork markers, and a step-through, best first."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import check_int, check_positive
from meshgrasp.grasps import Grasps
from meshgrasp.viz.colors import (
    AXIS_WIDTH,
    CONTACT_COLOR,
    FORK_WIDTH,
    PALM_WIDTH,
    SELECTED_ALPHA,
    SELECTED_FORK_WIDTH,
    SELECTED_OUTLINE_WIDTH,
    SELECTED_PALM_ALPHA,
    STEM_WIDTH,
    crowd_alpha,
)
from meshgrasp.viz.geometry import (
    contact_axes,
    drawn_indices,
    fork_points,
    fork_strips,
    gripper_boxes,
    posed,
    quaternions_xyzw,
)
from meshgrasp.viz.recording import GRASP_TIMELINE, rerun_sdk, stream
from meshgrasp.viz.scales import ColorScale, best_first_order, color_scale
from meshgrasp.viz.writers import check_grasps, log_selected_contacts

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr

__all__ = ["log_grasps"]


def log_grasps(grasps: Grasps, gripper: Any, *, scale: ColorScale | None = None,
               friction: float | None = None, length: float = 0.02,
               max_grasps: int | None = None, best: bool = False,
               recording: rr.RecordingStream | None = None, entity: str = "world") -> None:
    """Log jaw grasps as fork markers coloured by a metric, and step through them.

    The crowd (static), ``max_grasps`` grasps picked by
    :func:`~meshgrasp.viz.geometry.drawn_indices` (all when None; spread over the whole
    ranking, failures included, unless ``best``):

    - ``world/grasps/forks``: one ``LineStrips3D`` batch, two strips per grasp (its stem,
      then its fingers and crossbar as one U; :func:`~meshgrasp.viz.geometry.fork_points`),
      in the gripper's own dimensions with the fingers closed on the contacts, coloured by
      ``scale`` (fainter for large crowds).
    - ``world/grasps/contacts``: both contacts of each drawn grasp, in its colour.

    The step-through (every grasp on the ``grasp`` timeline, best first):
    ``world/selected`` carries grasp i's pose; ``world/selected/fork`` its fork, bold; a
    box gripper's fingers (``world/selected/fingers``, see-through with solid edges,
    closed to its width) and palm (``world/selected/palm``, a faint outline, so that a
    palm larger than the object does not dominate), a mesh gripper's mesh
    (``world/selected/gripper``); ``world/selected_contacts`` its contact axis, contacts,
    inward normals and friction cones.

    Parameters
    ----------
    grasps : Grasps
        Any order; drawn sorted best first (by epsilon).
    gripper : ParallelJawGripper
    scale : ColorScale, optional
        Colours, one value per grasp in the order of ``grasps`` (default: epsilon over
        these grasps; :func:`~meshgrasp.viz.scales.color_scale`).
    friction : float, optional
        Draw the selected grasp's friction cones with this coefficient.
    length : float, metres
        Arrow length / cone height of the selected contacts, contact point size, and twice
        the contact axis' overhang beyond the contacts.
    max_grasps : int, optional
        How many grasps to draw together (all when None).
    best : bool
        Draw the best ``max_grasps`` instead of a spread over the ranking.
    recording : rr.RecordingStream, optional
    entity : str
        The world entity under which ``grasps``, ``selected`` and ``selected_contacts`` go.

    Examples
    --------
    Five grasps on a box: the crowd of forks and the step-through, read back from the file:

    >>> import pathlib, tempfile
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, load_object, sample_antipodal_grasps
    >>> from meshgrasp.viz import entity_paths, log_grasps, open_recording
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> gripper = ParallelJawGripper()
    >>> grasps = sample_antipodal_grasps(box, gripper, 5, rng=0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "grasps.rrd"
    ...     with open_recording(save=path) as rec:
    ...         log_grasps(grasps, gripper, friction=0.5, recording=rec)
    ...     paths = entity_paths(path)
    ...     found = entity_paths(path, "/world/grasps")
    >>> found
    ['/world/grasps/contacts', '/world/grasps/forks']
    >>> "/world/selected/fingers" in paths and "/world/selected_contacts/cones" in paths
    True
    """
    check_grasps(grasps)
    length = check_positive("length", length)
    if max_grasps is not None:
        max_grasps = check_int("max_grasps", max_grasps, minimum=0)
    if friction is not None:
        friction = check_positive("friction", friction, allow_zero=True)
    if scale is None:
        scale = color_scale("epsilon", epsilon=grasps.epsilon,
                            force_closure=grasps.force_closure)
    elif len(scale) != len(grasps):
        raise ValueError(f"scale must hold one value per grasp ({len(grasps)}), got "
                         f"{len(scale)}")
    rerun = rerun_sdk()
    rec = stream(recording)
    order = best_first_order(grasps.epsilon)
    g = grasps[order]
    colors = scale.take(order).colors()
    count = len(g)
    poses = np.asarray(g.poses, dtype=np.float64)
    stems, forks = fork_points(gripper, g.widths)

    pick = drawn_indices(count, max_grasps, best=best)
    if len(pick):
        crowd = colors[pick].copy()
        crowd[:, 3] = crowd_alpha(len(pick))
        p = poses[pick]
        strips = fork_strips(posed(p, stems[pick]), posed(p, forks[pick]))
        rec.log(f"{entity}/grasps/forks",
                rerun.LineStrips3D(strips, colors=np.repeat(crowd, 2, axis=0),
                                   radii=rerun.Radius.ui_points(
                                       np.tile([STEM_WIDTH, FORK_WIDTH], len(pick)))),
                static=True)
        rec.log(f"{entity}/grasps/contacts",
                rerun.Points3D(g.contacts[pick].reshape(-1, 3),
                               colors=np.repeat(colors[pick], 2, axis=0),
                               radii=0.1 * length), static=True)
    if count == 0:
        return
    _log_step_through(rerun, rec, entity, g, gripper, poses, colors, stems, forks,
                      friction=friction, length=length)


def _log_step_through(rerun: Any, rec: Any, entity: str, g: Grasps, gripper: Any,
                      poses: np.ndarray, colors: np.ndarray, stems: np.ndarray,
                      forks: np.ndarray, *, friction: float | None, length: float) -> None:
    """Grasp i as row i of columns on the grasp timeline (columns, not a loop). No static
    colours on these entities: a static component would hide the per-grasp ones. Nor a
    static required component (a box's size, a mesh's vertices): on another timeline
    (``sim_time``, ``log_tick``) no grasp is selected, and rerun would draw it there at
    the origin; only styles (radii, fill mode, a box's lean) are static."""
    count = len(g)
    index = [rerun.TimeColumn(GRASP_TIMELINE, sequence=np.arange(count))]
    rec.send_columns(f"{entity}/selected", indexes=index,
                     columns=rerun.Transform3D.columns(
                         translation=poses[:, :3, 3],
                         quaternion=quaternions_xyzw(poses[:, :3, :3])))
    strips = fork_strips(stems, forks)
    rec.send_columns(f"{entity}/selected/fork", indexes=index,
                     columns=rerun.LineStrips3D.columns(
                         strips=strips, colors=np.repeat(colors, 2, axis=0)).partition(
                             np.full(count, 2)))
    rec.log(f"{entity}/selected/fork", rerun.LineStrips3D.from_fields(
        radii=rerun.Radius.ui_points(SELECTED_FORK_WIDTH)), static=True)
    boxes = gripper_boxes(gripper, g.widths)
    if boxes is not None:
        extents, transforms = boxes
        for path, sel, fill, alpha, width in (
                (f"{entity}/selected/fingers", slice(0, 2), "TransparentFillMajorWireframe",
                 255, SELECTED_OUTLINE_WIDTH),
                (f"{entity}/selected/palm", slice(2, None), "MajorWireframe",
                 SELECTED_PALM_ALPHA, PALM_WIDTH)):
            m = len(extents[sel])
            if m == 0:
                continue
            t = transforms[:, sel]
            rec.log(path, rerun.Boxes3D.from_fields(
                quaternions=quaternions_xyzw(t[0, :, :3, :3]),
                radii=rerun.Radius.ui_points(width), fill_mode=fill), static=True)
            box_colors = np.repeat(colors, m, axis=0)
            box_colors[:, 3] = alpha
            rec.send_columns(path, indexes=index, columns=rerun.Boxes3D.columns(
                half_sizes=np.tile(0.5 * extents[sel], (count, 1)),
                centers=t[:, :, :3, 3].reshape(-1, 3),
                colors=box_colors).partition(np.full(count, m)))
    else:
        # the mesh at step 0 of the grasp timeline (latest-at: every step), not static
        mesh = gripper.mesh()
        first = [rerun.TimeColumn(GRASP_TIMELINE, sequence=[0])]
        parts = {"vertex_positions": np.asarray(mesh.vertices, dtype=np.float32),
                 "vertex_normals": np.asarray(mesh.vertex_normals, dtype=np.float32),
                 "triangle_indices": np.asarray(mesh.faces, dtype=np.uint32)}
        rec.send_columns(f"{entity}/selected/gripper", indexes=first, columns=[
            column for name, values in parts.items()
            for column in rerun.Mesh3D.columns(**{name: values}).partition([len(values)])])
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
    log_selected_contacts(rerun, rec, f"{entity}/selected_contacts", index, g.contacts,
                          g.normals, friction=friction, length=length)

