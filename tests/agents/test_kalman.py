"""The kalman baseline (agents.landing_baselines.Kalman): what it reads, its declared state,
and that it beats intercept where intercept's filter is its weakness."""

from __future__ import annotations

import numpy as np
import pytest

from agents.policies import make_policy
from agents.rollout import run_landing
from envs.landing import LandingTask


def attributes(obj, path="kalman", out=None):
    """Every array and number of a controller and its filters, by path."""
    out = {} if out is None else out
    for k, v in vars(obj).items():
        if isinstance(v, np.ndarray):
            out[f"{path}.{k}"] = v.copy()
        elif isinstance(v, bool | int | float):
            out[f"{path}.{k}"] = v
        elif type(v).__module__.startswith("agents."):
            attributes(v, f"{path}.{k}", out)
    return out


def test_kalman_needs_its_settings_and_reads_its_sensors_from_the_reset_info():
    with pytest.raises(ValueError, match="kalman needs the task config's 'kalman' settings"):
        make_policy("kalman", LandingTask(1, "nominal"), "MagLaunch/Landing-v0")
    t = LandingTask(3, "standard", version="v1")
    k = make_policy("kalman", t, t.env_id)
    assert k.needs == ()  # deployable: a residual base
    pick = np.array([1, 8, 9])  # nominal, noisy, telemetry
    t.reset(np.arange(3), [0, 1, 2], {"scenario_index": pick})
    k.reset(np.arange(3), t.reset_info(np.arange(3)))
    floor_m, floor_v = t.cfg.kalman.noise_floor_m, t.cfg.kalman.noise_floor_mps
    noise = t.cfg.observation.noise_std
    assert k.r[0, 0] == floor_m**2 and k.r[1, 0] == floor_v**2  # ideal link
    assert k.r[0, 1] == pytest.approx(noise["rel_x_m"] ** 2) and k.delay[1] == 1  # noisy
    assert k.r[0, 2] == pytest.approx(0.02**2) and k.r[2, 2] == pytest.approx(0.04**2)
    assert k.r[1, 2] == pytest.approx(0.05**2) and k.delay[2] == 0  # telemetry: the link's


def test_a_restored_kalman_continues_bit_for_bit():
    def fresh():
        t = LandingTask(4, "degraded", version="v1")
        obs = t.reset(np.arange(4), [5, 6, 7, 8], {"scenario_index": np.array([0, 1, 2, 4])})
        k = make_policy("kalman", t, t.env_id)
        k.reset(np.arange(4), t.reset_info(np.arange(4)))
        return t, k, obs

    t, k, obs = fresh()
    for _ in range(150):
        a, _ = k.predict(obs)
        obs, *_ = t.step(a)
    saved_t, saved_k, saved_obs = t.state_dict(), k.state_dict(), obs.copy()
    before = attributes(k)
    first = []
    for _ in range(200):
        a, _ = k.predict(obs)
        first.append(a.copy())
        obs, *_ = t.step(a)
    t2, k2, _ = fresh()
    t2.load_state_dict(saved_t)
    k2.load_state_dict(saved_k)
    after = attributes(k2)
    assert sorted(before) == sorted(after)
    assert [p for p in before if not np.array_equal(before[p], after[p], equal_nan=True)] == []
    obs = saved_obs
    for a0 in first:
        a, _ = k2.predict(obs)
        assert np.array_equal(a, a0)
        obs, *_ = t2.step(a)


def test_kalman_lands_softer_than_intercept_through_noise_and_a_real_link():
    """On noisy sensors and the telemetry link (seeds used nowhere else) the filter's
    estimate brings the UAV down at under half intercept's along-track speed, softer, and
    loses no landing."""
    for scenario in ("noisy", "telemetry"):
        out = {}
        for p in ("intercept", "kalman"):
            rows, _ = run_landing(p, scenario, 16, 7000, version="v1")
            out[p] = (np.array([r["touchdown_rel_speed_along_mps"] for r in rows]),
                      np.array([r["peak_reaction_force_N"] for r in rows]),
                      sum(r["success"] for r in rows))
        (vi, fi, si), (vk, fk, sk) = out["intercept"], out["kalman"]
        assert np.percentile(vk, 95) < 0.5 * np.percentile(vi, 95), scenario
        assert np.percentile(fk, 95) < 0.8 * np.percentile(fi, 95), scenario
        assert sk >= si, scenario
