"""Strict JSON: every JSON text the library writes or prints goes through :func:`dumps`.

Python's ``json`` writes ``NaN``, ``Infinity`` and ``-Infinity`` by default, which no
JSON parser but Python's accepts (RFC 8259 has no such values). Here a non-finite float
becomes ``null`` and ``allow_nan=False`` guards the rest; numpy scalars and arrays become
plain numbers and lists, so every caller gets the same rule.

No numpy import: arrays and numpy scalars are recognised by their ``tolist``.
"""

from __future__ import annotations

import json
import math
from typing import Any

__all__ = ["dumps", "finite_or_none"]


def finite_or_none(value: Any) -> Any:
    """``value`` with every non-finite float (at any depth) replaced by None, tuples and
    numpy arrays as lists and numpy scalars as Python numbers.

    Examples
    --------
    >>> finite_or_none({"a": float("nan"), "b": [1.5, float("inf")], "c": (1, "x")})
    {'a': None, 'b': [1.5, None], 'c': [1, 'x']}
    """
    if isinstance(value, float):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_or_none(v) for v in value]
    if not isinstance(value, str | bytes | int) and callable(getattr(value, "tolist", None)):
        return finite_or_none(value.tolist())  # numpy arrays and scalars
    return value


def dumps(value: Any, **kwargs: Any) -> str:
    """``json.dumps`` of ``value`` as strict JSON: NaN and infinities are ``null``.

    Parameters
    ----------
    value : Any
        JSON-able data (numpy arrays and scalars allowed).
    **kwargs
        Passed to :func:`json.dumps` (``indent``, ``sort_keys``, ``default``, ...);
        ``allow_nan`` is always False.

    Returns
    -------
    str

    Examples
    --------
    >>> dumps({"epsilon": float("nan"), "n": 3})
    '{"epsilon": null, "n": 3}'
    """
    kwargs["allow_nan"] = False
    return json.dumps(finite_or_none(value), **kwargs)
