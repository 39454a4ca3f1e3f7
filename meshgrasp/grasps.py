"""Frozen result containers for scored grasp candidates.

``Grasps`` holds parallel-jaw grasps, ``ContactSets`` holds n-finger contact sets. Both are
columns of equal length: ``len``, integer/slice/boolean/fancy indexing and ``sorted_best_first``
return new containers over the same columns.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar, Self

import numpy as np

from meshgrasp import frames

__all__ = ["ContactSets", "Grasps"]


class _Columns:
    """Shared behaviour: every dataclass field is an array with one row per grasp."""

    #: Each column's shape after its row axis (None: any size, the same in every column
    #: that has one); ``force_closure`` is bool.
    _row_shapes: ClassVar[dict[str, tuple[int | None, ...]]]

    def _columns(self) -> dict[str, np.ndarray]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}  # type: ignore[arg-type]

    def __post_init__(self) -> None:
        sizes: set[int] = set()
        for name, col in self._columns().items():
            arr = np.asarray(col)
            if name == "force_closure" and arr.dtype != np.bool_:
                # 0/1 read as an index array would pick rows 0 and 1, not a mask
                if arr.size and not np.isin(arr, (0, 1)).all():
                    raise ValueError(f"force_closure must be bool (or 0/1), got "
                                     f"{arr.dtype} values other than 0 and 1")
                arr = arr.astype(bool)
            want = self._row_shapes[name]
            if arr.ndim != 1 + len(want) or any(
                    w is not None and s != w for s, w in zip(arr.shape[1:], want, strict=True)):
                shape = ", ".join("k" if w is None else str(w) for w in ("n", *want))
                raise ValueError(f"{name} must have shape ({shape}), got {arr.shape}")
            sizes.update(s for s, w in zip(arr.shape[1:], want, strict=True) if w is None)
            if arr is not col:
                object.__setattr__(self, name, arr)
        if len(sizes) > 1:
            raise ValueError(f"contacts and normals must hold the same number of contacts "
                             f"per row, got {sorted(sizes)}")
        lengths = {name: len(col) for name, col in self._columns().items()}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"all columns must have the same length, got {lengths}")

    def __len__(self) -> int:
        return len(self.epsilon)  # type: ignore[attr-defined]

    def __getitem__(self, index: Any) -> Self:
        if isinstance(index, int | np.integer):
            # an integer keeps the container (one row); out of range is an error, as in numpy
            n, i = len(self), int(index)
            if not -n <= i < n:
                raise IndexError(f"grasp index {i} is out of range for {n} grasps")
            index = slice(i % n, i % n + 1)
        else:  # rows, as numpy picks them (its IndexError for a bad index), one axis only
            rows = np.arange(len(self))[index]
            if np.ndim(rows) != 1:
                raise IndexError(f"a grasp index must pick rows: an int, a slice, or a 1-D "
                                 f"integer or boolean array; it gave shape {np.shape(rows)}")
        return type(self)(**{name: col[index] for name, col in self._columns().items()})

    def sorted_best_first(self) -> Self:
        """The same grasps ordered by epsilon, largest first (a stable sort)."""
        order = np.argsort(-np.asarray(self.epsilon), kind="stable")  # type: ignore[attr-defined]
        return self[order]

    @classmethod
    def concatenate(cls, parts: list[Self]) -> Self:
        """Join containers of the same type, keeping their order."""
        if not parts:
            raise ValueError("parts must hold at least one container")
        names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
        return cls(**{n: np.concatenate([getattr(p, n) for p in parts]) for n in names})

    def __repr__(self) -> str:
        """One line: how many rows, how many force closure, and each column's shape (the
        arrays themselves are the attributes; a printed Grasps of 200 was pages long)."""
        rows = ("grasp" if isinstance(self, Grasps) else "set") + ("" if len(self) == 1 else "s")
        closure = int(np.count_nonzero(self.force_closure))  # type: ignore[attr-defined]
        shapes = ", ".join(f"{name} {col.shape}" for name, col in self._columns().items())
        return f"{type(self).__name__}({len(self)} {rows}, {closure} force closure; {shapes})"

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(np.array_equal(a, b) for a, b in
                   zip(self._columns().values(), other._columns().values(), strict=True))

    __hash__ = None  # type: ignore[assignment]


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class Grasps(_Columns):
    """Scored parallel-jaw grasps on one object.

    Attributes
    ----------
    poses : (n, 4, 4) float64
        Object-from-gripper-BASE transforms, metres, as ACRONYM and GraspGen store them
        (``+z`` approach, ``x`` closing; the convention is documented in
        :mod:`meshgrasp.gripper.parallel_jaw`). The grasp centre is at ``tcp_offsets`` along ``+z``.
    widths : (n,) float64, metres
        Distance between the two contacts along the closing axis.
    contacts : (n, 2, 3) float64, metres
        The two contact points in the object frame.
    normals : (n, 2, 3) float64
        Unit surface normals at the contacts, pointing INTO the object.
    force_closure : (n,) bool
        Verdict of the linearized force-closure test (two soft-finger contacts).
    epsilon : (n,) float64
        Ferrari–Canny epsilon quality (0 when not force closure).
    tcp_offsets : (n,) float64, metres
        The gripper's ``tcp_offset`` for each grasp: base origin to grasp centre along the
        pose's ``+z`` (one value per row, so grasps of different grippers concatenate).

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp import Grasps
    >>> g = Grasps(poses=np.tile(np.eye(4), (3, 1, 1)), widths=np.full(3, 0.04),
    ...            contacts=np.zeros((3, 2, 3)), normals=np.zeros((3, 2, 3)),
    ...            force_closure=np.array([True, False, True]),
    ...            epsilon=np.array([0.2, 0.0, 0.3]), tcp_offsets=np.full(3, 0.1034))
    >>> len(g), len(g[g.force_closure])
    (3, 2)
    >>> g.sorted_best_first().epsilon
    array([0.3, 0.2, 0. ])
    >>> g.tcp_poses[0, :3, 3]  # the grasp centre, tcp_offset along the approach axis
    array([0.    , 0.    , 0.1034])
    >>> g[:2]  # doctest: +ELLIPSIS
    Grasps(2 grasps, 1 force closure; poses (2, 4, 4), widths (2,), ..., tcp_offsets (2,))
    """

    poses: np.ndarray
    widths: np.ndarray
    contacts: np.ndarray
    normals: np.ndarray
    force_closure: np.ndarray
    epsilon: np.ndarray
    tcp_offsets: np.ndarray

    _row_shapes: ClassVar[dict[str, tuple[int | None, ...]]] = {
        "poses": (4, 4), "widths": (), "contacts": (2, 3), "normals": (2, 3),
        "force_closure": (), "epsilon": (), "tcp_offsets": ()}

    @property
    def tcp_poses(self) -> np.ndarray:
        """(n, 4, 4) float64: object-from-TCP frames, ``poses @ translate(0, 0, tcp_offset)``
        (origin midway between the contacts; see :func:`meshgrasp.frames.tcp_poses`)."""
        return frames.tcp_poses(self.poses, self.tcp_offsets)

    @classmethod
    def empty(cls) -> Grasps:
        """A container with no grasps (right shapes and dtypes)."""
        return cls(poses=np.zeros((0, 4, 4)), widths=np.zeros(0), contacts=np.zeros((0, 2, 3)),
                   normals=np.zeros((0, 2, 3)), force_closure=np.zeros(0, dtype=bool),
                   epsilon=np.zeros(0), tcp_offsets=np.zeros(0))


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class ContactSets(_Columns):
    """Scored n-finger contact sets on one object.

    Attributes
    ----------
    contacts : (n, k, 3) float64, metres
        The k contact points of each set, object frame.
    normals : (n, k, 3) float64
        Unit inward surface normals at the contacts.
    force_closure : (n,) bool
        Verdict of the force-closure test under the set's contact model.
    epsilon : (n,) float64
        Ferrari–Canny epsilon quality (0 when not force closure).

    Examples
    --------
    >>> import numpy as np
    >>> from meshgrasp import ContactSets
    >>> sets = ContactSets.empty(3)
    >>> len(sets), sets.contacts.shape
    (0, (0, 3, 3))
    >>> ContactSets.concatenate([sets, sets]) == sets
    True
    """

    contacts: np.ndarray
    normals: np.ndarray
    force_closure: np.ndarray
    epsilon: np.ndarray

    _row_shapes: ClassVar[dict[str, tuple[int | None, ...]]] = {
        "contacts": (None, 3), "normals": (None, 3), "force_closure": (), "epsilon": ()}

    @classmethod
    def empty(cls, contacts: int) -> ContactSets:
        """A container with no sets of ``contacts`` contacts."""
        return cls(contacts=np.zeros((0, contacts, 3)), normals=np.zeros((0, contacts, 3)),
                   force_closure=np.zeros(0, dtype=bool), epsilon=np.zeros(0))
