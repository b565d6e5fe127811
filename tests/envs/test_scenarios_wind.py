"""Scenarios, per-copy random streams and Dryden turbulence."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from envs import rng as R
from envs.config import ConfigError, task_defaults
from envs.passive import load_distribution, load_scenario
from envs.passive import resolve_passive as resolve
from envs.physics import load_params, uav_flight_state
from envs.physics.prediction import predict_touchdown
from envs.scenarios import Track, named_scenarios, suites
from envs.wind import DrydenBatch, dryden_parameters

TRACK = task_defaults(Track, "landing", "track")


@pytest.fixture(scope="module")
def params():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return load_params("gabriel")


def test_named_scenarios_and_suites(params):
    names = named_scenarios()
    for required in ("paper-landing", "nominal", "fast-low", "slow-high", "headwind",
                     "tailwind", "gusty", "noisy", "late"):
        assert required in names
    assert sorted(suites()["standard"]) == sorted(names)
    assert suites()["paper"] == ["paper-landing"]
    s = resolve("standard", params, TRACK)
    assert s.names == tuple(suites()["standard"])
    assert TRACK.usable(s.touchdown_x_m, s.touchdown_y_m).all()
    k = s.names.index
    assert s.wind_mps[0, k("headwind")] == -3.0 and s.wind_mps[0, k("tailwind")] == 3.0
    assert s.w20_mps[k("gusty")] > 0 and s.w20_mps[k("nominal")] == 0
    assert s.noise[k("noisy")] and s.delay_steps[k("noisy")] == 1
    assert s.uav["ahead_m"][k("late")] > s.uav["ahead_m"][k("nominal")]
    # P2's landing starts where its calm-air touchdown point is the cart's start
    assert s.touchdown_x_m[k("paper-landing")] == pytest.approx(0.0, abs=1e-9)
    assert s.touchdown_time_s[k("paper-landing")] == pytest.approx(5.574, abs=0.01)
    assert load_scenario("paper-landing").uav.drag_coefficient_0 == 0.0243


def test_random_draws_are_seeded_screened_and_within_the_ranges(params):
    a = resolve("random:7:40", params, TRACK)
    b = resolve("random:7:40", params, TRACK)
    c = resolve("random:8:40", params, TRACK)
    assert len(a) == 40 and a.names[0] == "random:7:40#0"
    assert np.array_equal(a.uav["altitude_m"], b.uav["altitude_m"])
    assert not np.array_equal(a.uav["altitude_m"], c.uav["altitude_m"])
    dist = load_distribution()
    for f in ("ahead_m", "altitude_m", "airspeed_mps", "flight_path_rad", "pitch_rad",
              "thrust_N", "lateral_m", "heading_rad"):
        lo, hi = getattr(dist, f)
        assert np.all((a.uav[f] >= lo) & (a.uav[f] <= hi)), f
    assert set(np.unique(a.w20_mps)) <= {0.0, 15 * 0.514444}
    track = TRACK
    assert track.usable(a.touchdown_x_m, a.touchdown_y_m).all()
    # the screening's coarse flight agrees with the simulator's own step
    u = a.uav
    rows = uav_flight_state(u["altitude_m"], u["airspeed_mps"], u["flight_path_rad"],
                            u["pitch_rad"], u["ahead_m"], u["lateral_m"], u["heading_rad"],
                            a.wind_mps)
    fine = predict_touchdown(params.batch(40, {"uav.thrust_N": u["thrust_N"]}), rows,
                             a.wind_mps)
    assert np.abs(fine.x_m - a.touchdown_x_m).max() < 0.05
    assert np.abs(fine.y_m - a.touchdown_y_m).max() < 1e-3


def test_screening_cache_round_trip(params, tmp_path, monkeypatch):
    monkeypatch.setenv("MAGLAUNCH_CACHE", str(tmp_path))
    from envs import scenarios

    scenarios._resolve_cached.cache_clear()
    a = resolve("random:3:12", params, TRACK)
    assert len(list(tmp_path.glob("draws-*.npz"))) == 1
    scenarios._resolve_cached.cache_clear()
    b = resolve("random:3:12", params, TRACK)
    assert a.names == b.names
    for f in a.uav:
        assert np.array_equal(a.uav[f], b.uav[f])
    assert np.array_equal(a.touchdown_x_m, b.touchdown_x_m)


def test_bad_specs(params):
    for bad in ("random:1", "random:-1:5", "random:1:0", "no-such-case"):
        with pytest.raises(ConfigError, match="is not allowed"):
            resolve(bad, params, TRACK)


# ---- random streams ----------------------------------------------------------------------


def test_streams_are_per_copy_and_batch_independent():
    keys = np.array([R.key_from_seed(s) for s in range(6)])
    s = R.Streams(6)
    s.seed(np.arange(6), keys)
    batch = np.concatenate([s.normal(3) for _ in range(4)], axis=0)
    for i in range(6):
        alone = R.Streams(1)
        alone.seed([0], keys[i:i + 1])
        one = np.concatenate([alone.normal(3) for _ in range(4)], axis=0)[:, 0]
        assert np.array_equal(one, batch[:, i])
    u = R.uniform(R.derive(keys, 5), np.zeros(6, np.uint64), 20000)
    assert u.min() > 0 and u.max() < 1
    assert u.mean() == pytest.approx(0.5, abs=0.005)
    z = R.normal(keys, np.zeros(6, np.uint64), 20000)
    assert z.mean() == pytest.approx(0.0, abs=0.02) and z.std() == pytest.approx(1.0, abs=0.02)
    assert abs(np.corrcoef(z[:, 0], z[:, 1])[0, 1]) < 0.03
    with pytest.raises(ValueError, match="seed = -3"):
        R.key_from_seed(-3)


# ---- Dryden turbulence -------------------------------------------------------------------


def test_dryden_parameters_follow_mil_f_8785c():
    l_u, l_w, s_u, s_w = dryden_parameters(30 * 0.3048, 30 * 0.514444)  # 30 ft, moderate
    assert l_w == pytest.approx(30 * 0.3048)
    assert l_u == pytest.approx(30 / (0.177 + 0.000823 * 30) ** 1.2 * 0.3048)
    assert s_w == pytest.approx(0.1 * 30 * 0.514444)
    assert s_u / s_w == pytest.approx(1 / (0.177 + 0.000823 * 30) ** 0.4)


@pytest.mark.parametrize("dt", [0.02, 0.005])
def test_dryden_statistics(dt):
    n, h, v, w20 = 4000, 10.0, 20.0, 15 * 0.514444
    d = DrydenBatch(n)
    d.reset(np.arange(n), np.array([R.key_from_seed(i) for i in range(n)]), w20, h, v)
    l_u, l_w, s_u, s_w = dryden_parameters(h, w20)
    lag = round(0.2 / dt)
    first = d.gust(h, v)
    samples = [first]
    for _ in range(lag):
        d.step(dt, h, v)
    samples.append(d.gust(h, v))
    g0, g1 = samples
    assert g0[0].std() == pytest.approx(s_u, rel=0.05)
    assert g0[1].std() == pytest.approx(s_u, rel=0.05)
    assert g0[2].std() == pytest.approx(s_w, rel=0.05)
    assert g1[2].std() == pytest.approx(s_w, rel=0.05)  # stationary
    rho = np.corrcoef(g0[0], g1[0])[0, 1]
    assert rho == pytest.approx(np.exp(-v * 0.2 / l_u), abs=0.04)
    tw = l_w / v
    x = v * 0.2 / l_w
    rho_w = np.corrcoef(g0[2], g1[2])[0, 1]
    assert rho_w == pytest.approx(np.exp(-x) * (1 - x / 2), abs=0.05)  # Dryden's w correlation
    assert tw > 0
    off = DrydenBatch(3)
    off.reset(np.arange(3), np.array([R.key_from_seed(i) for i in range(3)]), 0.0, h, v)
    off.step(dt, h, v)
    assert np.all(off.gust(h, v) == 0.0)


def test_the_test_session_keeps_the_scenario_cache_in_its_tmp(tmp_path_factory):
    import os

    from envs.scenarios import cache_dir

    base = tmp_path_factory.getbasetemp().resolve()
    assert cache_dir().resolve().is_relative_to(base)
    assert Path(os.environ["SB3_LOGDIR"]).resolve().is_relative_to(base)
