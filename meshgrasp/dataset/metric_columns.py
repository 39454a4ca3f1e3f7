"""Extra quality columns of a dataset: ``generate --metrics robust,resistance,linf``.

Each metric adds arrays under ``grasps/qualities/`` of every grasp file (one value per
grasp), and :func:`meshgrasp.dataset.load` / ``export`` carry them as table columns:

=====================================  ==================================================
``robust_force_closure``  (n,) float   probability of force closure under Dex-Net's noise
                                       (:func:`meshgrasp.evaluate.robust.robust_quality`, 25
                                       samples, contacts re-found by closing the jaws)
``robust_epsilon``        (n,) float   mean epsilon over those samples
``robust_epsilon_q10``    (n,) float   their 10 % quantile
``resistance``            (n,) float   multiples of the object's weight resisted in all
                                       26 default directions with each normal force at
                                       most ``RESISTANCE_MAX_FORCE`` (LP on the pyramids,
                                       :func:`meshgrasp.statics.resistance.wrench_resistance`)
``linf_epsilon``          (n,) float   L-infinity epsilon, exact
                                       (:func:`meshgrasp.statics.linf.linf_epsilon`)
=====================================  ==================================================

``robust:score`` and ``robust:skip`` write the same robust columns with
``robust_quality(collisions="score")`` (a perturbed pose whose open gripper collides is
scored from the contacts the jaws close on anyway: Dex-Net's robust metrics, which check
no hand; use it to compare with Dex-Net) or ``collisions="skip"`` (left out: the quality
given that the hand gets there; NaN where every sample collides). Plain ``robust`` counts
such a sample as a failure, as before the option existed, and its files are unchanged.

The group ``grasps/qualities`` carries the attribute ``metric_params`` (JSON: the metrics,
samples, noise, friction, max force, density used; ``collisions`` under ``robust`` when it
is not ``"fail"``). Antipodal (jaw) grasps only; the resistance needs the object's mass:
its volume (watertight meshes; else its convex hull's) times the run's ``density``
(default :data:`DEFAULT_DENSITY`).
"""

from __future__ import annotations

import dataclasses
import os
import pathlib
from typing import Any

import numpy as np

from meshgrasp._files import edit_hdf5
from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.evaluate.robust import DEXNET_NOISE, robust_quality
from meshgrasp.sampling.antipodal import default_torsion
from meshgrasp.statics.linf import linf_epsilon
from meshgrasp.statics.resistance import wrench_resistance
from meshgrasp.statics.wrench import wrench_matrix

__all__ = ["METRICS", "ROBUST_MODES", "COLUMNS", "RESISTANCE_MAX_FORCE", "DEFAULT_DENSITY",
           "check_metrics", "metric_columns", "write_metric_columns", "read_metric_columns"]

#: Accepted metric names, in column order.
METRICS = ("robust", "resistance", "linf")

#: ``robust:MODE``: the robust columns with ``robust_quality(collisions=MODE)``.
ROBUST_MODES = ("score", "skip")


class _Columns(dict):
    """``COLUMNS[name]``; a metric with its option (``"robust:score"``) has its metric's."""

    def __missing__(self, key: str) -> tuple[str, ...]:
        return self[_metric_name(key)]


#: The columns each metric writes.
COLUMNS = _Columns({"robust": ("robust_force_closure", "robust_epsilon", "robust_epsilon_q10"),
                    "resistance": ("resistance",), "linf": ("linf_epsilon",)})


def _metric_name(spec: str) -> str:
    """The metric of a checked name: ``"robust:score"`` -> ``"robust"``."""
    name, _, mode = spec.partition(":")
    if name == "robust" and mode in ROBUST_MODES:
        return name
    raise KeyError(spec)


def _robust_collisions(metrics: tuple[str, ...]) -> str:
    """The ``collisions`` mode of the robust metric among checked ``metrics``."""
    for m in metrics:
        if m.startswith("robust:"):
            return m.partition(":")[2]
    return "fail"


#: Normal force limit per finger, newtons: the Franka hand's continuous grasping force
#: (Franka Emika, "Panda datasheet": 70 N continuous, 140 N maximum).
RESISTANCE_MAX_FORCE = 70.0

#: Object density when the run gives none, kg/m^3 (water).
DEFAULT_DENSITY = 1000.0

#: Perturbations per grasp for the robust columns (Dex-Net 2.0's 25).
ROBUST_SAMPLES = 25


def check_metrics(metrics: Any) -> tuple[str, ...]:
    """``metrics`` (a comma-separated string or names) as a tuple in :data:`METRICS` order.

    ``robust:score`` and ``robust:skip`` (see the module docstring) stand in the robust
    metric's place, kept as given.

    Raises
    ------
    ValueError
        An unknown name (the message lists the known ones), or the robust metric twice.
    """
    names = metrics.split(",") if isinstance(metrics, str) else list(metrics)
    names = [str(n).strip() for n in names if str(n).strip()]
    known = set(METRICS) | {f"robust:{m}" for m in ROBUST_MODES}
    unknown = sorted(set(names) - known)
    if unknown:
        raise ValueError(f"metrics: unknown {', '.join(unknown)}; choose from "
                         f"{', '.join(METRICS)} (robust:score or robust:skip for the "
                         "robust collision modes)")
    robust = sorted({n for n in names if n.split(":")[0] == "robust"})
    if len(robust) > 1:
        raise ValueError(f"metrics: {' and '.join(robust)} write the same columns; "
                         "choose one")
    return tuple(next(n for n in names if n.split(":")[0] == m) for m in METRICS
                 if any(n.split(":")[0] == m for n in names))


def _mass(obj: Any, density: float) -> float:
    mesh = obj.mesh
    volume = float(mesh.volume) if mesh.is_watertight else float(mesh.convex_hull.volume)
    return volume * density


def metric_columns(obj: Any, gripper: Any, grasps: Any, metrics: tuple[str, ...], *,
                   friction: float, density: float | None = None,
                   torsion: float | None = None, num_edges: int | None = None,
                   rng: Any = None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Compute the columns of ``metrics`` for jaw grasps on one object.

    Parameters
    ----------
    obj : GraspObject
    gripper : ParallelJawGripper
    grasps : Grasps
    metrics : tuple of str
        From :func:`check_metrics`.
    friction : float
        The run's friction coefficient.
    density : float, kg/m^3, optional
        For the resistance's mass; default :data:`DEFAULT_DENSITY`.
    torsion : float, metres, optional
        The sampler's soft-finger coefficient; default
        :func:`meshgrasp.sampling.antipodal.default_torsion`.
    num_edges : int, optional
        The sampler's cone edges; default 8.
    rng : numpy.random.Generator or int or None
        For the robust samples.

    Returns
    -------
    columns : dict of str to (n,) float64
    params : dict
        JSON-able settings (stored as ``metric_params``).
    """
    n = len(grasps)
    torsion = default_torsion(gripper, friction) if torsion is None else float(torsion)
    edges = 8 if num_edges is None else int(num_edges)
    cols: dict[str, np.ndarray] = {}
    params: dict[str, Any] = {"metrics": list(metrics), "friction": friction,
                              "torsion": torsion, "num_edges": edges}
    if any(m.split(":")[0] == "robust" for m in metrics):
        collisions = _robust_collisions(metrics)
        r = robust_quality(obj, gripper, grasps.poses, samples=ROBUST_SAMPLES,
                           friction=friction, torsion=torsion, num_edges=edges,
                           collisions=collisions, rng=rng)
        cols["robust_force_closure"] = r.force_closure
        cols["robust_epsilon"] = r.epsilon_mean
        cols["robust_epsilon_q10"] = r.epsilon_quantile
        params["robust"] = {"samples": ROBUST_SAMPLES,
                            "noise": dataclasses.asdict(DEXNET_NOISE)}
        if collisions != "fail":  # only then a key: files of plain "robust" are unchanged
            params["robust"]["collisions"] = collisions
    if "resistance" in metrics:
        rho = DEFAULT_DENSITY if density is None else float(density)
        mass = _mass(obj, rho)
        cols["resistance"] = (wrench_resistance(
            grasps.contacts, grasps.normals, friction=friction, torsion=torsion,
            max_force=RESISTANCE_MAX_FORCE, mass=mass, center=obj.center_of_mass,
            num_edges=edges)
            if n else np.zeros(0))
        params["resistance"] = {"max_force": RESISTANCE_MAX_FORCE, "density": rho,
                                "mass": mass, "directions": 26, "method": "lp"}
    if "linf" in metrics:
        if n:
            W = wrench_matrix(grasps.contacts, grasps.normals, friction=friction,
                              num_edges=edges, torsion=torsion, center=obj.center_of_mass,
                              characteristic_length=obj.characteristic_length)
            cols["linf_epsilon"] = linf_epsilon(W, 2).value
        else:
            cols["linf_epsilon"] = np.zeros(0)
        params["linf"] = {"contacts": 2}
    return cols, params


def write_metric_columns(path: str | os.PathLike, columns: dict[str, np.ndarray],
                         params: dict[str, Any]) -> pathlib.Path:
    """Add (or replace) ``columns`` under ``grasps/qualities`` of the grasp file ``path``.

    Changed in memory and written back in one atomic write (a full disk is one OSError,
    the file untouched).
    """
    path = pathlib.Path(path)
    with edit_hdf5(path) as f:
        q = f["grasps/qualities"]
        n = len(q["epsilon"])
        for name, col in columns.items():
            if len(col) != n:
                raise ValueError(f"column {name} has {len(col)} rows, {path} {n} grasps")
            if name in q:
                del q[name]
            q.create_dataset(name, data=np.asarray(col, dtype=np.float64))
        q.attrs["metric_params"] = json_dumps(params, sort_keys=True)
    return path


def read_metric_columns(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """The metric columns stored in the grasp file ``path`` (empty when it has none)."""
    import h5py

    names = [c for m in METRICS for c in COLUMNS[m]]
    with h5py.File(path, "r") as f:
        q = f["grasps/qualities"]
        return {name: q[name][()] for name in names if name in q}
