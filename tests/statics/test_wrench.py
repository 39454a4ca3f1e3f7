"""wrench_matrix: shapes, column order, conventions and input validation."""

import numpy as np
import pytest

from meshgrasp.statics.wrench import cone_edges, tangent_basis, wrench_matrix


def test_planar_two_contact_matches_eq_3_36():
    mu, r = 0.4, 1.5
    W = wrench_matrix([[-r, 0.0], [r, 0.0]], [[1.0, 0.0], [-1.0, 0.0]], friction=mu)
    expected = np.array([[1, 1, -1, -1],
                         [mu, -mu, -mu, mu],
                         [-mu * r, mu * r, -mu * r, mu * r]])
    np.testing.assert_allclose(W, expected, atol=1e-15)


def test_frictionless_spatial_column_is_normal_and_moment():
    p = np.array([[0.1, 0.2, 0.3], [0.0, -0.1, 0.2]])
    n = np.array([[0.0, 0.0, -2.0], [1.0, 0.0, 0.0]])
    c = np.array([0.05, 0.0, 0.0])
    W = wrench_matrix(p, n, center=c, characteristic_length=0.5)
    assert W.shape == (6, 2)
    unit = n / np.linalg.norm(n, axis=1, keepdims=True)
    np.testing.assert_allclose(W[:3], unit.T)
    np.testing.assert_allclose(W[3:], np.cross(p - c, unit).T / 0.5)


def test_tangent_basis_is_right_handed_orthonormal_and_deterministic():
    rng = np.random.default_rng(0)
    n = rng.normal(size=(500, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n[:2] = [[0, 0, 1], [0, 0, -1]]
    t1, t2 = tangent_basis(n)
    np.testing.assert_allclose(np.cross(t1, t2), n, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", t1, n), 0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(t1, axis=1), 1, atol=1e-12)
    np.testing.assert_array_equal(tangent_basis(n.copy())[0], t1)


def test_cone_edges_have_unit_normal_component_and_radius_mu():
    n = np.array([[0.0, 0.6, 0.8]])
    d = cone_edges(n, np.array([0.3]), 8)[0]
    np.testing.assert_allclose(d @ n[0], 1.0)
    np.testing.assert_allclose(np.linalg.norm(d - n[0], axis=1), 0.3)


def test_spatial_columns_are_contact_major_edges_then_torsion_sign():
    rng = np.random.default_rng(1)
    p, n = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    m, gamma = 5, 0.02
    W = wrench_matrix(p, n, friction=0.5, num_edges=m, torsion=gamma)
    assert W.shape == (6, 3 * 2 * m)
    unit = n / np.linalg.norm(n, axis=1, keepdims=True)
    edges = cone_edges(unit, np.full(3, 0.5), m)
    for i in range(3):
        block = W[:, i * 2 * m:(i + 1) * 2 * m]
        for j in range(m):
            np.testing.assert_allclose(block[:3, j], edges[i, j])
            np.testing.assert_allclose(block[3:, j], np.cross(p[i], edges[i, j]) + gamma * unit[i])
            np.testing.assert_allclose(block[3:, m + j],
                                       np.cross(p[i], edges[i, j]) - gamma * unit[i])


def test_batched_equals_one_by_one_with_per_grasp_center_and_length():
    rng = np.random.default_rng(2)
    p, n = rng.normal(size=(4, 2, 3)), rng.normal(size=(4, 2, 3))
    mu = rng.uniform(0.1, 1, size=(4, 2))
    c, rho = rng.normal(size=(4, 3)), rng.uniform(0.5, 2, size=4)
    W = wrench_matrix(p, n, friction=mu, torsion=0.01, center=c, characteristic_length=rho)
    assert W.shape == (4, 6, 32)
    for k in range(4):
        one = wrench_matrix(p[k], n[k], friction=mu[k], torsion=0.01, center=c[k],
                            characteristic_length=rho[k])
        np.testing.assert_allclose(W[k], one)
    planar = wrench_matrix(p[..., :2], n[..., :2], friction=mu)
    assert planar.shape == (4, 3, 4)


def test_mixed_frictionless_contact_keeps_column_count():
    W = wrench_matrix(np.eye(3), -np.eye(3), friction=[0.0, 0.5, 0.5], num_edges=4)
    assert W.shape == (6, 12)
    np.testing.assert_allclose(W[:3, :4], np.tile([[-1.0], [0], [0]], 4))


@pytest.mark.parametrize(("kwargs", "name"), [
    (dict(points=[[0, 0, np.nan]], normals=[[0, 0, 1]]), "points"),
    (dict(points=[[0, 0, 0]], normals=[[0, 0, np.inf]]), "normals"),
    (dict(points=[[0, 0, 0]], normals=[[0, 0, 0]]), "normals"),
    (dict(points=[[0, 0, 0]], normals=[[0, 1]]), "normals"),
    (dict(points=[[0, 0, 0, 0]], normals=[[0, 0, 0, 1]]), "points"),
    (dict(points=[0, 0, 0], normals=[0, 0, 1]), "points"),
    (dict(points=[[0, 0, 0]], normals=[[0, 0, 1]], friction=-0.1), "friction"),
    (dict(points=[[0, 0, 0]], normals=[[0, 0, 1]], friction=[0.1, 0.2]), "friction"),
    (dict(points=[[0, 0, 0]], normals=[[0, 0, 1]], friction=np.nan), "friction"),
    (dict(points=[[0, 0, 0]], normals=[[0, 0, 1]], friction=0.5, num_edges=2), "num_edges"),
    (dict(points=[[0, 0, 0]], normals=[[0, 0, 1]], friction=0.5, num_edges=4.0),
     "num_edges"),
    (dict(points=[[0, 0, 0]], normals=[[0, 0, 1]], torsion=-1.0), "torsion"),
    (dict(points=[[0, 0]], normals=[[0, 1]], torsion=0.1), "torsion"),
    (dict(points=[[0, 0, 0]], normals=[[0, 0, 1]], center=[0, 0]), "center"),
    (dict(points=[[0, 0, 0]], normals=[[0, 0, 1]], center=[0, 0, np.nan]), "center"),
    (dict(points=[[0, 0, 0]], normals=[[0, 0, 1]], characteristic_length=0.0),
     "characteristic_length"),
    (dict(points=np.zeros((0, 3)), normals=np.zeros((0, 3))), "points"),
])
def test_bad_input_raises_value_error_naming_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        wrench_matrix(**kwargs)
