"""Rest states and initial conditions.

The cart levitates at the gap where the normal forces balance the weight it carries:
``F0 exp(-h/lambda) + k_Ns (h0 - h) = W cos(incl) cos(tilt)`` (vectorised Newton
iteration; damping and the cooling springs vanish at rest). Along an inclined track the
weight's along-track component must be held by the motor (the caller's command).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .frames import quat_from_euler, quat_multiply, quat_to_matrix, rotate
from .model import PhysicsModel
from .state import NX


def equilibrium_gap_m(model: PhysicsModel, loaded: Any) -> np.ndarray:
    """Equilibrium support gap per copy; ``loaded`` (bool or ``(N,)``) = UAV on the platform."""
    n = model.num_copies
    loaded = np.broadcast_to(np.asarray(loaded, dtype=bool), (n,))
    mass = np.where(loaded, model.M, model.m_s)
    weight = mass * model.g * np.cos(model.params["environment.track_inclination_rad"]) * np.cos(
        model.params["environment.track_tilt_rad"])
    f0 = 4.0 * model.F0_box
    lam_inv = model.inv_lambda
    h = np.full(n, float(np.mean(model.h0)))
    for _ in range(60):
        e = f0 * np.exp(-h * lam_inv)
        f = e + model.k_Ns * (model.h0 - h) - weight
        df = -e * lam_inv - model.k_Ns
        step = f / df
        h = h - step
        if np.all(np.abs(step) < 1e-15):
            break
    return h


def _track_pose(model: PhysicsModel) -> tuple[Any, ...]:
    """Quaternion of the track frame ``m`` in ``f`` (inclination about y, then tilt about x)."""
    incl = model.params["environment.track_inclination_rad"]
    tilt = model.params["environment.track_tilt_rad"]
    return quat_multiply(quat_from_euler(0.0, incl, 0.0), quat_from_euler(tilt, 0.0, 0.0))


def rest_state(model: PhysicsModel, x_m: Any = 0.0, loaded: Any = True) -> np.ndarray:
    """State ``(26, N)`` of carts at rest at their equilibrium gap, ``x_m`` along the track.

    The UAV rows hold the mounted pose on the platform (the attached phase); for a free UAV
    the caller overwrites them (:func:`uav_flight_state`). With a centre-of-mass offset the
    cart starts level at the heave equilibrium and settles in pitch within a few periods.
    """
    n = model.num_copies
    h = equilibrium_gap_m(model, loaded)
    y = np.zeros((NX, n))
    q_m = tuple(np.broadcast_to(np.asarray(c, dtype=float), (n,)) for c in _track_pose(model))
    r_m = quat_to_matrix(q_m)
    origin_m = (np.broadcast_to(np.asarray(x_m, dtype=float), (n,)), np.zeros(n),
                -(h + model.box_z))
    origin_f = rotate(r_m, origin_m)
    com = tuple(origin_f[i] + rotate(r_m, model.r_gs)[i] for i in range(3))
    for i in range(3):
        y[i] = com[i]
    for i in range(4):
        y[3 + i] = q_m[i]
    mount_uav(model, y, np.ones(n, dtype=bool))
    return y


def mount_uav(model: PhysicsModel, y: np.ndarray, mask: np.ndarray) -> None:
    """Overwrite the UAV rows of the copies in ``mask`` with the mounted (attached) pose.

    The UAV's pose and velocity follow from the cart's by the rigid mounting: reference
    point at ``mount_position_m`` in ``s``, pitched by ``mount_pitch_rad``.
    """
    q_s = (y[3], y[4], y[5], y[6])
    r_s = quat_to_matrix(q_s)
    c, s = model.mount_cos, model.mount_sin
    half = 0.5 * np.asarray(model.mount_pitch, dtype=float)
    q_mount = (np.cos(half), 0.0, np.sin(half), 0.0)
    q_b = quat_multiply(q_s, q_mount)
    r_b = quat_to_matrix(q_b)
    x_s = (y[0], y[1], y[2])
    off_s = rotate(r_s, model.r_gs)
    origin = (x_s[0] - off_s[0], x_s[1] - off_s[1], x_s[2] - off_s[2])
    ref = rotate(r_s, model.mount)
    com_off = rotate(r_b, model.r_gb)
    x_b = tuple(origin[i] + ref[i] + com_off[i] for i in range(3))
    w_s = (y[10], y[11], y[12])
    w_f = rotate(r_s, w_s)
    arm = (x_b[0] - x_s[0], x_b[1] - x_s[1], x_b[2] - x_s[2])
    v_b = (y[7] + w_f[1] * arm[2] - w_f[2] * arm[1],
           y[8] + w_f[2] * arm[0] - w_f[0] * arm[2],
           y[9] + w_f[0] * arm[1] - w_f[1] * arm[0])
    w_b = (c * w_s[0] - s * w_s[2], w_s[1], s * w_s[0] + c * w_s[2])
    rows = (*x_b, *q_b, *v_b, *w_b)
    for i, r in enumerate(rows):
        y[13 + i] = np.where(mask, r, y[13 + i])


def uav_flight_state(altitude_m: Any, airspeed_mps: Any, flight_path_rad: Any = 0.0,
                     pitch_rad: Any = 0.0, x_m: Any = 0.0, lateral_m: Any = 0.0,
                     heading_rad: Any = 0.0, wind_f: Any = None,
                     model: PhysicsModel | None = None) -> np.ndarray:
    """UAV rows ``(13, N)`` of a free UAV in flight.

    ``altitude_m``: height of the reference point above the rails; ``flight_path_rad``:
    angle of the air-relative velocity above the horizon (negative descending);
    ``pitch_rad``: nose up positive; ``heading_rad``: yaw. The ground velocity is the air
    velocity plus ``wind_f``. With a ``model`` whose UAV has a centre-of-mass offset, the
    returned position is that of the centre of mass.
    """
    alt, speed, gam, pitch, x, lat, psi = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (altitude_m, airspeed_mps, flight_path_rad,
                                               pitch_rad, x_m, lateral_m, heading_rad)))
    out = np.zeros((13,) + alt.shape)
    q = quat_from_euler(0.0 * alt, pitch, psi)
    vel = (speed * np.cos(gam) * np.cos(psi), speed * np.cos(gam) * np.sin(psi),
           -speed * np.sin(gam))
    if wind_f is not None:
        vel = tuple(vel[i] + np.asarray(wind_f)[i] for i in range(3))
    pos = (x, lat, -alt)
    if model is not None and model.uav_offset:
        off = rotate(quat_to_matrix(q), model.r_gb)
        pos = tuple(pos[i] + off[i] for i in range(3))
    for i, r in enumerate((*pos, *q, *vel)):
        out[i] = r
    return out
