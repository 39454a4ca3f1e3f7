"""Tabletop scenes: objects in stable poses on a support, none interpenetrating.

World frame (the scene's): metres, ``+z`` up, the support's top face is the plane
``z = support.top``. The default support is Contact-GraspNet's table (its
``scene_renderer.py`` and ``tools/create_table_top_scenes.py``): a box of 1.0 x 1.2 x
0.6 m centred on the origin, so its top is at ``z = 0.3`` and its scenes' object poses
are in the same frame as ours. A plane support (:meth:`Support.plane`) has its top at
``z = 0`` and a placement area of the given size; its collision geometry is a slab
:data:`PLANE_SLAB` wide and 1 m thick under that plane.

:func:`arrange_scene` draws the objects (without replacement while the set has enough,
with replacement after), then places each in turn: a stable pose drawn with its
probability (:mod:`meshgrasp.scene.placement`), a yaw uniform in ``[0, 2 pi)`` and a
position uniform over the part of the top where the object's whole footprint (the disc
its hull sweeps under any yaw) stays on the support, so its centre of mass projects inside
the support polygon by at least the footprint's radius. A draw whose object touches one
placed before it (python-fcl, :class:`meshgrasp.mesh.collision.ObjectCollision`, which
also finds one object inside another) is drawn again, up to ``max_tries`` times; an
object that never fits is left out (the scene then has fewer objects, and
:attr:`Scene.skipped` counts them). Everything comes from the one ``rng``: the same seed
gives the same scene.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import as_float_array, check_int, check_rng
from meshgrasp.mesh.collision import GripperBody, ObjectCollision, body_from_mesh
from meshgrasp.scene.placement import Placements, stable_placements
from meshgrasp.scene.settling import MAX_SETTLE_SHIFT, MAX_SETTLE_TURN
from meshgrasp.scene.settling import settle as settle_placed

if TYPE_CHECKING:  # pragma: no cover
    import trimesh

    from meshgrasp.mesh.objects import GraspObject

__all__ = ["Support", "SceneObject", "Scene", "arrange_scene", "draw_objects", "place_objects",
           "PLANE_SLAB", "TABLE_EXTENTS"]

logger = logging.getLogger(__name__)

#: Contact-GraspNet's table, metres (x, y, z), centred on the origin.
TABLE_EXTENTS = (1.0, 1.2, 0.6)
#: Side of the slab that stands for a plane support in collision checks, metres.
PLANE_SLAB = 100.0


@dataclasses.dataclass(frozen=True)
class Support:
    """What the objects rest on: a table box or a plane.

    Attributes
    ----------
    kind : {"box", "plane"}
    extents : (3,) tuple of float, metres
        A box's full size (centred on the origin, so its top is at ``extents[2] / 2``); for
        a plane, the placement area's size along ``x`` and ``y`` and 0.
    """

    kind: str = "box"
    extents: tuple[float, float, float] = TABLE_EXTENTS

    def __post_init__(self) -> None:
        if self.kind not in ("box", "plane"):
            raise ValueError(f"support kind must be 'box' or 'plane', got {self.kind!r}")
        ext = as_float_array("extents", self.extents, ndim=(1,), last=(3,))
        need = 3 if self.kind == "box" else 2
        if np.any(ext[:need] <= 0):
            raise ValueError(f"extents of a {self.kind} support must be > 0, got "
                             f"{tuple(ext.tolist())}")
        object.__setattr__(self, "extents", tuple(float(e) for e in ext))

    @classmethod
    def box(cls, extents: Sequence[float] = TABLE_EXTENTS) -> Support:
        """A table box of ``extents`` (metres), centred on the origin."""
        return cls("box", tuple(extents))  # type: ignore[arg-type]

    @classmethod
    def plane(cls, size: Sequence[float] = TABLE_EXTENTS[:2]) -> Support:
        """The plane ``z = 0``; objects are placed within ``size`` (x, y, metres)."""
        size = tuple(size)
        if len(size) != 2:
            raise ValueError(f"size must be (x, y), got {size!r}")
        return cls("plane", (float(size[0]), float(size[1]), 0.0))

    @property
    def top(self) -> float:
        """Height of the top face, metres."""
        return self.extents[2] / 2 if self.kind == "box" else 0.0

    def mesh(self) -> trimesh.Trimesh:
        """The support's collision geometry in the world frame (a plane: its slab)."""
        import trimesh

        if self.kind == "box":
            return trimesh.creation.box(extents=self.extents)
        slab = trimesh.creation.box(extents=(PLANE_SLAB, PLANE_SLAB, 1.0))
        slab.apply_translation((0.0, 0.0, -0.5))
        return slab

    def collision(self) -> ObjectCollision:
        """The support's fcl geometry: a box is convex, so it is its own one convex part
        and fcl's solid-against-solid test is exact (``solid="parts"``: no ray parity)."""
        mesh = self.mesh()
        return ObjectCollision(mesh, (mesh,), solid="parts")

    def to_dict(self) -> dict[str, Any]:
        """``{"kind", "extents", "top"}``, JSON-able."""
        return {"kind": self.kind, "extents": list(self.extents), "top": self.top}


@dataclasses.dataclass(frozen=True, eq=False)
class SceneObject:
    """An object of a set, ready to be placed: its placements and collision geometry.

    Build one per object and reuse it for every scene (the fcl geometry is built once).

    Attributes
    ----------
    key : str
        Its name in the set.
    obj : GraspObject
    placements : Placements
    """

    key: str
    obj: GraspObject
    placements: Placements

    @classmethod
    def prepare(cls, key: str, obj: GraspObject, *, settle: bool = False,
                **placement_options: Any) -> SceneObject:
        """The object with its :func:`stable_placements` (options passed on).

        With ``settle=True`` (the ``physics`` extra), only the placements that the MuJoCo
        drop-and-settle check holds at rest are kept (:mod:`meshgrasp.scene.settling`: less
        than 2 mm and 2 degrees over one second).
        """
        placements = stable_placements(obj, **placement_options)
        if settle and len(placements):
            moved = [settle_placed([obj], tf[None]) for tf in placements.transforms]
            keep = np.array([shift[0] < MAX_SETTLE_SHIFT and turn[0] < MAX_SETTLE_TURN
                             for shift, turn in moved])
            if not keep.all():
                logger.info("%s: %d of %d placements did not stay at rest in MuJoCo", key,
                            int((~keep).sum()), len(keep))
            placements = Placements(placements.transforms[keep],
                                    placements.probabilities[keep],
                                    placements.tipping_angles[keep])
        return cls(key, obj, placements)

    @functools.cached_property
    def body(self) -> GripperBody:
        """The object as an fcl body (placed against the others)."""
        return body_from_mesh(self.obj.mesh)

    @functools.cached_property
    def collision(self) -> ObjectCollision:
        """The object's fcl geometry (what the others are placed against)."""
        return self.obj.collision

    @functools.cached_property
    def radius(self) -> float:
        """Largest horizontal distance of a hull vertex from the centre of mass's vertical
        axis over its placements, metres: the footprint under any yaw."""
        hull = self.obj.mesh.convex_hull.vertices
        r = 0.0
        for tf in self.placements.transforms:
            v = hull @ tf[:3, :3].T + tf[:3, 3]
            r = max(r, float(np.hypot(v[:, 0], v[:, 1]).max()))
        return r


@dataclasses.dataclass(frozen=True, eq=False)
class Scene:
    """Objects placed on a support.

    Attributes
    ----------
    support : Support
    keys : tuple of str
        The placed objects' keys, in placement order (a key may repeat).
    objects : tuple of int
        Index of each placed object in the list given to :func:`arrange_scene`.
    transforms : (n, 4, 4) float64
        World-from-object transforms.
    skipped : int
        Objects drawn that found no free spot.
    """

    support: Support
    keys: tuple[str, ...]
    objects: tuple[int, ...]
    transforms: np.ndarray
    skipped: int = 0

    def __len__(self) -> int:
        return len(self.keys)


def _yaw(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    r = np.eye(4)
    r[:2, :2] = [[c, -s], [s, c]]
    return r


def _aabb(obj: GraspObject, tf: np.ndarray) -> np.ndarray:
    v = obj.mesh.convex_hull.vertices @ tf[:3, :3].T + tf[:3, 3]
    return np.stack([v.min(axis=0), v.max(axis=0)])


def draw_objects(size: int, count: int, rng: np.random.Generator) -> list[int]:
    """``count`` indices into a set of ``size`` objects: without replacement while the set
    has enough, with replacement when ``count > size``."""
    if size < 1:
        raise ValueError("objects: the set is empty")
    replace = count > size
    return [int(i) for i in rng.choice(size, size=count, replace=replace)]


def place_objects(items: Sequence[SceneObject], *, support: Support | None = None,
                  rng: np.random.Generator | int | None = None,
                  max_tries: int = 50) -> Scene:
    """Place each of ``items`` in turn on ``support`` (module docstring).

    Parameters
    ----------
    items : sequence of SceneObject
        The objects to place, in order (one may appear several times); one without a
        stable placement, or that fits nowhere, is left out and counted in
        :attr:`Scene.skipped`.
    support : Support, optional
        Default :meth:`Support.box` (Contact-GraspNet's table).
    rng : numpy.random.Generator, int or None
    max_tries : int
        Draws per object before it is left out (>= 1).

    Returns
    -------
    Scene
        ``Scene.objects`` indexes ``items``.
    """
    tries = check_int("max_tries", max_tries, minimum=1)
    support = Support() if support is None else support
    if not isinstance(support, Support):
        raise ValueError(f"support must be a Support, got {type(support).__name__}")
    rng = check_rng("rng", rng)
    half = np.asarray(support.extents[:2]) / 2
    placed: list[tuple[int, np.ndarray, np.ndarray]] = []  # (item index, tf, aabb)
    skipped = 0
    for index, item in enumerate(items):
        tf = None
        room = half - item.radius
        if len(item.placements) and np.all(room >= 0):
            for _ in range(tries):
                pose = item.placements.sample(rng)
                yaw = float(rng.uniform(0.0, 2.0 * np.pi))
                xy = rng.uniform(-room, room)
                shift = np.eye(4)
                shift[:3, 3] = (xy[0], xy[1], support.top)
                candidate = shift @ _yaw(yaw) @ pose
                box = _aabb(item.obj, candidate)
                if not any(_touches(item, candidate, box, items[j], tf_j, box_j)
                           for j, tf_j, box_j in placed):
                    tf = candidate
                    placed.append((index, tf, box))
                    break
        if tf is None:
            skipped += 1
            logger.debug("object %s was left out of the scene (%s)", item.key,
                         "no stable placement" if not len(item.placements)
                         else f"no free spot in {tries} tries")
    return Scene(support=support, keys=tuple(items[i].key for i, _, _ in placed),
                 objects=tuple(i for i, _, _ in placed),
                 transforms=np.array([tf for _, tf, _ in placed]).reshape(-1, 4, 4),
                 skipped=skipped)


def arrange_scene(objects: Sequence[SceneObject], count: int, *, support: Support | None = None,
                  rng: np.random.Generator | int | None = None,
                  max_tries: int = 50) -> Scene:
    """Draw ``count`` objects from ``objects`` and place them on ``support`` (module
    docstring): :func:`draw_objects` over the objects that have a stable placement, then
    :func:`place_objects`.

    Parameters
    ----------
    objects : sequence of SceneObject
        The set; objects without a placement are never drawn.
    count : int
        Objects to place (>= 1).
    support : Support, optional
        Default :meth:`Support.box` (Contact-GraspNet's table).
    rng : numpy.random.Generator, int or None
        The scene's randomness.
    max_tries : int
        Draws per object before it is left out (>= 1).

    Returns
    -------
    Scene
        ``Scene.objects`` indexes ``objects``.

    Examples
    --------
    >>> import trimesh
    >>> from meshgrasp import load_object
    >>> from meshgrasp.scene.layout import SceneObject, arrange_scene
    >>> obj = load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))
    >>> box = SceneObject.prepare("box", obj)
    >>> scene = arrange_scene([box], 3, rng=0)
    >>> len(scene), scene.keys, bool(scene.transforms[:, 2, 3].min() > 0.3)
    (3, ('box', 'box', 'box'), True)
    """
    n = check_int("count", count, minimum=1)
    rng = check_rng("rng", rng)
    usable = [i for i, o in enumerate(objects) if len(o.placements)]
    if not usable:
        raise ValueError("objects: none has a stable placement (see "
                         "meshgrasp.scene.placement)")
    drawn = [usable[i] for i in draw_objects(len(usable), n, rng)]
    scene = place_objects([objects[i] for i in drawn], support=support, rng=rng,
                          max_tries=max_tries)
    return dataclasses.replace(scene, objects=tuple(drawn[i] for i in scene.objects))


def _touches(item: SceneObject, tf: np.ndarray, box: np.ndarray, other: SceneObject,
             tf_other: np.ndarray, box_other: np.ndarray) -> bool:
    """Whether ``item`` at ``tf`` touches ``other`` at ``tf_other`` (world AABBs first)."""
    if np.any(box[0] > box_other[1]) or np.any(box_other[0] > box[1]):
        return False
    relative = np.linalg.inv(tf_other) @ tf
    return bool(other.collision.in_collision(item.body, relative)[0])
