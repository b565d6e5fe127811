"""The degraded world (issue 21): telemetry-poor, mismatch, gust-front, the suite degraded and
the distribution degraded-train; their draws, what they change, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from envs.approaches import PLANT, V1_DIR, ApproachDistribution, ApproachScenario
from envs.config import ConfigError, build
from envs.landing import LandingTask
from envs.physics.equilibrium import equilibrium_gap_m
from envs.scenarios import Request, distributions, named_scenarios, parse_spec, suites

NOMINAL = {"distance_m": 100.0, "glide_deg": 4.0, "airspeed_mps": 17.0, "aim_m": 40.0}


def scenario(**extra):
    return build(ApproachScenario, {"name": "x", "approach": NOMINAL, **extra}, "scenario x: ")


def test_the_degraded_suite_and_distribution_are_found_along_the_one_path():
    assert suites(V1_DIR)["degraded"] == ["telemetry", "noisy", "telemetry-poor", "mismatch",
                                          "gust-front", "severe"]
    assert {"telemetry-poor", "mismatch", "gust-front"} <= set(named_scenarios(V1_DIR))
    assert distributions(V1_DIR) == ["degraded-train", "distribution"]
    assert "degraded-train" not in named_scenarios(V1_DIR)
    assert parse_spec("degraded-train", V1_DIR, 7, 64) == Request(
        distribution="degraded-train", seed=7, n=64)
    assert parse_spec("degraded-train:3:5", V1_DIR, 7, 64) == Request(
        distribution="degraded-train", seed=3, n=5)
    assert parse_spec("random:3:5", V1_DIR, 7, 64) == Request(distribution="distribution",
                                                              seed=3, n=5)
    assert parse_spec("default", V1_DIR, 7, 64).n == 64
    with pytest.raises(ConfigError, match="'degraded-train' or 'degraded-train:SEED:N'"):
        parse_spec("degraded-trian", V1_DIR, 0, 1)
    with pytest.raises(ConfigError, match="is not allowed"):  # Landing-v0 has none
        LandingTask(1, "degraded-train")
    # the plain distribution mixes nothing in: its draws are those it always gave
    plain = build(ApproachDistribution, {"distance_m": [60, 150], "glide_deg": [3, 6],
                                         "airspeed_mps": [14, 20], "aim_m": [15, 70],
                                         "lateral_m": [-0.2, 0.2], "flare_height_m": [1, 3],
                                         "touchdown_sink_mps": [0.2, 0.6],
                                         "wind_along_mps": [-6, 6], "wind_across_mps": [-3, 3],
                                         "gustiness": [1, 2]}, "distribution.")
    assert not plain.mixes


def test_bad_degradations_name_the_field():
    cases = [
        ({"plant": {"uav_mass": [0.0, 1.2]}}, r"plant\.uav_mass\[0\] = 0\.0 is not allowed"),
        ({"plant": {"cart_mass": [1.1, 0.9]}}, r"plant\.cart_mass = \[1\.1, 0\.9\] is not "
                                               r"allowed: lo > hi"),
        ({"plant": {"motor_force": [0.7, 1.3]}}, r"plant\.motor_force\[1\] = 1\.3"),
        ({"plant": {"stiffness": [1, 1]}}, r"unknown config key scenario x: plant\.'stiffness'"),
        ({"telemetry": {"latency_s": -0.1}}, r"telemetry\.latency_s = -0\.1 is not allowed"),
        ({"telemetry": {"dropout": 1.0}}, r"telemetry\.dropout = 1\.0 is not allowed"),
        ({"gust": {"along_mps": [1, 2], "down_mps": [1, 2], "length_m": [40, 10],
                   "lead_s": [1, 3]}}, r"gust\.length_m = \[40\.0, 10\.0\] is not allowed"),
    ]
    for extra, message in cases:
        with pytest.raises(ConfigError, match=message):
            scenario(**extra)


def _task(spec, n=6, seed0=3):
    t = LandingTask(n, spec, version="v1")
    t.reset(np.arange(n), [seed0 + i for i in range(n)], {"scenario_index": np.arange(n) %
                                                          len(t.scenarios)})
    return t


def test_each_copy_draws_its_world_from_its_seed_within_the_ranges():
    a, b = _task("mismatch"), _task("mismatch")
    da, db = a.world_draws(np.arange(6)), b.world_draws(np.arange(6))
    assert all(np.array_equal(da[k], db[k]) for k in da)  # same seed, same draws
    info = a.reset_info(np.arange(6))  # in the reset info
    assert all(np.array_equal(info[k], v) for k, v in da.items())
    c = _task("mismatch", seed0=40)
    assert not np.array_equal(da["plant_uav_mass"], c.world_draws(np.arange(6))["plant_uav_mass"])
    sc = a.scenarios
    for j, name in enumerate(PLANT):
        lo, hi = sc.plant[name][:, 0]
        assert np.all((a.plant[j] >= lo) & (a.plant[j] <= hi))
        assert np.unique(a.plant[j]).size == 6 or lo == hi
    # the plant the physics sees, and the speed loop
    p, bp = a.params, a.sim.model.params
    f = dict(zip(PLANT, a.plant, strict=True))
    assert np.allclose(bp["uav.mass_kg"], p.uav.mass_kg * f["uav_mass"], rtol=1e-15)
    assert np.allclose(bp["cart.mass_kg"], p.cart.mass_kg * f["cart_mass"], rtol=1e-15)
    assert np.allclose(bp["motor.force_limit_N"], 180.0 * f["motor_force"], rtol=1e-15)
    assert np.allclose(bp["cart.drag_area_m2"], p.cart.drag_area_m2 * f["cart_drag"])
    assert np.allclose(a.kp, a.cfg.control.kp_Nspm / f["speed_loop_lag"])
    assert np.allclose(a.ki, a.cfg.control.ki_Npm / f["speed_loop_lag"])
    # the suspension: the same unloaded gap at the drawn cart mass' nominal, s times as stiff
    m = a.sim.model
    s = f["levitation_stiffness"]
    h0 = m.h0

    def stiffness(model, h):
        return 4.0 * model.F0_box * model.inv_lambda * np.exp(-h * model.inv_lambda) + \
            model.k_Ns

    nominal = LandingTask(6, "nominal", version="v1").sim.model
    assert np.allclose(4.0 * m.F0_box * np.exp(-h0 * m.inv_lambda),
                       4.0 * nominal.F0_box * np.exp(-h0 * nominal.inv_lambda), rtol=1e-12)
    assert np.allclose(stiffness(m, h0), s * stiffness(nominal, h0), rtol=1e-12)
    assert np.all(equilibrium_gap_m(m, False) > 0.004)  # it still levitates
    # without the mismatch nothing is drawn and nothing changes
    plain = _task("nominal")
    assert np.all(plain.plant == 1.0) and np.size(plain.sim.model.params["uav.mass_kg"]) == 1


def test_the_discrete_gust_is_the_1_cosine_ramp_and_the_oracle_replays_it():
    t = _task("gust-front", n=8)
    g = t.gust
    assert np.all(g[4] == 1.0)
    sc = t.scenarios
    lo_a, hi_a = sc.gust["along_mps"][:, 0]
    assert np.all((np.abs(g[2]) >= lo_a) & (np.abs(g[2]) <= hi_a))
    lo_d, hi_d = sc.gust["down_mps"][:, 0]
    assert np.all((np.abs(g[3]) >= lo_d) & (np.abs(g[3]) <= hi_d))
    assert np.any(g[2] < 0) and np.any(g[2] > 0)  # both signs drawn
    x = np.stack([g[0] - 1.0, g[0], g[0] + 0.5 * g[1], g[0] + g[1], g[0] + 3 * g[1]])
    w = np.stack([t.discrete_gust(xi) for xi in x])  # (5, 3, n)
    assert np.all(w[0] == 0.0) and np.all(w[1] == 0.0)
    assert np.allclose(w[2, 0], 0.5 * g[2]) and np.allclose(w[2, 2], 0.5 * g[3])
    assert np.allclose(w[3, 0], g[2]) and np.allclose(w[4, 2], g[3]) and np.all(w[:, 1] == 0)
    # entered lead_s before the calm-air touchdown
    lead = (sc.touchdown_x_m[0] - g[0]) / sc.ground_speed_mps[0]
    assert np.all((lead >= 1.0 - 1e-9) & (lead <= 3.0 + 1e-9))
    # the oracle's UAV-only replay (gust included) is the episode's own first contact; the
    # calm-air replay (no gust) is not
    from agents.rollout import run_landing

    holder = {}

    def oracle(task):
        from agents.policies import make_policy

        holder["p"] = make_policy("oracle", task, task.env_id)
        return holder["p"]

    rows, _ = run_landing(oracle, "gust-front", 4, 3, version="v1")
    contact = np.array([r["time_to_capture_s"] for r in rows])
    assert np.all(np.abs(contact - holder["p"].t_td) < 0.003), (contact, holder["p"].t_td)
    calm = sc.touchdown_time_s[0]
    assert np.max(np.abs(contact - calm)) > 0.02


def test_recordings_carry_the_drawn_world():
    t = LandingTask(2, "degraded", version="v1")
    rec = t.record(keep=True)
    t.reset(np.arange(2), [1, 2], {"scenario_index": np.array([3, 4])})  # mismatch, gust-front
    t.step(np.zeros((2, 1), dtype=np.float32))
    meta = [rec.episode(i).meta for i in range(2)]
    assert meta[0]["world"]["plant_uav_mass"] == t.plant[0, 0] != 1.0
    assert meta[1]["world"]["gust_length_m"] == t.gust[1, 1] > 0.0


@pytest.mark.parametrize("name", ["telemetry-poor", "noisy"])
def test_telemetry_history_rows_leave_the_observation_and_the_bases_unchanged(name):
    """observation.telemetry_history: rows 17.. are the link's older samples; rows 0-16, the
    episode and kalman's commands are those of the plain task, bit for bit, and a checkpoint
    taken mid-episode continues the history exactly."""
    from agents.policies import PolicyError, make_policy, observation_config
    from envs.landing import HISTORY_ROWS, decode, history_names, history_of_width

    k, n = 3, 4
    cfg = {"observation": {"telemetry_history": k}}
    plain, hist = LandingTask(n, name, version="v1"), LandingTask(n, name, cfg, version="v1")
    assert hist.single_observation_space.shape == (17 + 5 * k,)
    assert hist.obs_names[17:] == history_names(k) and len(HISTORY_ROWS) == 5
    seeds = list(range(11, 11 + n))
    o_p, o_h = plain.reset(np.arange(n), seeds, None), hist.reset(np.arange(n), seeds, None)
    pol_p, pol_h = make_policy("kalman", plain, plain.env_id), make_policy("kalman", hist,
                                                                          hist.env_id)
    pol_p.reset(np.arange(n), plain.reset_info(np.arange(n)))
    pol_h.reset(np.arange(n), hist.reset_info(np.arange(n)))
    changed = 0
    for t in range(150):
        a_p, _ = pol_p.predict(o_p)
        a_h, _ = pol_h.predict(o_h)
        assert np.array_equal(a_p, a_h) and np.array_equal(o_p, o_h[:, :17])
        if t == 60:
            saved = hist.state_dict()
        o_p, r_p, *_ = plain.step(a_p)
        o_h, r_h, *_ = hist.step(a_h)
        assert np.array_equal(r_p, r_h)
        d = decode(o_h)
        tel = hist.telemetry
        if hist.delay.any():  # the cart's sensor delay shows the rows late
            continue
        # the newest history row is the sample held before the current one, less the current
        assert np.allclose(d["hist1_dx_m"], tel.prev[:, 0, 0] - tel.held[:, 0], atol=1e-5)
        assert np.allclose(d["hist1_dvh_mps"], -(tel.prev[:, 0, 5] - tel.held[:, 5]),
                           atol=1e-5)
        assert np.allclose(d[f"hist{k}_age_s"], tel.prev_age_s[:, k - 1], atol=1e-6)
        assert np.all(d["hist1_age_s"] > d["telemetry_age_s"] - 1e-6)
        changed += int(np.any(d["hist1_dx_m"] != 0))
    assert changed > 100 or hist.delay.any()  # the samples move along the track
    # a checkpoint continues the history bit for bit
    again = LandingTask(n, name, cfg, version="v1")
    again.load_state_dict(saved)
    hist.load_state_dict(saved)
    for _ in range(30):
        a = np.full((n, 1), 0.2)
        assert np.array_equal(hist.step(a)[0], again.step(a)[0])
    assert history_of_width(32) == 3 and history_of_width(17) == 0
    with pytest.raises(ValueError, match="observation of 19 entries is not allowed"):
        decode(np.zeros((1, 19)))
    with pytest.raises(ConfigError, match="observation.telemetry_history = 2 is not allowed"):
        LandingTask(1, "nominal", {"observation": {"telemetry_history": 2}})
    with pytest.raises(ConfigError, match="telemetry_history = 17 is not allowed"):
        LandingTask(1, "nominal", {"observation": {"telemetry_history": 17}}, version="v1")
    assert observation_config("kalman", hist.env_id, None) is None
    with pytest.raises(PolicyError, match="does not exist"):
        observation_config("missing.zip", hist.env_id, cfg)


def test_guidance_rows_are_functions_of_the_observation_the_cart_sees():
    """observation.guidance: four rows computed from rows 0-16 as seen (sensor noise and
    delay included), checked against the formulas; the rest unchanged; widths decode."""
    from agents.policies import PolicyError, observation_config
    from envs.landing import GUIDANCE_NAMES, decode, observation_of_width

    n = 3
    cfg = {"observation": {"guidance": True}}
    plain, guided = LandingTask(n, "noisy", version="v1"), LandingTask(n, "noisy", cfg,
                                                                       version="v1")
    assert guided.obs_names[17:] == GUIDANCE_NAMES
    seeds = [3, 4, 5]
    o_p, o_g = plain.reset(np.arange(n), seeds, None), guided.reset(np.arange(n), seeds, None)
    for _ in range(120):
        assert np.array_equal(o_p, o_g[:, :17])
        d = decode(o_g.astype(np.float64))
        t_go = np.minimum(np.maximum(d["rel_z_m"], 0) / np.maximum(-d["rel_vz_mps"], 0.5), 10)
        miss = d["rel_x_m"] + d["rel_vx_mps"] * t_go
        assert np.allclose(d["time_to_go_s"], t_go, atol=1e-5)
        assert np.allclose(d["predicted_miss_m"], np.clip(miss, -600, 600), atol=1e-4)
        assert np.allclose(d["closing_speed_mps"], np.clip(miss / np.maximum(t_go, 0.5),
                                                           -200, 200), atol=1e-4)
        assert np.allclose(d["uav_ground_speed_mps"], d["cart_speed_mps"] + d["rel_vx_mps"],
                           atol=1e-4)
        a = np.full((n, 1), 0.25)
        o_p, o_g = plain.step(a)[0], guided.step(a)[0]
    assert observation_of_width(21) == {"telemetry_history": 0, "guidance": True}
    assert observation_of_width(27) == {"telemetry_history": 2, "guidance": False}
    assert observation_of_width(31) == {"telemetry_history": 2, "guidance": True}
    with pytest.raises(ConfigError, match="observation.guidance = true is not allowed"):
        LandingTask(1, "nominal", cfg)
    with pytest.raises(PolicyError, match="does not exist"):
        observation_config("onnx:missing.onnx", guided.env_id, None)


def test_a_graded_miss_costs_its_crossing_offset():
    """reward.miss_per_m: a missed platform's failure term grows by w per m of the crossing
    offset (capped at 50 m); 0 (the default) leaves the flat failure weight."""
    got = {}
    for w in (0.0, 0.5):
        task = LandingTask(2, "nominal", {"reward": {"miss_per_m": w}}, version="v1")
        task.reset(np.arange(2), [1, 2], None)
        fail = np.zeros(2)
        for _ in range(1500):
            _, _, term, _, info = task.step(np.full((2, 1), -0.3))  # too slow: it misses
            fail += info["reward_terms"]["failure"]
            if term.all():
                break
        m = task.episode_metrics(np.arange(2))
        assert list(m["failure_reason"]) == ["missed_platform"] * 2
        got[w] = (fail, m["crossing_offset_m"])
    offset = got[0.5][1]
    assert np.all(offset > 1.0) and np.array_equal(offset, got[0.0][1])
    assert np.array_equal(got[0.0][0], np.full(2, -10.0))
    assert np.allclose(got[0.5][0], -10.0 - 0.5 * np.minimum(offset, 50.0), rtol=0, atol=1e-12)


def test_a_graded_catch_costs_its_touchdown_speed_mismatch():
    """reward.touchdown_speed_per_mps: the capture term is w_capture less w per m/s of the
    along-track speed mismatch at touchdown (capped at 10 m/s); 0 leaves w_capture."""
    from agents.policies import make_policy

    got = {}
    for w in (0.0, 2.0):
        task = LandingTask(3, "nominal", {"reward": {"touchdown_speed_per_mps": w}},
                           version="v1")
        idx = np.arange(3)
        obs = task.reset(idx, [1, 2, 3], None)
        pol = make_policy("follow", task, task.env_id)
        pol.reset(idx, task.reset_info(idx))
        cap = np.zeros(3)
        for _ in range(1500):
            a, _ = pol.predict(obs)
            obs, _, term, trunc, info = task.step(a)
            cap += info["reward_terms"]["capture"]
            if (term | trunc).all():
                break
        m = task.episode_metrics(idx)
        assert m["captured"].all()
        got[w] = (cap, m["touchdown_rel_speed_along_mps"])
    mismatch = got[2.0][1]
    assert np.all(mismatch > 0.001) and np.array_equal(mismatch, got[0.0][1])
    assert np.array_equal(got[0.0][0], np.full(3, 10.0))
    assert np.allclose(got[2.0][0], 10.0 - 2.0 * np.minimum(mismatch, 10.0), rtol=0, atol=1e-12)
