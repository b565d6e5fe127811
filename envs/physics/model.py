"""Derived per-copy constants of the launcher model, computed once from the parameters.

:class:`PhysicsModel` turns a :class:`~envs.physics.params.BatchParams` into the numbers
the right-hand side needs (inverse masses and inertias, the combined rigid body of the
attached phase, box positions relative to the centre of mass, ...). Each is a Python float
when all copies share it, or an ``(N,)`` array; per-box quantities have shape ``(4, 1)``
so that they broadcast against ``(N,)`` into ``(4, N)``.

Flags such as :attr:`PhysicsModel.level_track` let the right-hand side skip work that is
zero for every copy (Python-level branches, never per copy).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .frames import axis_rotation, matmul
from .params import BatchParams, LauncherParams

SYM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def _sym6(mat: np.ndarray) -> tuple[Any, ...]:
    """Six components (xx, yy, zz, xy, xz, yz) of symmetric ``(..., 3, 3)`` matrices.

    A component that is zero for every copy becomes the float ``0.0`` so that
    :func:`sym_apply` can skip it.
    """
    out = []
    for i, j in SYM:
        c = mat[..., i, j]
        if np.ndim(c) == 0 or np.all(c == c.flat[0]):
            out.append(float(np.ravel(c)[0]))
        else:
            out.append(np.ascontiguousarray(c))
    return tuple(out)


def _sym6_from_rows(rows: list[list[Any]]) -> tuple[Any, ...]:
    """Six symmetric components from a nested 3x3 list of floats or arrays."""
    out = []
    for i, j in SYM:
        c = rows[i][j]
        arr = np.asarray(c, dtype=float)
        out.append(float(arr.flat[0]) if arr.ndim == 0 or np.all(arr == arr.flat[0]) else arr)
    return tuple(out)


def _inverse3(a: list[list[Any]]) -> list[list[Any]]:
    """Inverse of a 3x3 matrix (nested lists of floats or arrays) by its adjugate."""
    cof = [[None] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(3):
            r = [k for k in range(3) if k != i]
            c = [k for k in range(3) if k != j]
            minor = a[r[0]][c[0]] * a[r[1]][c[1]] - a[r[0]][c[1]] * a[r[1]][c[0]]
            cof[i][j] = minor if (i + j) % 2 == 0 else -minor
    det = a[0][0] * cof[0][0] + a[0][1] * cof[0][1] + a[0][2] * cof[0][2]
    inv_det = 1.0 / det
    return [[cof[j][i] * inv_det for j in range(3)] for i in range(3)]


def sym_apply(s: tuple[Any, ...], v: tuple[Any, Any, Any]) -> tuple[Any, Any, Any]:
    """``S v`` for a symmetric matrix given by :func:`_sym6` components; zeros are skipped."""
    xx, yy, zz, xy, xz, yz = s
    x, y, z = v

    def term(c: Any, a: Any) -> Any:
        return None if isinstance(c, float) and c == 0.0 else c * a

    def add(*terms: Any) -> Any:
        acc = None
        for t in terms:
            if t is not None:
                acc = t if acc is None else acc + t
        return 0.0 * x if acc is None else acc

    return (
        add(term(xx, x), term(xy, y), term(xz, z)),
        add(term(xy, x), term(yy, y), term(yz, z)),
        add(term(xz, x), term(yz, y), term(zz, z)),
    )


def _nonzero(v: Any) -> bool:
    return bool(np.any(np.asarray(v) != 0.0))


class PhysicsModel:
    """Everything the right-hand side needs, derived from per-copy parameters."""

    TRANSIENT = ("_takes",)  # the kept sub-models of :meth:`take` (envs.physics.stateful)

    def __init__(self, bp: BatchParams):
        self.params = bp
        self.num_copies = bp.num_copies
        p: LauncherParams = bp.base
        g = bp.__getitem__

        # ---- environment -------------------------------------------------------------
        self.g = g("environment.gravity_mps2")
        self.rho0 = g("environment.sea_level_density_kgpm3")
        self.rho_scale = g("environment.density_height_scale_m")
        self.rho_exp = g("environment.density_exponent")
        self.altitude0 = g("environment.launcher_altitude_m")
        incl, tilt = g("environment.track_inclination_rad"), g("environment.track_tilt_rad")
        self.level_track = not (_nonzero(incl) or _nonzero(tilt))
        # m -> f: first the inclination about y, then the tilt about x (both small)
        self.R_fm = matmul(axis_rotation("y", incl), axis_rotation("x", tilt))
        self.rho_ground = self.rho0 * (1.0 - self.altitude0 / self.rho_scale) ** self.rho_exp
        # binomial series of rho0 (1 - x)^n: c_k = rho0 C(n, k) (-1)^k
        coef = [self.rho0]
        for k in range(1, 9):
            coef.append(coef[-1] * (self.rho_exp - k + 1) / k * -1.0)
        self.rho_series = tuple(coef)

        # ---- cart --------------------------------------------------------------------
        self.m_s = g("cart.mass_kg")
        self.inv_m_s = 1.0 / self.m_s
        inertia_s = np.asarray(p.cart.inertia_kgm2)
        self.I_s = _sym6(inertia_s)
        self.Iinv_s = _sym6(np.linalg.inv(inertia_s))
        self.r_gs = tuple(float(c) for c in p.cart.com_offset_m)
        self.cart_offset = _nonzero(self.r_gs)
        boxes = np.asarray(p.cart.box_positions_m)
        self.box_z = float(boxes[0, 2])
        rel = boxes - np.asarray(self.r_gs)
        self.box_z_rel = float(rel[0, 2])
        self.box_rel = (rel[:, 0].reshape(4, 1).copy(), rel[:, 1].reshape(4, 1).copy())
        self.box_mean = tuple(float(c) for c in rel.mean(axis=0))
        bxs, bys = rel[:, 0], rel[:, 1]
        self.box_coord_sums = (4.0, float(bxs.sum()), float(bys.sum()), float(bxs @ bxs),
                               float(bys @ bys), float(bxs @ bys))
        self.cart_length = p.cart.length_m
        self.cart_width = p.cart.width_m
        self.cart_drag = 0.5 * self.rho_ground * g("cart.drag_area_m2")

        # ---- levitation --------------------------------------------------------------
        self.F0_box = g("levitation.meissner_force_N") / 4.0
        self.log_F0_box = np.log(self.F0_box)
        self.inv_lambda = 1.0 / g("levitation.decay_length_m")
        self.c_box = g("levitation.damping_Nspm") / 4.0
        self.k_y = g("levitation.lateral_stiffness_per_box_Npm")
        self.k_z = g("levitation.vertical_stiffness_per_box_Npm")
        self.has_k_z = _nonzero(self.k_z)
        self.k_roll = g("levitation.roll_stiffness_Nmprad")
        self.k_pitch = g("levitation.pitch_stiffness_Nmprad")
        self.k_contact = g("levitation.contact_stiffness_per_box_Npm")

        # ---- motor -------------------------------------------------------------------
        self.motor_limit = g("motor.force_limit_N")
        self.k_Ns = g("motor.vertical_stiffness_Npm")
        self.h0 = g("motor.equilibrium_gap_m")
        self.v_max = g("motor.speed_limit_mps")
        self.has_speed_limit = bool(np.any(np.isfinite(self.v_max)))

        # ---- UAV ---------------------------------------------------------------------
        self.m_b = g("uav.mass_kg")
        self.inv_m_b = 1.0 / self.m_b
        inertia_b = np.asarray(p.uav.inertia_kgm2)
        self.I_b = _sym6(inertia_b)
        self.Iinv_b = _sym6(np.linalg.inv(inertia_b))
        self.S = g("uav.wing_area_m2")
        self.span = g("uav.span_m")
        self.chord = g("uav.chord_m")
        self.r_gb = tuple(float(c) for c in p.uav.com_offset_m)
        self.uav_offset = _nonzero(self.r_gb)
        self.mount = tuple(float(c) for c in p.uav.mount_position_m)
        pitch = np.asarray(g("uav.mount_pitch_rad"), dtype=float)
        self.mount_pitch = g("uav.mount_pitch_rad")
        self.mount_cos = np.cos(pitch) if pitch.ndim else float(np.cos(pitch))
        self.mount_sin = np.sin(pitch) if pitch.ndim else float(np.sin(pitch))
        # contact point relative to the UAV's centre of mass, b frame
        self.contact_rel = tuple(
            float(c - o) for c, o in zip(p.uav.contact_point_m, self.r_gb, strict=True)
        )
        def rel_points(points: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            pts = np.asarray(points, dtype=float) - np.asarray(self.r_gb)
            return tuple(pts[:, i].reshape(-1, 1).copy() for i in range(3))  # type: ignore

        # skid pads (platform contact) and wing tips (ground), (k, 1) per axis, from the CoM
        self.skid_rel = rel_points(p.uav.skid_points_m)
        self.tip_rel = rel_points(p.uav.wing_tip_points_m)
        self.thrust0 = g("uav.thrust_N")
        self.thrust_rate = g("uav.thrust_rate_Nps")
        self.has_thrust = _nonzero(self.thrust0) or _nonzero(self.thrust_rate)
        self.has_thrust_rate = _nonzero(self.thrust_rate)

        # ---- aerodynamics ------------------------------------------------------------
        self.CL0 = g("aero.lift_coefficient_0")
        self.CLa = g("aero.lift_slope_prad")
        self.CD0 = g("aero.drag_coefficient_0")
        self.k_ind = g("aero.induced_drag_factor")
        self.has_induced = _nonzero(self.k_ind)
        self.Cma = g("aero.pitch_moment_slope_prad")
        self.Cm0 = -self.Cma * g("aero.zero_moment_alpha_rad")
        self.Cmq = g("aero.pitch_damping")
        self.CYb = g("aero.side_force_slope_prad")
        self.Clb = g("aero.roll_moment_slope_prad")
        self.Clp = g("aero.roll_damping")
        self.Cnb = g("aero.yaw_moment_slope_prad")
        self.Cnr = g("aero.yaw_damping")
        self.sin_stall = np.sin(g("aero.stall_alpha_rad"))
        self.half_S = 0.5 * self.S
        self.Cmq_half_c = 0.5 * self.Cmq * self.chord
        self.Clp_half_b = 0.5 * self.Clp * self.span
        self.Cnr_half_b = 0.5 * self.Cnr * self.span
        self.v_min = g("aero.min_airspeed_mps")
        self.inv_v_min = 1.0 / self.v_min
        self.CLde = g("aero.lift_elevator_prad")
        self.Cmde = g("aero.pitch_moment_elevator_prad")
        self.Clda = g("aero.roll_moment_aileron_prad")
        self.Cnda = g("aero.yaw_moment_aileron_prad")

        # ---- actuators (control inputs) ------------------------------------------------
        self.elevator_limit = g("actuators.elevator_limit_rad")
        self.aileron_limit = g("actuators.aileron_limit_rad")
        self.servo_tau = g("actuators.servo_time_constant_s")
        self.thrust_max = g("actuators.thrust_max_N")
        self.thrust_tau = g("actuators.thrust_time_constant_s")

        # ---- reaction ----------------------------------------------------------------
        self.platform_z = -g("reaction.platform_height_m")  # plane z_s (z down)
        self.k_r = g("reaction.stiffness_Npm")
        self.c_n = g("reaction.damping_normal_Nspm")
        self.c_t = g("reaction.damping_tangential_Nspm")
        self.c_rk = g("reaction.rotational_damping_Nmsprad")
        self.force_limit = g("reaction.structural_limit_N")
        # platform contact (contact model "platform")
        self.k_pad = g("reaction.platform_stiffness_Npm")
        self.hc_pad = 1.5 * g("reaction.platform_damping_spm")
        self.mu = g("reaction.friction_coefficient")
        self.v_slip2 = g("reaction.friction_speed_mps") ** 2
        self.inv_edge = 1.0 / g("reaction.platform_edge_m")
        self.platform_depth = g("reaction.platform_depth_m")
        self.latch_speed = g("reaction.latch_speed_mps")
        self.latch_tilt = g("reaction.latch_tilt_rad")
        self.latch_dwell = g("reaction.latch_dwell_s")
        self.k_latch = g("reaction.latch_stiffness_Npm")
        self.c_latch = g("reaction.latch_damping_Nspm")
        self.k_latch_rot = g("reaction.latch_rot_stiffness_Nmprad")
        self.c_latch_rot = g("reaction.latch_rot_damping_Nmsprad")
        self.latch_strength = g("reaction.latch_strength_N")
        self.ground_z = g("environment.ground_depth_m")  # the ground plane, z down in f

        # ---- attached phase: cart + UAV as one rigid body ----------------------------
        self.M = self.m_s + self.m_b
        self.inv_M = 1.0 / self.M
        self.frac_b = self.m_b / self.M  # r_sG = frac_b (x_s - x_b)
        self.frac_s = self.m_s / self.M  # r_bG = -frac_s (x_s - x_b)
        self._attached_inertia(inertia_s, inertia_b)

    def _attached_inertia(self, inertia_s: np.ndarray, inertia_b: np.ndarray) -> None:
        """Combined mass properties of the attached phase (parallel-axis theorem).

        Written element by element (no ``einsum``/``linalg``), so that a copy's values are
        bit-identical whether it is computed alone or inside a batch.
        """
        c, s = self.mount_cos, self.mount_sin
        r_mount = ((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c))
        m_s, m_b, inv_m = self.m_s, self.m_b, self.inv_M
        com_s = self.r_gs
        com_b = tuple(
            self.mount[i] + sum(r_mount[i][j] * self.r_gb[j] for j in range(3)) for i in range(3)
        )
        com_g = tuple((m_s * com_s[i] + m_b * com_b[i]) * inv_m for i in range(3))
        d_s = tuple(com_s[i] - com_g[i] for i in range(3))
        d_b = tuple(com_b[i] - com_g[i] for i in range(3))
        i_b = [[sum(r_mount[i][j] * inertia_b[j][k] * r_mount[l][k]
                    for j in range(3) for k in range(3)) for l in range(3)] for i in range(3)]
        i_g = [[None] * 3 for _ in range(3)]
        for i in range(3):
            for j in range(3):
                eye = 1.0 if i == j else 0.0
                i_g[i][j] = (
                    inertia_s[i][j] + i_b[i][j]
                    + m_s * ((d_s[0] ** 2 + d_s[1] ** 2 + d_s[2] ** 2) * eye - d_s[i] * d_s[j])
                    + m_b * ((d_b[0] ** 2 + d_b[1] ** 2 + d_b[2] ** 2) * eye - d_b[i] * d_b[j])
                )
        self.I_G = _sym6_from_rows(i_g)
        self.Iinv_G = _sym6_from_rows(_inverse3(i_g))
        self.com_attached_s = com_g  # combined CoM in s (floats or (N,) arrays)

    def take(self, idx: np.ndarray) -> PhysicsModel:
        """The model of the copies ``idx`` (same values, arrays sliced).

        A model is not changed after it is built, so the sub-models of the last few index
        sets are kept: a reset asks for the same copies' model several times.
        """
        idx = np.asarray(idx)
        takes = self.__dict__.setdefault("_takes", {})
        key = (idx.dtype.str, idx.shape, idx.tobytes())
        if key in takes:
            return takes[key]
        if not self.params.per_copy:
            sub = object.__new__(PhysicsModel)
            sub.__dict__.update(self.__dict__)
            sub._takes = {}
            sub.num_copies = int(idx.size)
            sub.params = self.params.take(idx)
        else:
            sub = PhysicsModel(self.params.take(idx))
        if len(takes) >= 8:
            takes.pop(next(iter(takes)))
        takes[key] = sub
        return sub
