"""Negatives: ACRONYM-style collision-free poses that fail, closed with the jaws module."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from meshgrasp.cli import main
from meshgrasp.dataset import load
from meshgrasp.evaluate.poses import evaluate_poses
from meshgrasp.evaluate.scoring import score_contacts
from meshgrasp.gripper.jaws import PAD_COMPLIANCE, PATCH_TOLERANCE, pad_grid
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.sampling.antipodal import default_torsion, sample_antipodal_grasps
from meshgrasp.sampling.negatives import normal_approach_poses, sample_negative_grasps
from meshgrasp.tolerances import SURFACE_TOL

GRIPPER = ParallelJawGripper()
ASSETS = ["box", "cylinder", "mug", "torus", "l_bracket", "t_shape"]


@pytest.fixture(scope="module")
def mixed(mug):
    return sample_antipodal_grasps(mug, GRIPPER, 20, negatives=0.3, rng=11,
                                   return_stats=True)


def test_negatives_are_at_least_the_fraction_asked_for(mixed):
    grasps, stats = mixed
    assert len(grasps) == 20 and stats.negatives == 6 and stats.returned == 20
    assert np.count_nonzero(~grasps.force_closure) >= 6
    # the antipodal grasps come first, the negatives last, labelled like its failures
    assert not grasps.force_closure[-6:].any() and (grasps.epsilon[-6:] == 0).all()


def test_negatives_are_collision_free_and_fail_under_every_contact_model(mug, mixed):
    grasps, _ = mixed
    neg = grasps[np.arange(14, 20)]
    assert not mug.collision.in_collision(GRIPPER.body(), neg.poses).any()
    gamma = default_torsion(GRIPPER, 0.5)
    # the settled patches (the default, what holds in physics) and the strict ones
    for tolerance in (PATCH_TOLERANCE, PAD_COMPLIANCE):
        again = evaluate_poses(mug, GRIPPER, neg.poses, friction=0.5, torsion=gamma,
                               patch_tolerance=tolerance)
        assert again.scored.all() and not again.force_closure.any()
        np.testing.assert_allclose(again.widths, neg.widths)
    closure, eps = score_contacts(mug, neg.contacts, neg.normals, friction=0.5, num_edges=8,
                          torsion=gamma)
    assert not closure.any() and (eps == 0).all()
    # their contacts are on the surface, pads' first touches between the fingers
    _, dist, _ = trimesh.proximity.closest_point(mug.mesh, neg.contacts.reshape(-1, 3))
    assert dist.max() < SURFACE_TOL * mug.characteristic_length
    assert (neg.widths <= GRIPPER.max_width).all() and (neg.widths > 0).all()


def test_candidates_that_close_only_once_the_pads_settle_are_not_negatives(mug):
    # among the raw candidates some fail at first touch but are closure settled: those
    # hold in physics, and none of them may come back as a negative
    rng = np.random.default_rng(7)
    poses = normal_approach_poses(mug, GRIPPER, 100, rng)  # 7 fail at first touch, 1 settled
    settled = evaluate_poses(mug, GRIPPER, poses, epsilon=False)
    strict = evaluate_poses(mug, GRIPPER, poses, epsilon=False, patch_tolerance=PAD_COMPLIANCE)
    assert (settled.force_closure & strict.scored & ~strict.force_closure).any()
    # 10 negatives: 2 of them close once settled if the sampler judges at first touch
    neg = sample_negative_grasps(mug, GRIPPER, 10, friction=0.5,
                                 torsion=default_torsion(GRIPPER, 0.5), num_edges=8,
                                 rng=np.random.default_rng(7))
    assert len(neg) == 10
    assert not evaluate_poses(mug, GRIPPER, neg.poses, epsilon=False).force_closure.any()


def test_candidate_poses_approach_along_the_normal_at_any_roll(mug):
    poses = normal_approach_poses(mug, GRIPPER, 200, np.random.default_rng(0))
    rot = poses[:, :3, :3]
    np.testing.assert_allclose(np.einsum("nji,njk->nik", rot, rot),
                               np.broadcast_to(np.eye(3), rot.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0)
    # the surface point lies on the approach line, between the finger base and the tips
    grid = pad_grid(GRIPPER)
    length = grid.tip - grid.uv[:, 1].min()
    base = poses[:, :3, 3] + (grid.tip - length) * poses[:, :3, 2]
    hits, rays, _ = mug.mesh.ray.intersects_location(base, poses[:, :3, 2],
                                                     multiple_hits=False)
    assert len(np.unique(rays)) == len(poses)
    dist = np.linalg.norm(hits - base[rays], axis=1)
    assert dist.max() <= length + 1e-9
    rolls = np.arctan2(rot[:, 1, 0], rot[:, 0, 0])
    assert np.ptp(rolls) > np.pi  # spread over the circle


def test_negatives_are_reproducible_and_default_zero_changes_nothing(mug):
    a = sample_antipodal_grasps(mug, GRIPPER, 4, negatives=0.5, rng=4)
    b = sample_antipodal_grasps(mug, GRIPPER, 4, negatives=0.5, rng=4)
    assert a == b
    plain = sample_antipodal_grasps(mug, GRIPPER, 4, rng=4)
    assert plain == sample_antipodal_grasps(mug, GRIPPER, 4, negatives=0.0, rng=4)
    # the antipodal part of a mixed draw is the plain draw's first grasps
    assert a[np.arange(2)] == plain[np.arange(2)]


def test_all_negatives(mug):
    grasps = sample_antipodal_grasps(mug, GRIPPER, 4, negatives=1.0, rng=0)
    assert len(grasps) == 4 and not grasps.force_closure.any()


def test_a_sphere_still_gets_negatives_from_shallow_poses():
    sphere = load_object(trimesh.creation.icosphere(subdivisions=3, radius=0.03))
    neg = sample_negative_grasps(sphere, GRIPPER, 5, friction=0.5,
                                 torsion=default_torsion(GRIPPER, 0.5), num_edges=8,
                                 rng=np.random.default_rng(2))
    assert len(neg) == 5


def test_negatives_warn_when_the_budget_runs_out(mug, caplog):
    neg = sample_negative_grasps(mug, GRIPPER, 50, friction=0.5, torsion=0.001,
                                 num_edges=8, rng=np.random.default_rng(0), max_candidates=10)
    assert len(neg) < 50
    assert "negative grasps after 10 candidate poses" in caplog.text


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan")])
def test_bad_negatives_fraction_is_named(mug, value):
    with pytest.raises(ValueError, match="negatives must be"):
        sample_antipodal_grasps(mug, GRIPPER, 5, negatives=value, rng=0)


@pytest.mark.slow
@pytest.mark.parametrize("name", ASSETS)
def test_sample_negatives_flag_gives_a_quarter_of_negatives(name, capsys):
    assert main(["sample", f"assets/{name}.obj", "--count", "40", "--negatives", "0.3",
                 "--json"]) == 0
    counts = json.loads(capsys.readouterr().out)["counts"]
    assert counts["returned"] >= 20
    negatives = counts["returned"] - counts["force_closure_returned"]
    assert negatives / counts["returned"] >= 0.25


@pytest.mark.slow
def test_generate_negatives_flag_gives_a_quarter_of_negatives(tmp_path, capsys):
    out = tmp_path / "data"
    assert main(["generate", "assets/", "--out", str(out), "--grasps-per-object", "24",
                 "--negatives", "0.3", "--workers", "1", "--executor", "serial",
                 "--no-progress"]) == 0
    data = load(out)
    checked = 0
    for key in np.unique(data["object"]):
        rows = data["object"] == key
        if rows.sum() >= 20:
            assert (~data["force_closure"][rows]).mean() >= 0.25, key
            checked += 1
    assert checked >= 5
    params = json.loads((out / "manifest.json").read_text())["params"]
    assert params["sampler_options"]["negatives"] == 0.3
