"""Colour scales: one metric over ALL grasps of an object, its range, and what red means.

A :class:`ColorScale` is built once from every grasp of the object (not only the drawn
ones), so that a grasp's colour says where it stands among all of them and the legend
states the true range. :func:`color_scale` builds one for ``epsilon``, ``force_closure``,
``physics`` or any stored per-grasp column (``grasps/qualities/<name>`` of a grasp file,
e.g. ``physics_drift`` or ``robust_epsilon``).

Rules
-----
- ``epsilon``: viridis from 0 (purple) to the largest epsilon (yellow); red: not force
  closure (their epsilon is 0).
- A yes/no metric (a bool column, or one that holds only 0 and 1: ``force_closure``,
  ``physics_held``, ``flex/object_in_gripper``): green yes, red no.
- Any other numeric column: viridis from its smallest (purple) to its largest (yellow)
  finite value; grey: no value (NaN). For columns named ``robust_*`` or ``*epsilon*`` red
  marks the grasps that are not force closure, as for epsilon.
- ``physics``: the physics check's held label (``physics_held``), else the success label
  ``flex/object_in_gripper`` when its source is a simulation (``mujoco:...``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from meshgrasp.viz.colors import NUM_BINS, color_table, colormap

__all__ = ["ColorScale", "color_scale", "color_column", "best_first_order"]

_BIN_SUCCESS, _BIN_MISSING, _BIN_FAILURE = -3, -2, -1


def best_first_order(epsilon: Any) -> np.ndarray:
    """(n,) int: indices that sort grasps best first (epsilon largest first, stable), as
    :meth:`meshgrasp.Grasps.sorted_best_first` does.

    Examples
    --------
    >>> from meshgrasp.viz.scales import best_first_order
    >>> best_first_order([0.02, 0.0, 0.05, 0.02])  # ties keep their order
    array([2, 0, 3, 1])
    """
    return np.argsort(-np.asarray(epsilon, dtype=np.float64), kind="stable")


@dataclasses.dataclass(frozen=True, eq=False)
class ColorScale:
    """How grasps are coloured by one metric.

    Attributes
    ----------
    name : str
        The metric (``epsilon``, ``force_closure``, a stored column name).
    values : (n,) float64
        The metric of every grasp (yes/no metrics as 0 and 1; NaN: no value).
    lo, hi : float
        The values at the bottom (purple) and top (yellow) of viridis.
    binary : bool
        A yes/no metric: green for 1, red for 0.
    red : (n,) bool
        Grasps drawn red, whatever their value.
    red_meaning : str
        What red means, for the legend (empty when no grasp can be red).
    source : str
        Where the values come from (e.g. ``mujoco:shake``), for the legend; may be empty.

    Examples
    --------
    >>> from meshgrasp.viz.scales import color_scale
    >>> scale = color_scale("epsilon", epsilon=[0.0, 0.02, 0.04],
    ...                     force_closure=[False, True, True])
    >>> scale.bins()  # -1: red
    array([-1,  8, 15])
    >>> scale.take([1, 2]).hi  # a subset keeps the range of all grasps
    0.04
    >>> scale.colorbar().shape
    (12, 256, 3)
    """

    name: str
    values: np.ndarray
    lo: float
    hi: float
    binary: bool
    red: np.ndarray
    red_meaning: str
    source: str = ""

    def __len__(self) -> int:
        return len(self.values)

    def take(self, index: Any) -> ColorScale:
        """The same scale (same range) for the grasps ``index`` picks."""
        return dataclasses.replace(self, values=self.values[index], red=self.red[index])

    def bins(self) -> np.ndarray:
        """(n,) int64: colour bin 0..NUM_BINS-1, or -3 yes (green), -2 no value (grey),
        -1 red."""
        v = self.values
        if self.binary:
            bins = np.where(v > 0.5, _BIN_SUCCESS, _BIN_FAILURE)
        else:
            span = self.hi - self.lo
            with np.errstate(invalid="ignore"):
                t = np.clip((v - self.lo) / span, 0.0, 1.0) if span > 0 else np.ones_like(v)
            bins = np.minimum((np.nan_to_num(t) * NUM_BINS).astype(np.int64), NUM_BINS - 1)
            bins = np.where(np.isfinite(v), bins, _BIN_MISSING)
        return np.where(self.red, _BIN_FAILURE, bins).astype(np.int64)

    def colors(self) -> np.ndarray:
        """(n, 4) uint8 RGBA of each grasp, as drawn."""
        return color_table()[self.bins()]

    def legend(self, count: int | None = None) -> str:
        """One line: the metric, its range (what purple and yellow are), and red."""
        n = len(self) if count is None else count
        where = f" ({self.source})" if self.source else ""
        if self.binary:
            yes = int(np.sum((self.values > 0.5) & ~self.red))
            return (f"{self.name}{where}: green yes ({yes} of {n}); red: "
                    f"{self.red_meaning or 'no'} ({len(self) - yes})")
        text = (f"{self.name}{where}: purple {self.lo:.4g} to yellow {self.hi:.4g}, "
                f"over all {n} grasps")
        missing = int(np.sum(~np.isfinite(self.values) & ~self.red))
        if missing:
            text += f"; grey: no value ({missing})"
        if self.red_meaning:
            text += f"; red: {self.red_meaning} ({int(self.red.sum())})"
        return text

    def title(self) -> str:
        """A short name for the legend panel: the metric and what red means."""
        return self.name + (f" (red: {self.red_meaning})" if self.red_meaning else "")

    def key_text(self) -> str:
        """The legend without numbers: the metric and what the colours mean."""
        if self.binary:
            return f"{self.name}, green yes, red {self.red_meaning or 'no'}"
        text = f"{self.name}, viridis from purple (low) to yellow (high)"
        return text + (f", red {self.red_meaning}" if self.red_meaning else "")

    def colorbar(self, width: int = 256, height: int = 12) -> np.ndarray:
        """(height, width, 3) uint8: an image of the scale, purple to yellow left to right
        (its last eighth red when grasps can be red); green | red for a yes/no metric."""
        if self.binary:
            half = width // 2
            row = np.vstack([np.tile(color_table()[_BIN_SUCCESS], (half, 1)),
                             np.tile(color_table()[_BIN_FAILURE], (width - half, 1))])
        else:
            red = width // 8 if self.red_meaning else 0
            t = (np.arange(width - red) + 0.5) / (width - red)
            bins = np.minimum((t * NUM_BINS).astype(np.int64), NUM_BINS - 1)
            row = np.vstack([colormap((bins + 0.5) / NUM_BINS),
                             np.tile(color_table()[_BIN_FAILURE], (red, 1))])
        return np.ascontiguousarray(np.broadcast_to(row[None, :, :3], (height, width, 3)))


def _is_yes_no(values: np.ndarray) -> bool:
    if values.dtype == bool:
        return True
    finite = values[np.isfinite(values)] if values.dtype.kind == "f" else values
    return len(finite) > 0 and bool(np.all((finite == 0) | (finite == 1)))


def color_column(name: str, metrics: Mapping[str, Any] | None = None,
                 sources: Mapping[str, str] | None = None) -> str:
    """The metric that colour name ``name`` means, checked against the columns there are:
    ``epsilon``, ``force_closure``, a key of ``metrics``, or for ``physics`` the
    physics labels' column (module docstring). :func:`color_scale` calls it first; a
    source that stores no per-grasp columns (a mesh sampled now, a ``.npz`` archive) can
    check its ``name`` with ``metrics=None`` before anything is read or sampled.

    Parameters
    ----------
    name : str
        As for :func:`color_scale`.
    metrics : mapping of str to array, optional
        The stored per-grasp columns (only their names are looked at).
    sources : mapping of str to str, optional
        Their ``source`` attributes (``physics`` takes ``flex/object_in_gripper`` only
        from a simulation).

    Returns
    -------
    str
        ``epsilon``, ``force_closure`` or the key of ``metrics`` to colour by.

    Raises
    ------
    ValueError
        Naming ``color_by``: not a string, an unknown metric (the message lists those
        there are), or ``physics`` without physics labels.

    Examples
    --------
    >>> from meshgrasp.viz.scales import color_column
    >>> color_column("physics", {"physics_held": None})
    'physics_held'
    >>> color_column("robust_epsilon")
    Traceback (most recent call last):
    ...
    ValueError: color_by: no metric 'robust_epsilon'; have epsilon, force_closure
    """
    if not isinstance(name, str):
        raise ValueError(f"color_by must be a metric name (a string), got {name!r}")
    metrics = metrics or {}
    if name in ("epsilon", "force_closure"):
        return name
    if name == "physics":
        label = "flex/object_in_gripper"
        if "physics_held" in metrics:
            return "physics_held"
        if label in metrics and (sources or {}).get(label, "").startswith("mujoco"):
            return label
        raise ValueError("color_by: 'physics' needs physics labels (physics_held, or "
                         "flex/object_in_gripper from a simulation: run `meshgrasp "
                         "simulate`); this file has none")
    if name not in metrics:
        have = sorted({"epsilon", "force_closure", *metrics})
        raise ValueError(f"color_by: no metric {name!r}; have {', '.join(have)}")
    return name


def color_scale(name: str, *, epsilon: Any, force_closure: Any,
                metrics: Mapping[str, Any] | None = None, sources: Mapping[str, str] | None = None,
                epsilon_max: float | None = None) -> ColorScale:
    """The colour scale of metric ``name`` over every grasp (see the module's rules).

    Parameters
    ----------
    name : str
        ``epsilon``, ``force_closure``, ``physics`` or a key of ``metrics``.
    epsilon : (n,) float
    force_closure : (n,) bool
    metrics : mapping of str to (n,) array, optional
        Stored per-grasp columns (:func:`meshgrasp.formats.graspfile.read_qualities`).
    sources : mapping of str to str, optional
        Where a column comes from (its ``source`` attribute), shown in the legend.
    epsilon_max : float, optional
        ``epsilon`` only: the value at the top of viridis (default the largest epsilon).

    Raises
    ------
    ValueError
        An unknown metric (the message lists those available), or a column whose length
        is not the number of grasps.

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp.viz.scales import color_scale
    >>> eps, fc = [0.0, 0.02, 0.04], [False, True, True]
    >>> color_scale("epsilon", epsilon=eps, force_closure=fc).legend()
    'epsilon: purple 0 to yellow 0.04, over all 3 grasps; red: not force closure (1)'
    >>> held = color_scale("held", epsilon=eps, force_closure=fc,
    ...                    metrics={"held": np.array([True, False, True])})
    >>> held.binary, held.legend()
    (True, 'held: green yes (2 of 3); red: no (1)')
    """
    metrics = dict(metrics or {})
    sources = dict(sources or {})
    name = color_column(name, metrics, sources)
    eps = np.asarray(epsilon, dtype=np.float64)
    fc = np.asarray(force_closure, dtype=bool)
    n = len(eps)
    if name == "epsilon":
        top = float(eps[fc].max()) if fc.any() else 0.0
        hi = float(epsilon_max) if epsilon_max is not None else (top if top > 0 else 1.0)
        return ColorScale("epsilon", eps, 0.0, hi, False, ~fc, "not force closure")
    if name == "force_closure":
        return ColorScale("force_closure", fc.astype(np.float64), 0.0, 1.0, True,
                          np.zeros(n, dtype=bool), "not force closure")
    raw = np.asarray(metrics[name])
    if raw.ndim != 1 or len(raw) != n:
        raise ValueError(f"color_by: {name!r} holds shape {raw.shape}, not one value per "
                         f"grasp ({n},)")
    if raw.dtype.kind not in "biuf":
        raise ValueError(f"color_by: {name!r} is not numeric (dtype {raw.dtype})")
    source = sources.get(name, "")
    label_source = sources.get("flex/object_in_gripper", "")
    if not source and name.startswith("physics_") and label_source.startswith("mujoco"):
        source = label_source  # the simulation wrote its columns and the label together
    if _is_yes_no(raw):
        values = raw.astype(np.float64)
        return ColorScale(name, values, 0.0, 1.0, True, np.zeros(n, dtype=bool), "no",
                          source)
    values = raw.astype(np.float64)
    finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if len(finite) else (0.0, 1.0)
    like_epsilon = name.startswith("robust_") or "epsilon" in name
    red = ~fc if like_epsilon else np.zeros(n, dtype=bool)
    return ColorScale(name, values, lo, hi, False, red,
                      "not force closure" if like_epsilon else "", source)
