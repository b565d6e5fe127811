"""The batched simulator: bit-identical copies, events against solve_ivp, bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from envs.physics import (
    LauncherSim,
    NonFiniteStateError,
    Phase,
    load_params,
    rest_state,
    uav_flight_state,
)
from envs.physics import quantities as qty
from envs.physics.prediction import predict_touchdown
from envs.physics.reference import simulate_reference


def params(name="gabriel", overrides=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return load_params(name, overrides)


def mixed_batch():
    """Five copies that separate, capture, miss, stay attached and fly free."""
    p = params()
    n = 5
    bp = p.batch(n, {
        "uav.thrust_N": np.array([3.0, 1.9, 1.9, 0.0, 1.0]),
        "uav.mount_pitch_rad": np.array([0.03, 0.0, 0.0, 0.01, 0.0]),
        "cart.mass_kg": np.array([0.9628, 1.4049, 1.2, 1.4049, 1.3]),
        "aero.drag_coefficient_0": np.array([0.0179, 0.0243, 0.0243, 0.02, 0.0179]),
    })
    sim = LauncherSim(bp)
    y = rest_state(sim.model, 0.0, loaded=True)
    y[7, 0] = 27.0  # near its lift-off speed
    y[7, 3] = 5.0
    uav = uav_flight_state(np.array([0.0, 0.45, 0.45, 0.0, 30.0]), 24.0, -0.05, 0.01,
                           np.array([0.0, -4.0, -4.0, 0.0, -50.0]),
                           np.array([0.0, 0.0, 0.8, 0.0, 0.0]))
    free = np.array([False, True, True, False, True])
    y[13:, free] = uav[:, free]
    phase = np.where(free, Phase.FREE, Phase.ATTACHED)
    # land copies 1 and 2 on the cart centre: shift the UAV by its predicted touchdown point
    pred = predict_touchdown(bp.take(np.array([1, 2])), y[13:, [1, 2]])
    y[13, [1, 2]] -= pred.x_m
    motor = np.array([60.0, 0.0, -10.0, 20.0, 5.0])
    wind = np.zeros((3, n))
    wind[:, 3] = [-2.0, 1.0, 0.0]
    wind[:, 4] = [3.0, -0.5, 0.1]
    return sim, y, phase, motor, wind


def test_copy_of_a_batch_equals_the_copy_alone_bit_for_bit():
    sim, y, phase, motor, wind = mixed_batch()
    sim.set_state(y, phase)
    alone = []
    for i in range(sim.n):
        s = LauncherSim(sim.model.params.copy_params(i), 1)
        s.set_state(y[:, i], phase[i])
        alone.append(s)
    for _ in range(20):
        sim.step(motor, wind, substeps=10)
        for i, s in enumerate(alone):
            s.step(motor[i:i + 1], wind[:, i:i + 1], substeps=10)
    ev = sim.events
    assert not np.isnan(ev.liftoff_time_s[0])
    assert not np.isnan(ev.touchdown_time_s[1]) and sim.phase[1] == Phase.CAPTURED
    assert not np.isnan(ev.miss_time_s[2]) and sim.phase[2] == Phase.FREE
    assert sim.phase[3] == Phase.ATTACHED
    for i, s in enumerate(alone):
        assert np.array_equal(sim.state[:, i], s.state[:, 0]), i
        assert np.array_equal(sim.t[i:i + 1], s.t)
        for name in ("liftoff_time_s", "touchdown_time_s", "miss_time_s",
                     "peak_reaction_force_N", "min_support_gap_m"):
            a, b = getattr(ev, name)[i], getattr(s.events, name)[0]
            assert (np.isnan(a) and np.isnan(b)) or a == b, (i, name)


def test_same_inputs_same_result_and_reset_clears_events():
    sim, y, phase, motor, wind = mixed_batch()
    sim.set_state(y, phase)
    sim.step(motor, wind, substeps=200)
    first = sim.state.copy()
    ev = sim.events.touchdown_time_s.copy()
    sim.set_state(y, phase)
    assert np.isnan(sim.events.touchdown_time_s).all()
    assert np.all(sim.t == 0.0)
    sim.step(motor, wind, substeps=200)
    assert np.array_equal(sim.state, first)
    assert np.array_equal(sim.events.touchdown_time_s, ev, equal_nan=True)


def test_separation_instant_matches_the_reference():
    p = params("energies2023", {"uav.thrust_N": 3.0, "uav.mount_pitch_rad": 0.03})
    sim = LauncherSim(p, 1)
    y = rest_state(sim.model, 0.0, loaded=True)
    y[7] = 26.5
    sim.set_state(y, Phase.ATTACHED)
    while np.isnan(sim.events.liftoff_time_s[0]):
        sim.step(60.0)
    ref = simulate_reference(p, y[:, 0], Phase.ATTACHED, 0.3, 60.0, rtol=1e-10, atol=1e-13,
                             method="DOP853")
    assert sim.events.liftoff_time_s[0] == pytest.approx(ref.events["liftoff_time_s"], abs=1e-3)
    assert sim.events.liftoff_time_s[0] > 0.02


def test_first_contact_instant_and_anchor():
    p = params("gabriel", {"uav.thrust_N": 1.9})
    uav = uav_flight_state(np.array([0.5]), 24.0, -0.05, 0.01, 0.0)
    uav[0] -= predict_touchdown(p, uav).x_m
    sim = LauncherSim(p, 1)
    y = rest_state(sim.model, 0.0, loaded=False)
    y[13:] = uav
    sim.set_state(y, Phase.FREE)
    ref = simulate_reference(p, y[:, 0], Phase.FREE, 0.5, 0.0, rtol=1e-10, atol=1e-13,
                             method="DOP853")
    while np.isnan(sim.events.touchdown_time_s[0]):
        sim.step(0.0)
    ev = sim.events
    assert ev.touchdown_time_s[0] == pytest.approx(ref.events["touchdown_time_s"], abs=2e-5)
    assert ev.touchdown_point_s[2, 0] == pytest.approx(-p.reaction.platform_height_m, abs=1e-6)
    assert abs(ev.touchdown_point_s[0, 0]) < 0.01  # on the cart centre, as predicted
    assert sim.modes.anchor_s[:, 0] == pytest.approx(ev.touchdown_point_s[:, 0])
    # relative velocity at contact: the UAV's along-track speed and sink rate
    assert ev.touchdown_velocity_s[0, 0] == pytest.approx(24.0, rel=0.05)
    assert 0.5 < ev.touchdown_velocity_s[2, 0] < 2.0


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_non_finite_state_names_the_copies():
    sim, y, phase, motor, wind = mixed_batch()
    sim.set_state(y, phase)
    push = np.zeros((3, sim.n))
    push[2, 2] = np.inf
    push[0, 4] = np.nan
    with pytest.raises(NonFiniteStateError, match=r"copies \[2, 4\]") as err:
        sim.step(motor, wind, uav_force_f=push)
    assert err.value.copies.tolist() == [2, 4]


def test_set_state_rejects_bad_input():
    sim = LauncherSim(params(), 2)
    y = rest_state(sim.model, 0.0, loaded=True)
    with pytest.raises(ValueError, match=r"state shape \(26, 1\).*\(26, 2\)"):
        sim.set_state(y[:, :1], Phase.ATTACHED)
    with pytest.raises(ValueError, match="phase"):
        sim.set_state(y, 7)
    y[5, 1] = np.nan
    with pytest.raises(NonFiniteStateError, match=r"copies \[1\]"):
        sim.set_state(y, Phase.ATTACHED)


def test_attached_uav_rows_follow_the_mounting():
    p = params("gabriel", {"uav.mount_pitch_rad": 0.043})
    sim = LauncherSim(p, 1)
    sim.set_state(rest_state(sim.model, 0.0, loaded=True), Phase.ATTACHED)
    sim.step(60.0, substeps=100)
    y = sim.state
    _, theta_b, _ = qty.uav_euler_rad(y)
    _, theta_s, _ = qty.cart_euler_rad(y)
    assert theta_b[0] - theta_s[0] == pytest.approx(0.043, abs=1e-12)
    # the belly point rests on the platform plane, lifted by the pitch about the reference point
    assert qty.platform_clearance_m(y, sim.model)[0] == pytest.approx(
        0.04 * (1 - np.cos(0.043)), abs=1e-12)
    assert y[20, 0] == pytest.approx(60.0 / 2.9049 * 0.2, rel=0.02)
