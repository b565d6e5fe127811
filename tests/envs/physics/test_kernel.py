"""The compiled physics path against the NumPy one (issue 14): parity, batching, selection."""

from __future__ import annotations

import numpy as np
import pytest

from agents.policies import make_policy
from envs.landing import LandingTask
from envs.physics import LauncherSim, kernel
from envs.physics.simulator import resolve_backend
from envs.takeoff import TakeoffTask
from evaluation.benchmark import landing_batch

pytestmark = pytest.mark.skipif(not kernel.AVAILABLE, reason="numba is not installed")

EVENTS = kernel.EVENTS_1D + kernel.EVENTS_3D


def _batch(monkeypatch, backend, n, seed=0):
    monkeypatch.setenv("MAGLAUNCH_BACKEND", backend)
    sim, _ = landing_batch(n, seed)
    assert sim.backend == backend
    return sim


def assert_parity(a: LauncherSim, b: LauncherSim, rtol: float = 1e-10) -> None:
    """Same state within ``rtol`` of each row's scale, same phases, events in the same substep."""
    ya, yb = a.state, b.state
    scale = np.maximum(np.abs(ya).max(axis=1, keepdims=True), 1.0)
    worst = float((np.abs(ya - yb) / scale).max())
    assert worst <= rtol, f"state differs by {worst:.3g} of its scale"
    np.testing.assert_array_equal(a.phase, b.phase)
    np.testing.assert_array_equal(a.modes.latched, b.modes.latched)
    np.testing.assert_allclose(a.t, b.t, rtol=0, atol=1e-12)
    for name in EVENTS:
        ea, eb = getattr(a.events, name), getattr(b.events, name)
        np.testing.assert_array_equal(np.isnan(ea), np.isnan(eb), err_msg=name)
        fin = np.isfinite(ea)
        if name.endswith("_time_s"):  # the same substep, to far below one
            np.testing.assert_allclose(ea[fin], eb[fin], rtol=0, atol=a.dt * 1e-6,
                                       err_msg=name)
        else:
            np.testing.assert_allclose(ea[fin], eb[fin], rtol=1e-8, atol=1e-9, err_msg=name)


def test_the_physics_benchmark_batch_agrees(monkeypatch):
    """Approaches that touch down on the cart (point capture): 1 s, both paths."""
    a, b = _batch(monkeypatch, "numpy", 48, 3), _batch(monkeypatch, "compiled", 48, 3)
    for sim in (a, b):
        sim.step(0.0, substeps=250)
        sim.step(np.linspace(-200.0, 200.0, 48), substeps=250)
    assert np.isfinite(a.events.touchdown_time_s).sum() >= 30
    assert_parity(a, b)


def test_a_copy_is_the_same_alone_in_a_batch_and_over_threads(monkeypatch):
    big = _batch(monkeypatch, "compiled", kernel.PARALLEL_FROM + 8, 5)
    small = _batch(monkeypatch, "compiled", kernel.PARALLEL_FROM + 8, 5)
    one = LauncherSim(small.params, 1, backend="compiled")
    one.set_state(big.state[:, 7:8].copy(), big.phase[7])
    for sim in (big, one):
        for _ in range(5):
            sim.step(50.0, substeps=100)
    np.testing.assert_array_equal(one.state[:, 0], big.state[:, 7])
    np.testing.assert_array_equal(one.events.touchdown_time_s[0], big.events.touchdown_time_s[7])
    # the serial loop gives the threaded one's bits
    monkeypatch.setattr(kernel, "PARALLEL_FROM", 10**9)
    for _ in range(5):
        small.step(50.0, substeps=100)
    np.testing.assert_array_equal(small.state, big.state)


def _landing_pair(monkeypatch, n, scenario, version="v1"):
    tasks = []
    for backend in ("numpy", "compiled"):
        monkeypatch.setenv("MAGLAUNCH_BACKEND", backend)
        tasks.append(LandingTask(n, scenario=scenario, version=version))
        assert tasks[-1].sim.backend == backend
    return tasks


def _fly(tasks, seconds, pick=None):
    """Both tasks from the same resets for ``seconds``, the cart on intercept's commands."""
    n = tasks[0].num_envs
    opts = None if pick is None else {"scenario_index": pick}
    obs = [t.reset(np.arange(n), list(range(100, 100 + n)), opts) for t in tasks]
    policy = make_policy("intercept", tasks[0], tasks[0].env_id)
    for _ in range(int(round(seconds / tasks[0].dt))):
        action, _ = policy.predict(obs[0])
        out = [t.step(action) for t in tasks]
        obs = [o[0] for o in out]
        np.testing.assert_allclose(out[0][1], out[1][1], rtol=1e-8, atol=1e-8)  # rewards
        for k in (2, 3):  # terminated, truncated
            np.testing.assert_array_equal(out[0][k], out[1][k])
        for name, term in out[0][4]["reward_terms"].items():
            np.testing.assert_allclose(term, out[1][4]["reward_terms"][name], rtol=1e-8,
                                       atol=1e-8, err_msg=name)
        np.testing.assert_allclose(obs[0], obs[1], rtol=1e-5, atol=1e-6)  # float32
        for true in (False, True):  # the raw quantities, and what the oracle reads
            np.testing.assert_allclose(tasks[0]._raw_obs(None, true), tasks[1]._raw_obs(
                None, true), rtol=1e-9, atol=1e-9)
    for name in ("energy", "max_track", "max_cart_pitch", "prev_peak", "phi", "ret",
                 "task_ret", "slide0", "slide", "max_tilt", "failure", "caught", "succeeded"):
        np.testing.assert_allclose(getattr(tasks[0], name), getattr(tasks[1], name), rtol=1e-8,
                                   atol=1e-8, err_msg=name)
    return obs


@pytest.mark.parametrize(("suite", "names", "latched"), [
    ("standard", 11, 8), pytest.param("stress", 1, 0, marks=pytest.mark.slow)])
def test_every_named_landing_v1_scenario_agrees_after_10_s(monkeypatch, suite, names, latched):
    tasks = _landing_pair(monkeypatch, names, suite)
    assert len(tasks[0].scenarios) == names
    _fly(tasks, 10.0, np.arange(names))
    assert_parity(tasks[0].sim, tasks[1].sim)
    assert np.isfinite(tasks[0].sim.events.latch_time_s).sum() >= latched


def test_random_landing_v1_draws_agree_after_10_s(monkeypatch):
    tasks = _landing_pair(monkeypatch, 24, "random:77:24")
    _fly(tasks, 10.0, np.arange(24))
    assert_parity(tasks[0].sim, tasks[1].sim)
    assert np.isfinite(tasks[0].sim.events.touchdown_time_s).sum() >= 16


@pytest.mark.slow
def test_a_thousand_random_landing_v1_draws_agree_after_10_s(monkeypatch):
    tasks = _landing_pair(monkeypatch, 1000, "random:2026:1000")
    _fly(tasks, 10.0, np.arange(1000))
    assert_parity(tasks[0].sim, tasks[1].sim)


def test_landing_v0_scenarios_agree(monkeypatch):
    tasks = _landing_pair(monkeypatch, 8, "standard", version="v0")
    _fly(tasks, 6.0, np.arange(8) % len(tasks[0].scenarios))
    assert_parity(tasks[0].sim, tasks[1].sim)


def test_takeoffs_agree(monkeypatch):
    """The attached phase, separation and free flight: one take-off per copy."""
    tasks = []
    for backend in ("numpy", "compiled"):
        monkeypatch.setenv("MAGLAUNCH_BACKEND", backend)
        tasks.append(TakeoffTask(6))
    for t in tasks:
        t.reset(np.arange(6), list(range(6)), None)
        t.step(np.linspace(-0.8, 0.8, 6 * t.single_action_space.shape[0]).reshape(6, -1))
    assert np.isfinite(tasks[0].sim.events.liftoff_time_s).all()
    assert_parity(tasks[0].sim, tasks[1].sim)


def test_frozen_copies_are_held_on_both_paths(monkeypatch):
    tasks = _landing_pair(monkeypatch, 6, "random:3:6")
    obs = [t.reset(np.arange(6), list(range(6)), {"scenario_index": np.arange(6)})
           for t in tasks]
    policy = make_policy("intercept", tasks[0], tasks[0].env_id)
    for k in range(400):
        if k == 200:
            for t in tasks:
                t.sim.freeze([1, 4])
            kept = [t.sim.state[:, [1, 4]].copy() for t in tasks]
            memory = tasks[1].autopilot.memory[:, [1, 4]].copy()
        action, _ = policy.predict(obs[0])
        obs = [t.step(action)[0] for t in tasks]
    for t, y in zip(tasks, kept, strict=True):
        np.testing.assert_array_equal(t.sim.state[:, [1, 4]], y)
        assert t.sim.t[1] == t.sim.t[4] == pytest.approx(4.0)
        assert t.sim.t[0] == pytest.approx(8.0)
    np.testing.assert_array_equal(tasks[1].autopilot.memory[:, [1, 4]], memory)
    assert_parity(tasks[0].sim, tasks[1].sim)
    tasks[1].reset(np.array([1]), [9], None)
    assert not tasks[1].sim.frozen[1] and tasks[1].sim.frozen[4]


def test_the_kernel_reads_the_autopilot_gains_in_their_order():
    from envs.autopilot import GAINS

    assert kernel.AUTOPILOT_GAINS == GAINS


def test_backend_selection_names_what_is_wrong(monkeypatch):
    monkeypatch.setenv("MAGLAUNCH_BACKEND", "fortran")
    with pytest.raises(ValueError, match="MAGLAUNCH_BACKEND = 'fortran'.*'compiled', 'numpy'"):
        LauncherSim("gabriel", 1)
    with pytest.raises(ValueError, match="backend = 'gpu'"):
        resolve_backend("gpu")
    monkeypatch.delenv("MAGLAUNCH_BACKEND")
    assert LauncherSim("gabriel", 1).backend == "compiled"  # the default where numba is
    monkeypatch.setattr(kernel, "AVAILABLE", False)
    assert resolve_backend(None) == "numpy"
    with pytest.raises(ValueError, match="numba is not installed"):
        resolve_backend("compiled")


def _both(monkeypatch, fn):
    out = {}
    for backend in ("numpy", "compiled"):
        monkeypatch.setenv("MAGLAUNCH_BACKEND", backend)
        out[backend] = fn()
    return out["numpy"], out["compiled"]


def _same(a, b, rtol=1e-9, atol=1e-9):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
    np.testing.assert_allclose(np.nan_to_num(a), np.nan_to_num(b), rtol=rtol, atol=atol)


@pytest.mark.parametrize("skids", [False, True])
def test_predicted_touchdowns_agree(monkeypatch, skids):
    """Glides at 14-20 m/s in a steady wind and in a wind asked every step; some start below
    the plane, some pass x_max, some are still flying at t_max."""
    from envs.physics import load_params, uav_flight_state
    from envs.physics.prediction import predict_touchdown

    params = load_params("gabriel-flight")
    rng = np.random.default_rng(4)
    n = 40
    rows = uav_flight_state(rng.uniform(-0.5, 4.0, n), rng.uniform(14.0, 20.0, n),
                            rng.uniform(-0.12, -0.02, n), 0.0, 0.0, rng.uniform(-1.5, 1.5, n),
                            heading_rad=rng.uniform(-0.3, 0.3, n))
    for wind in (np.array([1.0, -0.5, 0.0]), lambda t: np.stack([np.cos(t), np.sin(t), 0 * t])):
        a, b = _both(monkeypatch, lambda w=wind: predict_touchdown(
            params, rows, w, t_max_s=0.7, x_max_m=9.0, skids=skids))
        assert 10 < a.reached.sum() < n - 10
        np.testing.assert_array_equal(a.reached, b.reached)
        np.testing.assert_array_equal(a.crashed, b.crashed)
        for name in ("time_s", "x_m", "y_m", "velocity_f", "velocity_p_f", "attitude_rad"):
            _same(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize("version", ["v0", "v1"])
def test_replayed_touchdowns_agree(monkeypatch, version):
    """The oracle's plan: each copy's UAV alone with its episode's gusts (and autopilot)."""
    def replay():
        task = LandingTask(24, scenario="random:11:24", version=version)
        task.reset(np.arange(24), list(range(24)), {"scenario_index": np.arange(24)})
        return task.replay_touchdown(np.arange(24))

    a, b = _both(monkeypatch, replay)
    assert np.isfinite(a["time_s"]).sum() >= 20
    for name in a:
        _same(a[name], b[name])


def test_the_threaded_free_flight_is_the_serial_one(monkeypatch):
    from envs.physics import load_params, uav_flight_state
    from envs.physics.prediction import predict_touchdown

    monkeypatch.setenv("MAGLAUNCH_BACKEND", "compiled")
    params = load_params("gabriel-flight")
    n = kernel.PARALLEL_FROM + 16
    rng = np.random.default_rng(8)
    rows = uav_flight_state(rng.uniform(0.5, 3.0, n), rng.uniform(14.0, 20.0, n), -0.05)
    threaded = predict_touchdown(params, rows, None, t_max_s=2.0)
    monkeypatch.setattr(kernel, "PARALLEL_FROM", 10**9)
    serial = predict_touchdown(params, rows, None, t_max_s=2.0)
    assert threaded.reached.sum() > n // 2
    for name in ("time_s", "x_m", "y_m", "velocity_f", "velocity_p_f", "attitude_rad"):
        np.testing.assert_array_equal(getattr(threaded, name), getattr(serial, name))


# ---- the environment's random streams ---------------------------------------------------------


def test_streams_are_splitmix64_and_box_muller():
    """Against the published SplitMix64 sequence (state 1234567) and the definition itself."""
    from envs import rng as R

    bits = [6457827717110365317, 3203168211198807973, 9817491932198370423]
    u = R.uniform(np.array([1234567], dtype=np.uint64), np.zeros(1, dtype=np.uint64), 3)
    np.testing.assert_array_equal(u[:, 0], [((b >> 11) + 0.5) * 2.0**-53 for b in bits])
    keys = np.random.default_rng(1).integers(0, 2**63, 50).astype(np.uint64)
    counters = np.random.default_rng(2).integers(0, 10**6, 50).astype(np.uint64)
    with np.errstate(over="ignore"):
        out = [R.mix(keys + (counters + np.uint64(j + 1)) * R.GOLDEN) for j in range(6)]
    ref = ((np.array(out) >> np.uint64(11)).astype(float) + 0.5) * 2.0**-53
    np.testing.assert_array_equal(R.uniform(keys, counters, 6), ref)
    for k in (1, 5, 6):
        m = (k + 1) // 2
        r, ang = np.sqrt(-2.0 * np.log(ref[:m])), 2.0 * np.pi * ref[m:2 * m]
        box_muller = np.concatenate([r * np.cos(ang), r * np.sin(ang)])[:k]
        np.testing.assert_allclose(R.normal(keys, counters, k), box_muller, rtol=0, atol=1e-15)


def test_an_inclined_tilted_track_agrees():
    """The track frame apart from f (inclination, tilt): the attached run of a take-off."""
    import warnings

    from envs.physics import Phase, load_params, rest_state

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        params = load_params("gabriel")
    over = {"environment.track_inclination_rad": np.array([0.0, 0.02, -0.01]),
            "environment.track_tilt_rad": np.array([0.0, 0.004, 0.01])}
    sims = [LauncherSim(params, 3, over, backend=b) for b in ("numpy", "compiled")]
    for sim in sims:
        sim.set_state(rest_state(sim.model, 0.0, loaded=True), Phase.ATTACHED)
        for _ in range(30):
            sim.step(np.array([2000.0, 2200.0, 1800.0]), substeps=50)
    assert (sims[0].state[0] > 20.0).all()
    assert_parity(*sims)
