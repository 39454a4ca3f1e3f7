"""pair_epsilon's small helpers give numpy's floats: _cross is np.cross, _norm is
np.linalg.norm over the last axis, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from meshgrasp.statics import pair_epsilon


@pytest.mark.parametrize(("a_shape", "b_shape"), [
    ((7, 3), (7, 3)), ((4, 5, 3), (4, 5, 3)), ((4, 1, 3), (1, 6, 3)), ((3,), (9, 3))])
def test_cross_is_numpys_cross_bit_for_bit(a_shape, b_shape):
    rng = np.random.default_rng(len(a_shape) + len(b_shape))
    # mixed magnitudes: rounding differences would show
    a = rng.normal(size=a_shape) * 10.0 ** rng.integers(-8, 8, size=a_shape)
    b = rng.normal(size=b_shape) * 10.0 ** rng.integers(-8, 8, size=b_shape)
    ours, numpys = pair_epsilon._cross(a, b), np.cross(a, b)
    assert ours.shape == numpys.shape
    assert ours.tobytes() == numpys.tobytes()


def test_cross_of_strided_views_is_numpys_cross():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(6, 8, 6))
    a, b = x[:, ::2, 3:], x[:, 1::2, :3]
    assert pair_epsilon._cross(a, b).tobytes() == np.cross(a, b).tobytes()


@pytest.mark.parametrize("shape", [(5, 3), (2, 3, 7), (4, 6)])
def test_norm_is_numpys_norm_bit_for_bit(shape):
    rng = np.random.default_rng(sum(shape))
    x = rng.normal(size=shape) * 10.0 ** rng.integers(-8, 8, size=shape)
    assert (pair_epsilon._norm(x).tobytes()
            == np.linalg.norm(x, axis=-1).tobytes())
    assert (pair_epsilon._norm(x, keepdims=True).tobytes()
            == np.linalg.norm(x, axis=-1, keepdims=True).tobytes())
