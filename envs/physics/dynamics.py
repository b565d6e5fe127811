"""The right-hand side of the coupled cart-UAV model: a pure function of the state.

``derivative(t, y, model, inputs, modes, out)`` writes ``dy/dt`` of the ``(26, N)`` state
``y`` into ``out`` (layout in :mod:`envs.physics.state`). It is a pure function of its
arguments: the integrator, the event handling and the ``solve_ivp`` reference all call it.

Forces and moments (docs/model.md, "Forces"), each a function below:

- gravity at each body's centre of mass;
- the linear motor: thrust along ``x_m`` (clipped to the force limit) and a vertical
  spring about the forcer gap ``h0``, at the cart origin. The forcer gap is the mean of
  the four box gaps (the gap under the cart origin for the symmetric box layout);
- levitation per box: Meissner law ``F0/4 exp(-h/lambda)``, flux trapping (lateral and
  optional vertical springs toward the cooling position, roll and pitch restoring moments
  toward the cooling attitude), damping of the box point's normal velocity, and a stiff
  one-sided contact at ``h <= 0``;
- the cart's own drag ``C_D A``;
- UAV aerodynamics in wind axes with the density law, wind as an input, fading smoothly
  to zero below ``min_airspeed_mps``; UAV thrust ``N_b0 + dN_b/dt t`` along ``x_b``;
- the capture spring-damper between the UAV's contact point P and its anchor A on the
  cart, with the relative-rotation damper.

Newton-Euler is written for each body in its own frame, so the mass matrix is block
diagonal and constant. In the attached phase the two bodies form one rigid body: the
combined centre of mass G obeys ``M a_G = F``, the rotation ``I_G dw/dt + w x I_G w =
M_G``, and each body's acceleration follows from rigid-body kinematics. The platform force
that keeps the UAV attached is reported in ``aux`` as its normal ("push") component, the
separation event function.

Restoring moments of the flux trapping are written as gradients of ``k/2 (X - X_c)^2`` with
``X = z_m . x_s`` (pitch) and ``Y = z_m . y_s`` (roll), which equal ``-sin(theta)`` and
``sin(phi)`` for a pure pitch or roll: conservative, linear for small angles, no trig.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .frames import (
    cross,
    lin3,
    matmul_t,
    quat_multiply,
    quat_rate,
    quat_to_matrix,
    rotate,
    rotate_t,
)
from .model import PhysicsModel, sym_apply
from .state import Phase
from .stateful import Stateful


@dataclass
class Inputs:
    """Inputs held constant over a physics step (all shaped per copy).

    ``motor_force_N`` is the commanded thrust (clipped to the motor limit inside the
    model); ``wind_f`` the wind velocity ``(3, N)`` in ``f`` (steady plus gusts), or
    ``None`` for calm air; ``uav_force_f`` an extra external force on the UAV's centre of
    mass ``(3, N)`` (used by the vibration case to take the UAV's weight off), or ``None``;
    ``controls`` the UAV's actuator positions ``(3, N)``: elevator [rad, trailing edge down
    positive], aileron [rad, right wing down positive] and propeller thrust [N], or
    ``None`` for the papers' UAV with fixed controls (thrust ``uav.thrust_N``).
    """

    motor_force_N: np.ndarray
    wind_f: np.ndarray | None = None
    uav_force_f: np.ndarray | None = None
    controls: np.ndarray | None = None

    def take(self, idx: np.ndarray) -> Inputs:
        """The inputs of the copies ``idx``."""
        return Inputs(
            self.motor_force_N[idx],
            None if self.wind_f is None else self.wind_f[:, idx],
            None if self.uav_force_f is None else self.uav_force_f[:, idx],
            None if self.controls is None else self.controls[:, idx],
        )


@dataclass
class Modes(Stateful):
    """Per-copy discrete state: phase, capture anchor and the suspension's cooling state.

    ``anchor_s`` is the anchor A in the cart frame (set at first contact);
    ``cool_y_m``/``cool_h_m`` are the boxes' lateral positions and gaps at cooling, shape
    ``(4, N)``; ``cool_pitch``/``cool_roll`` the values of ``X = z_m . x_s`` and
    ``Y = z_m . y_s`` at cooling; ``cool_y_sums`` = ``(sum c_i, sum b_x,i c_i, sum b_y,i c_i)``
    of the lateral cooling positions ``c_i`` (set with :meth:`set_cooling`).
    """

    STATE = ("phase", "anchor_s", "cool_y_m", "cool_h_m", "cool_pitch", "cool_roll",
             "cool_y_sums", "latched", "latch_anchor_s", "latch_q0")
    #: the masks :meth:`refresh` derives from the phase, and its cache of capture gains
    TRANSIENT = ("attached", "captured", "crashed", "any_attached", "any_captured",
                 "any_latched", "any_crashed", "captured_f", "latched_f", "_gains")

    phase: np.ndarray
    anchor_s: np.ndarray
    cool_y_m: np.ndarray
    cool_h_m: np.ndarray
    cool_pitch: np.ndarray
    cool_roll: np.ndarray
    cool_y_sums: np.ndarray
    #: platform contact: latched copies, the UAV's centre of mass in the cart frame (from the
    #: cart origin) and its attitude relative to the cart at latching
    latched: np.ndarray = None  # type: ignore[assignment]
    latch_anchor_s: np.ndarray = None  # type: ignore[assignment]
    latch_q0: np.ndarray = None  # type: ignore[assignment]
    #: the contact model of the whole batch: False the papers' capture point, True the platform
    platform: bool = False
    attached: np.ndarray = field(init=False)
    captured: np.ndarray = field(init=False)
    crashed: np.ndarray = field(init=False)
    any_attached: bool = field(init=False)
    any_captured: bool = field(init=False)
    any_latched: bool = field(init=False)
    any_crashed: bool = field(init=False)
    #: the captured and latched masks as 0/1 floats (the contact forces' factors)
    captured_f: np.ndarray = field(init=False)
    latched_f: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        n = self.phase.size
        if self.latched is None:
            self.latched = np.zeros(n, dtype=bool)
            self.latch_anchor_s = np.zeros((3, n))
            self.latch_q0 = np.zeros((4, n))
            self.latch_q0[0] = 1.0
        self.refresh()

    def refresh(self) -> None:
        """Recompute the masks after ``phase`` changed."""
        self.attached = self.phase == Phase.ATTACHED
        self.captured = self.phase == Phase.CAPTURED
        self.crashed = self.phase == Phase.CRASHED
        self.latched &= self.captured
        self.any_attached = bool(self.attached.any())
        self.any_captured = bool(self.captured.any())
        self.any_latched = bool(self.latched.any())
        self.any_crashed = bool(self.crashed.any())
        self.captured_f = self.captured.astype(float)
        self.latched_f = self.latched.astype(float)
        self._gains: tuple[Any, PhysicsModel | None] = ((), None)

    def restored(self) -> None:
        """The masks of a restored phase (``envs.physics.stateful``)."""
        self.refresh()

    def capture_gains(self, model: PhysicsModel) -> tuple[Any, Any, Any, Any]:
        """Negated capture coefficients, zero where not captured.

        ``(-k_r, -c_t, -(c_n - c_t), -c_rk)``, cached until the phases change.
        """
        gains, owner = self._gains
        if owner is not model:
            on = self.captured_f
            gains = (-model.k_r * on, -model.c_t * on, -(model.c_n - model.c_t) * on,
                     -model.c_rk * on)
            self._gains = (gains, model)
        return gains

    @classmethod
    def empty(cls, n: int, platform: bool = False) -> Modes:
        """All copies free, no anchor, cooled level at the origin."""
        return cls(
            phase=np.full(n, Phase.FREE, dtype=np.int8),
            anchor_s=np.zeros((3, n)),
            cool_y_m=np.zeros((4, n)),
            cool_h_m=np.zeros((4, n)),
            cool_pitch=np.zeros(n),
            cool_roll=np.zeros(n),
            cool_y_sums=np.zeros((3, n)),
            platform=platform,
        )

    def take(self, idx: np.ndarray) -> Modes:
        """The modes of the copies ``idx`` (copies of the arrays)."""
        return Modes(
            self.phase[idx].copy(), self.anchor_s[:, idx].copy(), self.cool_y_m[:, idx].copy(),
            self.cool_h_m[:, idx].copy(), self.cool_pitch[idx].copy(), self.cool_roll[idx].copy(),
            self.cool_y_sums[:, idx].copy(), self.latched[idx].copy(),
            self.latch_anchor_s[:, idx].copy(), self.latch_q0[:, idx].copy(), self.platform,
        )  # fmt: skip

    def set_cooling(self, idx: np.ndarray, model: PhysicsModel, lat: np.ndarray, gap: np.ndarray,
                    pitch: Any, roll: Any) -> None:
        """Field-cool copies ``idx``: box lateral positions and gaps ``(4, k)``, attitude."""
        bx, by = model.box_rel
        self.cool_y_m[:, idx] = lat
        self.cool_h_m[:, idx] = gap
        self.cool_pitch[idx] = pitch
        self.cool_roll[idx] = roll
        c = self.cool_y_m[:, idx]
        self.cool_y_sums[:, idx] = np.stack([c.sum(axis=0), (bx * c).sum(axis=0),
                                             (by * c).sum(axis=0)])

    def put(self, idx: np.ndarray, other: Modes) -> None:
        """Write ``other`` (modes of ``len(idx)`` copies) into the copies ``idx``."""
        self.phase[idx] = other.phase
        self.anchor_s[:, idx] = other.anchor_s
        self.cool_y_m[:, idx] = other.cool_y_m
        self.cool_h_m[:, idx] = other.cool_h_m
        self.cool_pitch[idx] = other.cool_pitch
        self.cool_roll[idx] = other.cool_roll
        self.cool_y_sums[:, idx] = other.cool_y_sums
        self.latched[idx] = other.latched
        self.latch_anchor_s[:, idx] = other.latch_anchor_s
        self.latch_q0[:, idx] = other.latch_q0
        self.refresh()


@dataclass
class Aux:
    """By-products of one evaluation, written when requested (all per copy)."""

    push_N: np.ndarray | None = None  #: platform force normal to the platform (attached)
    gaps_m: np.ndarray | None = None  #: (4, N) support gaps
    reaction_f: tuple[Any, Any, Any] | None = None  #: capture force on the UAV, f frame
    motor_thrust_N: Any = None  #: thrust after clipping
    #: platform contact: the normal force of each skid (k, N) and the latch's force on the UAV
    pad_N: np.ndarray | None = None
    latch_f: tuple[Any, Any, Any] | None = None


def motor_thrust(model: PhysicsModel, command_N: np.ndarray, v_track: Any) -> Any:
    """Thrust along ``x_m``: the command clipped to the force limit (and speed limit)."""
    thrust = np.minimum(np.maximum(command_N, -model.motor_limit), model.motor_limit)
    if model.has_speed_limit:
        over = (np.abs(v_track) >= model.v_max) & (thrust * v_track > 0)
        thrust = np.where(over, 0.0, thrust)
    return thrust


def box_gaps_and_lateral(model: PhysicsModel, x_m: Any, r_m: Any,
                         lateral: bool = True) -> tuple[Any, Any]:
    """Gaps ``h_i = -(z + R2 . b_i)`` and lateral positions ``y + R1 . b_i`` of the boxes.

    ``x_m``: the cart's centre of mass and ``r_m`` its attitude, both in the track frame.
    Shape ``(4, N)``. The one formula for both, used by the forces and the cooling state.
    """
    bx, by = model.box_rel
    gap = (-(x_m[2] + r_m[8] * model.box_z_rel) - r_m[6] * bx) - r_m[7] * by
    if not lateral:
        return gap, None
    lat = ((x_m[1] + r_m[5] * model.box_z_rel) + r_m[3] * bx) + r_m[4] * by
    return gap, lat


def suspension(model: PhysicsModel, x_s: Any, v_s: Any, r_s: Any, w_f: Any, modes: Modes,
               command_N: np.ndarray, aux: Aux | None) -> tuple[Any, Any]:
    """Levitation, flux trapping, box contact and linear motor: force and moment on the cart.

    Works in the track frame ``m`` (identical to ``f`` on a level track). Each box's gap,
    lateral position and normal velocity is affine in its coordinates ``b_i`` (s frame, from
    the centre of mass), so the forces that are linear in them (lateral springs, damping)
    are summed in closed form from the box-coordinate sums; only the Meissner law and the
    contact are evaluated box by box. The moment is ``sum r_i x F_i = R sum b_i F_i``.
    Returns the force and the moment about the cart's centre of mass, both in ``f``.
    """
    if model.level_track:
        r, x, v, w = r_s, x_s, v_s, w_f
    else:
        r = matmul_t(model.R_fm, r_s)
        x, v, w = rotate_t(model.R_fm, x_s), rotate_t(model.R_fm, v_s), rotate_t(model.R_fm, w_f)
    bx, by = model.box_rel
    sb = model.box_coord_sums  # (n, sum bx, sum by, sum bx^2, sum by^2, sum bx by)
    gap = box_gaps_and_lateral(model, x, r, lateral=False)[0]
    if aux is not None:
        aux.gaps_m = gap
    # Meissner law (and contact) box by box: force along -z_m
    e = np.exp(model.log_F0_box - gap * model.inv_lambda)
    if gap.min() <= 0.0:
        e += model.k_contact * np.maximum(-gap, 0.0)
    if model.has_k_z:
        e += model.k_z * (modes.cool_h_m - gap)
    t = e * bx
    ex = (t[0] + t[1]) + (t[2] + t[3])
    t = e * by
    ey = (t[0] + t[1]) + (t[2] + t[3])
    e0 = (e[0] + e[1]) + (e[2] + e[3])
    # damping of the normal velocities v_i = vc + c0 b_x,i + c1 b_y,i, in closed form
    c0 = w[0] * r[3] - w[1] * r[0]
    c1 = w[0] * r[4] - w[1] * r[1]
    vc = v[2] + (w[0] * r[5] - w[1] * r[2]) * model.box_z_rel
    cb = model.c_box
    d0 = cb * lin3(sb[0], vc, sb[1], c0, sb[2], c1)
    dx = cb * lin3(sb[1], vc, sb[3], c0, sb[5], c1)
    dy = cb * lin3(sb[2], vc, sb[5], c0, sb[4], c1)
    # lateral flux-trapping springs toward the cooling positions, in closed form
    lc = x[1] + r[5] * model.box_z_rel
    cs, ky = modes.cool_y_sums, model.k_y
    sy0 = -ky * (lin3(sb[0], lc, sb[1], r[3], sb[2], r[4]) - cs[0])
    sy1 = -ky * (lin3(sb[1], lc, sb[3], r[3], sb[5], r[4]) - cs[1])
    sy2 = -ky * (lin3(sb[2], lc, sb[5], r[3], sb[4], r[4]) - cs[2])
    # normal force sums along +z_m: sum F, sum b_x F, sum b_y F (sum b_z F = b_z sum F)
    sz0 = -(e0 + d0)
    sz1 = -(ex + dx)
    sz2 = -(ey + dy)
    bz = model.box_z_rel
    # moment about the centre of mass: sum r_i x (0, fy_i, fz_i) with r_i = R b_i
    pz_x = lin3(r[0], sz1, r[1], sz2, r[2] * bz, sz0)
    pz_y = lin3(r[3], sz1, r[4], sz2, r[5] * bz, sz0)
    py_x = lin3(r[0], sy1, r[1], sy2, r[2] * bz, sy0)
    py_z = lin3(r[6], sy1, r[7], sy2, r[8] * bz, sy0)

    # linear motor at the cart origin: thrust along x_m, vertical spring about h0
    thrust = motor_thrust(model, command_N, v[0])
    if aux is not None:
        aux.motor_thrust_N = thrust
    h_forcer = (-(x[2] + r[8] * model.box_mean[2]) - r[6] * model.box_mean[0]) - r[7] * \
        model.box_mean[1]
    spring = model.k_Ns * (h_forcer - model.h0)  # along +z_m
    force = (thrust, sy0, sz0 + spring)
    # flux-trapping roll and pitch restoring moments about x_m and y_m (gradients of
    # k/2 (X - X_c)^2 with X = z_m . x_s = R20 and Y = z_m . y_s = R21)
    kp = -model.k_pitch * (r[6] - modes.cool_pitch)
    kr = -model.k_roll * (r[7] - modes.cool_roll)
    moment = (
        (pz_y - py_z) + (kp * r[3] + kr * r[4]),
        -pz_x - (kp * r[0] + kr * r[1]),
        py_x,
    )
    if model.cart_offset:
        arm = rotate(r, tuple(-c for c in model.r_gs))  # cart origin from the CoM
        f_mot = (thrust, 0.0, spring)
        moment = tuple(a + b for a, b in zip(moment, cross(arm, f_mot), strict=True))
    if not model.level_track:
        force, moment = rotate(model.R_fm, force), rotate(model.R_fm, moment)
    return force, moment


def air_density(model: PhysicsModel, height_m: Any) -> Any:
    """Density law of P1: ``rho0 (1 - H / 44300)^4.256``, ``H`` above sea level.

    Evaluated by its binomial series in ``x = H / 44300`` to degree 8 (Horner): relative
    error below 1e-14 up to 4.4 km and 3e-12 at 8.9 km, at under half the cost of ``pow``.
    """
    x = (model.altitude0 + height_m) * (1.0 / model.rho_scale)
    c = model.rho_series
    r = c[8] * x + c[7]
    for k in range(6, -1, -1):
        r = r * x + c[k]
    return r


def aerodynamics(model: PhysicsModel, v_air_b: tuple[Any, Any, Any], w_b: tuple[Any, Any, Any],
                 rho: Any, controls: np.ndarray | None = None) -> tuple[Any, Any]:
    """UAV aerodynamic force and moment in body axes, about the ``b`` origin.

    Lift and drag act in wind axes (lift normal to the airflow in the body x-z plane, drag
    against it, side force along the wind y axis). The coefficients use the flow angles
    ``alpha = asin(w / V_xz)`` and ``beta = asin(v / V)`` held at ``+-stall_alpha_rad``;
    below ``min_airspeed_mps`` everything fades to zero with a smoothstep in ``V``.
    ``controls`` (elevator, aileron, thrust rows) add ``C_L_de de`` and ``C_m_de de`` to lift
    and pitching moment and ``C_l_da da``, ``C_n_da da`` to roll and yaw; ``None`` leaves
    the papers' fixed-control coefficients untouched.
    """
    u, v, w = v_air_b
    uw2 = u * u + w * w
    v2 = uw2 + v * v
    speed = np.sqrt(v2)
    v_xz = np.sqrt(uw2)
    inv_v = 1.0 / np.maximum(speed, model.v_min)
    inv_vxz = 1.0 / np.maximum(v_xz, 1e-9)
    lim = model.sin_stall
    alpha = np.arcsin(np.minimum(np.maximum(w * inv_vxz, -lim), lim))
    beta = np.arcsin(np.minimum(np.maximum(v * inv_v, -lim), lim))
    qs = (model.half_S * rho) * v2  # dynamic pressure times wing area
    if np.min(speed) < model.v_min:  # fade out below the minimum airspeed (smoothstep)
        fade = np.minimum(speed * model.inv_v_min, 1.0)
        qs = qs * (fade * fade * (3.0 - 2.0 * fade))
    cl = model.CL0 + model.CLa * alpha
    if controls is not None:
        cl = cl + model.CLde * controls[0]
    cd = model.CD0 + model.k_ind * cl * cl if model.has_induced else model.CD0
    p, q, r = w_b
    cm = (model.Cm0 + model.Cma * alpha) + model.Cmq_half_c * (q * inv_v)
    c_roll = model.Clb * beta + model.Clp_half_b * (p * inv_v)
    c_yaw = model.Cnb * beta + model.Cnr_half_b * (r * inv_v)
    if controls is not None:
        cm = cm + model.Cmde * controls[0]
        c_roll = c_roll + model.Clda * controls[1]
        c_yaw = c_yaw + model.Cnda * controls[1]
    # unit vectors: drag -v/V; lift (w, 0, -u)/V_xz; side (-u v, V_xz^2, -w v)/(V_xz V)
    lift = (qs * cl) * inv_vxz
    drag = (qs * cd) * inv_v
    side = (qs * model.CYb) * (beta * inv_v)
    side_xz = (side * inv_vxz) * v
    force = (
        lift * w - (drag + side_xz) * u,
        side * v_xz - drag * v,
        -(lift * u) - (drag + side_xz) * w,
    )
    qsb = qs * model.span
    moment = (qsb * c_roll, (qs * model.chord) * cm, qsb * c_yaw)
    return force, moment


def capture(model: PhysicsModel, x_s: Any, v_s: Any, r_s: Any, w_s_f: Any, x_b: Any, v_b: Any,
            r_b: Any, w_b_f: Any, anchor_s: np.ndarray,
            gains: tuple[Any, Any, Any, Any]) -> tuple[Any, Any, Any, Any]:
    """Capture spring-damper between the contact point P (UAV) and the anchor A (cart).

    ``gains``: the negated spring, tangential and normal damping and rotational damping
    coefficients per copy (zero for copies that are not captured). The damping is
    ``-(c_t dv + (c_n - c_t) (z_s . dv) z_s)`` with ``dv`` the relative velocity of P and A.
    Returns the force on the UAV (``f``), the moment on the UAV about its centre of mass
    (``f``), the arm of A from the cart's centre of mass (``f``) and the rotational-damper
    moment on the UAV (``f``). The cart receives the opposite force at A and the opposite
    damper moment.
    """
    if model.cart_offset:
        a_rel = (anchor_s[0] - model.r_gs[0], anchor_s[1] - model.r_gs[1],
                 anchor_s[2] - model.r_gs[2])
    else:
        a_rel = (anchor_s[0], anchor_s[1], anchor_s[2])
    arm_a = rotate(r_s, a_rel)
    arm_p = rotate(r_b, model.contact_rel)
    v_a = cross(w_s_f, arm_a)
    v_p = cross(w_b_f, arm_p)
    d = tuple(x_b[i] + arm_p[i] - x_s[i] - arm_a[i] for i in range(3))
    dv = tuple(v_b[i] + v_p[i] - v_s[i] - v_a[i] for i in range(3))
    k, ct, cnt, crk = gains
    zn = cnt * (r_s[2] * dv[0] + r_s[5] * dv[1] + r_s[8] * dv[2])
    force = (k * d[0] + ct * dv[0] + zn * r_s[2], k * d[1] + ct * dv[1] + zn * r_s[5],
             k * d[2] + ct * dv[2] + zn * r_s[8])
    rot = tuple(crk * (w_b_f[i] - w_s_f[i]) for i in range(3))
    return force, cross(arm_p, force), arm_a, rot


def platform_contact(model: PhysicsModel, x_s: Any, v_s: Any, r_s: Any, w_s_f: Any, x_b: Any,
                     v_b: Any, r_b: Any, w_b_f: Any, on: np.ndarray
                     ) -> tuple[Any, Any, Any, np.ndarray]:
    """The platform's contact with the UAV's skid pads (contact model ``platform``).

    Each skid point j below the platform's surface by ``d`` (on the platform: the support
    fades to zero over ``platform_edge_m`` at its edges and ``platform_depth_m`` below its
    surface, where a point is under the cart) feels the one-sided Hunt-Crossley
    normal force ``k d (1 + 1.5 alpha d')`` (no jump at first contact: zero at ``d = 0``) and
    regularised Coulomb friction ``-mu F_n v_t / sqrt(v_t^2 + v0^2)`` against its sliding
    velocity over the platform. ``on``: copies whose contact is active (float mask).
    Returns the force on the UAV (``f``), the moment on the UAV about its centre of mass
    (``f``), the moment of the opposite forces on the cart about the cart's centre of mass
    (``f``) and the normal force of each point ``(k, N)``.
    """
    sx, sy, sz = model.skid_rel
    arm = tuple(r_b[3 * i] * sx + r_b[3 * i + 1] * sy + r_b[3 * i + 2] * sz for i in range(3))
    p = tuple(x_b[i] + arm[i] for i in range(3))  # (k, N) points in f
    if model.cart_offset:
        off = rotate(r_s, model.r_gs)
        o = tuple(x_s[i] - off[i] for i in range(3))
    else:
        o = x_s
    d = tuple(p[i] - o[i] for i in range(3))
    ps = tuple(r_s[i] * d[0] + r_s[3 + i] * d[1] + r_s[6 + i] * d[2] for i in range(3))
    depth = np.maximum(ps[2] - model.platform_z, 0.0)
    # the support fades over platform_edge_m at the platform's edges and at platform_depth_m
    # below its surface (a point that deep is under the cart, not on the platform)
    support = np.clip((0.5 * model.cart_length - np.abs(ps[0])) * model.inv_edge, 0.0, 1.0) * \
        np.clip((0.5 * model.cart_width - np.abs(ps[1])) * model.inv_edge, 0.0, 1.0) * \
        np.clip((model.platform_depth - depth) * model.inv_edge, 0.0, 1.0)
    ac = tuple(p[i] - x_s[i] for i in range(3))  # from the cart's centre of mass
    v_p = cross(w_b_f, arm)
    v_c = cross(w_s_f, ac)
    dv = tuple(v_b[i] + v_p[i] - v_s[i] - v_c[i] for i in range(3))
    dvs = tuple(r_s[i] * dv[0] + r_s[3 + i] * dv[1] + r_s[6 + i] * dv[2] for i in range(3))
    fn = np.maximum(model.k_pad * depth * (1.0 + model.hc_pad * dvs[2]), 0.0) * support * on
    slip = model.mu * fn / np.sqrt(dvs[0] * dvs[0] + dvs[1] * dvs[1] + model.v_slip2)
    fs = (-slip * dvs[0], -slip * dvs[1], -fn)  # on the UAV, cart frame
    f = tuple(r_s[3 * i] * fs[0] + r_s[3 * i + 1] * fs[1] + r_s[3 * i + 2] * fs[2]
              for i in range(3))  # (k, N) in f
    m_b = cross(arm, f)
    m_c = cross(ac, f)
    total = tuple(f[i].sum(axis=0) for i in range(3))
    return (total, tuple(m_b[i].sum(axis=0) for i in range(3)),
            tuple(-m_c[i].sum(axis=0) for i in range(3)), fn)


def latch(model: PhysicsModel, modes: Modes, x_s: Any, v_s: Any, r_s: Any, q_s: Any, w_s_f: Any,
          x_b: Any, v_b: Any, q_b: Any, w_b_f: Any) -> tuple[Any, Any, Any]:
    """The latch holding a latched UAV on the platform where it latched.

    A hook, not a second pad: along and across the platform a spring-damper between the
    UAV's centre of mass and the cart point it latched at (``latch_anchor_s``); normal to
    the platform it only pulls the UAV back down when it rises above that point (the pads
    carry it when it presses down, so latching adds nothing to the impact); and a
    rotational spring-damper about the platform's normal and its long axis (yaw and roll)
    toward the relative attitude at latching (``latch_q0``), pitch being the pads'. Zero
    for copies that are not latched. Returns the force on the UAV at its centre of mass
    (``f``), the moment on the UAV (``f``) and the moment of the opposite force and moment
    on the cart about the cart's centre of mass (``f``).
    """
    on = modes.latched_f
    a = modes.latch_anchor_s
    if model.cart_offset:
        a = (a[0] - model.r_gs[0], a[1] - model.r_gs[1], a[2] - model.r_gs[2])
    arm = rotate(r_s, (a[0], a[1], a[2]))  # the anchor from the cart's centre of mass
    v_t = cross(w_s_f, arm)
    d = tuple(x_b[i] - x_s[i] - arm[i] for i in range(3))
    dv = tuple(v_b[i] - v_s[i] - v_t[i] for i in range(3))
    k, c = model.k_latch * on, model.c_latch * on
    d_s, dv_s = rotate_t(r_s, d), rotate_t(r_s, dv)  # in the cart frame
    fs = [-k * d_s[i] - c * dv_s[i] for i in range(3)]
    fs[2] = np.maximum(fs[2], 0.0)  # z down: only a pull back toward the platform
    f = rotate(r_s, (fs[0], fs[1], fs[2]))
    q_rel = quat_multiply((q_s[0], -q_s[1], -q_s[2], -q_s[3]), q_b)
    q0 = modes.latch_q0
    q_err = quat_multiply(q_rel, (q0[0], -q0[1], -q0[2], -q0[3]))
    sgn = np.where(q_err[0] < 0.0, -2.0, 2.0)
    w_rel = rotate_t(r_s, tuple(w_b_f[i] - w_s_f[i] for i in range(3)))
    kr, cr = model.k_latch_rot * on, model.c_latch_rot * on
    ms = (-kr * sgn * q_err[1] - cr * w_rel[0], 0.0 * on, -kr * sgn * q_err[3] - cr * w_rel[2])
    m = rotate(r_s, ms)
    m_cart = cross(arm, f)
    return f, m, tuple(-m_cart[i] - m[i] for i in range(3))


def uav_loads(model: PhysicsModel, t: Any, x_b: Any, v_b: Any, w_b: Any, r_b: Any,
              wind: Any, extra_f: Any, controls: np.ndarray | None = None) -> tuple[Any, Any]:
    """Gravity, aerodynamics, thrust and an external force on the UAV.

    The thrust is the actuator's (``controls[2]``) when controls are given, else the
    parameter set's ``N_b0 + dN_b/dt t``. Returns the force (``f`` frame) and the moment
    about the centre of mass (``b`` frame).
    """
    if model.uav_offset:
        arm_ref = rotate(r_b, tuple(-c for c in model.r_gb))  # b origin from CoM, f
        v_ref = tuple(a + b for a, b in zip(v_b, cross(rotate(r_b, w_b), arm_ref), strict=True))
        height = -(x_b[2] + arm_ref[2])
    else:
        v_ref, height = v_b, -x_b[2]
    v_air = v_ref if wind is None else (v_ref[0] - wind[0], v_ref[1] - wind[1], v_ref[2] - wind[2])
    f_aero, m_b = aerodynamics(model, rotate_t(r_b, v_air), w_b, air_density(model, height),
                               controls)
    if controls is not None:
        f_aero = (f_aero[0] + controls[2], f_aero[1], f_aero[2])
    elif model.has_thrust:
        thrust = model.thrust0 + model.thrust_rate * t if model.has_thrust_rate else model.thrust0
        f_aero = (f_aero[0] + thrust, f_aero[1], f_aero[2])
    if model.uav_offset:
        m_b = tuple(a + b for a, b in zip(
            m_b, cross(tuple(-c for c in model.r_gb), f_aero), strict=True))
    fb = rotate(r_b, f_aero)
    f_b = (fb[0], fb[1], fb[2] + model.m_b * model.g)
    if extra_f is not None:
        f_b = (f_b[0] + extra_f[0], f_b[1] + extra_f[1], f_b[2] + extra_f[2])
    return f_b, m_b


def uav_derivative(t: Any, y: np.ndarray, model: PhysicsModel, wind: Any,
                   out: np.ndarray, controls: np.ndarray | None = None) -> np.ndarray:
    """``dy/dt`` of a free UAV alone, ``y`` the UAV rows ``(13, N)`` (same forces as above)."""
    x_b, q_b = (y[0], y[1], y[2]), (y[3], y[4], y[5], y[6])
    v_b, w_b = (y[7], y[8], y[9]), (y[10], y[11], y[12])
    r_b = quat_to_matrix(q_b)
    f_b, m_b = uav_loads(model, t, x_b, v_b, w_b, r_b, wind, None, controls)
    out[0:3] = y[7:10]
    for i, r in enumerate((*quat_rate(q_b, w_b), *(f * model.inv_m_b for f in f_b),
                           *euler_rates(model.I_b, model.Iinv_b, w_b, m_b))):
        out[3 + i] = r
    return out


def euler_rates(inertia: tuple[Any, ...], inverse: tuple[Any, ...], w: Any, moment: Any) -> Any:
    """Euler's equations ``dw/dt = I^-1 (M - w x I w)`` in the body frame.

    ``inertia``/``inverse``: six symmetric components (xx, yy, zz, xy, xz, yz); a diagonal
    inertia (constant zero products) uses ``w x I w = ((Izz - Iyy) wy wz, ...)``.
    """
    if all(isinstance(c, float) and c == 0.0 for c in inertia[3:]):
        ixx, iyy, izz = inertia[:3]
        gyro = ((izz - iyy) * (w[1] * w[2]), (ixx - izz) * (w[2] * w[0]),
                (iyy - ixx) * (w[0] * w[1]))
    else:
        gyro = cross(w, sym_apply(inertia, w))
    return sym_apply(inverse, (moment[0] - gyro[0], moment[1] - gyro[1], moment[2] - gyro[2]))


def derivative(t: Any, y: np.ndarray, model: PhysicsModel, inputs: Inputs, modes: Modes,
               out: np.ndarray, aux: Aux | None = None) -> np.ndarray:
    """Write ``dy/dt`` of the ``(26, N)`` state ``y`` at times ``t`` (``(N,)`` or float)."""
    # ---- cart kinematics ----------------------------------------------------------------
    x_s = (y[0], y[1], y[2])
    q_s = (y[3], y[4], y[5], y[6])
    v_s = (y[7], y[8], y[9])
    w_s = (y[10], y[11], y[12])
    r_s = quat_to_matrix(q_s)
    w_s_f = rotate(r_s, w_s)

    # ---- UAV kinematics -----------------------------------------------------------------
    x_b = (y[13], y[14], y[15])
    q_b = (y[16], y[17], y[18], y[19])
    v_b = (y[20], y[21], y[22])
    w_b = (y[23], y[24], y[25])
    r_b = quat_to_matrix(q_b)

    # ---- cart forces ----------------------------------------------------------------------
    f_s, m_s = suspension(model, x_s, v_s, r_s, w_s_f, modes, inputs.motor_force_N, aux)
    wind = inputs.wind_f
    va_s = v_s if wind is None else (v_s[0] - wind[0], v_s[1] - wind[1], v_s[2] - wind[2])
    drag_s = -model.cart_drag * np.sqrt(va_s[0] ** 2 + va_s[1] ** 2 + va_s[2] ** 2)
    f_s = (f_s[0] + drag_s * va_s[0], f_s[1] + drag_s * va_s[1],
           f_s[2] + drag_s * va_s[2] + model.m_s * model.g)

    # ---- UAV forces ----------------------------------------------------------------------
    f_b, m_b = uav_loads(model, t, x_b, v_b, w_b, r_b, wind, inputs.uav_force_f,
                         inputs.controls)

    # ---- platform contact and latch (contact model "platform") -------------------------------
    if modes.any_captured and modes.platform:
        w_b_f = rotate(r_b, w_b)
        f_r, m_r, m_c, pads = platform_contact(model, x_s, v_s, r_s, w_s_f, x_b, v_b, r_b, w_b_f,
                                               modes.captured_f)
        if modes.any_latched:
            f_l, m_l, m_cl = latch(model, modes, x_s, v_s, r_s, q_s, w_s_f, x_b, v_b, q_b,
                                   w_b_f)
            f_r = tuple(f_r[i] + f_l[i] for i in range(3))
            m_r = tuple(m_r[i] + m_l[i] for i in range(3))
            m_c = tuple(m_c[i] + m_cl[i] for i in range(3))
        f_b = (f_b[0] + f_r[0], f_b[1] + f_r[1], f_b[2] + f_r[2])
        f_s = (f_s[0] - f_r[0], f_s[1] - f_r[1], f_s[2] - f_r[2])
        m_s = (m_s[0] + m_c[0], m_s[1] + m_c[1], m_s[2] + m_c[2])
        m_b = tuple(a + b for a, b in zip(m_b, rotate_t(r_b, m_r), strict=True))
        if aux is not None:
            aux.reaction_f = f_r
            aux.pad_N = pads
            aux.latch_f = f_l if modes.any_latched else None
    # ---- capture spring-damper ------------------------------------------------------------
    elif modes.any_captured:
        w_b_f = rotate(r_b, w_b)
        f_r, m_r, arm_a, rot = capture(model, x_s, v_s, r_s, w_s_f, x_b, v_b, r_b, w_b_f,
                                       modes.anchor_s, modes.capture_gains(model))
        m_cart = cross(arm_a, f_r)
        f_b = (f_b[0] + f_r[0], f_b[1] + f_r[1], f_b[2] + f_r[2])
        f_s = (f_s[0] - f_r[0], f_s[1] - f_r[1], f_s[2] - f_r[2])
        m_s = (m_s[0] - m_cart[0] - rot[0], m_s[1] - m_cart[1] - rot[1],
               m_s[2] - m_cart[2] - rot[2])
        m_b = tuple(a + b for a, b in zip(m_b, rotate_t(r_b, (m_r[0] + rot[0], m_r[1] + rot[1],
                                                              m_r[2] + rot[2])), strict=True))
        if aux is not None:
            aux.reaction_f = f_r
    elif aux is not None:
        aux.reaction_f = None
        aux.pad_N = None
        aux.latch_f = None

    # ---- Newton-Euler, free bodies -----------------------------------------------------------
    inv_ms, inv_mb = model.inv_m_s, model.inv_m_b
    for i in range(3):
        np.multiply(f_s[i], inv_ms, out=out[7 + i])
        np.multiply(f_b[i], inv_mb, out=out[20 + i])
    dw_s = euler_rates(model.I_s, model.Iinv_s, w_s, rotate_t(r_s, m_s))
    dw_b = euler_rates(model.I_b, model.Iinv_b, w_b, m_b)

    # ---- attached phase: one rigid body about the combined centre of mass -------------------
    if modes.any_attached:
        att = modes.attached
        f_tot = (f_s[0] + f_b[0], f_s[1] + f_b[1], f_s[2] + f_b[2])
        a_g = (f_tot[0] * model.inv_M, f_tot[1] * model.inv_M, f_tot[2] * model.inv_M)
        sep = (x_s[0] - x_b[0], x_s[1] - x_b[1], x_s[2] - x_b[2])
        r_sg = (model.frac_b * sep[0], model.frac_b * sep[1], model.frac_b * sep[2])
        r_bg = (-model.frac_s * sep[0], -model.frac_s * sep[1], -model.frac_s * sep[2])
        m_b_f = rotate(r_b, m_b)
        c_s, c_b = cross(r_sg, f_s), cross(r_bg, f_b)
        m_g = rotate_t(r_s, tuple(m_s[i] + m_b_f[i] + c_s[i] + c_b[i] for i in range(3)))
        dw_g = euler_rates(model.I_G, model.Iinv_G, w_s, m_g)
        alpha_f = rotate(r_s, dw_g)
        cen_s = cross(w_s_f, cross(w_s_f, r_sg))
        cen_b = cross(w_s_f, cross(w_s_f, r_bg))
        tan_s, tan_b = cross(alpha_f, r_sg), cross(alpha_f, r_bg)
        a_s_att = tuple(a_g[i] + tan_s[i] + cen_s[i] for i in range(3))
        a_b_att = tuple(a_g[i] + tan_b[i] + cen_b[i] for i in range(3))
        c, s = model.mount_cos, model.mount_sin
        dw_b_att = (c * dw_g[0] - s * dw_g[2], dw_g[1], s * dw_g[0] + c * dw_g[2])
        if aux is not None:
            # platform force on the UAV, and its component along the platform normal -z_s
            plat = tuple(model.m_b * a_b_att[i] - f_b[i] for i in range(3))
            aux.push_N = -(plat[0] * r_s[2] + plat[1] * r_s[5] + plat[2] * r_s[8])
        for i in range(3):
            np.copyto(out[7 + i], a_s_att[i], where=att)
            np.copyto(out[20 + i], a_b_att[i], where=att)
        dw_s = tuple(np.where(att, dw_g[i], dw_s[i]) for i in range(3))
        dw_b = tuple(np.where(att, dw_b_att[i], dw_b[i]) for i in range(3))
    elif aux is not None:
        aux.push_N = None

    # ---- assemble (accelerations are already in out[7:10] and out[20:23]) ------------------
    out[0:3] = y[7:10]
    out[13:16] = y[20:23]
    for rows, vals in ((range(3, 7), quat_rate(q_s, w_s)), (range(10, 13), dw_s),
                       (range(16, 20), quat_rate(q_b, w_b)), (range(23, 26), dw_b)):
        for i, r in zip(rows, vals, strict=True):
            out[i] = r
    if modes.any_crashed:  # a UAV on the ground lies still
        out[13:26, modes.crashed] = 0.0
    return out
