"""Robust grasp quality: force closure and epsilon under pose and friction uncertainty.

:func:`robust_quality` asks how a parallel-jaw grasp fares when it does not land where it
was planned. For each grasp it draws ``samples`` perturbations of

* the gripper pose: a translation and a rotation of the grasp centre (TCP) frame, in that
  frame (rotation about the grasp centre);
* the object pose: a rotation about its centre of mass and a translation;
* the friction coefficient: ``mu + N(0, sigma)``, clipped at 0;

then closes the jaws again from the perturbed pose (:func:`meshgrasp.gripper.jaws.close_jaws`,
the sampler's ray engine), so a perturbed grasp can collide on the way in, lose a contact
or land on another face, and scores the contacts it finds as the sampler does (two soft
fingers, :func:`meshgrasp.sampling.antipodal.default_torsion`). Moving the object by ``T`` is the
same as moving the gripper by ``T^-1`` relative to it, so the mesh never moves: each
sample is the pose ``T_obj^-1 @ tcp @ T_grip @ translate(0, 0, -tcp_offset)``.

A sample counts as failed when the jaws close on nothing; its epsilon is 0. A sample whose
*open* gripper collides with the object is handled by ``collisions`` (:data:`COLLISIONS`):

* ``"fail"`` (the default): a failure, epsilon 0. A real hand that hits the object on the
  way in does not make the planned grasp.
* ``"score"``: the jaws are closed from that pose anyway (the closing rays without the
  collision check, :func:`meshgrasp.gripper.jaws.close_jaws` with ``check_collision=False``) and
  the contacts they find are scored. This is what Dex-Net's robust metrics compute: they
  close two point fingers along the grasp axis from each perturbed grasp and check no
  gripper body (its optional ``check_approach`` tests the two fingertips' approach lines,
  not the hand; the nominal grasp's collision is a separate filter). Compare with
  Dex-Net's numbers under this option.
* ``"skip"``: the sample is left out, and the statistics are over the others
  (:attr:`RobustQuality.scored` counts them; NaN where every sample collides): the
  quality *given* that the hand gets there.

The results are the probability of force closure (Dex-Net's "probability of force
closure", PFC) with its binomial standard error, the mean epsilon (Dex-Net's robust
Ferrari–Canny) with its standard error, and a low quantile of epsilon (10 % by default),
with the share of samples whose open gripper collided in every mode.

Noise model (:data:`DEXNET_NOISE`): Dex-Net 2.0 as published (Mahler et al., "Dex-Net 2.0:
Deep Learning to Plan Robust Grasps with Synthetic Point Clouds and Analytic Grasp
Metrics", RSS 2017), zero-mean Gaussians with standard deviations gripper translation
5 mm, gripper rotation 0.001 rad, object translation 10 mm, object rotation 0.01 rad,
friction 0.1. Two differences from Dex-Net's code, where we implement the stated model:
its code passes the friction sigma as a variance (a standard deviation of about 0.32) and
never applies its width noise. Rotations are rotation vectors with independent Gaussian
components of the given standard deviation (``exp`` of a random axis-angle).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from meshgrasp._checks import check_bool, check_instance, check_int, check_positive, check_rng
from meshgrasp.typed import ArrayLike, Seed

if TYPE_CHECKING:  # pragma: no cover
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import GraspObject

__all__ = ["PoseNoise", "DEXNET_NOISE", "COLLISIONS", "RobustQuality", "robust_quality",
           "perturbed_poses"]

#: What ``robust_quality(collisions=...)`` does with a sample whose open gripper collides
#: (see the module docstring): a failure, scored anyway (Dex-Net), or left out.
COLLISIONS = ("fail", "score", "skip")


@dataclasses.dataclass(frozen=True)
class PoseNoise:
    """Standard deviations of the perturbations (zero-mean Gaussians).

    Attributes
    ----------
    gripper_translation : float, metres
        Per axis, of the grasp centre, in the gripper's frame.
    gripper_rotation : float, radians
        Per component of the rotation vector about the grasp centre.
    object_translation : float, metres
        Per axis, of the object.
    object_rotation : float, radians
        Per component of the rotation vector about the object's centre of mass.
    friction : float
        Of the friction coefficient (clipped at 0 after the draw).
    """

    gripper_translation: float = 0.005
    gripper_rotation: float = 0.001
    object_translation: float = 0.01
    object_rotation: float = 0.01
    friction: float = 0.1

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            check_positive(f"noise.{field.name}", getattr(self, field.name), allow_zero=True)

    def scaled(self, factor: float) -> PoseNoise:
        """Every standard deviation times ``factor`` (>= 0)."""
        f = check_positive("factor", factor, allow_zero=True)
        return PoseNoise(**{k: v * f for k, v in dataclasses.asdict(self).items()})


#: Dex-Net 2.0's noise as published (see the module docstring).
DEXNET_NOISE = PoseNoise()


@dataclasses.dataclass(frozen=True, eq=False)
class RobustQuality:
    """Robust quality of a batch of grasps.

    Attributes
    ----------
    force_closure : (n,) float64
        Fraction of the scored samples that are force closure (probability of force
        closure); NaN where none is scored (``collisions="skip"``, every sample collides).
    force_closure_stderr : (n,) float64
        Its binomial standard error, ``sqrt(p (1 - p) / scored)``.
    epsilon_mean : (n,) float64
        Mean epsilon over the scored samples (0 for failed samples); NaN when
        ``epsilon=False``.
    epsilon_stderr : (n,) float64
        Standard error of that mean (sample standard deviation over ``sqrt(scored)``).
    epsilon_quantile : (n,) float64
        The ``quantile`` (default 10 %) of epsilon over the scored samples.
    contact_lost : (n,) float64
        Fraction of the scored samples that failed for want of contact: the jaws closed on
        nothing or (``collisions="fail"``) the open gripper collided.
    collided : (n,) float64
        Fraction of all samples whose open gripper collided with the object, whatever
        ``collisions`` did with them.
    scored : (n,) int64
        Samples in the statistics: ``samples``, less the colliding ones with
        ``collisions="skip"``.
    samples : int
    collisions : str
        The ``collisions`` mode used.
    """

    force_closure: np.ndarray
    force_closure_stderr: np.ndarray
    epsilon_mean: np.ndarray
    epsilon_stderr: np.ndarray
    epsilon_quantile: np.ndarray
    contact_lost: np.ndarray
    collided: np.ndarray
    scored: np.ndarray
    samples: int
    collisions: str = "fail"

    def __len__(self) -> int:
        return len(self.force_closure)


def _rotations(rotvec: np.ndarray) -> np.ndarray:
    """Rotation matrices ``exp([v]_x)`` of rotation vectors ``(..., 3)`` (Rodrigues)."""
    theta = np.linalg.norm(rotvec, axis=-1)[..., None, None]
    k = np.zeros(rotvec.shape[:-1] + (3, 3))
    x, y, z = rotvec[..., 0], rotvec[..., 1], rotvec[..., 2]
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -z, y, -x
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = z, -y, x
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(theta > 1e-12, np.sin(theta) / theta, 1.0 - theta**2 / 6.0)
        b = np.where(theta > 1e-12, (1.0 - np.cos(theta)) / theta**2, 0.5 - theta**2 / 24.0)
    return np.eye(3) + a * k + b * (k @ k)


def _rigid(rot: np.ndarray, trans: np.ndarray) -> np.ndarray:
    out = np.zeros(rot.shape[:-2] + (4, 4))
    out[..., :3, :3] = rot
    out[..., :3, 3] = trans
    out[..., 3, 3] = 1.0
    return out


def _inverse(T: np.ndarray) -> np.ndarray:
    rt = np.swapaxes(T[..., :3, :3], -1, -2)
    return _rigid(rt, -np.einsum("...ij,...j->...i", rt, T[..., :3, 3]))


def perturbed_poses(poses: ArrayLike, *, tcp_offset: float, center_of_mass: ArrayLike,
                    friction: float, samples: int, noise: PoseNoise = DEXNET_NOISE,
                    rng: Seed = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Draw the perturbed gripper poses and friction coefficients of every sample.

    Parameters
    ----------
    poses : (n, 4, 4) or (4, 4) float64
        Object-from-gripper-base transforms, metres.
    tcp_offset : float, metres
        Base origin to grasp centre along ``+z``.
    center_of_mass : (3,) float64, metres
        The object rotates about it.
    friction : float
        Nominal coefficient.
    samples : int
    noise : PoseNoise
    rng : numpy.random.Generator or int or None

    Returns
    -------
    poses : (n, samples, 4, 4) float64
        Perturbed object-from-gripper-base transforms (the object left in place).
    friction : (n, samples) float64
        Perturbed coefficients, >= 0.
    object_motion : (n, samples, 4, 4) float64
        The object motion ``T_obj`` drawn (for references that move the mesh instead).

    Raises
    ------
    ValueError
        Naming the parameter: poses that are not rigid transforms, ``samples < 1``,
        negative ``friction`` or ``tcp_offset``, a ``center_of_mass`` not of shape (3,).
    """
    from meshgrasp._checks import as_float_array
    from meshgrasp.gripper.jaws import as_poses

    poses = as_poses(poses)
    samples = check_int("samples", samples, minimum=1)
    friction = check_positive("friction", friction, allow_zero=True)
    tcp_offset = check_positive("tcp_offset", tcp_offset, allow_zero=True, unit="metres")
    center_of_mass = as_float_array("center_of_mass", center_of_mass, ndim=(1,), last=(3,))
    return _draw(poses, tcp_offset, center_of_mass, friction, samples, noise, rng)


def _draw(poses: np.ndarray, tcp_offset: float, center_of_mass: np.ndarray, friction: float,
          samples: int, noise: PoseNoise, rng: Seed) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`perturbed_poses` on validated input (``rng`` is checked here)."""
    gen = check_rng("rng", rng)
    n = len(poses)
    shape = (n, samples, 3)
    g_t = gen.normal(0.0, 1.0, shape) * noise.gripper_translation
    g_r = gen.normal(0.0, 1.0, shape) * noise.gripper_rotation
    o_t = gen.normal(0.0, 1.0, shape) * noise.object_translation
    o_r = gen.normal(0.0, 1.0, shape) * noise.object_rotation
    mu = np.maximum(0.0, friction + gen.normal(0.0, 1.0, (n, samples)) * noise.friction)
    offset = np.eye(4)
    offset[2, 3] = tcp_offset
    tcp = poses[:, None] @ offset  # (n, 1, 4, 4)
    grip = _rigid(_rotations(g_r), g_t)
    com = np.asarray(center_of_mass, dtype=np.float64)
    rot_o = _rotations(o_r)
    # rotation about the centre of mass, then the translation
    obj = _rigid(rot_o, com - np.einsum("...ij,j->...i", rot_o, com) + o_t)
    moved = _inverse(obj) @ tcp @ grip @ _inverse(offset)
    return moved, mu, obj


def _pair_scores(points: np.ndarray, normals: np.ndarray, friction: np.ndarray, *,
                 torsion: float, num_edges: int, center: np.ndarray, length: float,
                 epsilon: bool) -> tuple[np.ndarray, np.ndarray]:
    """Closure and epsilon of two soft contacts per row, as the sampler scores them.

    Epsilon: the exact two-contact path (:func:`meshgrasp.statics.pair_epsilon.
    pair_closure_and_epsilon`, no hull; it hands frictionless or torsion-free grasps to
    the general hull path itself). Closure alone: the batched closure test.
    """
    from meshgrasp.statics.closure import is_force_closure
    from meshgrasp.statics.pair_epsilon import pair_closure_and_epsilon
    from meshgrasp.statics.wrench import wrench_matrix

    if len(points) == 0:
        return np.zeros(0, dtype=bool), np.zeros(0)
    if epsilon:
        return pair_closure_and_epsilon(points, normals, friction=friction, torsion=torsion,
                                        num_edges=num_edges, center=center,
                                        characteristic_length=length)
    W = wrench_matrix(points, normals, friction=friction, num_edges=num_edges,
                      torsion=torsion, center=center, characteristic_length=length)
    return np.asarray(is_force_closure(W), dtype=bool), np.zeros(len(points))


def robust_quality(obj: GraspObject, gripper: ParallelJawGripper, grasps: Any, *,
                   samples: int = 25, noise: PoseNoise = DEXNET_NOISE, friction: float = 0.5,
                   torsion: float | None = None, num_edges: int = 8, epsilon: bool = True,
                   quantile: float = 0.1, collisions: str = "fail",
                   rng: Seed = None) -> RobustQuality:
    """Probability of force closure and robust epsilon of parallel-jaw grasps.

    See the module docstring for the perturbations, the re-closing, the collision modes
    and the noise model.

    Parameters
    ----------
    obj : GraspObject
    gripper : ParallelJawGripper
        The gripper the grasps were planned for (its ``tcp_offset`` and pads).
    grasps : Grasps or (n, 4, 4) float64
        Grasps (their ``poses``) or object-from-gripper-base transforms, metres.
    samples : int
        Perturbations per grasp (Dex-Net 2.0 used 25).
    noise : PoseNoise
        Standard deviations; default :data:`DEXNET_NOISE`.
    friction : float
        Nominal Coulomb coefficient.
    torsion : float, metres, optional
        Soft-finger coefficient; default ``default_torsion(gripper, friction)`` (fixed
        across the friction samples).
    num_edges : int
        Cone edges.
    epsilon : bool
        Score epsilon too (False: force closure only, faster).
    quantile : float
        The low quantile of epsilon reported, in [0, 1].
    collisions : {"fail", "score", "skip"}
        A sample whose open gripper collides with the object: a failure (default), scored
        from the contacts the closing jaws find anyway (Dex-Net's robust metrics, which
        check no gripper body), or left out of the statistics.
    rng : numpy.random.Generator or int or None
        Same seed, same values (the draws do not depend on ``collisions``).

    Returns
    -------
    RobustQuality

    Raises
    ------
    ValueError
        Naming the parameter: ``samples < 1``, negative ``friction`` or ``torsion``,
        ``quantile`` outside [0, 1], ``collisions`` not in :data:`COLLISIONS`, poses that
        are not rigid transforms.
    """
    from meshgrasp.evaluate.scoring import default_torsion
    from meshgrasp.grasps import Grasps
    from meshgrasp.gripper.jaws import as_poses, close_jaws
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.objects import GraspObject

    check_instance("obj", obj, GraspObject, "meshgrasp.load_object")
    check_instance("gripper", gripper, ParallelJawGripper)
    epsilon = check_bool("epsilon", epsilon)
    S = check_int("samples", samples, minimum=1)
    mu = check_positive("friction", friction, allow_zero=True)
    q = check_positive("quantile", quantile, allow_zero=True)
    if q > 1:
        raise ValueError(f"quantile must be in [0, 1], got {quantile!r}")
    if not isinstance(noise, PoseNoise):
        raise ValueError(f"noise must be a PoseNoise, got {type(noise).__name__}")
    if collisions not in COLLISIONS:
        raise ValueError(f"collisions must be one of {', '.join(COLLISIONS)}, "
                         f"got {collisions!r}")
    gamma = default_torsion(gripper, mu) if torsion is None else check_positive(
        "torsion", torsion, allow_zero=True, unit="metres")
    poses = as_poses(grasps.poses if isinstance(grasps, Grasps) else grasps, "grasps")
    n = len(poses)
    moved, mus, _ = _draw(poses, float(gripper.tcp_offset), obj.center_of_mass, mu, S, noise,
                          rng)
    flat = moved.reshape(n * S, 4, 4)
    closed = close_jaws(obj, gripper, flat, pad="point")
    collided = closed.collides
    touch, normals, contact = closed.first_touch, closed.first_normals, closed.contact
    if collisions == "score" and collided.any():
        # close the colliding samples again without the check; the others are unchanged
        again = close_jaws(obj, gripper, flat[collided], pad="point", check_collision=False)
        touch, normals, contact = touch.copy(), normals.copy(), contact.copy()
        touch[collided], normals[collided] = again.first_touch, again.first_normals
        contact[collided] = again.contact
    ok = np.flatnonzero(contact)
    closure = np.zeros(n * S, dtype=bool)
    eps = np.zeros(n * S)
    fmu = np.repeat(mus.reshape(-1)[ok, None], 2, axis=1)
    closure[ok], eps[ok] = _pair_scores(
        touch[ok], normals[ok], fmu, torsion=gamma, num_edges=num_edges,
        center=obj.center_of_mass, length=obj.characteristic_length, epsilon=epsilon)
    keep = (~collided if collisions == "skip" else np.ones(n * S, dtype=bool)).reshape(n, S)
    return _statistics(closure.reshape(n, S), eps.reshape(n, S),
                       (~contact).reshape(n, S), keep, collided.reshape(n, S),
                       epsilon=epsilon, quantile=q, collisions=collisions)


def _statistics(closure: np.ndarray, eps: np.ndarray, lost: np.ndarray, keep: np.ndarray,
                collided: np.ndarray, *, epsilon: bool, quantile: float,
                collisions: str) -> RobustQuality:
    """Per-grasp statistics over the samples where ``keep`` (all (n, S) arrays)."""
    n, S = closure.shape
    k = keep.sum(axis=1)
    some = k > 0
    kk = np.maximum(k, 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = np.where(some, (closure & keep).sum(axis=1) / kk, np.nan)
        p_err = np.sqrt(p * (1 - p) / kk)
        lost_share = np.where(some, (lost & keep).sum(axis=1) / kk, np.nan)
    e_mean = e_err = e_q = np.full(n, np.nan)
    if epsilon and keep.all():  # every sample scored: plain statistics
        e_mean = eps.mean(axis=1)
        e_err = eps.std(axis=1, ddof=1) / np.sqrt(S) if S > 1 else np.zeros(n)
        e_q = np.quantile(eps, quantile, axis=1) if n else np.zeros(0)
    elif epsilon:
        e = np.where(keep, eps, np.nan)
        e_mean, e_err, e_q = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
        if some.any():  # nan-aware statistics only over rows with a sample (no warnings)
            rows = e[some]
            e_mean[some] = np.nanmean(rows, axis=1)
            e_q[some] = np.nanquantile(rows, quantile, axis=1)
            many = k[some] > 1
            sd = np.zeros(len(rows))
            if many.any():
                sd[many] = np.nanstd(rows[many], axis=1, ddof=1)
            e_err[some] = sd / np.sqrt(k[some])
    return RobustQuality(force_closure=p, force_closure_stderr=p_err, epsilon_mean=e_mean,
                         epsilon_stderr=e_err, epsilon_quantile=e_q, contact_lost=lost_share,
                         collided=collided.mean(axis=1) if S else np.zeros(n),
                         scored=k.astype(np.int64), samples=S, collisions=collisions)
