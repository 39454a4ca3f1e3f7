"""Lazy public names for meshgrasp's packages (private).

A package lists its public API once, in the ``__init__.pyi`` stub beside its
``__init__.py`` (``from meshgrasp.m import name as name``, what type checkers and IDEs
read); :func:`stub_exports` reads that list as ``name -> defining module`` and
:func:`attach` gives the package the module-level ``__getattr__`` and ``__dir__`` that
import each name on first use, so
importing the package imports none of its modules (no trimesh, scipy or solver import
until a name is used). A submodule is reached the same way: ``meshgrasp.dataset.load``
works after a plain ``import meshgrasp``, importing ``meshgrasp.dataset`` on that first
access.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import pathlib
from collections.abc import Callable
from typing import Any

__all__ = ["attach", "stub_exports"]


def stub_exports(init_file: str | pathlib.Path) -> dict[str, str]:
    """The public API a package's stub lists: ``{name: defining module}``.

    Parameters
    ----------
    init_file : str or path
        The package's ``__init__.py`` (its ``__file__``); the stub is the ``.pyi`` beside it.

    Returns
    -------
    dict of str to str
        One entry per ``from MODULE import NAME as NAME`` of the stub (an explicit
        re-export), in the stub's order.

    Raises
    ------
    ValueError
        A stub import that is not such a re-export (relative, ``*``, or renamed): the
        stub is the list, so it holds nothing else.
    """
    stub = pathlib.Path(init_file).with_suffix(".pyi")
    exports: dict[str, str] = {}
    for node in ast.parse(stub.read_text(encoding="utf-8"), str(stub)).body:
        if isinstance(node, ast.Import) or (isinstance(node, ast.ImportFrom)
                                            and node.module in ("__future__", "typing")):
            continue
        if isinstance(node, ast.ImportFrom):
            for alias in node.names:
                if node.level or node.module is None or alias.asname != alias.name:
                    raise ValueError(f"{stub}:{node.lineno}: not an explicit re-export "
                                     f"('from MODULE import NAME as NAME'): "
                                     f"{ast.unparse(node)}")
                exports[alias.name] = node.module
    return exports


def attach(namespace: dict[str, Any], exports: dict[str, str]
           ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` of the package whose ``globals()`` is ``namespace``.

    Parameters
    ----------
    namespace : dict
        The package's ``globals()``: a name, once imported, is stored there, and its
        ``__all__`` (when set) is what ``dir()`` shows.
    exports : dict of str to str
        Public name -> the module defining it. A name that is not listed but is a
        submodule of the package (``namespace["__name__"] + "." + name``) is imported and
        returned as that module; anything else raises ``AttributeError``.

    Examples
    --------
    >>> namespace = {"__name__": "pkg", "__all__": ["sqrt"]}
    >>> getattr_, dir_ = attach(namespace, {"sqrt": "math"})
    >>> getattr_("sqrt")(4.0), dir_(), "sqrt" in namespace
    (2.0, ['sqrt'], True)
    >>> getattr_, _ = attach({"__name__": "xml"}, {})
    >>> getattr_("dom").__name__                      # a submodule, imported on access
    'xml.dom'
    """
    package = namespace["__name__"]

    def __getattr__(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            submodule = f"{package}.{name}"
            if name.startswith("__") or importlib.util.find_spec(submodule) is None:
                raise AttributeError(f"module {package!r} has no attribute {name!r}")
            value = importlib.import_module(submodule)  # stores itself in namespace too
            namespace[name] = value
            return value
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value  # later lookups find it without __getattr__
        return value

    def __dir__() -> list[str]:
        return list(namespace.get("__all__", sorted(exports)))

    return __getattr__, __dir__
