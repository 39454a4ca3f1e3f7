"""A tiny example dataset of boxes, for docstring examples, tutorials and quick tries.

:func:`example_dataset` writes box meshes into ``FOLDER/meshes`` and runs
:func:`meshgrasp.dataset.generate` on them into ``FOLDER`` (serially, no progress bar),
so that an example of anything that reads a dataset folder (exports, tables, the viewer,
the contact sheet) takes one line instead of six.
"""

from __future__ import annotations

import math
import os
import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

from meshgrasp._checks import check_int

__all__ = ["EXAMPLE_BOXES", "example_dataset"]

#: The default example object: one box, key ``"box"``, extents (x, y, z) in metres
#: (narrower than the default gripper's opening along x and y).
EXAMPLE_BOXES: Mapping[str, tuple[float, float, float]] = {"box": (0.05, 0.04, 0.1)}


def example_dataset(folder: str | os.PathLike, *, count: int = 5, seed: int = 0,
                    boxes: Mapping[str, Sequence[float]] | None = None,
                    **keywords: Any) -> pathlib.Path:
    """Write a small dataset of boxes into ``folder`` and return the folder.

    The meshes go to ``folder/meshes/KEY.obj`` (the dataset's mesh root, so the folder
    is self-contained: moved or copied, its grasp files still find their meshes), the
    dataset to ``folder`` (``manifest.json``, ``grasps/KEY.h5``: the layout of
    :mod:`meshgrasp.dataset`). Running it again on the same folder with the same
    arguments finds every object finished and writes nothing new.

    Parameters
    ----------
    folder : path-like
        The dataset folder (created if missing).
    count : int
        Grasps per object (``grasps_per_object`` of :func:`meshgrasp.dataset.generate`),
        at least 1.
    seed : int
        The dataset's seed.
    boxes : mapping of str to (3,) float, optional
        Object key -> box extents (x, y, z), metres, each positive and finite; default
        :data:`EXAMPLE_BOXES` (one 0.05 x 0.04 x 0.1 m box, key ``"box"``). A key is a
        file name: no ``/``, ``\\`` or leading ``.``.
    **keywords
        Further options of :func:`meshgrasp.dataset.generate` (``sampler``, ``physics``,
        ``metrics``, ...); ``executor="serial"`` and ``progress=False`` unless given.

    Returns
    -------
    pathlib.Path
        ``folder``.

    Raises
    ------
    ValueError
        ``count``, ``boxes`` or a generate option is bad (the message names it).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meshgrasp.dataset import example_dataset, list_grasp_files
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     data = example_dataset(pathlib.Path(tmp) / "data", count=5, seed=0)
    ...     found = [(key, path.name) for key, path in list_grasp_files(data)]
    ...     meshes = sorted(p.name for p in (data / "meshes").iterdir())
    >>> found, meshes
    ([('box', 'box.h5')], ['box.obj'])
    """
    import trimesh

    from meshgrasp.dataset import generate

    count = check_int("count", count, minimum=1)
    boxes = _check_boxes(EXAMPLE_BOXES if boxes is None else boxes)
    if "grasps_per_object" in keywords:
        raise TypeError("example_dataset() takes the grasp count as count, "
                        "not grasps_per_object")
    folder = pathlib.Path(folder)
    meshes = folder / "meshes"
    meshes.mkdir(parents=True, exist_ok=True)
    files = []
    for key, extents in boxes.items():
        path = meshes / f"{key}.obj"
        trimesh.creation.box(extents=extents).export(path)
        files.append(path)
    keywords = {"executor": "serial", "progress": False, **keywords}
    generate(files, folder, grasps_per_object=count, seed=seed, mesh_root=meshes,
             **keywords)
    return folder


def _check_boxes(boxes: Mapping[str, Sequence[float]]) -> dict[str, tuple[float, ...]]:
    """``boxes`` as key -> three positive finite floats, or ``ValueError`` naming it."""
    if not isinstance(boxes, Mapping) or not boxes:
        raise ValueError(f"boxes: expected a non-empty mapping of key to (x, y, z) "
                         f"extents, got {boxes!r}")
    out: dict[str, tuple[float, ...]] = {}
    for key, extents in boxes.items():
        if (not isinstance(key, str) or not key or key.startswith(".")
                or "/" in key or "\\" in key):
            raise ValueError(f"boxes: key {key!r} is not a file name")
        try:
            values = tuple(float(v) for v in extents)
        except (TypeError, ValueError):
            values = ()
        if len(values) != 3 or not all(math.isfinite(v) and v > 0 for v in values):
            raise ValueError(f"boxes: {key!r}: extents must be three positive finite "
                             f"numbers (metres), got {extents!r}")
        out[key] = values
    return out
