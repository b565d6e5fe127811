"""Named physical quantities of a batched state: what tasks, metrics and plots read.

Every function takes the ``(26, N)`` state ``y`` (or a ``(26,)`` single state) and the
:class:`~envs.physics.model.PhysicsModel`, and returns per-copy arrays. Reward and metric
code asks for ``airspeed_mps(y, model)``; it never slices the state itself.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .frames import (
    cross,
    euler_from_matrix,
    matmul_t,
    quat_multiply,
    quat_to_matrix,
    rotate,
    rotate_t,
)
from .model import PhysicsModel

Vec = tuple[Any, Any, Any]


def _rows(y: np.ndarray, sl: slice) -> tuple[Any, ...]:
    return tuple(y[i] for i in range(sl.start, sl.stop))


def cart_matrix(y: np.ndarray) -> tuple[Any, ...]:
    """Rotation matrix ``s`` to ``f`` of the cart."""
    return quat_to_matrix(_rows(y, slice(3, 7)))


def uav_matrix(y: np.ndarray) -> tuple[Any, ...]:
    """Rotation matrix ``b`` to ``f`` of the UAV."""
    return quat_to_matrix(_rows(y, slice(16, 20)))


def _origin(y: np.ndarray, rows: slice, quat: slice, com_offset: Any, r: Any) -> Vec:
    """A body's frame origin from its centre-of-mass rows and its CoM offset."""
    x = _rows(y, rows)
    if not any(c != 0.0 for c in com_offset):
        return x
    off = rotate(quat_to_matrix(_rows(y, quat)) if r is None else r, com_offset)
    return (x[0] - off[0], x[1] - off[1], x[2] - off[2])


def cart_origin_f(y: np.ndarray, model: PhysicsModel, r_s: Any = None) -> Vec:
    """Position of the cart origin ``O_s`` (geometric centre) in ``f``."""
    return _origin(y, slice(0, 3), slice(3, 7), model.r_gs, r_s)


def uav_reference_f(y: np.ndarray, model: PhysicsModel, r_b: Any = None) -> Vec:
    """Position of the UAV's reference point (``b`` origin, 25 % MAC) in ``f``."""
    return _origin(y, slice(13, 16), slice(16, 20), model.r_gb, r_b)


def box_points_m(y: np.ndarray, model: PhysicsModel) -> Vec:
    """Bottom-face centres of the four boxes in the track frame ``m``, each ``(4, N)``."""
    r_s = cart_matrix(y)
    x = _rows(y, slice(0, 3))
    bx, by = model.box_rel
    bz = model.box_z_rel
    pos = tuple(x[i] + r_s[3 * i] * bx + r_s[3 * i + 1] * by + r_s[3 * i + 2] * bz
                for i in range(3))
    return pos if model.level_track else rotate_t(model.R_fm, pos)


def support_gaps_m(y: np.ndarray, model: PhysicsModel) -> np.ndarray:
    """Gaps ``h`` of the four support boxes above the rail surface, shape ``(4, N)``."""
    return box_gaps_and_lateral_m(y, model)[0]


def box_gaps_and_lateral_m(y: np.ndarray, model: PhysicsModel) -> tuple[Any, Any]:
    """Gaps and lateral track positions of the four boxes, each ``(4, N)``.

    Computed exactly as the suspension forces compute them.
    """
    from .dynamics import box_gaps_and_lateral

    x = _rows(y, slice(0, 3))
    if not model.level_track:
        x = rotate_t(model.R_fm, x)
    return box_gaps_and_lateral(model, x, cart_attitude_in_track(y, model))


def cart_attitude_in_track(y: np.ndarray, model: PhysicsModel) -> tuple[Any, ...]:
    """Rotation matrix ``s`` to ``m``: the cart's attitude relative to the track."""
    r_s = cart_matrix(y)
    return r_s if model.level_track else matmul_t(model.R_fm, r_s)


def contact_point_s(y: np.ndarray, model: PhysicsModel) -> Vec:
    """The UAV's contact point P in the cart frame, relative to the cart origin."""
    r_s, r_b = cart_matrix(y), uav_matrix(y)
    o = cart_origin_f(y, model, r_s)
    arm = rotate(r_b, model.contact_rel)
    p = (y[13] + arm[0] - o[0], y[14] + arm[1] - o[1], y[15] + arm[2] - o[2])
    return rotate_t(r_s, p)


def platform_clearance_m(y: np.ndarray, model: PhysicsModel) -> Any:
    """Height of P above the platform plane (positive above): the touchdown event function."""
    r_s, r_b = cart_matrix(y), uav_matrix(y)
    o = cart_origin_f(y, model, r_s)
    arm = rotate(r_b, model.contact_rel)
    p = (y[13] + arm[0] - o[0], y[14] + arm[1] - o[1], y[15] + arm[2] - o[2])
    return model.platform_z - (r_s[2] * p[0] + r_s[5] * p[1] + r_s[8] * p[2])


def contact_point_and_velocity_s(y: np.ndarray, model: PhysicsModel) -> tuple[Vec, Vec]:
    """P in the cart frame (from the cart origin) and its velocity relative to the cart."""
    r_s, r_b = cart_matrix(y), uav_matrix(y)
    o = cart_origin_f(y, model, r_s)
    arm_p = rotate(r_b, model.contact_rel)
    point = rotate_t(r_s, (y[13] + arm_p[0] - o[0], y[14] + arm_p[1] - o[1],
                           y[15] + arm_p[2] - o[2]))
    p_f = (y[13] + arm_p[0], y[14] + arm_p[1], y[15] + arm_p[2])
    arm_a = (p_f[0] - y[0], p_f[1] - y[1], p_f[2] - y[2])  # from the cart's CoM
    w_s_f = rotate(r_s, _rows(y, slice(10, 13)))
    w_b_f = rotate(r_b, _rows(y, slice(23, 26)))
    v_p = cross(w_b_f, arm_p)
    v_a = cross(w_s_f, arm_a)
    dv = tuple(y[20 + i] + v_p[i] - y[7 + i] - v_a[i] for i in range(3))
    return point, rotate_t(r_s, dv)


def uav_air_velocity_b(y: np.ndarray, model: PhysicsModel, wind_f: Any = None) -> Vec:
    """Air-relative velocity of the UAV's reference point in body axes."""
    r_b = uav_matrix(y)
    v = _rows(y, slice(20, 23))
    if model.uav_offset:
        arm = rotate(r_b, tuple(-c for c in model.r_gb))
        v = tuple(a + b for a, b in zip(v, cross(rotate(r_b, _rows(y, slice(23, 26))), arm),
                                        strict=True))
    if wind_f is not None:
        v = (v[0] - wind_f[0], v[1] - wind_f[1], v[2] - wind_f[2])
    return rotate_t(r_b, v)


def airspeed_mps(y: np.ndarray, model: PhysicsModel, wind_f: Any = None) -> Any:
    """UAV airspeed."""
    u, v, w = uav_air_velocity_b(y, model, wind_f)
    return np.sqrt(u * u + v * v + w * w)


def angle_of_attack_rad(y: np.ndarray, model: PhysicsModel, wind_f: Any = None) -> Any:
    """True angle of attack ``atan2(w, u)`` of the UAV (not clipped)."""
    u, _, w = uav_air_velocity_b(y, model, wind_f)
    return np.arctan2(w, u)


def uav_euler_rad(y: np.ndarray) -> Vec:
    """UAV Euler angles ``(phi, theta, psi)`` (derived output)."""
    return euler_from_matrix(uav_matrix(y))


def cart_euler_rad(y: np.ndarray) -> Vec:
    """Cart Euler angles ``(phi, theta, psi)`` (derived output)."""
    return euler_from_matrix(cart_matrix(y))


def uav_speed_mps(y: np.ndarray) -> Any:
    """Ground speed of the UAV's centre of mass."""
    return np.sqrt(y[20] ** 2 + y[21] ** 2 + y[22] ** 2)


def uav_height_m(y: np.ndarray, model: PhysicsModel) -> Any:
    """Altitude of the UAV's reference point above the rails."""
    return -uav_reference_f(y, model)[2]


def mechanical_energy_J(y: np.ndarray, model: PhysicsModel, modes: Any) -> Any:
    """Kinetic plus potential energy of every conservative force of the model.

    Potentials: gravity ``-m g z``; Meissner ``F0/4 lambda exp(-h/lambda)`` and contact
    ``k_c/2 h^2`` (h < 0) per box; flux-trapping springs ``k_y/2 (y - y_c)^2`` and
    ``k_z/2 (h - h_c)^2`` per box and ``k/2 (X - X_c)^2`` in pitch and roll; the motor's
    vertical spring ``k_Ns/2 (h_forcer - h0)^2``; the capture spring ``k_r/2 |P - A|^2``.
    Damping, thrust, aerodynamics and the motor's thrust do work and are not included.
    """
    r_s, r_b = cart_matrix(y), uav_matrix(y)
    w_s, w_b = _rows(y, slice(10, 13)), _rows(y, slice(23, 26))
    ke = 0.5 * model.m_s * (y[7] ** 2 + y[8] ** 2 + y[9] ** 2)
    ke = ke + 0.5 * model.m_b * (y[20] ** 2 + y[21] ** 2 + y[22] ** 2)
    from .model import sym_apply

    ke = ke + 0.5 * sum(a * b for a, b in zip(w_s, sym_apply(model.I_s, w_s), strict=True))
    ke = ke + 0.5 * sum(a * b for a, b in zip(w_b, sym_apply(model.I_b, w_b), strict=True))
    pe = -(model.m_s * y[2] + model.m_b * y[15]) * model.g
    pos = box_points_m(y, model)
    gap = -np.asarray(pos[2])
    lam = 1.0 / model.inv_lambda
    per_box = model.F0_box * lam * np.exp(-gap / lam)
    per_box = per_box + 0.5 * model.k_contact * np.minimum(gap, 0.0) ** 2
    per_box = per_box + 0.5 * model.k_y * (np.asarray(pos[1]) - modes.cool_y_m) ** 2
    per_box = per_box + 0.5 * model.k_z * (gap - modes.cool_h_m) ** 2
    pe = pe + per_box.sum(axis=0)
    r = cart_attitude_in_track(y, model)
    pe = pe + 0.5 * model.k_pitch * (r[6] - modes.cool_pitch) ** 2
    pe = pe + 0.5 * model.k_roll * (r[7] - modes.cool_roll) ** 2
    c = model.box_mean
    x_m = _rows(y, slice(0, 3))
    if not model.level_track:
        x_m = rotate_t(model.R_fm, x_m)
    h_forcer = -(x_m[2] + r[6] * c[0] + r[7] * c[1] + r[8] * c[2])
    pe = pe + 0.5 * model.k_Ns * (h_forcer - model.h0) ** 2
    if modes.any_captured:
        a_rel = tuple(modes.anchor_s[i] - model.r_gs[i] for i in range(3))
        arm_a = rotate(r_s, a_rel)
        arm_p = rotate(r_b, model.contact_rel)
        d2 = sum((y[13 + i] + arm_p[i] - y[i] - arm_a[i]) ** 2 for i in range(3))
        pe = pe + np.where(modes.captured, 0.5 * model.k_r * d2, 0.0)
    return ke + pe


def point_f(uav: np.ndarray, arm_b: Vec, r_b: Any = None) -> Vec:
    """Position in ``f`` of the UAV's point at ``arm_b`` (body frame, from the CoM).

    From the UAV rows ``(13, N)`` alone (``y[UAV]`` of a full state): ``x + R arm``, each
    component summed left to right (the compiled path's order).
    """
    r = quat_to_matrix(tuple(uav[3:7])) if r_b is None else r_b
    c = arm_b
    return tuple(uav[i] + r[3 * i] * c[0] + r[3 * i + 1] * c[1] + r[3 * i + 2] * c[2]
                 for i in range(3))  # type: ignore[return-value]


def contact_height_m(y: np.ndarray, model: PhysicsModel) -> Any:
    """Height of the UAV's contact point P above the rails."""
    return -point_f(y[13:], model.contact_rel)[2]


def point_velocity_f(uav: np.ndarray, arm_b: Vec) -> Vec:
    """Velocity in ``f`` of the UAV's point at ``arm_b`` (body frame, from the CoM).

    From the UAV rows ``(13, N)`` alone: ``v + R (w x arm)``.
    """
    r_b = quat_to_matrix(tuple(uav[3:7]))
    w_arm = cross(tuple(uav[10:13]), arm_b)
    turn = rotate(r_b, w_arm)
    return (uav[7] + turn[0], uav[8] + turn[1], uav[9] + turn[2])


def _points_f(y: np.ndarray, rel: tuple[np.ndarray, ...], r_b: Any = None) -> tuple[Any, ...]:
    """UAV body points ``rel`` ((k, 1) per axis, from the CoM) in ``f`` with their arms.

    Both are (k, N) per axis; the arms are measured from the UAV's CoM.
    """
    r_b = uav_matrix(y) if r_b is None else r_b
    sx, sy, sz = rel
    arm = tuple(r_b[3 * i] * sx + r_b[3 * i + 1] * sy + r_b[3 * i + 2] * sz for i in range(3))
    return tuple(y[13 + i] + arm[i] for i in range(3)), arm


def skid_points_s(y: np.ndarray, model: PhysicsModel) -> tuple[Any, Any, Any]:
    """The UAV's skid points in the cart frame, from the cart origin, (k, N) each."""
    r_s = cart_matrix(y)
    o = cart_origin_f(y, model, r_s)
    p, _ = _points_f(y, model.skid_rel)
    d = tuple(p[i] - o[i] for i in range(3))
    return tuple(r_s[i] * d[0] + r_s[3 + i] * d[1] + r_s[6 + i] * d[2] for i in range(3))


def skid_clearance_m(y: np.ndarray, model: PhysicsModel) -> tuple[Any, np.ndarray]:
    """Height of the lowest skid point above the platform plane, and which point it is."""
    ps = skid_points_s(y, model)
    clear = model.platform_z - ps[2]
    j = np.argmin(clear, axis=0)
    return np.take_along_axis(clear, j[None, :], axis=0)[0], j


def skid_point_and_velocity_s(y: np.ndarray, model: PhysicsModel) -> tuple[Vec, Vec]:
    """The lowest skid point in the cart frame (from the cart origin) and its velocity.

    The velocity is relative to the cart point it coincides with, in the cart frame.
    """
    _, j = skid_clearance_m(y, model)
    rel = tuple(np.asarray(c)[j, 0] for c in model.skid_rel)
    r_s, r_b = cart_matrix(y), uav_matrix(y)
    o = cart_origin_f(y, model, r_s)
    arm_p = rotate(r_b, rel)
    p_f = (y[13] + arm_p[0], y[14] + arm_p[1], y[15] + arm_p[2])
    point = rotate_t(r_s, (p_f[0] - o[0], p_f[1] - o[1], p_f[2] - o[2]))
    arm_a = (p_f[0] - y[0], p_f[1] - y[1], p_f[2] - y[2])
    w_s_f = rotate(r_s, _rows(y, slice(10, 13)))
    w_b_f = rotate(r_b, _rows(y, slice(23, 26)))
    v_p, v_a = cross(w_b_f, arm_p), cross(w_s_f, arm_a)
    dv = tuple(y[20 + i] + v_p[i] - y[7 + i] - v_a[i] for i in range(3))
    return point, rotate_t(r_s, dv)


def uav_velocity_relative_to_cart_f(y: np.ndarray) -> Vec:
    """The UAV's centre-of-mass velocity relative to the cart point at the same place (f)."""
    w_s_f = rotate(cart_matrix(y), _rows(y, slice(10, 13)))
    turn = cross(w_s_f, (y[13] - y[0], y[14] - y[1], y[15] - y[2]))
    return tuple(y[20 + i] - y[7 + i] - turn[i] for i in range(3))  # type: ignore[return-value]


def uav_com_in_cart_s(y: np.ndarray, model: PhysicsModel) -> Vec:
    """The UAV's centre of mass in the cart frame, from the cart origin."""
    r_s = cart_matrix(y)
    o = cart_origin_f(y, model, r_s)
    return rotate_t(r_s, (y[13] - o[0], y[14] - o[1], y[15] - o[2]))


def uav_attitude_in_cart(y: np.ndarray) -> tuple[Any, Any, Any, Any]:
    """The quaternion of the UAV's attitude relative to the cart's."""
    q_s = _rows(y, slice(3, 7))
    return quat_multiply((q_s[0], -q_s[1], -q_s[2], -q_s[3]), _rows(y, slice(16, 20)))


def uav_tilt_rad(y: np.ndarray) -> Any:
    """The angle between the UAV's and the cart's z axes (0: level on the platform)."""
    r_s, r_b = cart_matrix(y), uav_matrix(y)
    c = r_s[2] * r_b[2] + r_s[5] * r_b[5] + r_s[8] * r_b[8]
    return np.arccos(np.clip(c, -1.0, 1.0))


def uav_lowest_point_z_f(y: np.ndarray, model: PhysicsModel) -> Any:
    """The largest z (lowest point, z down) of the UAV's skids and wing tips in ``f``."""
    r_b = uav_matrix(y)
    skids, _ = _points_f(y, model.skid_rel, r_b)
    tips, _ = _points_f(y, model.tip_rel, r_b)
    return np.maximum(skids[2].max(axis=0), tips[2].max(axis=0))
