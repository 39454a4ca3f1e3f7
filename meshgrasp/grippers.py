"""Parallel-jaw gripper geometry: finger and palm boxes (or user meshes) in the gripper frame.

Pose convention (every module reads it from here)
-------------------------------------------------
A grasp pose is the 4x4 transform **object-from-gripper**: it maps points given in the
gripper frame into the object frame. In the gripper frame:

- ``+z`` is the **approach** direction: the hand moves along ``+z`` towards the object; the
  fingers point along ``+z`` and the palm sits behind them at negative ``z``.
- ``x`` is the **closing** axis: the two fingers sit at ``x = -w/2`` and ``x = +w/2`` (their
  inner faces, ``w`` the opening) and close towards ``x = 0``.
- ``y = z x x`` completes a right-handed frame (the finger pads' width lies along ``y``).
- The **origin is the grasp centre**: midway between the two inner finger faces, at
  ``contact_depth`` behind the fingertips along ``-z``. A sampled grasp puts its two contacts
  on the gripper's ``x`` axis at ``x = -w/2`` (contact 0) and ``x = +w/2`` (contact 1).

Box geometry at opening ``w`` (all boxes axis-aligned in the gripper frame)::

        x = -w/2    x = +w/2
      |  finger |  .  | finger |   fingertips at z = +contact_depth
      |         | (0) |        |   grasp centre at the origin
      +---------+-----+--------+   finger base at z = contact_depth - finger_length
      |          palm          |   palm: z in [base - palm_depth, base]
      +------------------------+

The default dimensions approximate the Franka Emika Panda hand: an 80 mm maximum opening
(Franka's datasheet: 2 x 40 mm finger stroke), fingers 45 mm long beyond the hand body
(franka_description: the finger joint sits 58.4 mm and the TCP 103.4 mm in front of the hand
flange, 103.4 - 58.4 = 45 mm), about 20 mm wide and 10 mm thick at the pads, and a hand
housing of roughly 200 mm x 60 mm across, 60 mm deep (bounding box of the hand body).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import check_positive

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

    from meshgrasp.collision import GripperBody

_BOX_FIELDS = ("max_width", "min_width", "finger_length", "finger_width", "finger_thickness",
               "contact_depth", "palm_length", "palm_width", "palm_depth")


def _translation(x: float, y: float, z: float) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


@dataclasses.dataclass(frozen=True)
class _MeshGeometry:
    """User meshes of a gripper (see :meth:`ParallelJawGripper.from_mesh`)."""

    finger_vertices: tuple[tuple[float, float, float], ...]
    finger_faces: tuple[tuple[int, int, int], ...]
    palm_vertices: tuple[tuple[float, float, float], ...] | None
    palm_faces: tuple[tuple[int, int, int], ...] | None


@dataclasses.dataclass(frozen=True)
class ParallelJawGripper:
    """A two-finger parallel-jaw gripper described by boxes (or meshes) in its own frame.

    See the module docstring for the pose convention: ``+z`` approaches, ``x`` closes, the
    origin is the grasp centre between the finger pads, poses are object-from-gripper.

    Parameters
    ----------
    max_width : float, metres
        Largest opening (distance between the inner finger faces). Default 0.08.
    min_width : float, metres
        Smallest opening (fingers fully closed). Default 0.0; ``0 <= min_width < max_width``.
    finger_length : float, metres
        Finger extent along the approach axis ``z``. Default 0.045.
    finger_width : float, metres
        Finger extent along ``y`` (the pad width). Default 0.02.
    finger_thickness : float, metres
        Finger extent along the closing axis ``x``. Default 0.01.
    contact_depth : float, metres
        Distance from the fingertips back to the grasp centre along ``-z``: how deep the
        object reaches between the pads. Default 0.02; must be <= ``finger_length``.
    palm_length, palm_width, palm_depth : float, metres
        Palm box extents along ``x``, ``y`` and ``z``; the palm sits directly behind the
        finger bases. Defaults 0.2, 0.06, 0.06.

    Notes
    -----
    A gripper built by :meth:`from_mesh` keeps its meshes instead of the finger and palm
    boxes for :meth:`mesh` and :meth:`body`; :meth:`boxes` then returns their bounding boxes.
    """

    max_width: float = 0.08
    min_width: float = 0.0
    finger_length: float = 0.045
    finger_width: float = 0.02
    finger_thickness: float = 0.01
    contact_depth: float = 0.02
    palm_length: float = 0.2
    palm_width: float = 0.06
    palm_depth: float = 0.06
    _meshes: _MeshGeometry | None = dataclasses.field(default=None, repr=False)

    def __post_init__(self) -> None:
        for name in _BOX_FIELDS:
            value = check_positive(name, getattr(self, name), unit="metres",
                                allow_zero=name in ("min_width", "contact_depth"))
            object.__setattr__(self, name, value)
        if not self.max_width > self.min_width:
            raise ValueError(f"max_width must be > min_width, got max_width={self.max_width} "
                             f"and min_width={self.min_width}")
        if self.contact_depth > self.finger_length:
            raise ValueError(f"contact_depth must be <= finger_length, got contact_depth="
                             f"{self.contact_depth} and finger_length={self.finger_length}")

    # ------------------------------------------------------------------ geometry
    def check_width(self, width: float | None) -> float:
        """Return the opening to use: ``max_width`` for None, else ``width`` validated."""
        if width is None:
            return self.max_width
        w = check_positive("width", width, allow_zero=True, unit="metres")
        if not self.min_width <= w <= self.max_width:
            raise ValueError(f"width must lie in [min_width, max_width] = [{self.min_width}, "
                             f"{self.max_width}], got {width!r}")
        return w

    def boxes(self, width: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The collision boxes at opening ``width`` (fully open when None).

        Returns
        -------
        extents : (m, 3) float64, metres
            Box side lengths along the box's own x, y, z (m = 3: finger at -x, finger at
            +x, palm).
        transforms : (m, 4, 4) float64
            Gripper-from-box transforms (box centres; rotation identity for the default
            boxes).
        """
        w = self.check_width(width)
        if self._meshes is not None:
            return self._mesh_boxes(w)
        return self._box_geometry(w)

    def _box_geometry(self, w: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`boxes` of the default box geometry at a validated opening ``w``."""
        t, fl = self.finger_thickness, self.finger_length
        finger_z = self.contact_depth - fl / 2
        base_z = self.contact_depth - fl
        extents = np.array([[t, self.finger_width, fl],
                            [t, self.finger_width, fl],
                            [self.palm_length, self.palm_width, self.palm_depth]])
        transforms = np.stack([_translation(-(w / 2 + t / 2), 0.0, finger_z),
                               _translation(+(w / 2 + t / 2), 0.0, finger_z),
                               _translation(0.0, 0.0, base_z - self.palm_depth / 2)])
        return extents, transforms

    def parts(self, width: float | None = None) -> list[trimesh.Trimesh]:
        """The gripper's pieces (fingers, then palm) as meshes in the gripper frame."""
        return self._parts(self.check_width(width))

    def _parts(self, w: float) -> list[trimesh.Trimesh]:
        """:meth:`parts` at a validated opening ``w``."""
        import trimesh

        if self._meshes is None:
            extents, transforms = self._box_geometry(w)
            return [trimesh.creation.box(extents=e, transform=tf)
                    for e, tf in zip(extents, transforms, strict=True)]
        g = self._meshes
        right = trimesh.Trimesh(np.asarray(g.finger_vertices, dtype=np.float64),
                                np.asarray(g.finger_faces, dtype=np.int64), process=False)
        left = right.copy()
        # Mirror in x for the other finger (trimesh re-orients the faces of a reflection).
        left.apply_transform(np.diag([-1.0, 1.0, 1.0, 1.0]))
        right.apply_translation([w / 2, 0.0, 0.0])
        left.apply_translation([-w / 2, 0.0, 0.0])
        pieces = [left, right]
        if g.palm_vertices is not None:
            pieces.append(trimesh.Trimesh(np.asarray(g.palm_vertices, dtype=np.float64),
                                          np.asarray(g.palm_faces, dtype=np.int64),
                                          process=False))
        return pieces

    def mesh(self, width: float | None = None) -> trimesh.Trimesh:
        """Collision geometry at opening ``width`` (fully open when None), gripper frame."""
        import trimesh

        mesh = trimesh.util.concatenate(self.parts(width))
        assert isinstance(mesh, trimesh.Trimesh)  # concatenating Trimesh gives a Trimesh
        return mesh

    def body(self, width: float | None = None) -> GripperBody:
        """The fcl-ready rigid body at opening ``width`` (fully open when None)."""
        from meshgrasp import collision

        if self._meshes is None:
            extents, transforms = self.boxes(width)
            return collision.body_from_boxes(extents, transforms)
        return collision.body_from_mesh(self.mesh(width))

    def _mesh_boxes(self, w: float) -> tuple[np.ndarray, np.ndarray]:
        extents, transforms = [], []
        for piece in self._parts(w):
            lo, hi = piece.bounds
            extents.append(hi - lo)
            transforms.append(_translation(*((lo + hi) / 2)))
        return np.asarray(extents), np.stack(transforms)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mesh(cls, finger: trimesh.Trimesh, palm: trimesh.Trimesh | None = None, *,
                  max_width: float, min_width: float = 0.0) -> ParallelJawGripper:
        """A gripper whose collision geometry is a user's finger mesh (and palm mesh).

        Parameters
        ----------
        finger : trimesh.Trimesh
            The ``+x`` finger at zero opening, in the gripper frame: its inner (pad) face
            lies in the plane ``x = 0`` with the finger on the ``x >= 0`` side, and the
            grasp centre (where the contact is) at the origin. At opening ``w`` it is moved
            to ``x + w/2``; the other finger is its mirror image in ``x``, moved to
            ``-x - w/2``.
        palm : trimesh.Trimesh, optional
            The rest of the hand in the gripper frame; it does not move with the opening.
        max_width, min_width : float, metres
            The opening range.

        Notes
        -----
        The box fields (finger_length, ...) are set to the bounding boxes of the meshes for
        display and JSON; :meth:`mesh` and :meth:`body` use the meshes themselves.
        """
        fv, ff = _mesh_arrays("finger", finger)
        if fv[:, 0].min() < -1e-9:
            raise ValueError("finger must lie on the x >= 0 side of the plane x = 0 (its pad "
                             f"face at x = 0), got min x = {fv[:, 0].min():.6g}")
        lo, hi = fv.min(axis=0), fv.max(axis=0)
        size = np.maximum(hi - lo, 1e-9)
        pv = pf = None
        psize = size
        if palm is not None:
            pva, pfa = _mesh_arrays("palm", palm)
            pv, pf = _as_tuples(pva), _as_tuples(pfa)
            psize = np.maximum(pva.max(axis=0) - pva.min(axis=0), 1e-9)
        return cls(max_width=max_width, min_width=min_width,
                   finger_length=float(size[2]), finger_width=float(size[1]),
                   finger_thickness=float(size[0]),
                   contact_depth=float(min(max(hi[2], 0.0), size[2])),
                   palm_length=float(psize[0]), palm_width=float(psize[1]),
                   palm_depth=float(psize[2]),
                   _meshes=_MeshGeometry(_as_tuples(fv), _as_tuples(ff), pv, pf))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able description (``type``, the sizes, and the meshes when present)."""
        d: dict[str, Any] = {"type": "parallel_jaw"}
        d.update({name: getattr(self, name) for name in _BOX_FIELDS})
        if self._meshes is not None:
            g = self._meshes
            d["finger_mesh"] = {"vertices": [list(v) for v in g.finger_vertices],
                                "faces": [list(f) for f in g.finger_faces]}
            if g.palm_vertices is not None:
                d["palm_mesh"] = {"vertices": [list(v) for v in g.palm_vertices],
                                  "faces": [list(f) for f in g.palm_faces or ()]}
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ParallelJawGripper:
        """Inverse of :meth:`to_dict`; unknown keys raise ``ValueError``."""
        if not isinstance(d, dict):
            raise ValueError(f"d must be a dict, got {type(d).__name__}")
        d = dict(d)
        kind = d.pop("type", "parallel_jaw")
        if kind != "parallel_jaw":
            raise ValueError(f"type must be 'parallel_jaw', got {kind!r}")
        finger = d.pop("finger_mesh", None)
        palm = d.pop("palm_mesh", None)
        unknown = set(d) - set(_BOX_FIELDS)
        if unknown:
            raise ValueError(f"unknown gripper parameters: {sorted(unknown)}")
        if finger is None:
            if palm is not None:
                raise ValueError("palm_mesh given without finger_mesh")
            return cls(**d)
        import trimesh

        def _mesh(m: dict[str, Any]) -> trimesh.Trimesh:
            return trimesh.Trimesh(np.asarray(m["vertices"], dtype=np.float64),
                                   np.asarray(m["faces"], dtype=np.int64), process=False)

        return cls.from_mesh(_mesh(finger), None if palm is None else _mesh(palm),
                             max_width=d.get("max_width", cls.max_width),
                             min_width=d.get("min_width", cls.min_width))


def _as_tuples(a: np.ndarray) -> tuple[tuple[Any, ...], ...]:
    return tuple(tuple(row) for row in a.tolist())


def _mesh_arrays(name: str, mesh: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (v, 3) float64, faces (f, 3) int64)`` of a user mesh, validated."""
    v = np.asarray(getattr(mesh, "vertices", None), dtype=np.float64)
    f = np.asarray(getattr(mesh, "faces", None), dtype=np.int64)
    if v.ndim != 2 or v.shape[1:] != (3,) or len(f) == 0 or not np.isfinite(v).all():
        raise ValueError(f"{name} must be a non-empty trimesh.Trimesh with finite vertices")
    return v, f


#: Named presets for the CLI's ``--gripper`` option.
PRESETS: dict[str, dict[str, Any]] = {
    "panda": {},  # the defaults (Franka Emika Panda hand, see the module docstring)
    "robotiq-2f85": {  # Robotiq 2F-85 datasheet: 85 mm stroke; pads ~22 mm wide
        "max_width": 0.085, "finger_length": 0.04, "finger_width": 0.022,
        "finger_thickness": 0.012, "contact_depth": 0.015, "palm_length": 0.15,
        "palm_width": 0.07, "palm_depth": 0.08},
}


def gripper_from_spec(spec: str | dict[str, Any] | None) -> ParallelJawGripper:
    """A gripper from a preset name, a JSON string, a JSON file path, or a dict.

    ``None`` gives the default (``"panda"``).
    """
    import json
    import pathlib

    if spec is None:
        return ParallelJawGripper()
    if isinstance(spec, dict):
        return ParallelJawGripper.from_dict(spec)
    text = str(spec).strip()
    if text in PRESETS:
        return ParallelJawGripper(**PRESETS[text])
    if not text.startswith("{"):
        path = pathlib.Path(text)
        if not path.is_file():
            raise ValueError(f"gripper must be a preset ({', '.join(PRESETS)}), a JSON object "
                             f"or a JSON file, got {spec!r}")
        text = path.read_text()
    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"gripper is not valid JSON: {exc}") from exc
    return ParallelJawGripper.from_dict(d)
