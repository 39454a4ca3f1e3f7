"""Epsilon from hulls of growing column subsets (``method="subsets"``): the certificate
(the lowest facet of a subset's hull supports every column) gives the full hull's epsilon."""

import logging

import numpy as np
import pytest

from meshgrasp.statics import quality
from meshgrasp.statics.quality import closure_and_epsilon, epsilon_quality
from meshgrasp.statics.wrench import wrench_matrix


def two_patch_grasps(n: int, seed: int, *, curved: bool) -> np.ndarray:
    """(n, 6, 64): two opposite pads, four contact points each (a 1-2 cm rectangle), eight
    cone edges at mu = 0.5; ``curved`` tilts each point's normal by up to 10 degrees."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        half = rng.uniform(0.005, 0.01, 2)
        corners = np.array([[0.0, sy * half[0], sz * half[1]]
                            for sy in (-1, 1) for sz in (-1, 1)])
        offset = rng.uniform(-0.01, 0.01, 3)
        points = np.concatenate([corners + [-0.03, 0, 0], corners + [0.03, 0, 0]]) + offset
        normals = np.repeat([[1.0, 0, 0], [-1.0, 0, 0]], 4, axis=0)
        if curved:
            normals = normals + rng.uniform(-0.18, 0.18, (8, 3)) * [0, 1, 1]
            normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        out.append(wrench_matrix(points, normals, friction=0.5, num_edges=8,
                                 center=np.zeros(3), characteristic_length=0.05))
    return np.stack(out)


@pytest.mark.parametrize("curved", [False, True])
def test_subsets_give_the_full_hulls_epsilon_on_two_patch_grasps(curved):
    # (a flat pair's full hull is the slow one: about 0.1 s of degenerate qhull each)
    W = two_patch_grasps(2 if curved else 1, seed=int(curved), curved=curved)
    closure, every = closure_and_epsilon(W, method="hull")
    closure_s, subsets = closure_and_epsilon(W, method="subsets")
    assert closure.all() and np.array_equal(closure_s, closure)
    np.testing.assert_allclose(subsets, every, rtol=1e-9)


@pytest.mark.parametrize("curved", [False, True])
def test_subsets_certify_with_hulls_of_fewer_columns(monkeypatch, curved):
    sizes = []
    build = quality.qhull

    def recorded(points, **kwargs):
        sizes.append(len(points))
        return build(points, **kwargs)

    monkeypatch.setattr(quality, "qhull", recorded)
    W = two_patch_grasps(1, seed=2, curved=curved)[0]
    value = epsilon_quality(W, method="subsets")
    assert sizes and max(sizes) < 48  # the certificate held before every column joined
    assert value == pytest.approx(epsilon_quality(W), rel=1e-9)


def test_a_refused_subset_hull_takes_the_full_hull(monkeypatch, caplog):
    W = two_patch_grasps(1, seed=3, curved=False)[0]
    expected = epsilon_quality(W)
    monkeypatch.setattr(quality, "qhull", lambda points, **kwargs: None)
    with caplog.at_level(logging.DEBUG, logger="meshgrasp.statics.quality"):
        assert epsilon_quality(W, method="subsets") == pytest.approx(expected, rel=1e-12)
    assert "did not certify" in caplog.text


@pytest.mark.parametrize("factor", [2.0 ** -40, 3.7, 2.0 ** 60])
def test_subset_epsilon_scales_with_W(factor):
    W = two_patch_grasps(1, seed=4, curved=True)[0]
    base = epsilon_quality(W, method="subsets")
    assert epsilon_quality(factor * W, method="subsets") == pytest.approx(factor * base,
                                                                          rel=1e-12)


def test_subsets_agree_with_the_hull_on_random_sets_in_four_dimensions():
    rng = np.random.default_rng(5)
    for _ in range(20):
        W = rng.normal(size=(4, 40)) + rng.uniform(-0.3, 0.3, (4, 1))
        assert epsilon_quality(W, method="subsets") == pytest.approx(epsilon_quality(W),
                                                                     rel=1e-9, abs=1e-15)


def test_subsets_give_zero_without_closure_and_small_sets_take_the_hull():
    W = two_patch_grasps(1, seed=6, curved=False)[0]
    shifted = W + 5.0 * np.abs(W).max() * np.eye(6)[:, :1]  # the origin far outside
    assert epsilon_quality(shifted, method="subsets") == 0.0
    cross = np.hstack([np.eye(6), -np.eye(6)])  # 12 columns: the full hull at once
    assert epsilon_quality(cross, method="subsets") == pytest.approx(1 / np.sqrt(6),
                                                                     rel=1e-12)


def test_method_must_be_hull_or_subsets():
    with pytest.raises(ValueError, match="method must be one of 'hull', 'subsets'"):
        epsilon_quality(np.hstack([np.eye(2), -np.eye(2)]), method="facets")
    with pytest.raises(ValueError, match="method"):
        closure_and_epsilon(np.hstack([np.eye(2), -np.eye(2)])[None], method=None)
