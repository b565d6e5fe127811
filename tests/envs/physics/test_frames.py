"""Quaternion and rotation helpers against direct constructions."""

from __future__ import annotations

import numpy as np
import pytest

from envs.physics import frames as F


def _mat(r):
    return np.array(r, dtype=float).reshape(3, 3, -1).transpose(2, 0, 1)


@pytest.fixture
def angles():
    rng = np.random.default_rng(7)
    return rng.uniform(-1.2, 1.2, 50), rng.uniform(-1.4, 1.4, 50), rng.uniform(-3, 3, 50)


def test_euler_round_trip_and_orthonormal(angles):
    phi, theta, psi = angles
    q = F.quat_from_euler(phi, theta, psi)
    r = _mat(F.quat_to_matrix(q))
    assert np.allclose(r @ r.transpose(0, 2, 1), np.eye(3), atol=1e-14)
    assert np.allclose(np.linalg.det(r), 1.0, atol=1e-14)
    back = F.euler_from_quat(q)
    assert np.allclose(back[0], phi, atol=1e-12)
    assert np.allclose(back[1], theta, atol=1e-12)
    assert np.allclose(back[2], psi, atol=1e-12)


def test_zyx_sequence_and_nose_up_convention(angles):
    phi, theta, psi = angles
    r = _mat(F.quat_to_matrix(F.quat_from_euler(phi, theta, psi)))
    expect = np.einsum("nij,njk,nkl->nil",
                       _mat(F.axis_rotation("z", psi)), _mat(F.axis_rotation("y", theta)),
                       _mat(F.axis_rotation("x", phi)))
    assert np.allclose(r, expect, atol=1e-14)
    # positive pitch lifts the nose: the body x axis points up (negative z_f)
    x_axis = F.rotate(F.quat_to_matrix(F.quat_from_euler(0.0, 0.1, 0.0)), (1.0, 0.0, 0.0))
    assert x_axis[2] == pytest.approx(-np.sin(0.1))


def test_product_composes_rotations(angles):
    phi, theta, psi = angles
    p = F.quat_from_euler(phi, theta, psi)
    q = F.quat_from_euler(psi[::-1] * 0.3, phi * 0.5, theta[::-1])
    rp, rq = _mat(F.quat_to_matrix(p)), _mat(F.quat_to_matrix(q))
    rpq = _mat(F.quat_to_matrix(F.quat_multiply(p, q)))
    assert np.allclose(rpq, rp @ rq, atol=1e-14)
    assert np.allclose(_mat(F.matmul(F.quat_to_matrix(p), F.quat_to_matrix(q))), rp @ rq)
    assert np.allclose(_mat(F.matmul_t(F.quat_to_matrix(p), F.quat_to_matrix(q))),
                       rp.transpose(0, 2, 1) @ rq)


def test_quaternion_rate_matches_a_finite_difference(angles):
    phi, theta, psi = angles
    q = F.quat_from_euler(phi, theta, psi)
    w = (np.full(50, 0.7), np.full(50, -0.4), np.full(50, 1.1))
    h = 1e-7
    # rotate by omega*h in the body frame: q(t+h) = q * exp(omega h / 2)
    ang = np.sqrt(0.7**2 + 0.4**2 + 1.1**2) * h
    axis = np.array([0.7, -0.4, 1.1]) / np.sqrt(0.7**2 + 0.4**2 + 1.1**2)
    dq = (np.cos(ang / 2), *(axis * np.sin(ang / 2)))
    q2 = F.quat_multiply(q, dq)
    fd = [(a - b) / h for a, b in zip(q2, q, strict=True)]
    assert np.allclose(fd, F.quat_rate(q, w), atol=1e-7)


def test_rotate_transpose_inverts_and_cross_is_right_handed():
    r = F.quat_to_matrix(F.quat_from_euler(0.3, -0.2, 1.0))
    v = (1.0, -2.0, 0.5)
    back = F.rotate_t(r, F.rotate(r, v))
    assert np.allclose(back, v, atol=1e-15)
    assert F.cross((1, 0, 0), (0, 1, 0)) == (0, 0, 1)
    with pytest.raises(ValueError, match="axis = 'w'"):
        F.axis_rotation("w", 0.1)


def test_a_body_point_and_the_contact_height_follow_the_attitude():
    """P = x + R c: level, P sits at the CoM plus c (z down); pitched nose up by theta, a
    point ahead of the CoM rises by sin(theta) times its distance."""
    from envs.physics import PhysicsModel, load_params
    from envs.physics import quantities as qty
    from envs.physics.state import NX, UAV, UAV_QUAT, UAV_X, UAV_Z

    model = PhysicsModel(load_params("gabriel").batch(2))
    theta = np.array([0.0, 0.3])
    y = np.zeros((NX, 2))
    y[UAV_X], y[UAV_Z] = 5.0, -2.0  # 2 m above the rails
    y[UAV_QUAT] = np.array([F.quat_from_euler(0.0, th, 0.0) for th in theta]).T
    c = model.contact_rel
    p = np.array(qty.point_f(y[UAV], c))
    np.testing.assert_allclose(p[:, 0], [5.0 + c[0], c[1], -2.0 + c[2]], atol=1e-15)
    ahead = np.array(qty.point_f(y[UAV], (1.0, 0.0, 0.0)))
    np.testing.assert_allclose(ahead[2], -2.0 - np.sin(theta), atol=1e-15)
    np.testing.assert_allclose(ahead[0], 5.0 + np.cos(theta), atol=1e-15)
    np.testing.assert_array_equal(qty.contact_height_m(y, model), -p[2])
