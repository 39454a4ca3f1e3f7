"""Object sets: mesh files, folders, globs and manifest files resolved into keyed objects.

``objects`` items (mixed freely) are mesh files, folders (every mesh file below them,
recursively: .obj .stl .ply .off .glb .gltf .dae .3mf, and .urdf robot descriptions),
glob patterns (``"meshes/**/*.obj"``), or manifest files:

- ``.json``: a list (or ``{"objects": [...]}``) of paths or of objects
  ``{"file": PATH, "scale": S, "friction": MU, "key": NAME}`` (all but ``file`` optional);
- ``.csv``: a header row with a ``file`` column and optional ``scale``, ``friction``,
  ``key`` columns (empty cells take the defaults);
- ``.txt``: one path per line, ``#`` comments and blank lines ignored.

A ``.urdf`` file is an object (:mod:`meshgrasp.mesh.description`: its mesh at the URDF's
scale, its mass): the mesh files a folder's or glob's URDFs use are theirs, not objects of
their own, so a folder of PyBullet's ``random_urdfs`` (``NNN/NNN.urdf`` beside
``NNN/NNN.obj``) is one object per URDF, keyed ``NNN/NNN``. A simple MJCF model (``.xml``,
``.mjcf``) is an object when named as a file or in a manifest.

Relative paths in a manifest are relative to the manifest's folder. A per-object scale or
friction wins over the ``scale``/``friction`` arguments, which apply to every other object.
A manifest entry whose file does not exist is still an object of the set (a warning is
logged): it fails alone when it is generated, like any broken object. Messages name an
entry as a person counts: ``entry N`` of a JSON list (the first is 1), ``row N`` of a CSV
file as a spreadsheet numbers it (the header is row 1, the first object row 2), ``line
N`` of a text file (every line counted, comments and blank ones too).

Each object has a KEY that names it in a dataset: its path relative to the folder or glob
root it was found under (for a single file or a manifest entry: the file name), without the
suffix, or the manifest's ``key``. Keys must be unique, and so must the output file names
they give (``"/"`` in a key becomes ``"__"``).
"""

from __future__ import annotations

import csv
import dataclasses
import glob
import io
import json
import logging
import math
import os
import pathlib
from collections.abc import Iterable
from typing import Any

# No numpy here: a spawned dataset worker imports this module before it limits its threads.

__all__ = ["ObjectSpec", "resolve_objects", "key_file_stem", "MESH_SUFFIXES", "MANIFEST_SUFFIXES"]

logger = logging.getLogger(__name__)

#: The object files meshgrasp reads in folders, globs and ``view``: trimesh's mesh formats
#: and URDF descriptions (:data:`meshgrasp.mesh.description.FOLDER_DESCRIPTION_SUFFIXES`).
MESH_SUFFIXES = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf", ".dae", ".3mf", ".urdf")
MANIFEST_SUFFIXES = (".json", ".csv", ".txt")


@dataclasses.dataclass(frozen=True)
class ObjectSpec:
    """One object of a set.

    Attributes
    ----------
    key : str
        Unique name in the set (see the module docstring); names the output file.
    file : str
        Absolute path of the mesh file.
    scale : float
        Source units to metres.
    friction : float
        Coulomb friction coefficient used to score its grasps.
    root : str
        Absolute folder its file is stored relative to (``mesh_file``): the folder, glob
        root or manifest folder it was found under (a single file: its folder); a dataset
        sets it to the dataset's mesh root.
    """

    key: str
    file: str
    scale: float
    friction: float
    root: str = ""

    @property
    def mesh_file(self) -> str:
        """``file`` relative to ``root`` (POSIX separators); ``file`` when no root."""
        if not self.root:
            return self.file
        return pathlib.Path(os.path.relpath(self.file, self.root)).as_posix()

    @property
    def output_name(self) -> str:
        """File name of its grasp file in a dataset's ``grasps/`` folder."""
        return key_file_stem(self.key) + ".h5"


def key_file_stem(key: str) -> str:
    """The file stem of object ``key``'s grasp file: ``"/"`` becomes ``"__"``.

    Examples
    --------
    >>> from meshgrasp.dataset.objectsets import key_file_stem
    >>> key_file_stem("kitchen/mug")
    'kitchen__mug'
    """
    return key.replace("/", "__")


def _is_glob(text: str) -> bool:
    return any(c in text for c in "*?[")


def _glob_root(pattern: str) -> pathlib.Path:
    """The folder keys are relative to: the pattern's part before its first wildcard."""
    prefix = pattern[:min(pattern.find(c) for c in "*?[" if c in pattern)]
    return pathlib.Path(prefix) if prefix.endswith(os.sep) else pathlib.Path(prefix).parent


def _key_of(path: pathlib.Path, root: pathlib.Path | None) -> str:
    rel = path.relative_to(root) if root is not None else pathlib.Path(path.name)
    return rel.with_suffix("").as_posix()


def _number(name: str, value: Any, where: str = "") -> float | None:
    """``value`` as a checked scale (> 0) or friction (>= 0); None when missing or blank.

    ``where`` (a manifest entry) prefixes the message; the arguments of
    :func:`resolve_objects` have none, so the message names the parameter once.
    """
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    # The rule and wording of _checks.check_positive, which is not imported: it needs numpy.
    prefix = f"{where}: " if where else ""
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{prefix}{name} must be a number, got {value!r}") from exc
    if not math.isfinite(v) or v < 0 or (name == "scale" and v == 0):
        raise ValueError(f"{prefix}{name} must be finite and "
                         f"{'> 0' if name == 'scale' else '>= 0'}, got {value!r}")
    return v


def _text(path: pathlib.Path) -> str:
    """An object manifest's text, or a ValueError naming it when it is not UTF-8. A byte
    order mark in front (Excel's "CSV UTF-8", Windows Notepad) is not part of the text."""
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: an object manifest must be UTF-8 text (is it a mesh or "
                         "grasp file?)") from None


def _manifest_entries(path: pathlib.Path) -> list[tuple[str, dict[str, Any]]]:
    """``(where, entry)`` for each entry ``{"file", "scale"?, "friction"?, "key"?}`` of an
    object manifest file; ``where`` names it as a person counts (module docstring)."""
    suffix = path.suffix.lower()
    if suffix == ".json":
        try:
            data = json.loads(_text(path))
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path} is not valid JSON ({exc})") from None
        if isinstance(data, dict):
            data = data.get("objects")
        if not isinstance(data, list):
            raise ValueError(f"{path}: a JSON object manifest must be a list of objects "
                             "or {\"objects\": [...]}")
        entries = [(f"{path} entry {i}", {"file": e} if isinstance(e, str) else e)
                   for i, e in enumerate(data, start=1)]
    elif suffix == ".csv":
        with io.StringIO(_text(path), newline="") as fh:
            reader = csv.DictReader(fh)
            if reader.fieldnames is None or "file" not in reader.fieldnames:
                raise ValueError(f"{path}: a CSV object manifest needs a header row with a "
                                 "'file' column")
            # Row numbers as a spreadsheet shows them: the header is row 1.
            entries = [(f"{path} row {i}", dict(row)) for i, row in enumerate(reader, start=2)]
    else:
        lines = (ln.split("#", 1)[0].strip() for ln in _text(path).splitlines())
        entries = [(f"{path} line {i}", {"file": ln})
                   for i, ln in enumerate(lines, start=1) if ln]
    for where, e in entries:
        if not isinstance(e, dict) or not e.get("file"):
            raise ValueError(f"{where} has no 'file'")
    return entries


def _without_described_meshes(found: list[pathlib.Path]) -> list[pathlib.Path]:
    """``found`` less the mesh files that its URDF files use (they are those objects')."""
    descriptions = [p for p in found if p.suffix.lower() == ".urdf"]
    if not descriptions:
        return found
    # here, not at the top: reading a URDF imports numpy (yourdfpy), which a spawned
    # worker must not before it limits its threads
    from meshgrasp.mesh.description import described_mesh_files

    used = {os.path.normcase(f) for p in descriptions for f in described_mesh_files(p)}
    return [p for p in found
            if p.suffix.lower() == ".urdf" or os.path.normcase(str(p.resolve())) not in used]


def _found(item: str) -> list[tuple[pathlib.Path, str, float | None, float | None,
                                    pathlib.Path]]:
    """``(path, key, scale or None, friction or None, root)`` for one ``objects`` item."""
    path = pathlib.Path(item)
    if _is_glob(item):
        root = _glob_root(item)
        found = sorted(pathlib.Path(p) for p in glob.glob(item, recursive=True)
                       if pathlib.Path(p).suffix.lower() in MESH_SUFFIXES
                       and pathlib.Path(p).is_file())
        if not found:
            raise ValueError(f"objects: the pattern {item!r} matches no mesh file")
        found = _without_described_meshes(found)
        return [(p, _key_of(p, root), None, None, root) for p in found]
    if path.is_dir():
        found = sorted(p for p in path.rglob("*")
                       if p.suffix.lower() in MESH_SUFFIXES and p.is_file())
        if not found:
            raise ValueError(f"objects: the folder {item!r} holds no mesh file "
                             f"({', '.join(MESH_SUFFIXES)})")
        found = _without_described_meshes(found)
        return [(p, _key_of(p, path), None, None, path) for p in found]
    if not path.exists():
        raise FileNotFoundError(f"objects: no such file or folder: {item}")
    if path.suffix.lower() not in MANIFEST_SUFFIXES:
        return [(path, _key_of(path, None), None, None, path.parent)]
    out = []
    for where, e in _manifest_entries(path):
        p = pathlib.Path(e["file"])
        p = p if p.is_absolute() else path.parent / p
        if not p.is_file():
            # An object of the set, not a typo on the command line: it fails alone when
            # its turn comes (failures.jsonl), the others go on.
            logger.warning("%s: no such file: %s (that object will fail; the others go on)",
                           where, p)
        key = str(e["key"]) if e.get("key") else _key_of(p, None)
        out.append((p, key, _number("scale", e.get("scale"), where),
                    _number("friction", e.get("friction"), where), path.parent))
    return out


def resolve_objects(objects: str | os.PathLike | Iterable[str | os.PathLike], *,
                    scale: float | None = None, friction: float = 0.5) -> list[ObjectSpec]:
    """Expand files, folders, globs and manifest files into object specs, sorted by key.

    Parameters
    ----------
    objects : path-like or iterable of path-like
        See the module docstring for what each item may be.
    scale : float, optional
        Scale for objects without their own (default 1.0: files are in metres).
    friction : float
        Friction for objects without their own.

    Returns
    -------
    list of ObjectSpec
        One per distinct object (the same file named twice counts once).

    Raises
    ------
    FileNotFoundError
        An item of ``objects`` does not exist (a manifest entry whose file is missing
        does not raise: it is an object that will fail, see the module docstring).
    ValueError
        A glob or folder matches no mesh, a manifest is malformed, ``scale`` or
        ``friction`` is out of range, two objects share a key or an output file, or an
        item is not a path (a trimesh mesh, a GraspObject).
    """
    if isinstance(objects, str | os.PathLike):
        objects = [objects]
    items = list(objects) if isinstance(objects, Iterable) else [objects]
    for item in items:  # a loaded mesh cannot go to a worker: each reads its own file
        if not isinstance(item, str | os.PathLike):
            raise ValueError(f"objects must be mesh files, folders, globs or manifests "
                             f"(paths), or a list of them, got {type(item).__name__}")
    default_scale = 1.0 if scale is None else _number("scale", scale)
    default_friction = _number("friction", friction)
    if default_scale is None or default_friction is None:
        raise ValueError(f"scale and friction must be numbers, got {scale!r}, {friction!r}")
    specs = [ObjectSpec(key=key, file=str(p.resolve()),
                        scale=default_scale if s is None else s,
                        friction=default_friction if f is None else f,
                        root=str(root.resolve()))
             for item in items for p, key, s, f, root in _found(os.fspath(item))]
    for attr in ("key", "output_name"):
        seen: dict[str, str] = {}
        for spec in specs:
            other = seen.setdefault(getattr(spec, attr), spec.file)
            if other != spec.file:
                raise ValueError(f"objects: {other} and {spec.file} share the {attr} "
                                 f"{getattr(spec, attr)!r}; give each its own key (the key "
                                 "column of a manifest)")
    unique = {s.key: s for s in specs}
    return sorted(unique.values(), key=lambda s: s.key)
