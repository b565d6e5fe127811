"""Frames, rotations and quaternions: the conventions, written down once.

Frames (all right-handed, z pointing **down**, the aerospace convention of the papers):

``f`` inertial
    x along the track axis in the direction of travel, y to the right, z down. The origin
    lies on the rail surface beneath the cart's starting position, so ``-z_f`` is the
    height above the rails. The launcher stands at sea level unless
    ``environment.launcher_altitude_m`` says otherwise.
``m`` track ("magnetic")
    x along the track, z normal to the launcher base, same origin as ``f``. The base may be
    inclined by ``theta_m/f`` about y and tilted by ``phi_m/f`` about x; level by default,
    in which case ``m`` and ``f`` coincide. The rail surface is ``z_m = 0``; a support's gap
    ``h`` is its height above that surface, ``h = -z_m``.
``s`` cart
    origin at the cart's geometric centre, x forward, y from the left to the right support,
    z down.
``b`` UAV
    origin at 25 % of the mean aerodynamic chord, x along the chord forward, y along the
    right wing, z down.
``a`` wind
    x along the air-relative velocity; angle of attack ``alpha``, sideslip ``beta``.

Quaternions are stored scalar first, ``q = (w, x, y, z)``, unit norm, and rotate vectors
from the body frame into ``f``: ``v_f = R(q) v_body``. Composition is the Hamilton product,
``q_f_b = q_f_s * q_s_b``.

Euler angles ``(phi, theta, psi)`` are the aerospace z-y-x sequence (yaw, then pitch, then
roll), *derived outputs only*: ``theta > 0`` is nose up, ``phi > 0`` right wing down.

Array layout: every helper works component-major. A vector is a tuple ``(x, y, z)`` and a
quaternion a tuple ``(w, x, y, z)`` whose components are NumPy arrays of one shape (one
element per copy, usually ``(N,)``) or Python floats; a rotation matrix is the row-major
9-tuple ``(R00, R01, R02, R10, ..., R22)``. Writing the arithmetic out by component is
several times faster than ``einsum``/``np.cross`` on ``(N, 3)`` arrays at the batch sizes
used here.
"""

from __future__ import annotations

from typing import Any, TypeAlias

import numpy as np

Scalar: TypeAlias = Any  # an ndarray (one element per copy) or a Python float
Vec3: TypeAlias = tuple[Scalar, Scalar, Scalar]
Quat: TypeAlias = tuple[Scalar, Scalar, Scalar, Scalar]
Mat3: TypeAlias = tuple[Scalar, Scalar, Scalar, Scalar, Scalar, Scalar, Scalar, Scalar, Scalar]


def quat_to_matrix(q: Quat) -> Mat3:
    """Rotation matrix ``R(q)`` (body to ``f``) of a unit quaternion ``(w, x, y, z)``."""
    w, x, y, z = q
    x2, y2, z2 = x + x, y + y, z + z
    xx, yy, zz = x * x2, y * y2, z * z2
    xy, xz, yz = x * y2, x * z2, y * z2
    wx, wy, wz = w * x2, w * y2, w * z2
    return (
        1.0 - (yy + zz), xy - wz, xz + wy,
        xy + wz, 1.0 - (xx + zz), yz - wx,
        xz - wy, yz + wx, 1.0 - (xx + yy),
    )  # fmt: skip


def _is_zero(a: Scalar) -> bool:
    return isinstance(a, float | int) and a == 0


def lin3(a0: Scalar, b0: Scalar, a1: Scalar, b1: Scalar, a2: Scalar, b2: Scalar) -> Scalar:
    """``a0 b0 + a1 b1 + a2 b2``, skipping terms with a constant zero factor."""
    acc = None
    for a, b in ((a0, b0), (a1, b1), (a2, b2)):
        if _is_zero(a) or _is_zero(b):
            continue
        t = b if (isinstance(a, float | int) and a == 1) else a * b
        acc = t if acc is None else acc + t
    return 0.0 if acc is None else acc


def rotate(r: Mat3, v: Vec3) -> Vec3:
    """``R v``: a body-frame vector expressed in the outer frame."""
    x, y, z = v
    if _is_zero(x) or _is_zero(y) or _is_zero(z):
        return (lin3(r[0], x, r[1], y, r[2], z), lin3(r[3], x, r[4], y, r[5], z),
                lin3(r[6], x, r[7], y, r[8], z))
    return (
        r[0] * x + r[1] * y + r[2] * z,
        r[3] * x + r[4] * y + r[5] * z,
        r[6] * x + r[7] * y + r[8] * z,
    )


def rotate_t(r: Mat3, v: Vec3) -> Vec3:
    """``R^T v``: an outer-frame vector expressed in the body frame."""
    x, y, z = v
    if _is_zero(x) or _is_zero(y) or _is_zero(z):
        return (lin3(r[0], x, r[3], y, r[6], z), lin3(r[1], x, r[4], y, r[7], z),
                lin3(r[2], x, r[5], y, r[8], z))
    return (
        r[0] * x + r[3] * y + r[6] * z,
        r[1] * x + r[4] * y + r[7] * z,
        r[2] * x + r[5] * y + r[8] * z,
    )


def matmul(a: Mat3, b: Mat3) -> Mat3:
    """Matrix product ``A B`` of two row-major 9-tuples."""
    return tuple(
        a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j]
        for i in range(3)
        for j in range(3)
    )  # type: ignore[return-value]


def matmul_t(a: Mat3, b: Mat3) -> Mat3:
    """Matrix product ``A^T B`` of two row-major 9-tuples."""
    return tuple(
        a[i] * b[j] + a[3 + i] * b[3 + j] + a[6 + i] * b[6 + j]
        for i in range(3)
        for j in range(3)
    )  # type: ignore[return-value]


def cross(a: Vec3, b: Vec3) -> Vec3:
    """Cross product ``a x b``."""
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def dot(a: Vec3, b: Vec3) -> Scalar:
    """Scalar product ``a . b``."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def quat_multiply(p: Quat, q: Quat) -> Quat:
    """Hamilton product ``p * q``."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (
        pw * qw - px * qx - py * qy - pz * qz,
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
    )


def quat_rate(q: Quat, omega_body: Vec3) -> Quat:
    """Time derivative ``q_dot = 0.5 q * (0, omega)`` with ``omega`` in the body frame."""
    w, x, y, z = q
    p, r_, s = omega_body
    return (
        -0.5 * (x * p + y * r_ + z * s),
        0.5 * (w * p + y * s - z * r_),
        0.5 * (w * r_ + z * p - x * s),
        0.5 * (w * s + x * r_ - y * p),
    )


def quat_from_euler(phi: Scalar, theta: Scalar, psi: Scalar) -> Quat:
    """Quaternion of the z-y-x Euler angles (roll ``phi``, pitch ``theta``, yaw ``psi``)."""
    cr, sr = np.cos(0.5 * np.asarray(phi)), np.sin(0.5 * np.asarray(phi))
    cp, sp = np.cos(0.5 * np.asarray(theta)), np.sin(0.5 * np.asarray(theta))
    cy, sy = np.cos(0.5 * np.asarray(psi)), np.sin(0.5 * np.asarray(psi))
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def euler_from_matrix(r: Mat3) -> Vec3:
    """Z-y-x Euler angles ``(phi, theta, psi)`` of a rotation matrix (derived output only)."""
    phi = np.arctan2(r[7], r[8])
    theta = -np.arcsin(np.clip(r[6], -1.0, 1.0))
    psi = np.arctan2(r[3], r[0])
    return phi, theta, psi


def euler_from_quat(q: Quat) -> Vec3:
    """Z-y-x Euler angles ``(phi, theta, psi)`` of a unit quaternion (derived output only)."""
    return euler_from_matrix(quat_to_matrix(q))


def axis_rotation(axis: str, angle: Scalar) -> Mat3:
    """Rotation matrix (body to outer) of a rotation by ``angle`` about x, y or z."""
    c, s = np.cos(angle), np.sin(angle)
    zero, one = 0.0 * c, 1.0 + 0.0 * c
    if axis == "x":
        return (one, zero, zero, zero, c, -s, zero, s, c)
    if axis == "y":
        return (c, zero, s, zero, one, zero, -s, zero, c)
    if axis == "z":
        return (c, -s, zero, s, c, zero, zero, zero, one)
    raise ValueError(f"axis = {axis!r} is not allowed: must be 'x', 'y' or 'z'")
