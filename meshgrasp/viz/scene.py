"""One object's whole scene: grasps, legend, scores plot, summary and default blueprint."""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import check_int
from meshgrasp.grasps import ContactSets, Grasps
from meshgrasp.viz.colors import FADED_OBJECT_COLOR, OBJECT_COLOR
from meshgrasp.viz.contact_sets import log_contact_sets
from meshgrasp.viz.geometry import bounding_sphere, drawn_indices, fork_points, posed
from meshgrasp.viz.jaw_grasps import log_grasps
from meshgrasp.viz.physics_replay import SIM_TIMELINE, TRIAL
from meshgrasp.viz.recording import GRASP_TIMELINE, rerun_sdk, stream
from meshgrasp.viz.scales import ColorScale, best_first_order, color_scale
from meshgrasp.viz.writers import LEGEND_BAR, check_grasps, log_legend, log_object, log_world

if TYPE_CHECKING:  # pragma: no cover
    import rerun as rr
    import rerun.blueprint as rrb

    from meshgrasp.mesh.objects import GraspObject

__all__ = [
    "EYE_DISTANCE", "EYE_DIRECTION", "summary_markdown", "log_scores", "default_blueprint",
    "legend_view",
    "scene_frame", "log_grasp_scene",
]

logger = logging.getLogger(__name__)

#: Camera distance from the look target, in radii of the framed sphere.
EYE_DISTANCE = 1.9

#: Orbit eye direction from the look target: in front, to the side and above.
EYE_DIRECTION = np.array([0.55, -0.7, 0.45])


def summary_markdown(grasps: Grasps | ContactSets, summary: Mapping[str, Any] | None = None, *,
                     max_grasps: int | None = None, best: bool = False,
                     scale: ColorScale | None = None) -> str:
    """The summary panel's markdown: the colour legend, parameters, counts, epsilon
    quantiles; ``max_grasps`` and ``best`` as :func:`log_grasp_scene` drew them (None:
    all).

    Examples
    --------
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, load_object, sample_antipodal_grasps
    >>> from meshgrasp.viz import summary_markdown
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> grasps = sample_antipodal_grasps(box, ParallelJawGripper(), 5, rng=0)
    >>> text = summary_markdown(grasps, {"friction": 0.5})
    >>> print(text.splitlines()[0])
    # meshgrasp grasps
    >>> "- grasps: 5" in text, "| friction | 0.5 |" in text
    (True, True)
    """
    eps = np.asarray(grasps.epsilon, dtype=np.float64)
    fc = np.asarray(grasps.force_closure, dtype=bool)
    if scale is None:
        scale = color_scale("epsilon", epsilon=eps, force_closure=fc)
    lines = ["# meshgrasp grasps", "", f"**Colour**: {scale.legend()}.", ""]
    n = len(grasps)
    drawn = len(drawn_indices(n, max_grasps, best=best))
    lines += ["## Counts", "", f"- grasps: {n}",
              f"- force closure: {int(fc.sum())} ({100.0 * fc.mean() if n else 0.0:.1f} %)",
              f"- not force closure: {int(n - fc.sum())}"]
    if drawn < n:
        which = "the best" if best else "spread over the ranking (best, worst, between):"
        lines.append(f"- drawn together: {which} {drawn} (the `grasp` timeline has all)")
    lines.append("")
    if fc.any():
        q = np.quantile(eps[fc], [0.0, 0.25, 0.5, 0.75, 1.0])
        lines += ["## Epsilon (force-closure grasps)", "",
                  "| min | 25 % | median | 75 % | max |", "|---|---|---|---|---|",
                  "| " + " | ".join(f"{v:.4g}" for v in q) + " |", ""]
    if summary:
        lines += ["## Parameters", "", "| parameter | value |", "|---|---|"]
        lines += [f"| {k} | {_fmt(v)} |" for k, v in summary.items()]
        lines.append("")
    lines += ["Step through the grasps best first (by epsilon) on the `grasp` timeline."]
    return "\n".join(lines)


def _fmt(value: Any) -> str:
    if isinstance(value, float | np.floating):
        return f"{float(value):.6g}"
    if isinstance(value, np.ndarray):
        return np.array2string(value, precision=4, separator=", ")
    return str(value).replace("|", "\\|").replace("\n", " ")


def log_scores(grasps: Grasps | ContactSets, summary: Mapping[str, Any] | None = None, *,
               recording: rr.RecordingStream | None = None, max_grasps: int | None = None,
               best: bool = False, scale: ColorScale | None = None,
               entity: str = "scores", summary_entity: str = "summary") -> None:
    """Log epsilon (and the colour metric) over the ``grasp`` timeline, and the summary.

    Parameters
    ----------
    grasps : Grasps or ContactSets
        Any order; sorted best first (stable) so that row i of ``scores/epsilon`` is the
        grasp drawn at ``world/selected`` at index i.
    summary : mapping, optional
        Parameters to list in the summary panel (object, sampler settings, ...).
    recording : rerun.RecordingStream, optional
    max_grasps : int, optional
        How many grasps the 3D view draws together (noted in the summary; None: all).
    best : bool
        Whether those are the best ones (else spread over the ranking).
    scale : ColorScale, optional
        The colour metric, in the order of ``grasps``; plotted as ``scores/<name>`` too
        when it is neither epsilon nor a yes/no metric, and named in the summary.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, load_object, sample_antipodal_grasps
    >>> from meshgrasp.viz import entity_paths, log_scores, open_recording
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> grasps = sample_antipodal_grasps(box, ParallelJawGripper(), 5, rng=0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "scores.rrd"
    ...     with open_recording(save=path) as rec:
    ...         log_scores(grasps, {"friction": 0.5}, recording=rec)
    ...     paths = entity_paths(path)
    >>> [p for p in paths if p.startswith(("/scores", "/summary"))]
    ['/scores/epsilon', '/summary']
    """
    check_grasps(grasps, sets=True)
    rerun = rerun_sdk()
    rec = stream(recording)
    order = best_first_order(grasps.epsilon)
    g = grasps[order]
    index = [rerun.TimeColumn(GRASP_TIMELINE, sequence=np.arange(len(g)))]
    rec.log(f"{entity}/epsilon",
            rerun.SeriesLines(names="epsilon", colors=(255, 190, 60), widths=2.0), static=True)
    if len(g):
        rec.send_columns(f"{entity}/epsilon", indexes=index,
                         columns=rerun.Scalars.columns(
                             scalars=np.asarray(g.epsilon, dtype=np.float64)))
    # A yes/no metric is not plotted (its counts are in the legend): 0/1 steps next to
    # epsilon's range would read as noise.
    if scale is not None and scale.name != "epsilon" and not scale.binary and len(g):
        path = f"{entity}/{scale.name.replace('/', '_')}"
        rec.log(path, rerun.SeriesLines(names=scale.name, colors=(120, 200, 255), widths=1.5),
                static=True)
        rec.send_columns(path, indexes=index,
                         columns=rerun.Scalars.columns(scalars=scale.values[order]))
    rec.log(summary_entity, rerun.TextDocument(
        summary_markdown(grasps, summary, max_grasps=max_grasps, best=best, scale=scale),
        media_type=rerun.MediaType.MARKDOWN), static=True)


def default_blueprint(center: Any = None, radius: float | None = None, *,
                      num_grasps: int | None = None, epsilon_max: float | None = None,
                      legend: str | None = None, timeline: str = GRASP_TIMELINE,
                      trial: str | None = None) -> rrb.Blueprint:
    """The default layout: the 3D world; the legend, the summary and the plot beside it.

    Parameters
    ----------
    center : (3,) float, metres, optional
        Where the 3D camera looks (:func:`log_grasp_scene`: :func:`scene_frame`).
    radius : float, metres, optional
        Radius of the sphere around ``center`` to frame (the object and the drawn forks).
    num_grasps : int, optional
        Length of the ``grasp`` timeline: the plot's x range (else rerun's automatic one).
    epsilon_max : float, optional
        Top of the plot's y range (from 0; else rerun's automatic one).
    legend : str, optional
        Name of the legend panel (the colour bar at ``legend``): the colour metric and its
        range. No legend panel when None.
    timeline : str
        The timeline the time panel shows (``object`` for a whole dataset).
    trial : str, optional
        Name of a second 3D view beside the grasps, of a replayed physics trial alone
        (``world/trial``, :func:`~meshgrasp.viz.physics_replay.log_trial`), which the
        grasps' view then leaves out; the time panel shows its ``sim_time``.

    The convex parts start hidden (toggle ``world/object/parts`` in the blueprint panel).

    Examples
    --------
    >>> from meshgrasp.viz import default_blueprint
    >>> bp = default_blueprint((0.0, 0.0, 0.0), 0.1, num_grasps=5, epsilon_max=0.03,
    ...                        legend="epsilon")
    >>> type(bp).__name__
    'Blueprint'
    """
    import rerun.blueprint as rrb

    eye = None
    if center is not None and radius is not None:
        c = np.asarray(center, dtype=np.float64)
        eye = rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital,
                                position=c + EYE_DISTANCE * radius * EYE_DIRECTION
                                / np.linalg.norm(EYE_DIRECTION),
                                look_target=c, eye_up=(0.0, 0.0, 1.0))
    rerun = rerun_sdk()
    plot: dict[str, Any] = {}
    if num_grasps:
        plot["axis_x"] = rrb.TimeAxis(view_range=rerun.TimeRange(
            start=rerun.TimeRangeBoundary.absolute(seq=0),
            end=rerun.TimeRangeBoundary.absolute(seq=max(num_grasps - 1, 1))))
    if epsilon_max is not None and epsilon_max > 0:
        plot["axis_y"] = rrb.ScalarAxis(range=(0.0, 1.05 * float(epsilon_max)))
    hidden = rrb.EntityBehavior(visible=False)
    contents = "$origin/**" if trial is None else ["+ /world/**", f"- /{TRIAL}/**"]
    views = [rrb.Spatial3DView(origin="world", name="grasps", eye_controls=eye,
                               overrides={"world/object/parts": hidden}, contents=contents)]
    if trial is not None:  # the trial alone, where the crowd does not hide it
        views.append(rrb.Spatial3DView(origin="world", name=trial,  # framed by rerun: the hand too
                                       contents=[f"+ /{TRIAL}/**"]))
        timeline = SIM_TIMELINE
    side: list[Any] = []
    shares: list[float] = []
    if legend is not None:
        side.append(legend_view(legend))
        shares.append(0.35)
    side += [rrb.TextDocumentView(origin="summary", name="summary"),
             rrb.TimeSeriesView(origin="scores", name="scores, best first", **plot)]
    shares += [1.0, 1.0]
    return rrb.Blueprint(
        rrb.Horizontal(*views, rrb.Vertical(*side, row_shares=shares),
                       column_shares=[3] * len(views) + [1]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        time_panel(rrb, timeline))


def time_panel(rrb: Any, timeline: str) -> Any:
    """The collapsed time panel on ``timeline``, paused where this rerun can say so
    (``TimePanel(play_state=...)`` exists from 0.38 up to 0.45; 0.46 dropped it)."""
    try:
        return rrb.TimePanel(timeline=timeline, state="collapsed", play_state="paused")
    except TypeError:
        return rrb.TimePanel(timeline=timeline, state="collapsed")


def legend_view(name: str) -> Any:
    """The legend panel: the colour bar (:data:`~meshgrasp.viz.writers.LEGEND_BAR` pixels
    at ``legend/bar``) with room for its labels above and below, titled ``name``.

    Examples
    --------
    >>> from meshgrasp.viz.scene import legend_view
    >>> type(legend_view("epsilon")).__name__
    'Spatial2DView'
    """
    import rerun.blueprint as rrb

    w, h = LEGEND_BAR
    return rrb.Spatial2DView(
        origin="legend", name=name, contents=["legend/bar", "legend/labels"],
        visual_bounds=rrb.VisualBounds2D(x_range=(-0.12 * w, 1.12 * w),
                                         y_range=(-2.2 * h, 3.2 * h)))


def scene_frame(obj: GraspObject, grasps: Grasps | ContactSets, gripper: Any = None, *,
                max_grasps: int | None = None, best: bool = False
                ) -> tuple[np.ndarray, float]:
    """Centre and radius of the sphere the default camera frames: the object's vertices
    and the forks drawn together (for jaw grasps; their stems reach out past the object).

    Returns
    -------
    center : (3,) float64, metres
    radius : float, metres

    Examples
    --------
    Without grasps, the sphere around the box's corners:

    >>> import trimesh
    >>> from meshgrasp import Grasps, load_object
    >>> from meshgrasp.viz import scene_frame
    >>> box = load_object(trimesh.creation.box(extents=(0.06, 0.08, 0.1)))
    >>> center, radius = scene_frame(box, Grasps.empty())
    >>> center.round(6).tolist(), round(radius, 6)  # metres: half the box's diagonal
    ([0.0, 0.0, 0.0], 0.070711)
    """
    points = [np.asarray(obj.mesh.vertices, dtype=np.float64)]
    if isinstance(grasps, Grasps) and gripper is not None and len(grasps):
        g = grasps[best_first_order(grasps.epsilon)]
        pick = drawn_indices(len(g), max_grasps, best=best)
        stems, forks = fork_points(gripper, g.widths[pick])
        p = np.asarray(g.poses, dtype=np.float64)[pick]
        points += [posed(p, stems).reshape(-1, 3), posed(p, forks).reshape(-1, 3)]
    return bounding_sphere(np.concatenate(points))


def log_grasp_scene(obj: GraspObject, grasps: Grasps | ContactSets, gripper: Any, *,
                    summary: Mapping[str, Any] | None = None, max_grasps: int | None = None,
                    best: bool = False, friction: float | None = None,
                    color_by: str | ColorScale = "epsilon",
                    metrics: Mapping[str, Any] | None = None,
                    metric_sources: Mapping[str, str] | None = None,
                    epsilon_max: float | None = None,
                    recording: rr.RecordingStream | None = None,
                    blueprint: bool = True, trial: str | None = None) -> None:
    """Log everything about one object's grasps, with the default blueprint.

    Parameters
    ----------
    obj : GraspObject
    grasps : Grasps or ContactSets
        Jaw grasps (drawn as forks) or n-finger contact sets (contacts, linked).
    gripper : ParallelJawGripper or None
        The gripper of jaw grasps (unused for contact sets).
    summary : mapping, optional
        Extra parameters for the summary panel (sampler settings, ...); the object's name,
        source, scale and size are added.
    max_grasps : int, optional
        How many grasps to draw together (all when None): spread over the whole ranking
        (best, worst and between, failures included) unless ``best``. The ``grasp``
        timeline, the plot and the summary cover every grasp.
    best : bool
        Draw the best ``max_grasps`` instead.
    friction : float, optional
        Friction coefficient for the selected grasp's cones (none drawn when None).
    color_by : str or ColorScale
        The metric that colours the grasps: ``epsilon``, ``force_closure``, ``physics`` or
        a key of ``metrics`` (:func:`~meshgrasp.viz.scales.color_scale`), over all grasps;
        or a ready scale, one value per grasp in the order of ``grasps``.
    metrics : mapping of str to (n,) array, optional
        Stored per-grasp columns (:func:`meshgrasp.formats.graspfile.read_qualities`), in the
        order of ``grasps``.
    metric_sources : mapping of str to str, optional
        The columns' ``source`` attributes (shown in the legend).
    epsilon_max : float, optional
        With ``color_by="epsilon"``: epsilon at the top of the colormap (default the
        largest).
    recording : rerun.RecordingStream, optional
    blueprint : bool
        Send :func:`default_blueprint` (made the default and active one).
    trial : str, optional
        With ``blueprint``: the name of the blueprint's view of a replayed trial that the
        caller logs (``default_blueprint(trial=...)``; ``meshgrasp view --replay``).

    Examples
    --------
    Everything of one object in one call (world, object, grasps, legend, scores, summary,
    and the default blueprint), here to a file read back:

    >>> import pathlib, tempfile
    >>> import rerun as rr
    >>> import trimesh
    >>> from meshgrasp import ParallelJawGripper, load_object, sample_antipodal_grasps
    >>> from meshgrasp.viz import entity_paths, log_grasp_scene, open_recording
    >>> box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    >>> gripper = ParallelJawGripper()
    >>> grasps = sample_antipodal_grasps(box, gripper, 5, rng=0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "scene.rrd"
    ...     with open_recording(save=path) as rec:
    ...         log_grasp_scene(box, grasps, gripper, friction=0.5, recording=rec)
    ...     paths = set(entity_paths(path))
    ...     blueprints = len(rr.chunk.RrdReader(path).blueprints())
    >>> {"/world/object/mesh", "/world/grasps/forks", "/legend/text", "/summary"} <= paths
    True
    >>> blueprints
    1
    """
    check_grasps(grasps, sets=True)
    sets = isinstance(grasps, ContactSets)
    if not sets and gripper is None:
        raise ValueError("gripper is required to draw parallel-jaw grasps")
    if max_grasps is not None:
        max_grasps = check_int("max_grasps", max_grasps, minimum=0)
    scale = color_by if isinstance(color_by, ColorScale) else color_scale(
        str(color_by), epsilon=grasps.epsilon, force_closure=grasps.force_closure,
        metrics=metrics, sources=metric_sources, epsilon_max=epsilon_max)
    rec = stream(recording)
    info: dict[str, Any] = {"object": obj.name, "source": obj.source, "scale": obj.scale,
                            "watertight": obj.watertight,
                            "characteristic length (m)": float(obj.characteristic_length),
                            "centre of mass (m)": np.asarray(obj.center_of_mass)}
    if friction is not None:
        info["friction"] = friction
    info.update(summary or {})
    n = len(grasps)
    drawn = len(drawn_indices(n, max_grasps, best=best))
    length = 0.3 * float(obj.characteristic_length)
    if blueprint:
        center, radius = scene_frame(obj, grasps, gripper, max_grasps=max_grasps, best=best)
        top = epsilon_max if epsilon_max is not None else (
            float(np.max(grasps.epsilon)) if n else None)
        if top is not None and scale.name != "epsilon" and not scale.binary:
            top = max(top, scale.hi)  # the plot holds the colour metric too
        rec.send_blueprint(default_blueprint(center, radius, num_grasps=n, epsilon_max=top,
                                             legend=scale.title(), trial=trial),
                           make_active=True, make_default=True)
    log_world(recording=rec)
    # Contact sets: the object see-through, so that the contacts behind it show.
    log_object(obj, recording=rec, color=FADED_OBJECT_COLOR if sets else OBJECT_COLOR)
    if isinstance(grasps, ContactSets):
        log_contact_sets(grasps, scale=scale, friction=friction, length=length,
                         max_grasps=max_grasps, best=best, recording=rec)
    else:
        log_grasps(grasps, gripper, scale=scale, friction=friction, length=length,
                   max_grasps=max_grasps, best=best, recording=rec)
    log_legend(scale, recording=rec)
    log_scores(grasps, info, recording=rec, max_grasps=max_grasps, best=best, scale=scale)
    if drawn < n:
        logger.info("drawing %d of %d grasps together", drawn, n)
