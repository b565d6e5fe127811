"""docs/model.md, "Validation" items 5, 6, 8: conservation, P2's matrix form, convergence."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from envs.physics import LauncherSim, Phase, load_params, rest_state, uav_flight_state
from envs.physics import dynamics as D
from envs.physics import quantities as qty
from envs.physics.frames import quat_from_euler, quat_multiply, rotate
from envs.physics.model import PhysicsModel
from envs.physics.reference import simulate_reference

NO_AERO = {f"aero.{k}": 0.0 for k in (
    "lift_coefficient_0", "lift_slope_prad", "drag_coefficient_0", "pitch_moment_slope_prad",
    "pitch_damping", "side_force_slope_prad", "roll_moment_slope_prad", "roll_damping",
    "yaw_moment_slope_prad", "yaw_damping")} | {"cart.drag_area_m2": 0.0}


def params(name="gabriel", overrides=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return load_params(name, overrides)


def tilt(y, i, roll, pitch, yaw):
    q = quat_multiply(tuple(y[3:7, i]), quat_from_euler(roll, pitch, yaw))
    y[3:7, i] = q


# ---- 6.5 energy and momentum ----------------------------------------------------------------


@pytest.mark.slow
def test_energy_is_conserved_without_damping_motor_and_aerodynamics():
    # softened springs so that RK4's own dissipation (omega dt)^6 stays far below 1e-6
    p = params("gabriel", NO_AERO | {
        "levitation.damping_Nspm": 0.0, "reaction.damping_normal_Nspm": 0.0,
        "reaction.damping_tangential_Nspm": 0.0, "reaction.rotational_damping_Nmsprad": 0.0,
        "levitation.decay_length_m": 0.02, "levitation.meissner_force_N": 100.0,
        "motor.vertical_stiffness_Npm": 0.0, "levitation.pitch_stiffness_Nmprad": 30.0,
        "levitation.roll_stiffness_Nmprad": 20.0, "levitation.lateral_stiffness_per_box_Npm": 20.0,
        "levitation.vertical_stiffness_per_box_Npm": 30.0, "reaction.stiffness_Npm": 1000.0,
        "uav.contact_point_m": (0.0, 0.0, 0.0), "numerics.dt_s": 0.001})
    sim = LauncherSim(p, 2)
    phase = np.array([Phase.ATTACHED, Phase.CAPTURED])
    rest = rest_state(sim.model, 0.0, loaded=True)
    y = rest.copy()
    y[2] -= 1e-3
    y[1] += 3e-3
    for i in range(2):
        tilt(y, i, 0.02, -0.015, 0.01)
    y[10:13] += np.array([[0.3], [0.2], [-0.1]])
    y[7] += 1.0
    # copy 1: the UAV hangs on the capture spring, displaced and spinning
    y[13:16, 1] += [0.002, 0.001, 0.0147 - 0.002]
    y[20:23, 1] += [0.3, 0.1, -0.1]
    y[23:26, 1] = [0.5, -0.3, 0.2]
    sim.set_state(y, phase, cooling_state=rest)
    sim.modes.anchor_s[:, 1] = p.uav.mount_position_m
    sim.modes.refresh()
    e0 = qty.mechanical_energy_J(sim.state, sim.model, sim.modes)
    worst = np.zeros(2)
    for _ in range(20):
        sim.step(0.0, substeps=500)
        e = qty.mechanical_energy_J(sim.state, sim.model, sim.modes)
        worst = np.maximum(worst, np.abs(e / e0 - 1.0))
    assert sim.t[0] == pytest.approx(10.0)
    assert np.isnan(sim.events.box_contact_time_s).all()
    assert worst.max() < 1e-6
    assert worst.min() > 0.0  # (not trivially constant)


def test_momentum_is_conserved_through_the_capture_spring():
    # no gravity, no track forces (the cart floats 10 m above the rails), no aerodynamics
    p = params("gabriel", NO_AERO | {
        "environment.gravity_mps2": 0.0, "motor.vertical_stiffness_Npm": 0.0,
        "levitation.lateral_stiffness_per_box_Npm": 0.0, "levitation.pitch_stiffness_Nmprad": 0.0,
        "levitation.roll_stiffness_Nmprad": 0.0, "levitation.damping_Nspm": 0.0})
    sim = LauncherSim(p, 1)
    y = rest_state(sim.model, 0.0, loaded=True)
    y[2] -= 10.0
    y[15] -= 10.0
    y[7:10, 0] = [2.0, 0.1, -0.3]
    y[10:13, 0] = [0.4, -1.0, 0.3]
    sim.set_state(y, Phase.CAPTURED)
    y = sim.state
    y[20:23, 0] += [8.0, -0.5, 2.0]  # the UAV hits the anchor hard
    y[23:26, 0] = [3.0, 1.0, -2.0]
    sim.modes.anchor_s[:, 0] = np.asarray(qty.contact_point_s(y, sim.model))[:, 0]
    sim.modes.refresh()

    def momentum():
        return p.cart.mass_kg * sim.state[7:10, 0] + p.uav.mass_kg * sim.state[20:23, 0]

    p0 = momentum()
    uav0 = p.uav.mass_kg * sim.state[20:23, 0].copy()
    sim.step(0.0, substeps=1000)
    assert sim.events.peak_reaction_force_N[0] > 50.0
    assert np.allclose(momentum(), p0, rtol=0, atol=1e-12 * np.abs(p0).max())
    # while each body's own momentum changed
    assert np.abs(p.uav.mass_kg * sim.state[20:23, 0] - uav0).max() > 1.0


# ---- 6.6 P2's matrix form --------------------------------------------------------------------


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def test_attached_accelerations_equal_the_coupled_matrix_form():
    """Newton-Euler about the combined CoM against P2 eq. 1 (6x6, about the cart origin)."""
    p = params("gabriel", {"cart.com_offset_m": (0.01, -0.004, 0.003),
                           "uav.com_offset_m": (-0.02, 0.0, 0.005), "uav.mount_pitch_rad": 0.04,
                           "uav.thrust_N": 2.5})
    sim = LauncherSim(p, 1)
    y = rest_state(sim.model, 0.0, loaded=True)
    y[2] -= 2e-4
    tilt(y, 0, 0.004, 0.003, -0.002)
    y[7:10, 0] = [25.0, 0.3, -0.02]
    y[10:13, 0] = [0.7, -1.3, 0.4]
    sim.set_state(y, Phase.ATTACHED)
    y = sim.state.copy()
    model, modes = sim.model, sim.modes
    wind = np.array([[-3.0], [1.0], [0.2]])
    u = D.Inputs(np.array([45.0]), wind, None)
    out = np.empty_like(y)
    D.derivative(np.array([0.3]), y, model, u, modes, out)

    # external forces, each body's own, then assembled about the cart origin O
    x_s, v_s = tuple(y[0:3]), tuple(y[7:10])
    r_s = qty.cart_matrix(y)
    w_s = y[10:13, 0]
    w_f = rotate(r_s, tuple(y[10:13]))
    f_sus, m_sus = D.suspension(model, x_s, v_s, r_s, w_f, modes, u.motor_force_N, None)
    va = y[7:10, 0] - wind[:, 0]
    f_s = np.array([float(np.asarray(c).item()) for c in f_sus]) - model.cart_drag * np.linalg.norm(
        va) * va + [0, 0, p.cart.mass_kg * p.environment.gravity_mps2]
    m_s = np.array([float(np.asarray(c).item()) for c in m_sus])
    r_b = qty.uav_matrix(y)
    rb = np.array(r_b, dtype=float).reshape(3, 3)
    rs = np.array(r_s, dtype=float).reshape(3, 3)
    w_b = y[23:26, 0]
    ref_off = -rb @ np.array(p.uav.com_offset_m)
    v_ref = y[20:23, 0] + np.cross(rb @ w_b, ref_off)
    v_air_b = tuple(np.atleast_1d(c) for c in rb.T @ (v_ref - wind[:, 0]))
    rho = D.air_density(model, -(y[15, 0] + ref_off[2]))
    fa, ma = D.aerodynamics(model, v_air_b, tuple(np.atleast_1d(c) for c in w_b), rho)
    fa = np.array([float(np.asarray(c).item()) for c in fa]) + [2.5, 0, 0]
    ma = np.array([float(np.asarray(c).item()) for c in ma]) + np.cross(
        -np.array(p.uav.com_offset_m), fa)
    f_b = rb @ fa + [0, 0, p.uav.mass_kg * p.environment.gravity_mps2]
    m_b = rb @ ma
    o = y[0:3, 0] - rs @ np.array(p.cart.com_offset_m)
    mass = p.cart.mass_kg + p.uav.mass_kg
    g_pt = (p.cart.mass_kg * y[0:3, 0] + p.uav.mass_kg * y[13:16, 0]) / mass
    r = g_pt - o
    # inertia about O in f: each body's own inertia plus m d d^T terms about O
    i_s = rs @ np.array(p.cart.inertia_kgm2) @ rs.T
    i_b = rb @ np.array(p.uav.inertia_kgm2) @ rb.T
    i_o = i_s + i_b
    for m, c in ((p.cart.mass_kg, y[0:3, 0] - o), (p.uav.mass_kg, y[13:16, 0] - o)):
        i_o = i_o + m * (c @ c * np.eye(3) - np.outer(c, c))
    f = f_s + f_b
    m_o = m_s + m_b + np.cross(y[0:3, 0] - o, f_s) + np.cross(y[13:16, 0] - o, f_b)
    w = rs @ w_s
    a = np.block([[mass * np.eye(3), -mass * skew(r)], [mass * skew(r), i_o]])
    b = np.concatenate([f - mass * np.cross(w, np.cross(w, r)), m_o - np.cross(w, i_o @ w)])
    sol = np.linalg.solve(a, b)
    a_o, alpha = sol[:3], sol[3:]

    ours_alpha = rs @ out[10:13, 0]
    arm = y[0:3, 0] - o
    ours_a_o = out[7:10, 0] - np.cross(ours_alpha, arm) - np.cross(w, np.cross(w, arm))
    assert np.allclose(ours_alpha, alpha, rtol=1e-9, atol=1e-9 * np.abs(alpha).max())
    assert np.allclose(ours_a_o, a_o, rtol=1e-9, atol=1e-9 * np.abs(a_o).max())
    # and the UAV's rows carry the same rigid-body motion
    arm_b = y[13:16, 0] - o
    a_b = a_o + np.cross(alpha, arm_b) + np.cross(w, np.cross(w, arm_b))
    assert np.allclose(out[20:23, 0], a_b, rtol=1e-9, atol=1e-9 * np.abs(a_b).max())
    assert np.abs(alpha).max() > 1.0 and np.abs(a_o).max() > 10.0  # a non-trivial state


# ---- 6.8 convergence against solve_ivp --------------------------------------------------------


def test_rk4_error_falls_sixteenfold_when_dt_halves():
    p = params()
    sim = LauncherSim(p, 1)
    y = rest_state(sim.model, 0.0, loaded=False)
    y[13:] = uav_flight_state(np.array([8.0]), 22.0, -0.02, 0.01, -40.0)
    y[2] -= 3e-4
    y[1] += 1e-3
    y[7] = 3.0
    y[10:13, 0] = [0.5, -0.8, 0.2]
    y[23:26, 0] = [0.3, 0.2, -0.1]
    t_end = 0.1
    ref = simulate_reference(p, y[:, 0], Phase.FREE, t_end, 20.0, method="DOP853", rtol=1e-12,
                             atol=1e-15, t_eval=np.array([t_end]))
    y_ref = ref.y[:, -1]
    errors = []
    for dt in (0.0005, 0.00025, 0.000125):
        s = LauncherSim(p.replace({"numerics.dt_s": dt}), 1)
        s.set_state(y, Phase.FREE)
        s.step(20.0, substeps=round(t_end / dt))
        errors.append(np.max(np.abs(s.state[:, 0] - y_ref) / (np.abs(y_ref) + 1e-3)))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(12.0 < r < 22.0 for r in ratios), ratios
    assert errors[-1] < 1e-5


def test_model_take_keeps_per_copy_values():
    p = params()
    bp = p.batch(3, {"uav.mass_kg": np.array([1.0, 1.5, 2.0]), "uav.mount_pitch_rad":
                     np.array([0.0, 0.03, 0.043])})
    m = PhysicsModel(bp)
    sub = m.take(np.array([2]))
    alone = PhysicsModel(bp.copy_params(2).batch(1))
    for name in ("m_b", "inv_M", "frac_s", "mount_cos"):
        assert np.asarray(getattr(sub, name)).item() == np.asarray(getattr(alone, name)).item()
    for a, b in zip(sub.Iinv_G, alone.Iinv_G, strict=True):
        assert np.asarray(a).item() == np.asarray(b).item()
