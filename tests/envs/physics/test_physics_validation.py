"""docs/model.md, "Validation": the physics against analytic values and the papers."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.optimize import brentq

from envs.physics import LauncherSim, Phase, load_params, rest_state, uav_flight_state
from envs.physics import quantities as qty
from envs.physics.prediction import predict_touchdown
from evaluation.paper_cases import run_landing, run_takeoff, run_vibration


def params(name="gabriel", overrides=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return load_params(name, overrides)


def root_gap(p, loaded):
    """Equilibrium gap by bracketing root finding, straight from the parameter values."""
    weight = (p.cart.mass_kg + (p.uav.mass_kg if loaded else 0.0)) * p.environment.gravity_mps2
    f0, lam = p.levitation.meissner_force_N, p.levitation.decay_length_m
    k, h0 = p.motor.vertical_stiffness_Npm, p.motor.equilibrium_gap_m
    return brentq(lambda h: f0 * math.exp(-h / lam) + k * (h0 - h) - weight, 1e-5, 0.05,
                  xtol=1e-15)


# ---- 6.1 rest -----------------------------------------------------------------------------


@pytest.mark.parametrize("loaded", [False, True])
def test_cart_rests_at_the_equilibrium_gap(loaded):
    p = params()
    h = root_gap(p, loaded)
    sim = LauncherSim(p, 2)
    y = rest_state(sim.model, 0.0, loaded=loaded)
    if not loaded:  # the UAV flies far above, out of the way
        y[13:] = uav_flight_state(np.full(2, 500.0), 20.0, 0.0, 0.0, -1000.0)
    # copy 1 starts 0.3 mm above the equilibrium and oscillates about it
    y[2, 1] -= 3e-4
    sim.set_state(y, Phase.ATTACHED if loaded else Phase.FREE,
                  cooling_state=rest_state(sim.model, 0.0, loaded=loaded))
    gaps = []
    for _ in range(200):
        sim.step(0.0, substeps=5)
        gaps.append(qty.support_gaps_m(sim.state, sim.model).mean(axis=0))
    gaps = np.array(gaps)
    assert qty.support_gaps_m(y, sim.model)[:, 0] == pytest.approx(np.full(4, h), abs=1e-12)
    assert np.abs(gaps[:, 0] - h).max() < 1e-9  # stays there
    assert abs(gaps[:, 1].mean() - h) < 1e-5  # and the perturbed copy oscillates about it
    assert gaps[:, 1].max() - gaps[:, 1].min() > 4e-4


def test_default_gaps_unloaded_and_loaded():
    p = params()
    assert 1e3 * root_gap(p, False) == pytest.approx(6.60, abs=0.05)
    assert 5.3 <= 1e3 * root_gap(p, True) <= 5.8
    sim = LauncherSim(p, 1)
    assert 1e3 * qty.support_gaps_m(rest_state(sim.model, 0.0, False), sim.model).mean() == \
        pytest.approx(1e3 * root_gap(p, False), abs=1e-9)


# ---- 6.2 vibration --------------------------------------------------------------------------


def test_vibration_period_and_damping(paper_results):
    _, summary = paper_results
    for s in ("gabriel", "energies2023"):
        v = summary[s]["vibration"]
        assert v["period_s"] == pytest.approx(0.070, abs=0.005)
        assert v["period_s"] == pytest.approx(v["linearised_period_s"], rel=0.02)
        assert v["damping_ratio"] == pytest.approx(v["expected_damping_ratio"], rel=0.2)
        assert v["damping_ratio"] < 0.01
        # the cart sits 1.17 mm lower with the UAV aboard
        assert v["gap_unloaded_mm"] - v["gap_loaded_mm"] == pytest.approx(1.17, abs=0.05)
    p = params()
    m = p.cart.mass_kg
    omega = math.sqrt(p.environment.gravity_mps2 / p.levitation.decay_length_m
                      + p.motor.vertical_stiffness_Npm / m)
    assert summary["gabriel"]["vibration"]["linearised_period_s"] == pytest.approx(
        2 * math.pi / omega, rel=1e-12)
    assert summary["gabriel"]["vibration"]["expected_damping_ratio"] == pytest.approx(
        0.004, abs=0.0005)


# ---- 6.3 take-off -------------------------------------------------------------------------


TABLE1 = {0.5: (3.0441, 12.1460), 1.0: (12.0982, 24.0420), 2.0: (47.5198, 46.4800),
          2.5: (73.3234, 56.6600), 2.6: (79.0863, 57.6130)}


def test_table1_rows_before_liftoff(paper_results):
    results, _ = paper_results
    h = results[("energies2023", "sim1")].history
    for t, (dist, speed) in TABLE1.items():
        assert np.interp(t, h["t"], h["distance"]) == pytest.approx(dist, rel=0.01)
        # the table's speed at 2.6 s lags its own distance column (docs/model.md)
        if t <= 2.5:
            assert np.interp(t, h["t"], h["speed"]) == pytest.approx(speed, rel=0.01)


@pytest.mark.parametrize("case, t, v, d, dt, dd", [
    ("sim1", 2.70, 58.5, 81.0, 0.15, 8.0),
    ("sim2", 1.117, 28.1, 15.8, 0.04, 0.8),
    ("sim3", 0.950, 24.0, 11.5, 0.04, 0.8),
])
def test_liftoff_energies2023(paper_results, case, t, v, d, dt, dd):
    _, summary = paper_results
    r = summary["energies2023"][case]
    assert r["liftoff_time_s"] == pytest.approx(t, abs=dt)
    assert r["liftoff_speed_mps"] == pytest.approx(v, rel=0.05 if case == "sim1" else 0.02)
    assert r["liftoff_distance_m"] == pytest.approx(d, abs=dd)


def test_after_liftoff(paper_results):
    _, summary = paper_results
    e = summary["energies2023"]
    assert e["sim3"]["sinks_below_liftoff_height"]
    assert not e["sim1"]["sinks_below_liftoff_height"]
    assert not e["sim2"]["sinks_below_liftoff_height"]
    assert e["sim1"]["max_pitch_within_0.3s_rad"] > 0.15
    assert e["sim2"]["max_pitch_within_0.3s_rad"] < 0.15
    results, _ = paper_results
    # after lift-off the free UAV trims near alpha 0.04 rad (sim2, 1.5-2 s after)
    h = results[("energies2023", "sim2")].history
    late = h["t"] > e["sim2"]["liftoff_time_s"] + 1.5
    assert np.mean(h["alpha"][late]) == pytest.approx(0.0406, abs=0.005)


def test_gabriel_lifts_off_later_at_the_same_speeds(paper_results):
    _, summary = paper_results
    for case, t in (("sim1", 3.1), ("sim2", 1.32), ("sim3", 1.12)):
        g, e = summary["gabriel"][case], summary["energies2023"][case]
        assert g["liftoff_time_s"] == pytest.approx(t, abs=0.05)
        assert g["liftoff_time_s"] > e["liftoff_time_s"] + 0.15
        assert g["liftoff_speed_mps"] == pytest.approx(e["liftoff_speed_mps"], rel=0.01)


def test_liftoff_speed_independent_of_cart_mass_and_motor_force():
    masses = np.array([0.9628, 1.4049, 2.0, 0.9628, 0.9628, 1.4049])
    forces = np.array([60.0, 60.0, 60.0, 45.0, 90.0, 100.0])
    for thrust, pitch, spread in ((0.0, 0.0, 0.025), (3.0, 0.03, 0.01)):
        sim = LauncherSim(params(), 6, overrides={
            "cart.mass_kg": masses, "uav.thrust_N": thrust, "uav.mount_pitch_rad": pitch,
            "motor.force_limit_N": 100.0})
        sim.set_state(rest_state(sim.model, 0.0, True), Phase.ATTACHED)
        while np.isnan(sim.events.liftoff_time_s).any() and sim.t[0] < 6:
            sim.step(np.where(sim.phase == Phase.ATTACHED, forces, 0.0), substeps=10)
        v, t = sim.events.liftoff_speed_mps, sim.events.liftoff_time_s
        assert (v.max() - v.min()) / v.mean() < spread
        assert t.max() / t.min() > 2.0  # while the time to get there doubles


# ---- 6.4 landing ----------------------------------------------------------------------------


def test_landing_touches_down_in_the_fifth_second(paper_results):
    _, summary = paper_results
    for s in ("energies2023", "gabriel"):
        r = summary[s]["landing"]
        assert 4.0 <= r["touchdown_time_s"] <= 5.6
        assert r["touchdown_distance_m"] == pytest.approx(131.0, abs=8.0)
        assert r["touchdown_time_s"] == pytest.approx(r["predicted_touchdown_time_s"], abs=1e-9)
        assert not r["missed"]
        assert r["peak_reaction_force_N"] > 500.0  # an uncontrolled cart at rest: a harsh hit


# ---- dt sensitivity (docs/model.md, "Numerics") ----------------------------------------


def _short_landing(dt):
    p = params("energies2023", {"numerics.dt_s": dt, "uav.thrust_N": 1.96,
                                "aero.drag_coefficient_0": 0.0243})
    uav = uav_flight_state(np.array([0.6]), 26.5, -0.06, 0.02, 0.0)
    uav[0] -= predict_touchdown(params("energies2023", {"uav.thrust_N": 1.96,
                                       "aero.drag_coefficient_0": 0.0243}), uav).x_m - 0.05
    sim = LauncherSim(p, 1)
    y = rest_state(sim.model, 0.0, loaded=False)
    y[13:] = uav
    sim.set_state(y, Phase.FREE)
    while sim.t[0] < 0.8:
        sim.step(0.0, substeps=round(0.01 / dt))
    ev = sim.events
    return float(ev.touchdown_time_s[0]), float(ev.peak_reaction_force_N[0])


@pytest.mark.slow
def test_metrics_move_less_than_half_a_percent_at_a_quarter_of_dt(paper_results):
    _, summary = paper_results
    fine = {"numerics.dt_s": 0.0005}
    take = run_takeoff(["energies2023"], fine, after_liftoff_s=0.0)
    vib = run_vibration(["energies2023"], fine)
    e = summary["energies2023"]
    for case in ("sim1", "sim2", "sim3"):
        for k in ("liftoff_time_s", "liftoff_speed_mps", "liftoff_distance_m"):
            assert take[("energies2023", case)].results[k] == pytest.approx(e[case][k],
                                                                            rel=0.005)
    assert vib[("energies2023", "vibration")].results["period_s"] == pytest.approx(
        e["vibration"]["period_s"], rel=0.005)
    t2, f2 = _short_landing(0.002)
    t05, f05 = _short_landing(0.0005)
    assert not math.isnan(t2)
    assert t05 == pytest.approx(t2, rel=0.005)
    assert f05 == pytest.approx(f2, rel=0.005)


@pytest.mark.slow
def test_paper_landing_moves_less_than_half_a_percent_at_a_quarter_of_dt(paper_results):
    _, summary = paper_results
    fine = run_landing(["energies2023"], {"numerics.dt_s": 0.0005}, t_after_capture_s=0.5)
    r = fine[("energies2023", "landing")].results
    e = summary["energies2023"]["landing"]
    for k in ("touchdown_time_s", "touchdown_distance_m", "peak_reaction_force_N"):
        assert r[k] == pytest.approx(e[k], rel=0.005)
