"""The UAV's control inputs, trim, autopilot and the Landing-v1 world (issue 11)."""

from __future__ import annotations

import typing
import warnings

import gymnasium
import numpy as np
import pytest
import yaml

import envs
from envs.approaches import load_approach_distribution, resolve_approaches
from envs.autopilot import check_settings, default_settings
from envs.config import CONFIGS, ConfigError, _task_file, build, task_defaults
from envs.landing import LandingTask, decode
from envs.physics import Phase, PhysicsModel, load_params
from envs.physics.actuators import Actuators, neutral
from envs.physics.dynamics import uav_derivative
from envs.physics.prediction import predict_touchdown
from envs.physics.trim import TrimError, trim_glide
from envs.scenarios import Track

TRACK = task_defaults(Track, "landing", "track")

with warnings.catch_warnings():
    warnings.simplefilter("ignore", UserWarning)
    FLIGHT = load_params("gabriel-flight")
    PAPERS = load_params("gabriel")
SMALL = {"scenario_pool": {"size": 24}}


def model(n, params=FLIGHT, over=None):
    return PhysicsModel(params.batch(n, over or {}))


# ---- control inputs in the physics core ------------------------------------------------------


class Neutral:
    """A controller that holds the papers' fixed controls."""

    def __init__(self, m):
        self.m = m

    def command(self, t, uav, wind, dt, captured):
        return neutral(self.m, uav.shape[1])

    def take(self, idx):
        return self


def test_neutral_controls_reproduce_the_passive_uav_bit_for_bit():
    # approaches that fly, touch down on the cart and are caught (the benchmark's): every
    # state, event and force equal
    from evaluation.benchmark import landing_batch

    runs = []
    for controls in ("none", "array", "controller"):
        sim, _ = landing_batch(4, seed=1)
        states = []
        for _ in range(60):
            c = None if controls == "none" else neutral(sim.model, 4) if controls == "array" \
                else Neutral(sim.model)
            sim.step(0.0, None, substeps=10, controls=c)
            states.append(sim.state.copy())
        runs.append((np.array(states), sim.events.touchdown_time_s.copy(),
                     sim.events.peak_reaction_force_N.copy()))
    assert np.isfinite(runs[0][1]).sum() >= 3  # caught
    for other in runs[1:]:
        assert np.array_equal(runs[0][0], other[0])
        assert np.array_equal(runs[0][1], other[1], equal_nan=True)
        assert np.array_equal(runs[0][2], other[2])


def test_each_control_derivative_has_its_sign():
    # a step on each input from trimmed flight gives the expected angular/linear acceleration
    m = model(1)
    tr = trim_glide(m, 17.0, -np.radians(4.0), np.zeros(3), 10.0)
    base = uav_derivative(0.0, tr.uav, m, np.zeros((3, 1)), np.empty_like(tr.uav), tr.controls)

    def step(row, delta):
        c = tr.controls.copy()
        c[row] += delta
        return uav_derivative(0.0, tr.uav, m, np.zeros((3, 1)), np.empty_like(tr.uav), c)

    d = step(0, 0.05)  # elevator trailing edge down: nose down, more lift (upward: -z)
    assert d[11, 0] - base[11, 0] < -1.0 and d[9, 0] - base[9, 0] < 0.0
    d = step(1, 0.05)  # aileron: roll right, slight adverse yaw
    assert d[10, 0] - base[10, 0] > 1.0 and d[12, 0] - base[12, 0] < 0.0
    d = step(2, 1.0)  # thrust: accelerates forward, no moment
    assert d[7, 0] - base[7, 0] == pytest.approx(np.cos(tr.pitch_rad[0]) / m.m_b, rel=1e-9)
    assert np.allclose(d[10:13], base[10:13], atol=1e-12)
    # magnitude of the elevator's pitch acceleration: C_m_de q S c de / I_yy (analytic)
    q = 0.5 * 1.225 * (1 - 10.1 / 44300) ** 4.256 * 17.0 ** 2
    expect = m.Cmde * q * m.S * m.chord * 0.05 / 0.0367
    assert step(0, 0.05)[11, 0] - base[11, 0] == pytest.approx(expect, rel=2e-3)


def test_actuators_are_first_order_lags_within_their_limits():
    m = model(2)
    act = Actuators(m)
    cmd = np.array([[0.2, 5.0], [-0.1, -5.0], [3.0, 50.0]])
    for _ in range(25):
        act.update(m, cmd, 0.002)
    t = 25 * 0.002
    lag_s, lag_t = 1 - np.exp(-t / 0.03), 1 - np.exp(-t / 0.1)
    assert act.position[0, 0] == pytest.approx(0.2 * lag_s, rel=1e-12)
    assert act.position[1, 0] == pytest.approx(-0.1 * lag_s, rel=1e-12)
    assert act.position[2, 0] == pytest.approx(3.0 * lag_t, rel=1e-12)
    # clipped: elevator and aileron to +-0.35 rad, thrust to 8 N
    assert act.position[:, 1] == pytest.approx([0.35 * lag_s, -0.35 * lag_s, 8.0 * lag_t])


def test_trim_residual_below_1e9_and_crabbed_into_crosswind():
    n = 6
    m = model(n)
    va = np.array([14.0, 16.0, 18.0, 20.0, 17.0, 17.0])
    gam = -np.radians([3.0, 4.0, 5.0, 6.0, 4.0, 4.0])
    wind = np.array([[0, 0, 0, 0, -6.0, 2.0], [0, 0, 0, 0, 3.0, -3.0], [0.0] * 6])
    tr = trim_glide(m, va, gam, wind, 10.0)
    assert np.all(tr.residual_force_N < 1e-9) and np.all(tr.residual_moment_Nm < 1e-9)
    # the ground velocity runs along the track at the glide angle
    v = tr.uav[7:10]
    assert np.allclose(v[1], 0.0, atol=1e-12)
    assert np.allclose(np.arctan2(v[2], v[0]), -gam, rtol=1e-12)
    # the air velocity has the airspeed; the heading is the crab into the crosswind
    va_f = v - wind
    assert np.allclose(np.linalg.norm(va_f, axis=0), va, rtol=1e-12)
    # wind toward +y: the nose points into it (-y)
    assert tr.heading_rad[4] < -0.1 and tr.heading_rad[5] > 0.1 and tr.heading_rad[0] == 0
    with pytest.raises(TrimError, match="outside the limits"):  # 6 deg in a tailwind
        trim_glide(model(1), 14.0, -np.radians(6.0), np.array([5.0, 0.0, 0.0]), 10.0)
    with pytest.raises(TrimError, match="cannot fly along the track"):
        trim_glide(model(1), 10.0, -np.radians(4.0), np.array([-12.0, 0.0, 0.0]), 10.0)


def test_trimmed_start_has_no_transient_in_calm_air():
    # the nominal approach (calm, no lateral offset): P starts on its glide path, trimmed
    t = LandingTask(1, "nominal", version="v1")
    t.reset(np.arange(1), [0], None)
    start = t.sim.state[13:].copy()
    controls = t.sim.actuators.position.copy()
    for _ in range(100):  # 2 s
        t.step(np.zeros((1, 1)))
    end = t.sim.state[13:]
    assert np.max(np.abs(end[7:10] - start[7:10])) < 2e-3  # m/s
    assert np.max(np.abs(end[3:7] - start[3:7])) < 1e-4  # quaternion
    assert np.max(np.abs(t.sim.actuators.position - controls)) < 2e-3
    assert t.autopilot.glide_err[0] < 1e-3 and t.autopilot.speed_err[0] < 0.01


def test_autopilot_lands_at_its_target_sink_in_calm_air():
    sset = resolve_approaches("random:5:24", FLIGHT, TRACK, 0, 24,
                              distribution=_calm())
    task = LandingTask(24, sset, SMALL, version="v1")
    idx = np.arange(24)
    task.reset(idx, list(range(24)), {"scenario_index": idx})
    res = task.replay_touchdown(idx, t_max_s=60.0)
    assert np.all(np.isfinite(res["time_s"]))
    err = np.abs(res["p_sink_mps"] - sset.settings["touchdown_sink_mps"])
    assert err.max() < 0.1
    assert np.max(np.abs(res["p_y_m"])) < 0.05
    assert np.max(np.abs(res["bank_rad"])) < 0.02
    assert np.percentile(res["glide_path_error_m"], 95) < 0.3
    assert np.percentile(res["airspeed_error_mps"], 95) < 0.5


def _calm():
    import dataclasses

    return dataclasses.replace(load_approach_distribution(), wind_along_mps=(0.0, 0.0),
                               wind_across_mps=(0.0, 0.0), turbulence="none")


# ---- Landing-v1 ---------------------------------------------------------------------------------


def test_landing_v1_is_registered_and_v0_stays():
    assert {"MagLaunch/Landing-v0", "MagLaunch/Landing-v1"} <= set(gymnasium.registry)
    env = gymnasium.make("MagLaunch/Landing-v1", scenario="nominal")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (17,) and env.unwrapped.task.version == "v1"
    vec = gymnasium.make_vec("MagLaunch/Landing-v1", num_envs=2, scenario="nominal")
    assert vec.reset(seed=0)[0].shape == (2, 17)
    sb3 = envs.make_sb3_vec_env("MagLaunch/Landing-v1", 2, seed=0, scenario="nominal")
    assert sb3.reset().shape == (2, 17)


@pytest.mark.parametrize("contact", [pytest.param("point", marks=pytest.mark.slow), "platform"])
def test_paper_landing_in_v1_is_v0s_bit_for_bit(contact):
    # the papers' passive UAV flies exactly as in Landing-v0; with the papers' point contact
    # the whole episode is v0's, on the platform everything up to the touchdown
    a = LandingTask(1, "paper-landing", version="v0")
    b = LandingTask(1, "paper-landing", {"contact": contact}, version="v1")
    oa, ob = a.reset(np.arange(1), [3], None), b.reset(np.arange(1), [3], None)
    assert np.array_equal(oa[0], ob[0, :15]) and ob[0, 15] == 0.0
    from agents.policies import make_policy

    pol = make_policy("intercept", a, a.env_id)  # acts on v0's observations, drives both
    pol.reset(np.arange(1), a.reset_info(np.arange(1)))
    obs = oa
    for _ in range(1000):
        act, _ = pol.predict(obs)
        ra, rb = a.step(act), b.step(act)
        obs = ra[0]
        if contact == "platform" and a.sim.phase[0] != Phase.FREE:
            break
        assert np.array_equal(a.sim.state, b.sim.state)
        assert np.array_equal(ra[0][0], rb[0][0, :15]) and ra[1][0] == rb[1][0]
        if ra[2][0]:
            break
    assert np.isfinite(a.sim.events.touchdown_time_s[0])
    if contact == "point":
        assert ra[2][0]
        ma, mb = a.episode_metrics(np.arange(1)), b.episode_metrics(np.arange(1))
        assert ma["peak_reaction_force_N"][0] == mb["peak_reaction_force_N"][0]
        assert np.isnan(mb["glide_path_error_m"][0])  # no autopilot flew


def test_telemetry_delays_and_holds_what_the_cart_sees():
    t = LandingTask(1, "telemetry", version="v1")
    obs = t.reset(np.arange(1), [0], None)
    ages, lags = [], []
    act = np.zeros((1, 1))
    for _ in range(60):
        obs, *_ = t.step(act)
        o, true = decode(obs), t._raw_obs(None, true=True)
        ages.append(o["telemetry_age_s"][0])
        lags.append(true[0, 0] - o["rel_x_m"][0])  # the UAV moved on since its sample
    ages = np.round(np.array(ages[10:]), 9)
    # 15 Hz updates, 0.1 s latency at 50 Hz: ages 0.10 .. 0.16 s, never fresher
    assert ages.min() == pytest.approx(0.10) and ages.max() == pytest.approx(0.16)
    v = t.sim.state[20, 0]  # P_now - P_sample: the UAV's own travel over the sample's age
    assert np.median(lags[10:]) == pytest.approx(v * np.median(ages), rel=0.15)


@pytest.mark.slow
def test_turbulence_follows_the_mean_wind():
    sset = resolve_approaches("standard", FLIGHT, TRACK)
    k = {n: i for i, n in enumerate(sset.names)}
    w = sset.wind_mps
    assert sset.w20_mps[k["headwind"]] == pytest.approx(np.hypot(*w[:2, k["headwind"]]))
    assert sset.w20_mps[k["crosswind"]] == pytest.approx(3.0)
    assert sset.w20_mps[k["gusty"]] == pytest.approx(30 * 0.514444)  # moderate, as v0's
    assert sset.w20_mps[k["nominal"]] == 0.0
    severe = resolve_approaches("severe", FLIGHT, TRACK)
    assert severe.w20_mps[0] == pytest.approx(45 * 0.514444)
    pool = resolve_approaches("random:3:64", FLIGHT, TRACK, 0, 64)
    speed = np.hypot(pool.wind_mps[0], pool.wind_mps[1])
    ratio = pool.w20_mps / speed
    assert np.all((ratio >= 1.0 - 1e-12) & (ratio <= 2.0 + 1e-12))  # gustiness 1-2
    assert np.all(np.abs(pool.wind_mps[0]) <= 6.0) and np.all(np.abs(pool.wind_mps[1]) <= 3.0)


@pytest.mark.slow
def test_v1_metrics_are_reported():
    t = LandingTask(2, "nominal", version="v1")
    from agents.policies import make_policy

    pol = make_policy("intercept", t, t.env_id)
    obs = t.reset(np.arange(2), [0, 1], None)
    pol.reset(np.arange(2), t.reset_info(np.arange(2)))
    for _ in range(600):
        a, _ = pol.predict(obs)
        obs, _, term, trunc, _ = t.step(a)
        if np.all(term | trunc):
            break
    m = t.episode_metrics(np.arange(2))
    assert np.all(m["captured"])
    assert np.all(np.abs(m["touchdown_lateral_offset_m"]) < 0.01)
    assert np.all(np.abs(m["touchdown_bank_rad"]) < 0.01)
    assert np.all((m["touchdown_pitch_rad"] > 0.0) & (m["touchdown_pitch_rad"] < 0.25))
    assert np.all(m["glide_path_error_m"] < 0.05) and np.all(m["airspeed_error_mps"] < 0.3)
    assert np.all(np.abs(m["touchdown_sink_rate_mps"] - 0.3) < 0.1)


# ---- bad input ----------------------------------------------------------------------------------


def test_bad_autopilot_and_scenario_input_names_the_field(tmp_path, monkeypatch):
    with pytest.raises(ConfigError, match=r"autopilot\.roll_kp = 50\.0 is not allowed"):
        check_settings({"roll_kp": np.array([50.0])})
    with pytest.raises(ConfigError, match=r"autopilot\.touchdown_sink_mps = -0\.1 .*\[0\.05"):
        LandingTask(1, "nominal", {"autopilot": {"touchdown_sink_mps": -0.1}}, version="v1")
    with pytest.raises(ConfigError, match="unknown config key autopilot.'rol_kp'"):
        LandingTask(1, "nominal", {"autopilot": {"rol_kp": 1.0}}, version="v1")
    # scenario files: flare above the start, a negative latency, a sink at or below zero
    import envs.approaches as ap
    import envs.scenarios as sc

    folder = tmp_path / "v1"
    folder.mkdir()
    (folder / "distribution.yaml").write_text((ap.V1_DIR / "distribution.yaml").read_text())
    (folder / "suites.yaml").write_text("standard: [high]\n")
    (folder / "high.yaml").write_text(
        "name: high\napproach: {distance_m: 40.0, glide_deg: 3.0, airspeed_mps: 17.0, "
        "aim_m: 40.0}\nautopilot: {flare_height_m: 3.0}\n")
    (folder / "late.yaml").write_text(
        "name: late\napproach: {distance_m: 90.0, glide_deg: 4.0, airspeed_mps: 17.0, "
        "aim_m: 40.0}\ntelemetry: {latency_s: -0.05}\n")
    (folder / "sink.yaml").write_text(
        "name: sink\napproach: {distance_m: 90.0, glide_deg: 4.0, airspeed_mps: 17.0, "
        "aim_m: 40.0}\nautopilot: {touchdown_sink_mps: 0.0}\n")
    monkeypatch.setattr(ap, "V1_DIR", folder)
    sc._resolve_cached.cache_clear()
    with pytest.raises(ConfigError, match=r"flare_height_m = 3\.0 is not allowed: must be "
                                          r"below the start height"):
        resolve_approaches("high", FLIGHT, TRACK)
    with pytest.raises(ConfigError, match=r"telemetry\.latency_s = -0\.05 is not allowed"):
        resolve_approaches("late", FLIGHT, TRACK)
    with pytest.raises(ConfigError, match=r"autopilot\.touchdown_sink_mps = 0\.0 is not "
                                          "allowed"):
        resolve_approaches("sink", FLIGHT, TRACK)
    assert sc.named_scenarios(folder) == ["high", "late", "sink"]
    sc._resolve_cached.cache_clear()


def test_task_settings_have_one_source_the_task_files():
    """The config dataclasses declare types and ranges, no values: a key missing from the
    task file is refused, and code without a task reads the file's values."""
    import dataclasses

    from envs.landing import LandingConfig
    from envs.takeoff import TakeoffConfig

    def fields_of(cls):
        for f in dataclasses.fields(cls):
            yield cls, f
            tp = typing.get_type_hints(cls)[f.name]
            for arg in (tp, *typing.get_args(tp)):
                if dataclasses.is_dataclass(arg):
                    yield from fields_of(arg)

    with_default = [f"{c.__name__}.{f.name}" for c, f in
                    (*fields_of(LandingConfig), *fields_of(TakeoffConfig))
                    if f.default is not dataclasses.MISSING
                    or f.default_factory is not dataclasses.MISSING]
    assert with_default == []
    assert LandingTask(1, "nominal", version="v1").cfg.autopilot == default_settings()
    assert LandingTask(1, "nominal").cfg.track == TRACK
    assert TRACK.length_m == yaml.safe_load(
        (CONFIGS / "tasks" / "landing.yaml").read_text())["track"]["length_m"]
    with pytest.raises(ConfigError, match=r"config key 'autopilot.flare_height_m' is required"):
        build(LandingConfig, {**_task_file("landing-v1"), "autopilot": {}})


def test_predicted_touchdown_with_the_autopilot_matches_the_episode():
    # the calm-air prediction of the scenario set (4 ms screening) and the episode's own flight
    t = LandingTask(1, "nominal", version="v1")
    t.reset(np.arange(1), [0], None)
    res = t.replay_touchdown(np.arange(1))
    assert res["x_m"][0] == pytest.approx(t.scenarios.touchdown_x_m[0], abs=0.01)
    assert res["time_s"][0] == pytest.approx(t.scenarios.touchdown_time_s[0], abs=0.005)
    m = model(1)
    pred = predict_touchdown(m, t.scenarios.uav_rows, None, 30.0)  # no autopilot: a glide
    assert pred.reached[0] and pred.x_m[0] != pytest.approx(res["x_m"][0], abs=1.0)


# ---- the acceptance figures (200 draws; slow) ---------------------------------------


@pytest.mark.slow
def test_autopilot_alone_over_200_draws():
    from evaluation.approach import fly, summarise

    calm = summarise(fly("calm", 200, 2026))
    assert calm["reached"] == 1.0 and calm["sink_error_max_mps"] <= 0.1
    assert calm["glide_path_error_p95_m"] <= 0.3 and calm["airspeed_error_p95_mps"] <= 0.5
    assert calm["lateral_offset_p95_m"] <= 0.05
    assert summarise(fly("light", 200, 2026))["lateral_offset_p95_m"] <= 0.13
    assert summarise(fly("gusty", 200, 2026))["within_half_width"] >= 0.90


@pytest.mark.slow
def test_baselines_catch_the_autopilot_over_200_draws():
    from agents.rollout import run_landing

    for policy, target in (("oracle", 0.99), ("intercept", 0.98)):
        rows, _ = run_landing(policy, "random:2026:200", 1, 0, version="v1")
        assert np.mean([r["captured"] for r in rows]) >= target, policy
        sink = np.array([r["touchdown_sink_rate_mps"] for r in rows if r["captured"]])
        assert 0.2 <= np.median(sink) <= 0.8 and np.percentile(sink, 95) <= 1.5


@pytest.mark.slow
def test_evaluate_cli_on_landing_v1(tmp_path):
    import json

    from evaluation import evaluate

    out = tmp_path / "ev"
    rc = evaluate.main(["--env", "landing-v1", "--suite", "nominal", "--episodes-per-scenario",
                        "1", "--policies", "intercept", "--out", str(out)])
    assert rc == 0
    entry = json.loads((out / "summary.json").read_text())["policies"]["intercept"]
    assert entry["capture_rate"] == 1.0
    for key in ("touchdown_lateral_offset_m", "touchdown_bank_rad", "glide_path_error_m",
                "airspeed_error_mps"):
        assert entry[key]["max"] is not None, key
    assert entry["touchdown_sink_rate_mps"]["max"] < 0.5

