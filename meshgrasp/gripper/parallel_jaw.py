"""Parallel-jaw gripper geometry: finger and palm boxes (or user meshes) in the BASE frame.

Pose convention: :mod:`meshgrasp.frames` (object-from-BASE poses, ``+z`` approach,
``x`` closing, the grasp centre at ``(0, 0, tcp_offset)``); its :func:`tcp_poses` and
:func:`base_poses` are re-exported here.

Box geometry at opening ``w`` (all boxes axis-aligned in the base frame)::

        x = -w/2    x = +w/2
      |  finger |     | finger |   fingertips at z = tcp_offset + contact_depth
      |         | (+) |        |   grasp centre (TCP) at z = tcp_offset
      +---------+-----+--------+   finger base at z = tip - finger_length
      |          palm          |   palm: z in [finger base - palm_depth, finger base]
      |      (base origin)     |
      +------------------------+

The default dimensions are the Franka Emika Panda hand as ACRONYM models it:

- ``tcp_offset = 0.1034``: franka_description puts the TCP (``panda_hand_tcp``) 103.4 mm in
  front of the hand flange. GraspGen's ``franka_panda.yaml`` gives ``depth: 0.10527``
  (1.9 mm deeper); ACRONYM's marker fingers span z = 0.066 to 0.1122 m, which both
  values lie within.
- fingertips at z = 0.1122 m (ACRONYM's ``create_gripper_marker``; franka_description's
  finger joint at 58.4 mm plus a 53.8 mm finger), so ``contact_depth = 0.0088``.
- an 80 mm maximum opening (Franka's datasheet: 2 x 40 mm finger stroke; ACRONYM's marker
  puts the finger lines at x = +-0.041).
- finger and hand boxes sized to the bounding boxes of the pieces of ACRONYM's
  ``franka_gripper_collision_mesh.stl`` (measured, not copied): each finger 26.5 mm along
  x, 21 mm along y, exposed 46.2 mm beyond the hand body (z 0.066 to 0.1122); the hand
  body 204.5 mm x 63.3 mm, z from -0.0259 to 0.066 m (``palm_depth = 0.0919``).
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import json
import pathlib
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp import tolerances
from meshgrasp._checks import check_positive
from meshgrasp.frames import base_poses, tcp_poses
from meshgrasp.gripper.description import (
    PRESET_FILES,
    Link,
    MujocoModel,
    data_dir,
    description_fields,
    parse_links,
    parse_mujoco,
)
from meshgrasp.mesh import collision

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

    from meshgrasp.mesh.collision import GripperBody

__all__ = ["PRESETS", "Link", "MujocoModel", "ParallelJawGripper", "base_poses", "fork_marker",
           "gripper_from_spec", "load_description", "preset", "tcp_poses"]

_BOX_FIELDS = ("max_width", "min_width", "finger_length", "finger_width", "finger_thickness",
               "contact_depth", "palm_length", "palm_width", "palm_depth", "tcp_offset")
#: Fields a gripper description adds (:mod:`meshgrasp.gripper.description`).
_DESCRIPTION_FIELDS = ("palm_gap", "links", "name", "force_limit", "mujoco")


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
    """A two-finger parallel-jaw gripper described by boxes (or meshes) in its base frame.

    See :mod:`meshgrasp.frames` for the pose convention: ``+z`` approaches, ``x`` closes, the
    origin is the gripper's base, the grasp centre between the finger pads lies at
    ``(0, 0, tcp_offset)``, poses are object-from-base. The defaults are the Franka hand
    as ACRONYM models it (module docstring).

    Parameters
    ----------
    max_width : float, metres
        Largest opening (distance between the inner finger faces). Default 0.08.
    min_width : float, metres
        Smallest opening (fingers fully closed). Default 0.0; ``0 <= min_width < max_width``.
    finger_length : float, metres
        Finger extent along the approach axis ``z`` (beyond the palm). Default 0.0462.
    finger_width : float, metres
        Finger extent along ``y`` (the pad width). Default 0.021.
    finger_thickness : float, metres
        Finger extent along the closing axis ``x``. Default 0.0265.
    contact_depth : float, metres
        Distance from the fingertips back to the grasp centre along ``-z``: how deep the
        object reaches between the pads. Default 0.0088; must be <= ``finger_length``.
    palm_length, palm_width, palm_depth : float, metres
        Palm box extents along ``x``, ``y`` and ``z``; the palm sits directly behind the
        finger bases. Defaults 0.2045, 0.0633, 0.0919.
    tcp_offset : float, metres
        Distance along ``+z`` from the base frame's origin to the grasp centre (TCP),
        >= 0 (0: the base frame is the centred frame). Default 0.1034.
    palm_gap : float, metres
        Space along ``z`` between the finger bases and the palm's top, bridged by
        ``links`` (a linkage hand's knuckles). Default 0.
    links : tuple of Link
        The open hand's other boxes (:class:`Link`). Default none.
    name : str, optional
        The hand's name (a preset's: ``"robotiq-2f85"``); recorded in files.
    force_limit : float, optional, N
        Grasp force per finger; physics uses it when no force limit is given. None: the
        physics default (70 N, the Franka hand's).
    mujoco : MujocoModel, optional
        The hand's MuJoCo model; None: physics builds one from the boxes
        (:func:`meshgrasp.gripper.mjcf.hand_mjcf`).

    Notes
    -----
    A gripper built by :meth:`from_mesh` keeps its meshes instead of the finger and palm
    boxes for :meth:`mesh` and :meth:`body`; :meth:`boxes` then returns their bounding boxes.

    Examples
    --------
    >>> from meshgrasp import ParallelJawGripper
    >>> g = ParallelJawGripper()
    >>> g.max_width, g.tcp_offset
    (0.08, 0.1034)
    >>> ParallelJawGripper(max_width=0.05).max_width
    0.05
    """
    max_width: float = 0.08
    min_width: float = 0.0
    finger_length: float = 0.0462
    finger_width: float = 0.021
    finger_thickness: float = 0.0265
    contact_depth: float = 0.0088
    palm_length: float = 0.2045
    palm_width: float = 0.0633
    palm_depth: float = 0.0919
    tcp_offset: float = 0.1034
    palm_gap: float = 0.0
    links: tuple[Link, ...] = ()
    name: str | None = None
    force_limit: float | None = None
    mujoco: MujocoModel | None = None
    _meshes: _MeshGeometry | None = dataclasses.field(default=None, repr=False)

    def __post_init__(self) -> None:
        for name in _BOX_FIELDS:
            value = check_positive(name, getattr(self, name), unit="metres",
                                allow_zero=name in ("min_width", "contact_depth", "tcp_offset"))
            object.__setattr__(self, name, value)
        if not self.max_width > self.min_width:
            raise ValueError(f"max_width must be > min_width, got max_width={self.max_width} "
                             f"and min_width={self.min_width}")
        if self.contact_depth > self.finger_length:
            raise ValueError(f"contact_depth must be <= finger_length, got contact_depth="
                             f"{self.contact_depth} and finger_length={self.finger_length}")
        object.__setattr__(self, "palm_gap", check_positive("palm_gap", self.palm_gap,
                                                            unit="metres", allow_zero=True))
        links = tuple(self.links)
        if not all(isinstance(link, Link) for link in links):
            raise ValueError("links must be Link boxes (meshgrasp.gripper.Link)")
        if links and self._meshes is not None:
            raise ValueError("links are boxes of a box gripper; a mesh gripper's meshes "
                             "hold its whole hand")
        object.__setattr__(self, "links", links)
        if self.force_limit is not None:
            object.__setattr__(self, "force_limit",
                               check_positive("force_limit", self.force_limit, unit="N"))
        if self.mujoco is not None and not isinstance(self.mujoco, MujocoModel):
            raise ValueError(f"mujoco must be a MujocoModel, got {type(self.mujoco).__name__}")

    @property
    def has_meshes(self) -> bool:
        """Whether the geometry is user meshes (:meth:`from_mesh`): :meth:`boxes` are then
        only their bounding boxes, not the gripper's shape."""
        return self._meshes is not None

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
            Box side lengths along the box's own x, y, z: finger at -x, finger at +x,
            palm, then the ``-x`` and ``+x`` copies of each of :attr:`links` (m = 3 +
            2 len(links)).
        transforms : (m, 4, 4) float64
            Base-from-box transforms (box centres; rotation identity but for a link's
            lean ``ry_deg``).
        """
        w = self.check_width(width)
        if self._meshes is not None:
            return self._mesh_boxes(w)
        return self._box_geometry(w)

    def _link_geometry(self, w: float) -> tuple[np.ndarray, np.ndarray]:
        """The links' boxes at opening ``w``: ``(2k, 3)`` extents and ``(2k, 4, 4)``
        transforms, each link's ``-x`` copy, then its ``+x`` one."""
        extents, transforms = [], []
        for link in self.links:
            offset = w / 2 if link.moves else 0.0  # a moving link's x is from its pad
            extents += [link.size, link.size]
            transforms += [link.transform(offset, mirror=True), link.transform(offset)]
        return np.asarray(extents, dtype=np.float64).reshape(-1, 3), \
            np.asarray(transforms, dtype=np.float64).reshape(-1, 4, 4)

    def _box_geometry(self, w: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`boxes` of the default box geometry at a validated opening ``w``."""
        t, fl = self.finger_thickness, self.finger_length
        tip_z = self.tcp_offset + self.contact_depth
        finger_z = tip_z - fl / 2
        base_z = tip_z - fl
        extents = np.array([[t, self.finger_width, fl],
                            [t, self.finger_width, fl],
                            [self.palm_length, self.palm_width, self.palm_depth]])
        palm_z = (base_z - self.palm_depth / 2 if self.palm_gap == 0.0
                  else base_z - self.palm_gap - self.palm_depth / 2)
        transforms = np.stack([_translation(-(w / 2 + t / 2), 0.0, finger_z),
                               _translation(+(w / 2 + t / 2), 0.0, finger_z),
                               _translation(0.0, 0.0, palm_z)])
        if self.links:
            link_extents, link_transforms = self._link_geometry(w)
            extents = np.concatenate([extents, link_extents])
            transforms = np.concatenate([transforms, link_transforms])
        return extents, transforms

    def parts(self, width: float | None = None) -> list[trimesh.Trimesh]:
        """The gripper's pieces (fingers, then palm) as meshes in the base frame."""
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
        """Collision geometry at opening ``width`` (fully open when None), base frame."""
        import trimesh

        mesh = trimesh.util.concatenate(self.parts(width))
        assert isinstance(mesh, trimesh.Trimesh)  # concatenating Trimesh gives a Trimesh
        return mesh

    def body(self, width: float | None = None) -> GripperBody:
        """The fcl-ready rigid body at opening ``width`` (fully open when None)."""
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
                  max_width: float, tcp_offset: float,
                  min_width: float = 0.0) -> ParallelJawGripper:
        """A gripper whose collision geometry is a user's finger mesh (and palm mesh).

        Parameters
        ----------
        finger : trimesh.Trimesh
            The ``+x`` finger at zero opening, in the base frame: its inner (pad) face
            lies in the plane ``x = 0`` with the finger on the ``x >= 0`` side; the grasp
            centre (where the contact is) is ``(0, 0, tcp_offset)``. At opening ``w`` it is
            moved to ``x + w/2``; the other finger is its mirror image in ``x``, moved to
            ``-x - w/2``.
        palm : trimesh.Trimesh, optional
            The rest of the hand in the base frame; it does not move with the opening.
        max_width, min_width : float, metres
            The opening range.
        tcp_offset : float, metres
            Base origin to grasp centre along ``+z`` (>= 0; 0 when the meshes are given in
            the centred frame).

        Notes
        -----
        The box fields (finger_length, ...) are set to the bounding boxes of the meshes for
        display and JSON; :meth:`mesh` and :meth:`body` use the meshes themselves.
        """
        fv, ff = _mesh_arrays("finger", finger)
        if fv[:, 0].min() < -tolerances.GRIPPER_MESH_SLACK:
            raise ValueError("finger must lie on the x >= 0 side of the plane x = 0 (its pad "
                             f"face at x = 0), got min x = {fv[:, 0].min():.6g}")
        lo, hi = fv.min(axis=0), fv.max(axis=0)
        size = np.maximum(hi - lo, tolerances.GRIPPER_MESH_SLACK)
        pv = pf = None
        psize = size
        if palm is not None:
            pva, pfa = _mesh_arrays("palm", palm)
            pv, pf = _as_tuples(pva), _as_tuples(pfa)
            psize = np.maximum(pva.max(axis=0) - pva.min(axis=0),
                               tolerances.GRIPPER_MESH_SLACK)
        tcp = check_positive("tcp_offset", tcp_offset, unit="metres", allow_zero=True)
        return cls(max_width=max_width, min_width=min_width,
                   finger_length=float(size[2]), finger_width=float(size[1]),
                   finger_thickness=float(size[0]),
                   contact_depth=float(min(max(hi[2] - tcp, 0.0), size[2])),
                   palm_length=float(psize[0]), palm_width=float(psize[1]),
                   palm_depth=float(psize[2]), tcp_offset=tcp,
                   _meshes=_MeshGeometry(_as_tuples(fv), _as_tuples(ff), pv, pf))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able description (``type``, the sizes, and the meshes when present)."""
        d: dict[str, Any] = {"type": "parallel_jaw"}
        d.update({name: getattr(self, name) for name in _BOX_FIELDS})
        # The fields a description adds, only where set: the default hand's dict (and
        # every file written before descriptions) stays as it was.
        if self.palm_gap:
            d["palm_gap"] = self.palm_gap
        if self.links:
            d["links"] = [link.to_dict() for link in self.links]
        if self.name is not None:
            d["name"] = self.name
        if self.force_limit is not None:
            d["force_limit"] = self.force_limit
        if self.mujoco is not None:
            d["mujoco"] = self.mujoco.to_dict()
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
        unknown = set(d) - set(_BOX_FIELDS) - set(_DESCRIPTION_FIELDS)
        if unknown:
            raise ValueError(_unknown_keys_message(sorted(unknown),
                                                   _BOX_FIELDS + _DESCRIPTION_FIELDS))
        if "links" in d:
            d["links"] = parse_links("links", d["links"])
        if d.get("mujoco") is not None:
            d["mujoco"] = parse_mujoco("mujoco", d["mujoco"], None)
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
                             min_width=d.get("min_width", cls.min_width),
                             tcp_offset=d.get("tcp_offset", cls.tcp_offset))


def fork_marker(gripper: ParallelJawGripper) -> np.ndarray:
    """The gripper as a fork of four line segments in its base frame, as ACRONYM draws
    grasps (its ``create_gripper_marker``: for the Franka hand a stem from the base
    origin to z = 0.066, a crossbar at z = 0.066 between x = -0.041 and +0.041, and two
    fingers there up to z = 0.1122 m).

    The stem runs from the origin to the top of the palm, the crossbar spans the open
    fingers' centre lines (``x = +-(max_width/2 + 1 mm)``), the fingers run from the
    palm's top to the fingertips. A grasp's two contacts lie between the fingers, at
    ``z = tcp_offset``.

    Returns
    -------
    (4, 2, 3) float64, metres
        Segments (stem, crossbar, -x finger, +x finger), each from its first point to its
        second.

    Examples
    --------
    >>> from meshgrasp.gripper.parallel_jaw import ParallelJawGripper, fork_marker
    >>> fork_marker(ParallelJawGripper()).shape
    (4, 2, 3)
    >>> round(float(fork_marker(ParallelJawGripper())[3, 1, 2]), 4)  # +x fingertip, metres
    0.1122
    """
    extents, transforms = gripper.boxes()
    tip = gripper.tcp_offset + gripper.contact_depth
    # a mesh gripper without a palm: the stem ends where the fingers start
    palm_top = (float(transforms[2, 2, 3] + extents[2, 2] / 2) if len(extents) > 2
                else tip - gripper.finger_length)
    x = gripper.max_width / 2 + 0.001
    return np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, palm_top]],
                     [[-x, 0.0, palm_top], [x, 0.0, palm_top]],
                     [[-x, 0.0, palm_top], [-x, 0.0, tip]],
                     [[x, 0.0, palm_top], [x, 0.0, tip]]])


def _unknown_keys_message(unknown: list[str], known: tuple[str, ...]) -> str:
    """``unknown gripper parameters: ...`` with the near match of each, and what is known."""
    hints = []
    for key in unknown:
        near = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
        hints.append(f"{key!r} (did you mean {near[0]!r}?)" if near else repr(key))
    return (f"unknown gripper parameters: {', '.join(hints)}; known: "
            f"{', '.join(known)}, finger_mesh, palm_mesh")


def _as_tuples(a: np.ndarray) -> tuple[tuple[Any, ...], ...]:
    return tuple(tuple(row) for row in a.tolist())


def _mesh_arrays(name: str, mesh: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (v, 3) float64, faces (f, 3) int64)`` of a user mesh, validated."""
    v = np.asarray(getattr(mesh, "vertices", None), dtype=np.float64)
    f = np.asarray(getattr(mesh, "faces", None), dtype=np.int64)
    if v.ndim != 2 or v.shape[1:] != (3,) or len(f) == 0 or not np.isfinite(v).all():
        raise ValueError(f"{name} must be a non-empty trimesh.Trimesh with finite vertices")
    return v, f


def load_description(source: str | pathlib.Path | dict[str, Any], *,
                     base: str | pathlib.Path | None = None,
                     where: str | None = None) -> ParallelJawGripper:
    """The gripper a description file (or its parsed JSON object) describes
    (:mod:`meshgrasp.gripper.description`, ``docs/grippers.md``).

    Parameters
    ----------
    source, base, where
        As :func:`meshgrasp.gripper.description.description_fields`.

    Raises
    ------
    ValueError
        Naming the description and the key that is missing, unknown or wrong.

    Examples
    --------
    >>> from meshgrasp.gripper.description import data_dir
    >>> from meshgrasp.gripper.parallel_jaw import load_description
    >>> g = load_description(data_dir() / "robotiq_2f85.json")
    >>> g.name, g.max_width, g.tcp_offset, g.force_limit
    ('robotiq-2f85', 0.085, 0.1303, 235.0)
    """
    fields, where = description_fields(source, base=base, where=where)
    try:
        return ParallelJawGripper(**fields)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None


@functools.cache
def preset(name: str) -> ParallelJawGripper:
    """The bundled gripper ``name`` (a key of :data:`PRESET_FILES`), read once (the
    gripper is immutable).

    Examples
    --------
    >>> from meshgrasp.gripper.parallel_jaw import preset
    >>> preset("robotiq-2f140").max_width
    0.1286
    """
    if name not in PRESET_FILES:
        near = difflib.get_close_matches(str(name), list(PRESET_FILES), n=1, cutoff=0.6)
        raise ValueError(f"gripper preset must be one of {', '.join(PRESET_FILES)}, got "
                         f"{name!r}" + (f" (did you mean {near[0]!r}?)" if near else ""))
    return load_description(data_dir() / PRESET_FILES[name])


#: Named presets for the CLI's ``--gripper`` option: name -> description file in
#: ``meshgrasp/data/grippers`` (:mod:`meshgrasp.gripper.description`, ``docs/grippers.md``).
PRESETS: dict[str, str] = dict(PRESET_FILES)


def gripper_from_spec(spec: str | dict[str, Any] | None) -> ParallelJawGripper:
    """A gripper from a preset name, a JSON string, a JSON file path, or a dict.

    The JSON is a gripper description (a ``format`` key: ``docs/grippers.md``) or the
    flat fields of :meth:`ParallelJawGripper.to_dict`. ``None`` gives the default
    :class:`ParallelJawGripper` (the ``"panda"`` preset's hand, without its name).

    Examples
    --------
    >>> from meshgrasp.gripper.parallel_jaw import gripper_from_spec
    >>> gripper_from_spec("robotiq-2f85").max_width
    0.085
    >>> gripper_from_spec('{"max_width": 0.06}').max_width
    0.06
    >>> from meshgrasp.gripper.identity import same_geometry
    >>> same_geometry(gripper_from_spec(None), gripper_from_spec("panda"))
    True
    """
    if spec is None:
        return ParallelJawGripper()
    if isinstance(spec, dict):
        return _from_json_object(spec, None)
    text = str(spec).strip()
    if text in PRESETS:
        return preset(text)
    folder = None
    if not text.startswith("{"):
        path = pathlib.Path(text)
        if not path.is_file():
            if path.suffix.lower() == ".json" or len(path.parts) > 1:
                raise ValueError(f"gripper: no such file: {text} (or give a preset: "
                                 f"{', '.join(PRESETS)})")
            near = difflib.get_close_matches(text, list(PRESETS), n=1, cutoff=0.6)
            raise ValueError(f"gripper must be a preset ({', '.join(PRESETS)}), a JSON object "
                             f"or a JSON file, got {spec!r}"
                             + (f" (did you mean {near[0]!r}?)" if near else ""))
        try:
            text = path.read_text(encoding="utf-8-sig")
        except UnicodeDecodeError:  # an HDF5 or mesh file given by mistake
            raise ValueError(f"gripper: {path} is not a JSON file (it is not UTF-8 text); "
                             f"give a preset ({', '.join(PRESETS)}), a JSON object or a JSON "
                             "file") from None
        where = f"the file {path}"
        folder = path.resolve().parent
    else:
        where = "the JSON object"
    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"gripper: {where} is not valid JSON ({exc})") from None
    if not isinstance(d, dict):
        raise ValueError(f"gripper: {where} must hold a JSON object of gripper dimensions, "
                         f"got {type(d).__name__}")
    return _from_json_object(d, folder, where)


def _from_json_object(d: dict[str, Any], folder: pathlib.Path | None,
                      where: str = "the JSON object") -> ParallelJawGripper:
    """A description (it names its ``format``) or :meth:`ParallelJawGripper.to_dict`'s
    flat fields."""
    if "format" in d:
        return load_description(d, base=folder, where=f"gripper: {where}")
    return ParallelJawGripper.from_dict(d)

