"""One object's whole scene: the scores plot, the summary panel and the default blueprint."""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import check_int
from meshgrasp.grasps import ContactSets, Grasps
from meshgrasp.viz.recording import GRASP_TIMELINE, rerun_sdk, stream
from meshgrasp.viz.writers import check_grasps, log_contact_sets, log_grasps, log_object, log_world

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr
    import rerun.blueprint as rrb

    from meshgrasp.objects import GraspObject

__all__ = [
    "summary_markdown", "log_scores", "default_blueprint", "log_grasp_scene",
]


logger = logging.getLogger(__name__)

#: Camera distance from the look target, in radii of the framed sphere.
_EYE_DISTANCE = 2.3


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
    check_grasps(grasps, sets=True)
    rerun = rerun_sdk()
    rec = stream(recording)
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
        plot["axis_x"] = rrb.TimeAxis(view_range=rerun_sdk().TimeRange(
            start=rerun_sdk().TimeRangeBoundary.absolute(seq=0),
            end=rerun_sdk().TimeRangeBoundary.absolute(seq=max(num_grasps - 1, 1))))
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
    check_grasps(grasps, sets=True)
    if not isinstance(grasps, ContactSets) and gripper is None:
        raise ValueError("gripper is required to draw parallel-jaw grasps")
    if max_grasps is not None:
        max_grasps = check_int("max_grasps", max_grasps, minimum=0)
    rec = stream(recording)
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
