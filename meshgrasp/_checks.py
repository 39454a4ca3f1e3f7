"""Input validation shared by the public entry points.

Each helper raises ``ValueError`` naming the parameter and what was wrong with it.
Validate once, at the public entry point; internal code trusts its arrays.
"""

from __future__ import annotations

import os
import pathlib
from collections.abc import Sequence

import numpy as np


def as_float_array(name: str, value: object, *, ndim: Sequence[int] | None = None,
                   last: Sequence[int] | None = None) -> np.ndarray:
    """Return ``value`` as a float64 array, checking its rank, last axis and finiteness.

    Complex values are refused (converting them would silently drop the imaginary part).

    Parameters
    ----------
    name : str
        Parameter name used in error messages.
    value : array_like
        The input.
    ndim : sequence of int, optional
        Allowed numbers of dimensions.
    last : sequence of int, optional
        Allowed sizes of the last axis.
    """
    try:  # np.asarray(..., float64) would drop the imaginary part
        complex_values = np.iscomplexobj(value)  # type: ignore[arg-type]  # anything numpy reads
        arr = None if complex_values else np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        if "inhomogeneous" in str(exc):  # nested sequences of unequal lengths
            raise ValueError(f"{name} must be a rectangular array: its rows have unequal "
                             f"lengths (a ragged {type(value).__name__})") from exc
        raise ValueError(f"{name} must be a numeric array, got {type(value).__name__}") from exc
    if arr is None:
        raise ValueError(f"{name} must be real, got complex values")
    if ndim is not None and arr.ndim not in ndim:
        raise ValueError(f"{name} must have {' or '.join(map(str, ndim))} dimensions, "
                         f"got shape {arr.shape}")
    if last is not None and (arr.ndim == 0 or arr.shape[-1] not in last):
        raise ValueError(f"{name} must have last axis of size {' or '.join(map(str, last))}, "
                         f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite; it contains NaN or infinity")
    return arr


def check_positive(name: str, value: float, *, allow_zero: bool = False,
                   unit: str = "") -> float:
    """Return ``value`` as a float, raising ``ValueError`` unless it is finite and > 0.

    ``allow_zero`` accepts 0 too; ``unit`` (e.g. ``"metres"``) is named in the message.
    """
    if np.iscomplexobj(value):
        raise ValueError(f"{name} must be real, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number, got {value!r}") from exc
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        unit_text = f" ({unit})" if unit else ""
        raise ValueError(f"{name} must be finite and {bound}{unit_text}, got {value!r}")
    return v


def check_bool(name: str, value: object) -> bool:
    """Return ``value`` as a bool, raising ``ValueError`` unless it is ``True`` or
    ``False`` (Python's or numpy's): ``"yes"``, ``1`` or ``None`` are refused."""
    if not isinstance(value, bool | np.bool_):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_int(name: str, value: object, *, minimum: int, maximum: int | None = None) -> int:
    """Return ``value`` as an int, raising ``ValueError`` unless it is an integer >= minimum
    (and <= ``maximum`` when given: one of :mod:`meshgrasp.limits`)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be <= {maximum:,} (meshgrasp.limits), got {value:,}")
    return int(value)


def check_folder(name: str, value: str | os.PathLike) -> pathlib.Path:
    """Return ``value`` as a path, raising ``ValueError`` (``"NAME: no such folder: VALUE"``)
    unless it is an existing folder: a mis-typed root (``mesh_root``) would else be searched
    silently and every file under it reported missing one by one."""
    path = pathlib.Path(value)
    if not path.is_dir():
        raise ValueError(f"{name}: no such folder: {value}")
    return path


def check_instance(name: str, value: object, cls: type, hint: str = "") -> None:
    """Raise ``ValueError`` naming ``name`` unless ``value`` is a ``cls``; ``hint`` (e.g.
    ``"meshgrasp.load_object"``) names where one comes from. A path or a trimesh mesh
    handed where a loaded object is expected would else fail deep inside with an
    ``AttributeError``."""
    if not isinstance(value, cls):
        where = f" ({hint})" if hint else ""
        raise ValueError(f"{name} must be a {cls.__name__}{where}, got "
                         f"{type(value).__name__}")


def check_rng(name: str, value: object) -> np.random.Generator:
    """``numpy.random.default_rng(value)``, raising ``ValueError`` naming ``name`` when it
    is not a seed numpy takes (None, an int >= 0, a SeedSequence, a Generator or
    BitGenerator); numpy's own message names no parameter. A bool is refused (``True``
    would seed 1)."""
    if isinstance(value, bool | np.bool_):
        raise ValueError(f"{name} must be None, an int seed >= 0 or a numpy.random.Generator, "
                         f"got {value!r}")
    try:
        return np.random.default_rng(value)  # type: ignore[arg-type]  # checked by numpy
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be None, an int seed >= 0 or a numpy.random.Generator, "
                         f"got {value!r}") from exc
