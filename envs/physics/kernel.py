"""The compiled physics path: the launcher's right-hand side, RK4 and events per copy.

:class:`~envs.physics.simulator.LauncherSim` runs its physics steps here when numba is
installed (``backend="compiled"``, the default then) and in :mod:`envs.physics.dynamics`
otherwise (``backend="numpy"``). Both forms compute the same model with the same
arithmetic, term by term and in the same order (the docstrings of
:mod:`envs.physics.dynamics` describe the forces); ``tests/envs/physics/test_kernel.py`` holds them
together on every named scenario and on random draws (state within 1e-10 relative after
10 s, events at the same substep). Where they may differ is the last bit of ``exp``,
``asin``, ``sqrt`` and friends (NumPy's vector loops against the C library) and the time
origin of an event inside a substep (see :func:`_substep`).

Layout: one loop over copies, each copy advanced through all its substeps with its state
in contiguous scratch rows, so a copy's arithmetic is the same alone or in any batch and
nothing is allocated per substep. Parameters travel as one ``(N, NP)`` float array
(:func:`pack`, offsets in :data:`OFFSETS`); the discrete state (phase, anchors, latch,
cooling references, events, peaks) lives in the simulator's own arrays, which the kernel
updates in place, so checkpoints and every reader of them see one truth.

Compilation is cached on disk (numba's ``cache=True``): the first process compiles (tens
of seconds), later ones load the machine code.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

try:  # the compiled path is optional: without numba the simulator uses NumPy
    import numba
    from numba import njit, prange
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = njit = prange = None
else:
    # numba's own thread pool, not OpenMP: torch's OpenMP team (the policies' inference)
    # then keeps its size, so inference is the same from run to run
    if numba.config.THREADING_LAYER == "default":
        numba.config.THREADING_LAYER = "workqueue"

#: whether the compiled path is available in this installation
AVAILABLE = njit is not None

# ---- parameter layout -------------------------------------------------------------------
#: (name in the packed row, attribute of PhysicsModel, number of values)
_LAYOUT: tuple[tuple[str, str, int], ...] = (
    ("g", "g", 1), ("alt0", "altitude0", 1), ("rho_scale", "rho_scale", 1),
    ("rho", "rho_series", 9), ("R_fm", "R_fm", 9),
    ("m_s", "m_s", 1), ("inv_m_s", "inv_m_s", 1), ("I_s", "I_s", 6), ("Iinv_s", "Iinv_s", 6),
    ("r_gs", "r_gs", 3), ("box_x", "box_rel", 8), ("box_z_rel", "box_z_rel", 1),
    ("box_mean", "box_mean", 3), ("box_sums", "box_coord_sums", 6),
    ("cart_length", "cart_length", 1), ("cart_width", "cart_width", 1),
    ("cart_drag", "cart_drag", 1),
    ("log_F0", "log_F0_box", 1), ("inv_lambda", "inv_lambda", 1), ("c_box", "c_box", 1),
    ("k_y", "k_y", 1), ("k_z", "k_z", 1), ("k_roll", "k_roll", 1), ("k_pitch", "k_pitch", 1),
    ("k_contact", "k_contact", 1),
    ("motor_limit", "motor_limit", 1), ("k_Ns", "k_Ns", 1), ("h0", "h0", 1),
    ("v_max", "v_max", 1),
    ("m_b", "m_b", 1), ("inv_m_b", "inv_m_b", 1), ("I_b", "I_b", 6), ("Iinv_b", "Iinv_b", 6),
    ("span", "span", 1), ("chord", "chord", 1), ("half_S", "half_S", 1),
    ("r_gb", "r_gb", 3), ("mount", "mount", 3), ("mount_pitch", "mount_pitch", 1),
    ("mount_cos", "mount_cos", 1), ("mount_sin", "mount_sin", 1),
    ("contact_rel", "contact_rel", 3), ("thrust0", "thrust0", 1),
    ("thrust_rate", "thrust_rate", 1),
    ("CL0", "CL0", 1), ("CLa", "CLa", 1), ("CD0", "CD0", 1), ("k_ind", "k_ind", 1),
    ("Cm0", "Cm0", 1), ("Cma", "Cma", 1), ("CYb", "CYb", 1), ("Clb", "Clb", 1),
    ("Cnb", "Cnb", 1), ("sin_stall", "sin_stall", 1), ("Cmq_half_c", "Cmq_half_c", 1),
    ("Clp_half_b", "Clp_half_b", 1), ("Cnr_half_b", "Cnr_half_b", 1), ("v_min", "v_min", 1),
    ("inv_v_min", "inv_v_min", 1), ("CLde", "CLde", 1), ("Cmde", "Cmde", 1),
    ("Clda", "Clda", 1), ("Cnda", "Cnda", 1),
    ("elevator_limit", "elevator_limit", 1), ("aileron_limit", "aileron_limit", 1),
    ("servo_tau", "servo_tau", 1), ("thrust_max", "thrust_max", 1),
    ("thrust_tau", "thrust_tau", 1),
    ("platform_z", "platform_z", 1), ("k_r", "k_r", 1), ("c_n", "c_n", 1), ("c_t", "c_t", 1),
    ("c_rk", "c_rk", 1), ("k_pad", "k_pad", 1), ("hc_pad", "hc_pad", 1), ("mu", "mu", 1),
    ("v_slip2", "v_slip2", 1), ("inv_edge", "inv_edge", 1),
    ("platform_depth", "platform_depth", 1), ("latch_speed", "latch_speed", 1),
    ("latch_tilt", "latch_tilt", 1), ("latch_dwell", "latch_dwell", 1),
    ("k_latch", "k_latch", 1), ("c_latch", "c_latch", 1), ("k_latch_rot", "k_latch_rot", 1),
    ("c_latch_rot", "c_latch_rot", 1), ("latch_strength", "latch_strength", 1),
    ("ground_z", "ground_z", 1),
    ("inv_M", "inv_M", 1), ("frac_b", "frac_b", 1), ("frac_s", "frac_s", 1),
    ("I_G", "I_G", 6), ("Iinv_G", "Iinv_G", 6),
)


def _offsets() -> tuple[dict[str, int], int]:
    out, at = {}, 0
    for name, _, size in _LAYOUT:
        out[name] = at
        at += size
    return out, at


OFFSETS, NP = _offsets()
_o = OFFSETS
G, ALT0, RHO_SCALE, RHO, R_FM = _o["g"], _o["alt0"], _o["rho_scale"], _o["rho"], _o["R_fm"]
M_S, INV_M_S, I_S, IINV_S, R_GS = _o["m_s"], _o["inv_m_s"], _o["I_s"], _o["Iinv_s"], _o["r_gs"]
BOX_X, BOX_Z, BOX_MEAN, BOX_SUMS = _o["box_x"], _o["box_z_rel"], _o["box_mean"], _o["box_sums"]
CART_L, CART_W, CART_DRAG = _o["cart_length"], _o["cart_width"], _o["cart_drag"]
LOG_F0, INV_LAMBDA, C_BOX, K_Y, K_Z = (_o["log_F0"], _o["inv_lambda"], _o["c_box"], _o["k_y"],
                                       _o["k_z"])
K_ROLL, K_PITCH, K_CONTACT = _o["k_roll"], _o["k_pitch"], _o["k_contact"]
MOTOR_LIMIT, K_NS, H0, V_MAX = _o["motor_limit"], _o["k_Ns"], _o["h0"], _o["v_max"]
M_B, INV_M_B, I_B, IINV_B = _o["m_b"], _o["inv_m_b"], _o["I_b"], _o["Iinv_b"]
SPAN, CHORD, HALF_S, R_GB, MOUNT = _o["span"], _o["chord"], _o["half_S"], _o["r_gb"], _o["mount"]
MOUNT_PITCH, MOUNT_COS, MOUNT_SIN = _o["mount_pitch"], _o["mount_cos"], _o["mount_sin"]
CONTACT_REL, THRUST0, THRUST_RATE = _o["contact_rel"], _o["thrust0"], _o["thrust_rate"]
CL0, CLA, CD0, K_IND, CM0, CMA = _o["CL0"], _o["CLa"], _o["CD0"], _o["k_ind"], _o["Cm0"], _o["Cma"]
CYB, CLB, CNB, SIN_STALL = _o["CYb"], _o["Clb"], _o["Cnb"], _o["sin_stall"]
CMQ, CLP, CNR = _o["Cmq_half_c"], _o["Clp_half_b"], _o["Cnr_half_b"]
V_MIN, INV_V_MIN, CLDE, CMDE, CLDA, CNDA = (_o["v_min"], _o["inv_v_min"], _o["CLde"], _o["Cmde"],
                                           _o["Clda"], _o["Cnda"])
ELEV_LIM, AIL_LIM, SERVO_TAU = _o["elevator_limit"], _o["aileron_limit"], _o["servo_tau"]
THRUST_MAX, THRUST_TAU = _o["thrust_max"], _o["thrust_tau"]
PLATFORM_Z, K_R, C_N, C_T, C_RK = _o["platform_z"], _o["k_r"], _o["c_n"], _o["c_t"], _o["c_rk"]
K_PAD, HC_PAD, MU, V_SLIP2, INV_EDGE = (_o["k_pad"], _o["hc_pad"], _o["mu"], _o["v_slip2"],
                                       _o["inv_edge"])
PLATFORM_DEPTH, LATCH_SPEED, LATCH_TILT = (_o["platform_depth"], _o["latch_speed"],
                                           _o["latch_tilt"])
LATCH_DWELL, K_LATCH, C_LATCH = _o["latch_dwell"], _o["k_latch"], _o["c_latch"]
K_LATCH_ROT, C_LATCH_ROT, LATCH_STRENGTH = (_o["k_latch_rot"], _o["c_latch_rot"],
                                            _o["latch_strength"])
GROUND_Z, INV_M, FRAC_B, FRAC_S, I_G, IINV_G = (_o["ground_z"], _o["inv_M"], _o["frac_b"],
                                                _o["frac_s"], _o["I_G"], _o["Iinv_G"])
del _o

# aux slots of one right-hand-side evaluation
A_PUSH, A_GAP, A_REACT, A_LATCH, A_PADS, A_THRUST = 0, 1, 5, 8, 11, 12
NAUX = 13
# phases (envs.physics.state.Phase)
ATTACHED, FREE, CAPTURED, CRASHED = 0, 1, 2, 3
# controls: the papers' fixed controls, held commands through the lags, given positions
CTRL_NONE, CTRL_COMMAND, CTRL_POSITION, CTRL_AUTOPILOT = 0, 1, 2, 3


def _fill(out: np.ndarray, at: int, value: Any) -> int:
    """Write one model attribute into the columns from ``at`` of ``out``; the next column.

    The attribute: a float, an (N,) array, per-box (4, 1) columns or a tuple of them.
    """
    if isinstance(value, tuple):
        for v in value:
            at = _fill(out, at, v)
        return at
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 2:  # per-box (4, 1) columns: one column per box
        out[:, at:at + arr.shape[0]] = arr[:, 0]
        return at + arr.shape[0]
    out[:, at] = arr
    return at + 1


def pack(model: Any) -> np.ndarray:
    """The ``(N, NP)`` parameter rows of a :class:`~envs.physics.model.PhysicsModel`."""
    out = np.empty((model.num_copies, NP))
    for name, attr, size in _LAYOUT:
        end = _fill(out, OFFSETS[name], getattr(model, attr))
        if end - OFFSETS[name] != size:
            raise ValueError(f"kernel layout: {attr} has {end - OFFSETS[name]} values, "
                             f"expected {size}")
    return out


def per_copy(a: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``a`` as a writeable C-contiguous float64 array of ``shape`` (what the kernels take).

    Scalars and ``(3,)`` vectors broadcast; an array that already is one is returned as it
    is, so every call meets one machine-code signature.
    """
    if isinstance(a, np.ndarray) and a.shape == shape and a.dtype == np.float64 and \
            a.flags.c_contiguous and a.flags.writeable:
        return a
    arr = np.asarray(a, dtype=float)
    if len(shape) == 2 and arr.ndim:
        arr = arr.reshape(shape[0], -1)
    return np.array(np.broadcast_to(arr, shape), dtype=np.float64, order="C")


def points(rel: tuple[np.ndarray, ...]) -> np.ndarray:
    """Body points ``(k, 3)`` from the model's ``(k, 1)``-per-axis form."""
    return np.ascontiguousarray(np.concatenate([np.asarray(c, dtype=float) for c in rel], axis=1))


def diagonal(inertia: tuple[Any, ...]) -> bool:
    """Whether an inertia's products are constant zeros (Euler's equations' short form)."""
    return all(isinstance(c, float) and c == 0.0 for c in inertia[3:])


if AVAILABLE:
    jit = njit(cache=True, error_model="numpy")
else:  # pragma: no cover
    def jit(f):
        """Without numba the kernel's functions stay plain Python (unused)."""
        return f


# ---- frames --------------------------------------------------------------------------
@jit
def _mat(w, x, y, z):
    x2, y2, z2 = x + x, y + y, z + z
    xx, yy, zz = x * x2, y * y2, z * z2
    xy, xz, yz = x * y2, x * z2, y * z2
    wx, wy, wz = w * x2, w * y2, w * z2
    return (1.0 - (yy + zz), xy - wz, xz + wy,
            xy + wz, 1.0 - (xx + zz), yz - wx,
            xz - wy, yz + wx, 1.0 - (xx + yy))


@jit
def _rot(r, x, y, z):
    return (r[0] * x + r[1] * y + r[2] * z, r[3] * x + r[4] * y + r[5] * z,
            r[6] * x + r[7] * y + r[8] * z)


@jit
def _rot_t(r, x, y, z):
    return (r[0] * x + r[3] * y + r[6] * z, r[1] * x + r[4] * y + r[7] * z,
            r[2] * x + r[5] * y + r[8] * z)


@jit
def _cross(a0, a1, a2, b0, b1, b2):
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


@jit
def _qmul(pw, px, py, pz, qw, qx, qy, qz):
    return (pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw)


@jit
def _qrate(w, x, y, z, p, q, r):
    return (-0.5 * (x * p + y * q + z * r), 0.5 * (w * p + y * r - z * q),
            0.5 * (w * q + z * p - x * r), 0.5 * (w * r + x * q - y * p))


@jit
def _sym(p, at, x, y, z):
    """``S v`` of the six symmetric components at ``p[at:at + 6]`` (xx yy zz xy xz yz)."""
    xx, yy, zz, xy, xz, yz = p[at], p[at + 1], p[at + 2], p[at + 3], p[at + 4], p[at + 5]
    return ((xx * x + xy * y) + xz * z, (xy * x + yy * y) + yz * z, (xz * x + yz * y) + zz * z)


@jit
def _euler(p, at_i, at_inv, diag, w0, w1, w2, m0, m1, m2):
    """Euler's equations ``I^-1 (M - w x I w)`` (dynamics.euler_rates)."""
    if diag:
        g0 = (p[at_i + 2] - p[at_i + 1]) * (w1 * w2)
        g1 = (p[at_i] - p[at_i + 2]) * (w2 * w0)
        g2 = (p[at_i + 1] - p[at_i]) * (w0 * w1)
    else:
        iw = _sym(p, at_i, w0, w1, w2)
        g0, g1, g2 = _cross(w0, w1, w2, iw[0], iw[1], iw[2])
    return _sym(p, at_inv, m0 - g0, m1 - g1, m2 - g2)


# ---- forces --------------------------------------------------------------------------
@jit
def _level(p):
    """Whether the track frame is ``f`` itself (R_fm the identity)."""
    return (p[R_FM] == 1.0 and p[R_FM + 4] == 1.0 and p[R_FM + 8] == 1.0
            and p[R_FM + 1] == 0.0 and p[R_FM + 2] == 0.0 and p[R_FM + 3] == 0.0
            and p[R_FM + 5] == 0.0 and p[R_FM + 6] == 0.0 and p[R_FM + 7] == 0.0)


@jit
def _r_fm(p):
    return (p[R_FM], p[R_FM + 1], p[R_FM + 2], p[R_FM + 3], p[R_FM + 4], p[R_FM + 5],
            p[R_FM + 6], p[R_FM + 7], p[R_FM + 8])


@jit
def _in_track(rf, rs):
    """``R_fm^T R_s``: the cart's attitude relative to the track (frames.matmul_t)."""
    return (rf[0] * rs[0] + rf[3] * rs[3] + rf[6] * rs[6],
            rf[0] * rs[1] + rf[3] * rs[4] + rf[6] * rs[7],
            rf[0] * rs[2] + rf[3] * rs[5] + rf[6] * rs[8],
            rf[1] * rs[0] + rf[4] * rs[3] + rf[7] * rs[6],
            rf[1] * rs[1] + rf[4] * rs[4] + rf[7] * rs[7],
            rf[1] * rs[2] + rf[4] * rs[5] + rf[7] * rs[8],
            rf[2] * rs[0] + rf[5] * rs[3] + rf[8] * rs[6],
            rf[2] * rs[1] + rf[5] * rs[4] + rf[8] * rs[7],
            rf[2] * rs[2] + rf[5] * rs[5] + rf[8] * rs[8])


@jit
def _box(p, j, x2, r, bz, cool_h, aux):
    """Box ``j``'s gap (into ``aux``) and normal force: Meissner law, contact, k_z spring."""
    bx, by = p[BOX_X + j], p[BOX_X + 4 + j]
    gap = (-(x2 + r[8] * bz) - r[6] * bx) - r[7] * by
    aux[A_GAP + j] = gap
    e = math.exp(p[LOG_F0] - gap * p[INV_LAMBDA])
    if gap <= 0.0:
        e += p[K_CONTACT] * -gap
    return e + p[K_Z] * (cool_h[j] - gap)


@jit
def _suspension(p, xs0, xs1, xs2, vs0, vs1, vs2, rs, wf0, wf1, wf2, cool_h, cool_pitch,
                cool_roll, cool_sums, cmd, aux):
    """dynamics.suspension for one copy: force and moment on the cart (f)."""
    level = _level(p)
    if level:
        r = rs
        x0, x1, x2, v0, v1, v2, w0, w1, w2 = xs0, xs1, xs2, vs0, vs1, vs2, wf0, wf1, wf2
    else:
        rf = _r_fm(p)
        r = _in_track(rf, rs)
        x0, x1, x2 = _rot_t(rf, xs0, xs1, xs2)
        v0, v1, v2 = _rot_t(rf, vs0, vs1, vs2)
        w0, w1, w2 = _rot_t(rf, wf0, wf1, wf2)
    bz = p[BOX_Z]
    e_0 = _box(p, 0, x2, r, bz, cool_h, aux)
    e_1 = _box(p, 1, x2, r, bz, cool_h, aux)
    e_2 = _box(p, 2, x2, r, bz, cool_h, aux)
    e_3 = _box(p, 3, x2, r, bz, cool_h, aux)
    ex = (e_0 * p[BOX_X] + e_1 * p[BOX_X + 1]) + (e_2 * p[BOX_X + 2] + e_3 * p[BOX_X + 3])
    ey = (e_0 * p[BOX_X + 4] + e_1 * p[BOX_X + 5]) + (e_2 * p[BOX_X + 6] + e_3 * p[BOX_X + 7])
    e0 = (e_0 + e_1) + (e_2 + e_3)
    sb0, sb1, sb2 = p[BOX_SUMS], p[BOX_SUMS + 1], p[BOX_SUMS + 2]
    sb3, sb4, sb5 = p[BOX_SUMS + 3], p[BOX_SUMS + 4], p[BOX_SUMS + 5]
    c0 = w0 * r[3] - w1 * r[0]
    c1 = w0 * r[4] - w1 * r[1]
    vc = v2 + (w0 * r[5] - w1 * r[2]) * bz
    cb = p[C_BOX]
    d0 = cb * ((sb0 * vc + sb1 * c0) + sb2 * c1)
    dx = cb * ((sb1 * vc + sb3 * c0) + sb5 * c1)
    dy = cb * ((sb2 * vc + sb5 * c0) + sb4 * c1)
    lc = x1 + r[5] * bz
    ky = p[K_Y]
    sy0 = -ky * (((sb0 * lc + sb1 * r[3]) + sb2 * r[4]) - cool_sums[0])
    sy1 = -ky * (((sb1 * lc + sb3 * r[3]) + sb5 * r[4]) - cool_sums[1])
    sy2 = -ky * (((sb2 * lc + sb5 * r[3]) + sb4 * r[4]) - cool_sums[2])
    sz0 = -(e0 + d0)
    sz1 = -(ex + dx)
    sz2 = -(ey + dy)
    pz_x = (r[0] * sz1 + r[1] * sz2) + (r[2] * bz) * sz0
    pz_y = (r[3] * sz1 + r[4] * sz2) + (r[5] * bz) * sz0
    py_x = (r[0] * sy1 + r[1] * sy2) + (r[2] * bz) * sy0
    py_z = (r[6] * sy1 + r[7] * sy2) + (r[8] * bz) * sy0
    lim = p[MOTOR_LIMIT]
    thrust = min(max(cmd, -lim), lim)
    if abs(v0) >= p[V_MAX] and thrust * v0 > 0.0:
        thrust = 0.0
    aux[A_THRUST] = thrust
    bm0, bm1, bm2 = p[BOX_MEAN], p[BOX_MEAN + 1], p[BOX_MEAN + 2]
    h_forcer = (-(x2 + r[8] * bm2) - r[6] * bm0) - r[7] * bm1
    spring = p[K_NS] * (h_forcer - p[H0])
    f0, f1, f2 = thrust, sy0, sz0 + spring
    kp = -p[K_PITCH] * (r[6] - cool_pitch)
    kr = -p[K_ROLL] * (r[7] - cool_roll)
    m0 = (pz_y - py_z) + (kp * r[3] + kr * r[4])
    m1 = -pz_x - (kp * r[0] + kr * r[1])
    m2 = py_x
    a0, a1, a2 = _rot(r, -p[R_GS], -p[R_GS + 1], -p[R_GS + 2])
    c = _cross(a0, a1, a2, thrust, 0.0, spring)
    m0, m1, m2 = m0 + c[0], m1 + c[1], m2 + c[2]
    if not level:
        rf = _r_fm(p)
        f0, f1, f2 = _rot(rf, f0, f1, f2)
        m0, m1, m2 = _rot(rf, m0, m1, m2)
    return f0, f1, f2, m0, m1, m2


@jit
def _density(p, height):
    """dynamics.air_density: the density law's binomial series (Horner)."""
    x = (p[ALT0] + height) * (1.0 / p[RHO_SCALE])
    r = p[RHO + 8] * x + p[RHO + 7]
    for k in range(6, -1, -1):
        r = r * x + p[RHO + k]
    return r


@jit
def _aero(p, u, v, w, wp, wq, wr, rho, use_ctrl, de, da):
    """dynamics.aerodynamics: force and moment in body axes about the b origin."""
    uw2 = u * u + w * w
    v2 = uw2 + v * v
    speed = math.sqrt(v2)
    v_xz = math.sqrt(uw2)
    inv_v = 1.0 / max(speed, p[V_MIN])
    inv_vxz = 1.0 / max(v_xz, 1e-9)
    lim = p[SIN_STALL]
    alpha = math.asin(min(max(w * inv_vxz, -lim), lim))
    beta = math.asin(min(max(v * inv_v, -lim), lim))
    qs = (p[HALF_S] * rho) * v2
    if speed < p[V_MIN]:
        fade = min(speed * p[INV_V_MIN], 1.0)
        qs = qs * (fade * fade * (3.0 - 2.0 * fade))
    cl = p[CL0] + p[CLA] * alpha
    if use_ctrl:
        cl = cl + p[CLDE] * de
    cd = p[CD0] + p[K_IND] * cl * cl
    cm = (p[CM0] + p[CMA] * alpha) + p[CMQ] * (wq * inv_v)
    c_roll = p[CLB] * beta + p[CLP] * (wp * inv_v)
    c_yaw = p[CNB] * beta + p[CNR] * (wr * inv_v)
    if use_ctrl:
        cm = cm + p[CMDE] * de
        c_roll = c_roll + p[CLDA] * da
        c_yaw = c_yaw + p[CNDA] * da
    lift = (qs * cl) * inv_vxz
    drag = (qs * cd) * inv_v
    side = (qs * p[CYB]) * (beta * inv_v)
    side_xz = (side * inv_vxz) * v
    f0 = lift * w - (drag + side_xz) * u
    f1 = side * v_xz - drag * v
    f2 = -(lift * u) - (drag + side_xz) * w
    qsb = qs * p[SPAN]
    return f0, f1, f2, qsb * c_roll, (qs * p[CHORD]) * cm, qsb * c_yaw


@jit
def _uav_loads(p, t, y, rb, wind, extra, use_ctrl, ctrl):
    """dynamics.uav_loads: force (f) and moment about the CoM (b) on the UAV."""
    gb0, gb1, gb2 = p[R_GB], p[R_GB + 1], p[R_GB + 2]
    a = _rot(rb, -gb0, -gb1, -gb2)
    wf = _rot(rb, y[23], y[24], y[25])
    c = _cross(wf[0], wf[1], wf[2], a[0], a[1], a[2])
    height = -(y[15] + a[2])
    va = _rot_t(rb, (y[20] + c[0]) - wind[0], (y[21] + c[1]) - wind[1], (y[22] + c[2]) - wind[2])
    de, da = (ctrl[0], ctrl[1]) if use_ctrl else (0.0, 0.0)
    f0, f1, f2, m0, m1, m2 = _aero(p, va[0], va[1], va[2], y[23], y[24], y[25],
                                   _density(p, height), use_ctrl, de, da)
    if use_ctrl:
        f0 = f0 + ctrl[2]
    else:
        f0 = f0 + (p[THRUST0] + p[THRUST_RATE] * t)
    c = _cross(-gb0, -gb1, -gb2, f0, f1, f2)
    m0, m1, m2 = m0 + c[0], m1 + c[1], m2 + c[2]
    fb = _rot(rb, f0, f1, f2)
    return (fb[0] + extra[0], fb[1] + extra[1], (fb[2] + p[M_B] * p[G]) + extra[2], m0, m1, m2)


@jit
def _capture(p, y, rs, wsf, rb, wbf, anchor):
    """dynamics.capture of a captured copy: force on the UAV, its moment, A's arm, damper."""
    arm_a = _rot(rs, anchor[0] - p[R_GS], anchor[1] - p[R_GS + 1], anchor[2] - p[R_GS + 2])
    arm_p = _rot(rb, p[CONTACT_REL], p[CONTACT_REL + 1], p[CONTACT_REL + 2])
    v_a = _cross(wsf[0], wsf[1], wsf[2], arm_a[0], arm_a[1], arm_a[2])
    v_p = _cross(wbf[0], wbf[1], wbf[2], arm_p[0], arm_p[1], arm_p[2])
    d0 = ((y[13] + arm_p[0]) - y[0]) - arm_a[0]
    d1 = ((y[14] + arm_p[1]) - y[1]) - arm_a[1]
    d2 = ((y[15] + arm_p[2]) - y[2]) - arm_a[2]
    dv0 = ((y[20] + v_p[0]) - y[7]) - v_a[0]
    dv1 = ((y[21] + v_p[1]) - y[8]) - v_a[1]
    dv2 = ((y[22] + v_p[2]) - y[9]) - v_a[2]
    k, ct, cnt, crk = -p[K_R], -p[C_T], -(p[C_N] - p[C_T]), -p[C_RK]
    zn = cnt * ((rs[2] * dv0 + rs[5] * dv1) + rs[8] * dv2)
    f0 = (k * d0 + ct * dv0) + zn * rs[2]
    f1 = (k * d1 + ct * dv1) + zn * rs[5]
    f2 = (k * d2 + ct * dv2) + zn * rs[8]
    m = _cross(arm_p[0], arm_p[1], arm_p[2], f0, f1, f2)
    return (f0, f1, f2, m[0], m[1], m[2], arm_a[0], arm_a[1], arm_a[2],
            crk * (wbf[0] - wsf[0]), crk * (wbf[1] - wsf[1]), crk * (wbf[2] - wsf[2]))


@jit
def _platform(p, y, rs, wsf, rb, wbf, skid, aux):
    """dynamics.platform_contact of a captured copy (the skids' normal forces into aux)."""
    o = _rot(rs, p[R_GS], p[R_GS + 1], p[R_GS + 2])
    o0, o1, o2 = y[0] - o[0], y[1] - o[1], y[2] - o[2]
    half_l, half_w = 0.5 * p[CART_L], 0.5 * p[CART_W]
    inv_edge = p[INV_EDGE]
    t0 = t1 = t2 = mb0 = mb1 = mb2 = mc0 = mc1 = mc2 = 0.0
    touching = 0
    for j in range(skid.shape[0]):
        arm = _rot(rb, skid[j, 0], skid[j, 1], skid[j, 2])
        p0, p1, p2 = y[13] + arm[0], y[14] + arm[1], y[15] + arm[2]
        ps = _rot_t(rs, p0 - o0, p1 - o1, p2 - o2)
        depth = max(ps[2] - p[PLATFORM_Z], 0.0)
        support = (min(max((half_l - abs(ps[0])) * inv_edge, 0.0), 1.0)
                   * min(max((half_w - abs(ps[1])) * inv_edge, 0.0), 1.0)
                   * min(max((p[PLATFORM_DEPTH] - depth) * inv_edge, 0.0), 1.0))
        ac0, ac1, ac2 = p0 - y[0], p1 - y[1], p2 - y[2]
        v_p = _cross(wbf[0], wbf[1], wbf[2], arm[0], arm[1], arm[2])
        v_c = _cross(wsf[0], wsf[1], wsf[2], ac0, ac1, ac2)
        dvs = _rot_t(rs, ((y[20] + v_p[0]) - y[7]) - v_c[0], ((y[21] + v_p[1]) - y[8]) - v_c[1],
                     ((y[22] + v_p[2]) - y[9]) - v_c[2])
        fn = max(p[K_PAD] * depth * (1.0 + p[HC_PAD] * dvs[2]), 0.0) * support * 1.0
        if fn > 0.0:
            touching += 1
        slip = p[MU] * fn / math.sqrt(dvs[0] * dvs[0] + dvs[1] * dvs[1] + p[V_SLIP2])
        f = _rot(rs, -slip * dvs[0], -slip * dvs[1], -fn)
        m = _cross(arm[0], arm[1], arm[2], f[0], f[1], f[2])
        mc = _cross(ac0, ac1, ac2, f[0], f[1], f[2])
        if j == 0:
            t0, t1, t2, mb0, mb1, mb2, mc0, mc1, mc2 = f[0], f[1], f[2], m[0], m[1], m[2], \
                mc[0], mc[1], mc[2]
        else:
            t0, t1, t2 = t0 + f[0], t1 + f[1], t2 + f[2]
            mb0, mb1, mb2 = mb0 + m[0], mb1 + m[1], mb2 + m[2]
            mc0, mc1, mc2 = mc0 + mc[0], mc1 + mc[1], mc2 + mc[2]
    aux[A_PADS] = touching
    return t0, t1, t2, mb0, mb1, mb2, -mc0, -mc1, -mc2


@jit
def _latch(p, y, rs, wsf, wbf, la, lq):
    """dynamics.latch of a latched copy: force (f), moment on the UAV (f), on the cart (f)."""
    arm = _rot(rs, la[0] - p[R_GS], la[1] - p[R_GS + 1], la[2] - p[R_GS + 2])
    v_t = _cross(wsf[0], wsf[1], wsf[2], arm[0], arm[1], arm[2])
    d_s = _rot_t(rs, (y[13] - y[0]) - arm[0], (y[14] - y[1]) - arm[1], (y[15] - y[2]) - arm[2])
    dv_s = _rot_t(rs, (y[20] - y[7]) - v_t[0], (y[21] - y[8]) - v_t[1], (y[22] - y[9]) - v_t[2])
    k, c = p[K_LATCH] * 1.0, p[C_LATCH] * 1.0
    fs2 = max(-k * d_s[2] - c * dv_s[2], 0.0)
    f = _rot(rs, -k * d_s[0] - c * dv_s[0], -k * d_s[1] - c * dv_s[1], fs2)
    q_rel = _qmul(y[3], -y[4], -y[5], -y[6], y[16], y[17], y[18], y[19])
    qe = _qmul(q_rel[0], q_rel[1], q_rel[2], q_rel[3], lq[0], -lq[1], -lq[2], -lq[3])
    sgn = -2.0 if qe[0] < 0.0 else 2.0
    w_rel = _rot_t(rs, wbf[0] - wsf[0], wbf[1] - wsf[1], wbf[2] - wsf[2])
    kr, cr = p[K_LATCH_ROT] * 1.0, p[C_LATCH_ROT] * 1.0
    m = _rot(rs, -kr * sgn * qe[1] - cr * w_rel[0], 0.0, -kr * sgn * qe[3] - cr * w_rel[2])
    mc = _cross(arm[0], arm[1], arm[2], f[0], f[1], f[2])
    return f[0], f[1], f[2], m[0], m[1], m[2], -mc[0] - m[0], -mc[1] - m[1], -mc[2] - m[2]


@jit
def _rhs(p, t, y, out, phase, latched, anchor, cool_h, cool_pitch, cool_roll, cool_sums,
         la, lq, cmd, wind, extra, use_ctrl, ctrl, platform, skid, diag_s, diag_b, diag_g,
         aux):
    """dynamics.derivative of one copy: ``dy/dt`` into ``out``, by-products into ``aux``."""
    rs = _mat(y[3], y[4], y[5], y[6])
    wsf = _rot(rs, y[10], y[11], y[12])
    rb = _mat(y[16], y[17], y[18], y[19])
    fs0, fs1, fs2, ms0, ms1, ms2 = _suspension(p, y[0], y[1], y[2], y[7], y[8], y[9], rs,
                                               wsf[0], wsf[1], wsf[2], cool_h, cool_pitch,
                                               cool_roll, cool_sums, cmd, aux)
    va0, va1, va2 = y[7] - wind[0], y[8] - wind[1], y[9] - wind[2]
    drag = -p[CART_DRAG] * math.sqrt((va0 * va0 + va1 * va1) + va2 * va2)
    fs0, fs1, fs2 = fs0 + drag * va0, fs1 + drag * va1, (fs2 + drag * va2) + p[M_S] * p[G]
    fb0, fb1, fb2, mb0, mb1, mb2 = _uav_loads(p, t, y, rb, wind, extra, use_ctrl, ctrl)
    aux[A_REACT] = aux[A_REACT + 1] = aux[A_REACT + 2] = 0.0
    aux[A_LATCH] = aux[A_LATCH + 1] = aux[A_LATCH + 2] = 0.0
    aux[A_PADS] = 0.0
    if phase == CAPTURED:
        wbf = _rot(rb, y[23], y[24], y[25])
        if platform:
            r0, r1, r2, mr0, mr1, mr2, mc0, mc1, mc2 = _platform(p, y, rs, wsf, rb, wbf, skid,
                                                                  aux)
            if latched:
                l0, l1, l2, ml0, ml1, ml2, mcl0, mcl1, mcl2 = _latch(p, y, rs, wsf, wbf, la, lq)
                r0, r1, r2 = r0 + l0, r1 + l1, r2 + l2
                mr0, mr1, mr2 = mr0 + ml0, mr1 + ml1, mr2 + ml2
                mc0, mc1, mc2 = mc0 + mcl0, mc1 + mcl1, mc2 + mcl2
                aux[A_LATCH], aux[A_LATCH + 1], aux[A_LATCH + 2] = l0, l1, l2
            fb0, fb1, fb2 = fb0 + r0, fb1 + r1, fb2 + r2
            fs0, fs1, fs2 = fs0 - r0, fs1 - r1, fs2 - r2
            ms0, ms1, ms2 = ms0 + mc0, ms1 + mc1, ms2 + mc2
            m = _rot_t(rb, mr0, mr1, mr2)
            mb0, mb1, mb2 = mb0 + m[0], mb1 + m[1], mb2 + m[2]
        else:
            (r0, r1, r2, mr0, mr1, mr2, aa0, aa1, aa2,
             rot0, rot1, rot2) = _capture(p, y, rs, wsf, rb, wbf, anchor)
            mc = _cross(aa0, aa1, aa2, r0, r1, r2)
            fb0, fb1, fb2 = fb0 + r0, fb1 + r1, fb2 + r2
            fs0, fs1, fs2 = fs0 - r0, fs1 - r1, fs2 - r2
            ms0, ms1, ms2 = (ms0 - mc[0]) - rot0, (ms1 - mc[1]) - rot1, (ms2 - mc[2]) - rot2
            m = _rot_t(rb, mr0 + rot0, mr1 + rot1, mr2 + rot2)
            mb0, mb1, mb2 = mb0 + m[0], mb1 + m[1], mb2 + m[2]
        aux[A_REACT], aux[A_REACT + 1], aux[A_REACT + 2] = r0, r1, r2
    out[7], out[8], out[9] = fs0 * p[INV_M_S], fs1 * p[INV_M_S], fs2 * p[INV_M_S]
    out[20], out[21], out[22] = fb0 * p[INV_M_B], fb1 * p[INV_M_B], fb2 * p[INV_M_B]
    m = _rot_t(rs, ms0, ms1, ms2)
    dws = _euler(p, I_S, IINV_S, diag_s, y[10], y[11], y[12], m[0], m[1], m[2])
    dwb = _euler(p, I_B, IINV_B, diag_b, y[23], y[24], y[25], mb0, mb1, mb2)
    aux[A_PUSH] = 0.0
    if phase == ATTACHED:
        inv_m = p[INV_M]
        ag0, ag1, ag2 = (fs0 + fb0) * inv_m, (fs1 + fb1) * inv_m, (fs2 + fb2) * inv_m
        sep0, sep1, sep2 = y[0] - y[13], y[1] - y[14], y[2] - y[15]
        fb_, fs_ = p[FRAC_B], -p[FRAC_S]
        rsg0, rsg1, rsg2 = fb_ * sep0, fb_ * sep1, fb_ * sep2
        rbg0, rbg1, rbg2 = fs_ * sep0, fs_ * sep1, fs_ * sep2
        mbf = _rot(rb, mb0, mb1, mb2)
        c_s = _cross(rsg0, rsg1, rsg2, fs0, fs1, fs2)
        c_b = _cross(rbg0, rbg1, rbg2, fb0, fb1, fb2)
        mg = _rot_t(rs, ((ms0 + mbf[0]) + c_s[0]) + c_b[0], ((ms1 + mbf[1]) + c_s[1]) + c_b[1],
                    ((ms2 + mbf[2]) + c_s[2]) + c_b[2])
        dwg = _euler(p, I_G, IINV_G, diag_g, y[10], y[11], y[12], mg[0], mg[1], mg[2])
        al = _rot(rs, dwg[0], dwg[1], dwg[2])
        t_s = _cross(wsf[0], wsf[1], wsf[2], rsg0, rsg1, rsg2)
        cen_s = _cross(wsf[0], wsf[1], wsf[2], t_s[0], t_s[1], t_s[2])
        t_b = _cross(wsf[0], wsf[1], wsf[2], rbg0, rbg1, rbg2)
        cen_b = _cross(wsf[0], wsf[1], wsf[2], t_b[0], t_b[1], t_b[2])
        tan_s = _cross(al[0], al[1], al[2], rsg0, rsg1, rsg2)
        tan_b = _cross(al[0], al[1], al[2], rbg0, rbg1, rbg2)
        out[7], out[8], out[9] = ((ag0 + tan_s[0]) + cen_s[0], (ag1 + tan_s[1]) + cen_s[1],
                                  (ag2 + tan_s[2]) + cen_s[2])
        ab0, ab1, ab2 = ((ag0 + tan_b[0]) + cen_b[0], (ag1 + tan_b[1]) + cen_b[1],
                         (ag2 + tan_b[2]) + cen_b[2])
        out[20], out[21], out[22] = ab0, ab1, ab2
        mb_ = p[M_B]
        pl0, pl1, pl2 = mb_ * ab0 - fb0, mb_ * ab1 - fb1, mb_ * ab2 - fb2
        aux[A_PUSH] = -((pl0 * rs[2] + pl1 * rs[5]) + pl2 * rs[8])
        c, s = p[MOUNT_COS], p[MOUNT_SIN]
        dws = dwg
        dwb = (c * dwg[0] - s * dwg[2], dwg[1], s * dwg[0] + c * dwg[2])
    out[0], out[1], out[2] = y[7], y[8], y[9]
    out[13], out[14], out[15] = y[20], y[21], y[22]
    qs = _qrate(y[3], y[4], y[5], y[6], y[10], y[11], y[12])
    qb = _qrate(y[16], y[17], y[18], y[19], y[23], y[24], y[25])
    out[3], out[4], out[5], out[6] = qs
    out[10], out[11], out[12] = dws
    out[16], out[17], out[18], out[19] = qb
    out[23], out[24], out[25] = dwb
    if phase == CRASHED:
        for k in range(13, 26):
            out[k] = 0.0


@jit
def _mount(p, y):
    """equilibrium.mount_uav for one copy: the UAV rows from the cart's by the mounting."""
    rs = _mat(y[3], y[4], y[5], y[6])
    c, s = p[MOUNT_COS], p[MOUNT_SIN]
    half = 0.5 * p[MOUNT_PITCH]
    qb = _qmul(y[3], y[4], y[5], y[6], math.cos(half), 0.0, math.sin(half), 0.0)
    rb = _mat(qb[0], qb[1], qb[2], qb[3])
    off = _rot(rs, p[R_GS], p[R_GS + 1], p[R_GS + 2])
    ref = _rot(rs, p[MOUNT], p[MOUNT + 1], p[MOUNT + 2])
    com = _rot(rb, p[R_GB], p[R_GB + 1], p[R_GB + 2])
    xb0 = ((y[0] - off[0]) + ref[0]) + com[0]
    xb1 = ((y[1] - off[1]) + ref[1]) + com[1]
    xb2 = ((y[2] - off[2]) + ref[2]) + com[2]
    wf = _rot(rs, y[10], y[11], y[12])
    a0, a1, a2 = xb0 - y[0], xb1 - y[1], xb2 - y[2]
    w0, w1, w2 = y[10], y[11], y[12]
    y[13], y[14], y[15] = xb0, xb1, xb2
    y[16], y[17], y[18], y[19] = qb
    y[20] = (y[7] + wf[1] * a2) - wf[2] * a1
    y[21] = (y[8] + wf[2] * a0) - wf[0] * a2
    y[22] = (y[9] + wf[0] * a1) - wf[1] * a0
    y[23], y[24], y[25] = c * w0 - s * w2, w1, s * w0 + c * w2


@jit
def _finish(p, y, phase):
    """simulator._finish_step: renormalise the quaternions, re-mount an attached UAV."""
    for a in (3, 16):
        nrm = math.sqrt(y[a] * y[a] + y[a + 1] * y[a + 1] + y[a + 2] * y[a + 2]
                        + y[a + 3] * y[a + 3])
        for k in range(a, a + 4):
            y[k] = y[k] / nrm
    if phase == ATTACHED:
        _mount(p, y)


# ---- named quantities of one copy (envs.physics.quantities) -------------------------------
@jit
def _cart_origin(p, y, rs):
    off = _rot(rs, p[R_GS], p[R_GS + 1], p[R_GS + 2])
    return y[0] - off[0], y[1] - off[1], y[2] - off[2]


@jit
def _clearance(p, y, skid, platform):
    """The first-contact event function and, for the platform, the lowest skid's index."""
    rs = _mat(y[3], y[4], y[5], y[6])
    rb = _mat(y[16], y[17], y[18], y[19])
    o = _cart_origin(p, y, rs)
    if not platform:
        arm = _rot(rb, p[CONTACT_REL], p[CONTACT_REL + 1], p[CONTACT_REL + 2])
        d0, d1, d2 = (y[13] + arm[0]) - o[0], (y[14] + arm[1]) - o[1], (y[15] + arm[2]) - o[2]
        return p[PLATFORM_Z] - ((rs[2] * d0 + rs[5] * d1) + rs[8] * d2), -1
    best, at = np.inf, 0
    for j in range(skid.shape[0]):
        arm = _rot(rb, skid[j, 0], skid[j, 1], skid[j, 2])
        ps = _rot_t(rs, (y[13] + arm[0]) - o[0], (y[14] + arm[1]) - o[1],
                    (y[15] + arm[2]) - o[2])
        c = p[PLATFORM_Z] - ps[2]
        if c < best:
            best, at = c, j
    return best, at


@jit
def _point_velocity(p, y, r0, r1, r2):
    """A UAV point (from its CoM, b) in the cart frame and its velocity relative to the cart."""
    rs = _mat(y[3], y[4], y[5], y[6])
    rb = _mat(y[16], y[17], y[18], y[19])
    o = _cart_origin(p, y, rs)
    arm_p = _rot(rb, r0, r1, r2)
    pf0, pf1, pf2 = y[13] + arm_p[0], y[14] + arm_p[1], y[15] + arm_p[2]
    point = _rot_t(rs, pf0 - o[0], pf1 - o[1], pf2 - o[2])
    wsf = _rot(rs, y[10], y[11], y[12])
    wbf = _rot(rb, y[23], y[24], y[25])
    v_p = _cross(wbf[0], wbf[1], wbf[2], arm_p[0], arm_p[1], arm_p[2])
    v_a = _cross(wsf[0], wsf[1], wsf[2], pf0 - y[0], pf1 - y[1], pf2 - y[2])
    vel = _rot_t(rs, ((y[20] + v_p[0]) - y[7]) - v_a[0], ((y[21] + v_p[1]) - y[8]) - v_a[1],
                 ((y[22] + v_p[2]) - y[9]) - v_a[2])
    return point, vel


@jit
def _com_in_cart(p, y):
    rs = _mat(y[3], y[4], y[5], y[6])
    o = _cart_origin(p, y, rs)
    return _rot_t(rs, y[13] - o[0], y[14] - o[1], y[15] - o[2])


@jit
def _uav_x(p, y):
    rb = _mat(y[16], y[17], y[18], y[19])
    return y[13] - _rot(rb, p[R_GB], p[R_GB + 1], p[R_GB + 2])[0]


@jit
def _lowest_z(y, skid, tips):
    rb = _mat(y[16], y[17], y[18], y[19])
    low = -np.inf
    for pts in (skid, tips):
        for j in range(pts.shape[0]):
            low = max(low, y[15] + ((rb[6] * pts[j, 0] + rb[7] * pts[j, 1]) + rb[8] * pts[j, 2]))
    return low


@jit
def _crossing(g0, g1):
    g0 = max(g0, 0.0)
    den = g0 - g1
    return min(max(g0 / den if den > 0.0 else 0.0, 0.0), 1.0)


# ---- the integrator ------------------------------------------------------------------------
@jit
def _rk4(p, t, ys, h, out, w, a0, a1, phase, latched, sc, use_ctrl, platform, skid, dg, cmd):
    """integrator.RK4.step of one copy; stages in ``w[2:6]``, by-products in a0 / a1."""
    k1, k2, k3, k4, tmp = w[2], w[3], w[4], w[5], w[6]
    cool_h, sums, anchor, la, lq = sc[0:4], sc[4:7], sc[7:10], sc[10:13], sc[13:17]
    wind, extra, ctrl = sc[17:20], sc[20:23], sc[23:26]
    cp, cr = sc[26], sc[27]
    half = 0.5 * h
    _rhs(p, t, ys, k1, phase, latched, anchor, cool_h, cp, cr, sums, la, lq, cmd, wind, extra,
         use_ctrl, ctrl, platform, skid, dg[0], dg[1], dg[2], a0)
    for k in range(26):
        tmp[k] = k1[k] * half + ys[k]
    th = t + half
    _rhs(p, th, tmp, k2, phase, latched, anchor, cool_h, cp, cr, sums, la, lq, cmd, wind, extra,
         use_ctrl, ctrl, platform, skid, dg[0], dg[1], dg[2], a1)
    for k in range(26):
        tmp[k] = k2[k] * half + ys[k]
    _rhs(p, th, tmp, k3, phase, latched, anchor, cool_h, cp, cr, sums, la, lq, cmd, wind, extra,
         use_ctrl, ctrl, platform, skid, dg[0], dg[1], dg[2], a1)
    for k in range(26):
        tmp[k] = k3[k] * h + ys[k]
    _rhs(p, t + h, tmp, k4, phase, latched, anchor, cool_h, cp, cr, sums, la, lq, cmd, wind,
         extra, use_ctrl, ctrl, platform, skid, dg[0], dg[1], dg[2], a1)
    sixth = h / 6.0
    for k in range(26):
        out[k] = ys[k] + (((k2[k] + k3[k]) * 2.0 + k1[k]) + k4[k]) * sixth


@jit
def _dense(ys, w, theta, h, out):
    """RK4's continuous extension at ``t0 + theta h`` (simulator._dense_output)."""
    t2 = theta * theta
    t3 = theta * theta * theta
    b1 = (theta - 1.5 * t2) + (2.0 / 3.0) * t3
    b23 = t2 - (2.0 / 3.0) * t3
    b4 = -0.5 * t2 + (2.0 / 3.0) * t3
    for k in range(26):
        out[k] = ys[k] + h * ((b1 * w[2, k] + b23 * (w[3, k] + w[4, k])) + b4 * w[5, k])


# ---- the UAV's landing autopilot (envs.autopilot.Autopilot.command, compiled) ------------------
#: the autopilot's per-copy row: its set-up, then its gains in envs.autopilot.GAINS order
AUTOPILOT_SETUP = ("plane", "mg", "g", "active", "thrust0", "aim_x", "glide", "airspeed",
                   "sink", "theta0", "de0", "thrust_trim", "tau", "h0", "c0", "c1", "c2")
(AP_PLANE, AP_MG, AP_G, AP_ACTIVE, AP_THRUST0, AP_AIM_X, AP_GLIDE, AP_AIRSPEED, AP_SINK,
 AP_THETA0, AP_DE0, AP_THRUST_TRIM, AP_TAU, AP_H0, AP_C) = range(15)
_k = len(AUTOPILOT_SETUP)
(AP_FLARE_H, AP_SINK_TD, AP_PATH_GAIN, AP_CLIMB_KP, AP_CLIMB_KI, AP_PITCH_KP, AP_PITCH_KD,
 AP_PITCH_LIM, AP_SPEED_KP, AP_SPEED_KI, AP_LAT_OMEGA, AP_LAT_ZETA, AP_BANK_LIM, AP_ROLL_KP,
 AP_ROLL_KD, AP_WL_HEIGHT, AP_WL_BANK, AP_ROLLOUT_DE, AP_ERR_WINDOW) = range(_k, _k + 19)
#: the gains' names in row order (checked against envs.autopilot.GAINS where it packs)
AUTOPILOT_GAINS = ("flare_height_m", "touchdown_sink_mps", "path_gain_ps", "climb_kp_radspm",
                   "climb_ki_radpm", "pitch_kp", "pitch_kd_s", "pitch_limit_rad",
                   "airspeed_kp_Nspm", "airspeed_ki_Npm", "lateral_omega_radps", "lateral_zeta",
                   "bank_limit_rad", "roll_kp", "roll_kd_s", "wings_level_height_m",
                   "wings_level_bank_rad", "rollout_elevator_rad", "error_window_m")
#: the autopilot's memory, in this order: flaring (0/1) and its four loop states
AUTOPILOT_MEMORY = ("flaring", "climb_int", "speed_int", "glide_err", "speed_err")
del _k


@jit
def _clip(x, lo, hi):
    return min(max(x, lo), hi)


@jit
def _autopilot(a, y, wind, dt, captured, mem, i):
    """Copy ``i``'s commands (elevator, aileron, thrust) from its UAV's state ``y`` (26 rows).

    The same law and arithmetic as ``envs.autopilot.Autopilot.command`` (read there); the
    loops' memory ``mem`` ``(5, N)`` (:data:`AUTOPILOT_MEMORY`) is updated in place.
    """
    r = _mat(y[16], y[17], y[18], y[19])
    c0, c1, c2 = a[AP_C], a[AP_C + 1], a[AP_C + 2]
    pz = ((y[15] + r[6] * c0) + r[7] * c1) + r[8] * c2
    h = -pz - a[AP_PLANE]
    x_p = ((y[13] + r[0] * c0) + r[1] * c1) + r[2] * c2
    y_p = ((y[14] + r[3] * c0) + r[4] * c1) + r[5] * c2
    va0, va1, va2 = y[20] - wind[0], y[21] - wind[1], y[22] - wind[2]
    speed = math.sqrt((va0 * va0 + va1 * va1) + va2 * va2)
    climb = -y[22]
    pitch = -math.asin(_clip(r[6], -1.0, 1.0))
    roll = math.atan2(r[7], r[8])
    p_rate, q_rate = y[23], y[24]
    active = a[AP_ACTIVE] != 0.0
    if active and h <= a[AP_FLARE_H]:
        mem[0, i] = 1.0
    flaring = mem[0, i] != 0.0
    sink = a[AP_SINK]
    err_h = h - (a[AP_AIM_X] - x_p) * math.tan(a[AP_GLIDE])
    if flaring:
        tau = a[AP_TAU]
        climb_cmd = -(max(h, 0.0) + a[AP_H0]) / (tau if tau > 0 else 1.0)
    else:
        climb_cmd = -sink - a[AP_PATH_GAIN] * err_h
    e_climb = climb_cmd - climb
    ff = (climb_cmd + sink) / max(a[AP_AIRSPEED], 1.0)
    theta_cmd = ((a[AP_THETA0] + ff) + a[AP_CLIMB_KP] * e_climb) + a[AP_CLIMB_KI] * mem[1, i]
    lim = a[AP_PITCH_LIM]
    theta_cmd = _clip(theta_cmd, -lim, lim)
    elevator = (a[AP_DE0] - a[AP_PITCH_KP] * (theta_cmd - pitch)) + a[AP_PITCH_KD] * q_rate
    e_speed = a[AP_AIRSPEED] - speed
    thrust = ((a[AP_THRUST_TRIM] + a[AP_MG] * ff) + a[AP_SPEED_KP] * e_speed) + \
        a[AP_SPEED_KI] * mem[2, i]
    w = a[AP_LAT_OMEGA]
    a_cmd = -w * w * y_p - 2.0 * a[AP_LAT_ZETA] * w * y[21]
    frac = _clip(h / max(a[AP_WL_HEIGHT], 1e-9), 0.0, 1.0)
    bank_lim = a[AP_WL_BANK] + (a[AP_BANK_LIM] - a[AP_WL_BANK]) * frac
    bank_lim = min(bank_lim, a[AP_BANK_LIM])
    bank_cmd = _clip(math.atan(a_cmd / a[AP_G]), -bank_lim, bank_lim)
    aileron = a[AP_ROLL_KP] * (bank_cmd - roll) - a[AP_ROLL_KD] * p_rate
    on = active and not captured
    if on:
        mem[1, i] = _clip(mem[1, i] + e_climb * dt, -2.0, 2.0)
        mem[2, i] = _clip(mem[2, i] + e_speed * dt, -5.0, 5.0)
        if h <= a[AP_ERR_WINDOW]:
            if not flaring:
                mem[3, i] = max(mem[3, i], abs(err_h))
            mem[4, i] = max(mem[4, i], abs(e_speed))
        return elevator, aileron, thrust
    if active:
        return a[AP_ROLLOUT_DE], 0.0, 0.0
    return 0.0, 0.0, a[AP_THRUST0]


@jit
def _actuate(p, act, i, u0, u1, u2, h, sc):
    """actuators.Actuators.update of copy ``i``: clip the commands, lag over ``h``."""
    lim = p[ELEV_LIM]
    de = min(max(u0, -lim), lim)
    lim = p[AIL_LIM]
    da = min(max(u1, -lim), lim)
    th = min(max(u2, 0.0), p[THRUST_MAX])
    a_s = -math.expm1(-h / p[SERVO_TAU])
    a_t = -math.expm1(-h / p[THRUST_TAU])
    act[0, i] += a_s * (de - act[0, i])
    act[1, i] += a_s * (da - act[1, i])
    act[2, i] += a_t * (th - act[2, i])
    for j in range(3):
        sc[23 + j] = act[j, i]


# ---- the simulator's step (simulator.LauncherSim.step) -----------------------------------------
# one-dimensional event records (EventLog), in this order
(E_LIFT_T, E_LIFT_V, E_LIFT_X, E_TD_T, E_TD_X, E_MISS_T, E_BOX_T, E_LATCH_T, E_UNLATCH_T,
 E_CRASH_T, E_PEAK_R, E_PEAK_BOX, E_MIN_GAP, E_STEP_PEAK) = range(14)
EVENTS_1D = ("liftoff_time_s", "liftoff_speed_mps", "liftoff_distance_m", "touchdown_time_s",
             "touchdown_distance_m", "miss_time_s", "box_contact_time_s", "latch_time_s",
             "unlatch_time_s", "crash_time_s", "peak_reaction_force_N", "peak_box_force_N",
             "min_support_gap_m", "step_peak_reaction_force_N")
# (3, N) event records
E_TD_P, E_TD_V, E_CROSS_P, E_TD_EUL, E_TD_COM = range(5)
EVENTS_3D = ("touchdown_point_s", "touchdown_velocity_s", "crossing_point_s",
             "touchdown_uav_euler_rad", "touchdown_com_s")
#: status bits returned by :func:`advance`
CHANGED, NONFINITE = 1, 2
#: batches from this size up run on all threads (numba's ``prange``); smaller ones in one
#: loop, where waking the threads would cost more than it saves
PARALLEL_FROM = 64


@jit
def _advance_copy(i, y, t, lag, phase, armed, clear, anchor_s, cool_h, cool_pitch,
                  cool_roll, cool_sums, latched, latch_anchor, latch_q0, seated, act, uav_x0,
                  ev1, ev3, P, skid, tips, platform, ground, diag, dt, nsub, motor, wind, extra,
                  ctrl_mode, ctrl, finish, scratch, status, ap_rows, ap_mem, frozen):
    """Copy ``i`` of :func:`advance` (a frozen copy is left as it is)."""
    if frozen[i]:
        status[i] = 0
        return
    w = scratch[i]
    a0, a1, sc = w[8, :NAUX], w[9, :NAUX], w[10]
    use_ctrl = ctrl_mode != CTRL_NONE
    st = 0
    p = P[i]
    ys, y1, ye = w[0], w[1], w[7]
    for k in range(26):
        ys[k] = y[k, i]
    for j in range(4):
        sc[j] = cool_h[j, i]
    for j in range(3):
        sc[4 + j] = cool_sums[j, i]
        sc[7 + j] = anchor_s[j, i]
        sc[10 + j] = latch_anchor[j, i]
        sc[17 + j] = wind[j, i]
        sc[20 + j] = extra[j, i]
    for j in range(4):
        sc[13 + j] = latch_q0[j, i]
    sc[26], sc[27] = cool_pitch[i], cool_roll[i]
    if ctrl_mode == CTRL_POSITION:
        for j in range(3):
            sc[23 + j] = ctrl[j, i]
    ph = phase[i]
    lat = latched[i]
    ti = t[i]
    lg = lag[i]
    cmd = motor[i]
    for _ in range(nsub):
        h = dt + lg
        if ctrl_mode == CTRL_COMMAND or ctrl_mode == CTRL_AUTOPILOT:
            if ctrl_mode == CTRL_AUTOPILOT:
                u0, u1, u2 = _autopilot(ap_rows[i], ys, sc[17:20], h, ph == CAPTURED, ap_mem, i)
            else:
                u0, u1, u2 = ctrl[0, i], ctrl[1, i], ctrl[2, i]
            _actuate(p, act, i, u0, u1, u2, h, sc)
        _rk4(p, ti, ys, h, y1, w, a0, a1, ph, lat, sc, use_ctrl, platform, skid, diag, cmd)
        _finish(p, y1, ph)
        # metrics of the step (at its start)
        g = min(min(a0[A_GAP], a0[A_GAP + 1]), min(a0[A_GAP + 2], a0[A_GAP + 3]))
        ev1[E_MIN_GAP][i] = min(ev1[E_MIN_GAP][i], g)
        if g <= 0.0:
            if np.isnan(ev1[E_BOX_T][i]):
                ev1[E_BOX_T][i] = ti
            ev1[E_PEAK_BOX][i] = max(ev1[E_PEAK_BOX][i], p[K_CONTACT] * max(-g, 0.0))
        if ph == CAPTURED:
            f0, f1, f2 = a0[A_REACT], a0[A_REACT + 1], a0[A_REACT + 2]
            mag = math.sqrt((f0 * f0 + f1 * f1) + f2 * f2)
            ev1[E_PEAK_R][i] = max(ev1[E_PEAK_R][i], mag)
            ev1[E_STEP_PEAK][i] = max(ev1[E_STEP_PEAK][i], mag)
        t_start = ti
        lagging = lg > 0.0
        ti = ti + h
        lg = 0.0
        theta = -1.0
        kind = 0
        if ph == ATTACHED and a1[A_PUSH] <= 0.0:
            theta, kind = _crossing(a0[A_PUSH], a1[A_PUSH]), 1
        if armed[i]:
            c1 = _clearance(p, y1, skid, platform)[0]
            if c1 <= 0.0:
                theta, kind = _crossing(clear[i], c1), 2
                c1 = np.inf
            clear[i] = c1
        else:
            clear[i] = np.inf
        if kind:
            _dense(ys, w, theta, h, ye)
            _finish(p, ye, ph)
            t0 = t_start if lagging else ti - h
            te = t0 + theta * h
            keep = True
            if kind == 1:
                ev1[E_LIFT_T][i] = te
                ev1[E_LIFT_V][i] = math.sqrt((ye[20] * ye[20] + ye[21] * ye[21])
                                             + ye[22] * ye[22])
                ev1[E_LIFT_X][i] = _uav_x(p, ye) - uav_x0[i]
                ph = FREE
            else:
                if platform:
                    jj = _clearance(p, ye, skid, platform)[1]
                    pt, vel = _point_velocity(p, ye, skid[jj, 0], skid[jj, 1], skid[jj, 2])
                else:
                    pt, vel = _point_velocity(p, ye, p[CONTACT_REL], p[CONTACT_REL + 1],
                                              p[CONTACT_REL + 2])
                inside = abs(pt[0]) <= 0.5 * p[CART_L] and abs(pt[1]) <= 0.5 * p[CART_W]
                armed[i] = False
                for j in range(3):
                    ev3[E_CROSS_P][j, i] = pt[j]
                if not inside:
                    ev1[E_MISS_T][i] = te
                    keep = False
                else:
                    ev1[E_TD_T][i] = te
                    rb = _mat(ye[16], ye[17], ye[18], ye[19])
                    eul = (math.atan2(rb[7], rb[8]), -math.asin(min(max(rb[6], -1.0), 1.0)),
                           math.atan2(rb[3], rb[0]))
                    com = _com_in_cart(p, ye)
                    for j in range(3):
                        ev3[E_TD_P][j, i] = pt[j]
                        ev3[E_TD_V][j, i] = vel[j]
                        ev3[E_TD_EUL][j, i] = eul[j]
                        ev3[E_TD_COM][j, i] = com[j]
                        anchor_s[j, i] = pt[j]
                        sc[7 + j] = pt[j]
                    ev1[E_TD_X][i] = _uav_x(p, ye) - uav_x0[i]
                    ph = CAPTURED
            if keep:
                for k in range(26):
                    y1[k] = ye[k]
                lg = ti - te
                ti = te
                st |= CHANGED
        # the latch (platform contact)
        if platform and ph == CAPTURED:
            if lat:
                f0, f1, f2 = a1[A_LATCH], a1[A_LATCH + 1], a1[A_LATCH + 2]
                if math.sqrt((f0 * f0 + f1 * f1) + f2 * f2) > p[LATCH_STRENGTH]:
                    lat = False
                    ev1[E_UNLATCH_T][i] = ti
                    st |= CHANGED
            seated_now = False
            if kind != 2 and not lat and a1[A_PADS] >= 2.0:
                rs = _mat(y1[3], y1[4], y1[5], y1[6])
                rb = _mat(y1[16], y1[17], y1[18], y1[19])
                wsf = _rot(rs, y1[10], y1[11], y1[12])
                turn = _cross(wsf[0], wsf[1], wsf[2], y1[13] - y1[0], y1[14] - y1[1],
                              y1[15] - y1[2])
                r0 = (y1[20] - y1[7]) - turn[0]
                r1 = (y1[21] - y1[8]) - turn[1]
                r2 = (y1[22] - y1[9]) - turn[2]
                ls = p[LATCH_SPEED]
                slow = ((r0 * r0 + r1 * r1) + r2 * r2) < ls * ls
                c = (rs[2] * rb[2] + rs[5] * rb[5]) + rs[8] * rb[8]
                level = math.acos(min(max(c, -1.0), 1.0)) < p[LATCH_TILT]
                seated_now = slow and level
            seated[i] = seated[i] + dt if seated_now else 0.0
            if seated_now and seated[i] >= p[LATCH_DWELL] - 1e-12:
                com = _com_in_cart(p, y1)
                q = _qmul(y1[3], -y1[4], -y1[5], -y1[6], y1[16], y1[17], y1[18], y1[19])
                for j in range(3):
                    latch_anchor[j, i] = com[j]
                    sc[10 + j] = com[j]
                for j in range(4):
                    latch_q0[j, i] = q[j]
                    sc[13 + j] = q[j]
                lat = True
                ev1[E_LATCH_T][i] = ti
                st |= CHANGED
        for k in range(26):
            ys[k] = y1[k]
    if finish:
        if lg > 0.0:  # catch up with the common time
            _rk4(p, ti, ys, lg, y1, w, a0, a1, ph, lat, sc, use_ctrl, platform, skid, diag,
                 cmd)
            _finish(p, y1, ph)
            for k in range(26):
                ys[k] = y1[k]
            ti = ti + lg
            clear[i] = _clearance(p, ys, skid, platform)[0] if armed[i] else np.inf
            lg = 0.0
        if ground and ph != CRASHED and ph != ATTACHED and (ph != CAPTURED or platform):
            if _lowest_z(ys, skid, tips) >= p[GROUND_Z]:
                ev1[E_CRASH_T][i] = ti
                ph = CRASHED
                lat = False
                for k in range(20, 26):
                    ys[k] = 0.0
                armed[i] = False
                st |= CHANGED
    for k in range(26):
        y[k, i] = ys[k]
        if not np.isfinite(ys[k]):
            st |= NONFINITE
    phase[i] = ph
    latched[i] = lat and ph == CAPTURED
    t[i] = ti
    lag[i] = lg
    status[i] = st


@jit
def advance(y, t, lag, phase, armed, clear, anchor_s, cool_h, cool_pitch, cool_roll,
            cool_sums, latched, latch_anchor, latch_q0, seated, act, uav_x0, ev1, ev3, P,
            skid, tips, platform, ground, diag, dt, nsub, motor, wind, extra, ctrl_mode,
            ctrl, finish, scratch, status, ap_rows, ap_mem, frozen):
    """Advance every copy by ``nsub`` substeps (and, with ``finish``, end the call).

    The simulator's arrays are updated in place. ``ctrl_mode``: CTRL_NONE (the papers'
    fixed controls), CTRL_COMMAND (``ctrl`` holds commands; the actuator positions ``act``
    follow them through their lags every substep), CTRL_POSITION (``ctrl`` holds the
    positions to hold) or CTRL_AUTOPILOT (the landing autopilot of rows ``ap_rows``
    ``(N, K)`` and memory ``ap_mem`` commands through the lags every substep).
    ``finish``: bring copies that stopped at an event up to the common
    time and check the ground, as the end of ``LauncherSim.step`` does. Each copy's
    :data:`CHANGED` / :data:`NONFINITE` status bits go to ``status``; ``scratch``:
    ``(N, 11, 28)`` work rows (:func:`scratch`); copies ``frozen`` are not advanced.
    """
    for i in range(y.shape[1]):
        _advance_copy(i, y, t, lag, phase, armed, clear, anchor_s, cool_h, cool_pitch,
                      cool_roll, cool_sums, latched, latch_anchor, latch_q0, seated, act,
                      uav_x0, ev1, ev3, P, skid, tips, platform, ground, diag, dt, nsub, motor,
                      wind, extra, ctrl_mode, ctrl, finish, scratch, status, ap_rows,
                      ap_mem, frozen)


if AVAILABLE:
    @njit(cache=True, error_model="numpy", parallel=True)
    def advance_parallel(y, t, lag, phase, armed, clear, anchor_s, cool_h, cool_pitch,
                         cool_roll, cool_sums, latched, latch_anchor, latch_q0, seated, act,
                         uav_x0, ev1, ev3, P, skid, tips, platform, ground, diag, dt, nsub,
                         motor, wind, extra, ctrl_mode, ctrl, finish, scratch, status,
                         ap_rows, ap_mem, frozen):
        """:func:`advance` with the copies spread over threads.

        Each copy's arithmetic is the same: the result is bit-identical to the serial loop.
        """
        for i in prange(y.shape[1]):
            _advance_copy(i, y, t, lag, phase, armed, clear, anchor_s, cool_h, cool_pitch,
                          cool_roll, cool_sums, latched, latch_anchor, latch_q0, seated, act,
                          uav_x0, ev1, ev3, P, skid, tips, platform, ground, diag, dt, nsub,
                          motor, wind, extra, ctrl_mode, ctrl, finish, scratch, status,
                          ap_rows, ap_mem, frozen)
else:  # pragma: no cover
    advance_parallel = advance


def scratch(n: int) -> np.ndarray:
    """Work rows of :func:`advance` for ``n`` copies (states, stages, by-products)."""
    return np.zeros((n, 11, 28))


# ---- a free UAV alone (prediction.predict_touchdown, LandingTask.replay_touchdown) -------------
@jit
def _uav_rhs(p, t, y, out, wind, use_ctrl, ctrl, diag_b, zero3):
    """dynamics.uav_derivative into ``out[13:26]`` of a 26-row scratch (UAV rows only)."""
    rb = _mat(y[16], y[17], y[18], y[19])
    f0, f1, f2, m0, m1, m2 = _uav_loads(p, t, y, rb, wind, zero3, use_ctrl, ctrl)
    out[13], out[14], out[15] = y[20], y[21], y[22]
    out[16], out[17], out[18], out[19] = _qrate(y[16], y[17], y[18], y[19], y[23], y[24], y[25])
    out[20], out[21], out[22] = f0 * p[INV_M_B], f1 * p[INV_M_B], f2 * p[INV_M_B]
    out[23], out[24], out[25] = _euler(p, I_B, IINV_B, diag_b, y[23], y[24], y[25], m0, m1, m2)


@jit
def _height(p, y, skid, use_skids, plane):
    """Height above the platform plane of P (or of the lowest skid), UAV rows of ``y``."""
    r = _mat(y[16], y[17], y[18], y[19])
    if use_skids:
        low = -np.inf
        for j in range(skid.shape[0]):
            low = max(low, ((y[15] + r[6] * skid[j, 0]) + r[7] * skid[j, 1])
                      + r[8] * skid[j, 2])
        return -low - plane
    c0, c1, c2 = p[CONTACT_REL], p[CONTACT_REL + 1], p[CONTACT_REL + 2]
    return -(((y[15] + r[6] * c0) + r[7] * c1) + r[8] * c2) - plane


@jit
def heights(uav, P, skid, use_skids, plane, out):
    """:func:`_height` of the UAV rows ``(13, N)``, into ``out`` ``(N,)``."""
    y = np.zeros(26)
    for i in range(uav.shape[1]):
        for k in range(13):
            y[13 + k] = uav[k, i]
        out[i] = _height(P[i], y, skid, use_skids, plane[i])


@jit
def _fly_copy(i, uav, t, live, P, skid, tips, use_skids, plane, dt, nsub, wind, diag_b,
              ctrl_mode, act, ap_rows, ap_mem, h_prev, hit, t_hit, uav_before, scratch,
              stop_below, x_max, ground, crashed, t_max):
    """Copy ``i`` of :func:`fly`."""
    if not live[i]:
        return
    p = P[i]
    w = scratch[i]
    ys, y1, sc = w[0], w[1], w[10]
    for k in range(13):
        ys[13 + k] = uav[k, i]
    for j in range(3):
        sc[17 + j] = wind[j, i]
        sc[20 + j] = 0.0
    use_ctrl = ctrl_mode != CTRL_NONE
    for j in range(3):
        sc[23 + j] = act[j, i]
    ti = t[i]
    for _ in range(nsub):
        if stop_below and h_prev[i] <= 0.0:
            live[i] = False
            break
        if ground and _lowest_z(ys, skid, tips) >= p[GROUND_Z]:
            crashed[i] = True
            live[i] = False
            break
        if x_max[i] < np.inf:
            r = _mat(ys[16], ys[17], ys[18], ys[19])
            c0, c1, c2 = p[CONTACT_REL], p[CONTACT_REL + 1], p[CONTACT_REL + 2]
            if ((ys[13] + r[0] * c0) + r[1] * c1) + r[2] * c2 > x_max[i]:
                live[i] = False
                break
        if ti >= t_max:
            break
        if ctrl_mode == CTRL_AUTOPILOT:
            u0, u1, u2 = _autopilot(ap_rows[i], ys, sc[17:20], dt, False, ap_mem, i)
            _actuate(p, act, i, u0, u1, u2, dt, sc)
        k1, k2, k3, k4, tmp = w[2], w[3], w[4], w[5], w[6]
        half = 0.5 * dt
        _uav_rhs(p, ti, ys, k1, sc[17:20], use_ctrl, sc[23:26], diag_b, sc[20:23])
        for k in range(13, 26):
            tmp[k] = k1[k] * half + ys[k]
        th_ = ti + half
        _uav_rhs(p, th_, tmp, k2, sc[17:20], use_ctrl, sc[23:26], diag_b, sc[20:23])
        for k in range(13, 26):
            tmp[k] = k2[k] * half + ys[k]
        _uav_rhs(p, th_, tmp, k3, sc[17:20], use_ctrl, sc[23:26], diag_b, sc[20:23])
        for k in range(13, 26):
            tmp[k] = k3[k] * dt + ys[k]
        _uav_rhs(p, ti + dt, tmp, k4, sc[17:20], use_ctrl, sc[23:26], diag_b, sc[20:23])
        sixth = dt / 6.0
        for k in range(13, 26):
            y1[k] = ys[k] + (((k2[k] + k3[k]) * 2.0 + k1[k]) + k4[k]) * sixth
        nrm = math.sqrt(y1[16] * y1[16] + y1[17] * y1[17] + y1[18] * y1[18]
                        + y1[19] * y1[19])
        for k in range(16, 20):
            y1[k] = y1[k] / nrm
        h1 = _height(p, y1, skid, use_skids, plane[i])
        if h1 <= 0.0 and h_prev[i] > 0.0:
            hit[i] = True
            live[i] = False
            t_hit[i] = ti
            for k in range(13):
                uav_before[k, i] = ys[13 + k]
        h_prev[i] = h1
        for k in range(13, 26):
            ys[k] = y1[k]
        ti = ti + dt
        if hit[i]:
            break
    for k in range(13):
        uav[k, i] = ys[13 + k]
    t[i] = ti


@jit
def fly(uav, t, live, P, skid, tips, use_skids, plane, dt, nsub, wind, diag_b, ctrl_mode,
        act, ap_rows, ap_mem, h_prev, hit, t_hit, uav_before, scratch, stop_below, x_max,
        ground, crashed, t_max):
    """Fly the free UAVs ``uav`` ``(13, N)`` of copies ``live`` for ``nsub`` steps of ``dt``.

    The forces, integrator and autopilot of the simulator; ``wind`` ``(3, N)`` held.
    ``h_prev``: each copy's height above the plane (:func:`_height`), updated. A copy whose
    height comes down through zero inside a step stops there: ``hit`` is set, ``t_hit``
    gets the step's start time, ``uav_before`` the rows at its start and ``uav`` those at
    its end (the caller interpolates), and ``live`` is cleared. Before each step (the
    checks of ``predict_touchdown``) a copy also stops: with ``stop_below`` when it is on or
    below the plane, with ``ground`` (and ``crashed`` set) when a skid or wing tip touches
    the ground, when P has passed ``x_max`` along the track, and (staying live) at ``t_max``.
    """
    for i in range(uav.shape[1]):
        _fly_copy(i, uav, t, live, P, skid, tips, use_skids, plane, dt, nsub, wind, diag_b,
                  ctrl_mode, act, ap_rows, ap_mem, h_prev, hit, t_hit, uav_before, scratch,
                  stop_below, x_max, ground, crashed, t_max)


if AVAILABLE:
    @njit(cache=True, error_model="numpy", parallel=True)
    def fly_parallel(uav, t, live, P, skid, tips, use_skids, plane, dt, nsub, wind, diag_b,
                     ctrl_mode, act, ap_rows, ap_mem, h_prev, hit, t_hit, uav_before, scratch,
                     stop_below, x_max, ground, crashed, t_max):
        """:func:`fly` with the copies spread over threads (bit-identical)."""
        for i in prange(uav.shape[1]):
            _fly_copy(i, uav, t, live, P, skid, tips, use_skids, plane, dt, nsub, wind,
                      diag_b, ctrl_mode, act, ap_rows, ap_mem, h_prev, hit, t_hit, uav_before,
                      scratch, stop_below, x_max, ground, crashed, t_max)
else:  # pragma: no cover
    fly_parallel = fly


# ---- the landing task's observed quantities (envs.landing: _uav_sample, _raw_obs) -------------
@jit
def uav_sample(y, P, wind, out):
    """The UAV's own quantities (``envs.landing.UAV_SAMPLE``) of every copy into ``out``.

    P in ``f``, the centre of mass's velocity, pitch, pitch rate, airspeed and angle of
    attack in the wind ``(3, N)``: ``LandingTask._uav_sample``'s arithmetic, per copy.
    """
    for i in range(y.shape[1]):
        p = P[i]
        r = _mat(y[16, i], y[17, i], y[18, i], y[19, i])
        c0, c1, c2 = p[CONTACT_REL], p[CONTACT_REL + 1], p[CONTACT_REL + 2]
        va0, va1, va2 = y[20, i] - wind[0, i], y[21, i] - wind[1, i], y[22, i] - wind[2, i]
        u_b = (r[0] * va0 + r[3] * va1) + r[6] * va2
        w_b = (r[2] * va0 + r[5] * va1) + r[8] * va2
        for k in range(3):
            out[k, i] = ((y[13 + k, i] + r[3 * k] * c0) + r[3 * k + 1] * c1) + r[3 * k + 2] * c2
            out[3 + k, i] = y[20 + k, i]
        out[6, i] = -math.asin(min(max(r[6], -1.0), 1.0))
        out[7, i] = y[24, i]
        out[8, i] = math.sqrt((va0 * va0 + va1 * va1) + va2 * va2)
        out[9, i] = math.atan2(w_b, u_b)


@jit
def landing_obs(y, P, uav, phase, latched, age, end_x, out):
    """``LandingTask._raw_obs`` of every copy, into ``out``.

    The UAV's quantities ``uav`` ``(10, N)`` (true, or the telemetry's held sample) against
    the cart's state now; rows 15-16 (the sample's age, the latch) where ``out`` has them.
    """
    for i in range(y.shape[1]):
        p = P[i]
        rs = _mat(y[3, i], y[4, i], y[5, i], y[6, i])
        off = _rot(rs, p[R_GS], p[R_GS + 1], p[R_GS + 2])
        pz = p[PLATFORM_Z]
        plat0 = (y[0, i] - off[0]) + rs[2] * pz
        plat1 = (y[1, i] - off[1]) + rs[5] * pz
        plat2 = (y[2, i] - off[2]) + rs[8] * pz
        out[0, i] = uav[0, i] - plat0
        out[1, i] = uav[1, i] - plat1
        out[2, i] = -(uav[2, i] - plat2)
        out[3, i] = uav[3, i] - y[7, i]
        out[4, i] = uav[4, i] - y[8, i]
        out[5, i] = -(uav[5, i] - y[9, i])
        for k in range(6, 10):
            out[k, i] = uav[k, i]
        out[10, i] = y[7, i]
        out[11, i] = -math.asin(min(max(rs[6], -1.0), 1.0))
        # the support gaps in the track frame (as the suspension computes them)
        x2 = y[2, i]
        r = rs
        if not _level(p):
            rf = _r_fm(p)
            x2 = _rot_t(rf, y[0, i], y[1, i], y[2, i])[2]
            r = _in_track(rf, rs)
        bz = p[BOX_Z]
        gap = np.inf
        for j in range(4):
            gap = min(gap, (-(x2 + r[8] * bz) - r[6] * p[BOX_X + j]) - r[7] * p[BOX_X + 4 + j])
        out[12, i] = gap
        out[13, i] = 1.0 if phase[i] == CAPTURED else 0.0
        out[14, i] = end_x - y[0, i]
        if out.shape[0] > 15:
            out[15, i] = age[i]
            out[16, i] = 1.0 if latched[i] else 0.0
