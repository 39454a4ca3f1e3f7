"""The largest sizes the library accepts, and why.

Each bound keeps one call within what a workstation can do (memory in one sampling round,
time of one convex hull); a larger value is refused up front with a ``ValueError`` that
names the parameter (the option, on the command line) and the bound, instead of running
out of memory or running for days. Every public entry point that takes the size checks it
(:func:`meshgrasp.sample_antipodal_grasps`, :func:`meshgrasp.sample_contact_sets`,
:func:`meshgrasp.sample_contacts`, :func:`meshgrasp.sampling.negatives.sample_negative_grasps`,
:func:`meshgrasp.statics.wrench.wrench_matrix` and everything built on it,
:class:`meshgrasp.dataset.GenerateOptions`, :func:`meshgrasp.dataset.executors.run_tasks`), and so
does every command.

For more grasps than :data:`MAX_GRASPS` of one object, sample several times with other
seeds and concatenate (:meth:`meshgrasp.Grasps.concatenate`).

No numpy here: imported by the executors, which spawned workers import before they limit
their threads.
"""

from __future__ import annotations

__all__ = ["MAX_GRASPS", "MAX_POINTS", "MAX_NUM_EDGES", "MAX_APPROACH_ANGLES",
           "MAX_RAYS_PER_SAMPLE", "MAX_BATCH_SIZE", "MAX_ROUND_POSES", "MAX_ROUND_RAYS",
           "MAX_SAMPLES", "MAX_CONTACTS", "MAX_POOL_FACTOR", "MAX_WORKERS", "MAX_EXTENT_RATIO",
           "MAX_SCENE_BODIES", "check_at_most"]

#: Grasps (or contact sets) one sampler call returns: ``count``, ``grasps_per_object``.
#: Each is scored with its own convex hull; 100,000 take minutes to an hour.
MAX_GRASPS = 100_000

#: Surface points one call draws (:func:`meshgrasp.sample_contacts`; ``count * contacts *
#: pool_factor`` of :func:`meshgrasp.sample_contact_sets`): 10 million points hold about
#: 0.5 GB.
MAX_POINTS = 10_000_000

#: Edges of one linearized friction cone. The closure hull of a grasp has ``contacts *
#: num_edges`` (soft fingers: twice as many) points in six dimensions and its facets grow
#: steeply: the example grasp of ``meshgrasp evaluate`` takes 0.02 CPU s at 8 edges, 4 s at
#: 64, 70 s at 128 and minutes at 256 on a 2-core machine; 100,000 edges would need 298 GiB.
MAX_NUM_EDGES = 256

#: Gripper orientations about each contact axis (one degree apart at the bound).
MAX_APPROACH_ANGLES = 360

#: Rays cast inside the friction cone of each surface point.
MAX_RAYS_PER_SAMPLE = 256

#: Surface points per sampling round (``batch_size``).
MAX_BATCH_SIZE = 65_536

#: Gripper poses one sampling round holds, ``batch_size * approach_angles`` (each pose
#: costs about 0.4 kB with its collision query): the default rounds of 4,096 points at 360
#: angles, about 1.4 GB in all on the mug (measured).
MAX_ROUND_POSES = 4096 * 360

#: Rays one sampling round casts, ``batch_size * rays_per_sample``.
MAX_ROUND_RAYS = 4096 * 256

#: Surface points one antipodal call draws in all (``max_samples``).
MAX_SAMPLES = 100_000_000

#: Contacts per contact set.
MAX_CONTACTS = 64

#: Candidate points per contact of a contact set (``pool_factor``).
MAX_POOL_FACTOR = 64

#: Worker processes of one run (a process pool or a local Dask cluster).
MAX_WORKERS = 256

#: A mesh more than this many times the gripper's opening across (8 m for the default
#: gripper) and of more than :data:`MAX_SCENE_BODIES` separate bodies is a scene, not an
#: object: :func:`meshgrasp.load_object` refuses it before uniting its bodies, which
#: would take very long (PyBullet's samurai_monastry.obj, 24,617 bodies over 125 m: past
#: 400 s).
MAX_EXTENT_RATIO = 100

#: See :data:`MAX_EXTENT_RATIO`.
MAX_SCENE_BODIES = 256

#: Scenes of one scene run (``meshgrasp scene --count``).
MAX_SCENES = 1_000_000

#: Camera views per scene (``--views``): four 640 x 480 views are about 5 MB of images.
MAX_VIEWS = 64

#: Objects per scene (``--objects-per-scene``).
MAX_OBJECTS_PER_SCENE = 50


def check_at_most(name: str, value: int, bound: int, *, what: str = "") -> int:
    """Return ``value``, raising ``ValueError`` when it is larger than ``bound``.

    Parameters
    ----------
    name : str
        The parameter (or product of parameters) named in the message.
    value : int
        The (already type-checked) value.
    bound : int
        The largest value accepted.
    what : str, optional
        Why the bound, appended to the message.
    """
    if value > bound:
        raise ValueError(f"{name} must be <= {bound:,}, got {value:,}"
                         f"{' (' + what + ')' if what else ''}")
    return value
