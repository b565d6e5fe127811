"""Landing-v0 and Takeoff-v0: checkers, vector conformance, determinism, bad input."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import envs
from envs.config import ConfigError, build, task_defaults
from envs.landing import (
    FAILURES,
    METRICS,
    OBS_NAMES,
    ControlConfig,
    LandingEnv,
    LandingTask,
    LandingVecEnv,
    decode,
    speed_action,
)
from envs.passive import Scenario
from envs.takeoff import TakeoffEnv, TakeoffVecEnv

SMALL = {"scenario_pool": {"size": 48}}  # a small pool of the training distribution
QUICK = {"max_run_s": 1.0, "after_liftoff_s": 0.2}  # take-offs cut short for API checks
SECTION5 = ("success", "failure_reason", "peak_reaction_force_N", "touchdown_rel_speed_mps",
            "touchdown_rel_speed_along_mps", "touchdown_sink_rate_mps", "touchdown_offset_m",
            "min_support_gap_mm", "max_cart_pitch_rad", "track_used_m", "motor_energy_J",
            "time_to_capture_s", "return")


def landing(**kw):
    kw.setdefault("config", SMALL)
    return gymnasium.make("MagLaunch/Landing-v0", **kw)


def landing_vec(n, **kw):
    kw.setdefault("config", SMALL)
    return gymnasium.make_vec("MagLaunch/Landing-v0", num_envs=n, **kw)


def intercept(obs):
    """A scripted controller from observations only: be beneath P when it comes down."""
    o = decode(np.atleast_2d(obs))
    t_td = np.clip(o["rel_z_m"] / np.maximum(-o["rel_vz_mps"], 0.2), 0.05, 30.0)
    vcmd = np.where(o["contact"] > 0.5, 0.0, o["cart_speed_mps"] + o["rel_vx_mps"]
                    + o["rel_x_m"] / np.maximum(0.3 * t_td, 0.15))
    return speed_action(vcmd, task_defaults(ControlConfig, "landing", "control"))


# ---- registration and checkers -----------------------------------------------------------


def test_registered_for_make_and_make_vec():
    assert set(envs.ENV_IDS) <= set(gymnasium.registry)
    e = landing(scenario="nominal")
    assert isinstance(e.unwrapped, LandingEnv)
    v = landing_vec(3, scenario="nominal")
    assert isinstance(v, LandingVecEnv) and v.num_envs == 3
    assert v.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    t = gymnasium.make_vec("MagLaunch/Takeoff-v0", num_envs=2)
    assert isinstance(t, TakeoffVecEnv)
    assert isinstance(gymnasium.make("MagLaunch/Takeoff-v0").unwrapped, TakeoffEnv)


@pytest.mark.parametrize("make", [lambda: landing(scenario="nominal"),
                                  lambda: landing(scenario="default"),
                                  lambda: gymnasium.make("MagLaunch/Landing-v1",
                                                         scenario="telemetry"),
                                  lambda: gymnasium.make("MagLaunch/Takeoff-v0", config=QUICK)])
def test_gymnasium_and_sb3_checkers_pass(make):
    # made outside the check: Gymnasium warns that Landing-v0 is out of date (v1 exists)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*is out of date.*")
        first, second = make().unwrapped, make().unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(first, skip_render_check=True)
        sb3_check_env(second, warn=True)


# ---- vector conformance --------------------------------------------------------------------


def rollout_vec(venv, seed, actions_fn, steps):
    obs, _ = venv.reset(seed=seed)
    out = []
    for _ in range(steps):
        a = actions_fn(obs)
        obs2, rew, term, trunc, info = venv.step(a)
        out.append((obs, a, obs2, rew, term, trunc, info))
        obs = obs2
    return out


def test_per_copy_autoreset_and_own_terminal_observation():
    n, seed = 3, 11
    venv = landing_vec(n, scenario="standard")
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-1, 1, (n, 1)) for _ in range(330)]
    it = iter(actions)
    steps = rollout_vec(venv, seed, lambda o: next(it), 330)
    ended = [(k, i) for k, s in enumerate(steps) for i in np.flatnonzero(s[4] | s[5])]
    assert len({i for _, i in ended}) >= 2  # several copies ended, at different steps
    assert len({k for k, _ in ended}) >= 2
    # each copy alone, with its own seed (seed + i) and the same actions
    for i in range(n):
        env = landing(scenario="standard").unwrapped
        obs, _ = env.reset(seed=seed + i)
        assert np.array_equal(obs, steps[0][0][i])
        for _k, s in enumerate(steps):
            o, r, te, tr, info = env.step(s[1][i])
            assert r == s[3][i]
            assert (te, tr) == (bool(s[4][i]), bool(s[5][i]))
            if te or tr:
                # the batch returns copy i's own last observation and its next first one
                assert np.array_equal(s[6]["final_obs"][i], o)
                assert s[6]["_final_obs"][i]
                for key in SECTION5:
                    a, b = s[6]["final_info"]["metrics"][key][i], info["metrics"][key]
                    assert (a == b) or (a != a and b is None), key
                o, _ = env.reset()
                assert np.array_equal(s[2][i], o)
                assert o[13] == 0.0 and abs(o[10]) < 1e-6  # a fresh episode: at rest, free
            else:
                assert np.array_equal(s[2][i], o)
                assert "final_obs" not in s[6] or not s[6]["_final_obs"][i]


@pytest.mark.slow
def test_no_shared_observation_arrays_and_no_constant_element():
    # a random policy around the scripted one, so that some copies capture their UAV
    n = 16
    venv = landing_vec(n, scenario="default")
    rng = np.random.default_rng(1)
    obs, _ = venv.reset(seed=3)
    seen = [obs]
    for _ in range(500):
        noise = rng.normal(0.0, 0.15, (n, 1)) + np.where(rng.random((n, 1)) < 0.3,
                                                          rng.uniform(-1, 1, (n, 1)), 0.0)
        obs2, *_ = venv.step(intercept(obs) + noise)
        assert not np.shares_memory(obs2, seen[-1])
        seen.append(obs2)
        obs = obs2
    first = seen[0].copy()
    seen[0][:] = 99.0  # scribbling on an old observation changes nothing later
    allobs = np.concatenate(seen[1:])
    assert np.all(np.isfinite(allobs))
    spread = allobs.max(axis=0) - allobs.min(axis=0)
    assert np.all(spread > 0), [OBS_NAMES[i] for i in np.flatnonzero(spread == 0)]
    venv2 = landing_vec(n, scenario="default")
    again, _ = venv2.reset(seed=3)
    assert np.array_equal(again, first)


def test_consecutive_resets_differ_and_seeded_resets_repeat():
    env = landing(scenario="default").unwrapped
    a, _ = env.reset(seed=5)
    b, _ = env.reset()
    c, _ = env.reset()
    assert not np.array_equal(a, b) and not np.array_equal(b, c)
    a2, _ = env.reset(seed=5)
    b2, _ = env.reset()
    assert np.array_equal(a, a2) and np.array_equal(b, b2)
    venv = landing_vec(4, scenario="default")
    x, _ = venv.reset(seed=1)
    y, _ = venv.reset()
    assert not np.array_equal(x, y)
    assert not np.array_equal(x[0], x[1])  # copies get different draws


# ---- determinism across faces ----------------------------------------------------------


@pytest.mark.slow
def test_gymnasium_and_sb3_faces_agree_step_for_step():
    n, seed = 4, 21
    venv = landing_vec(n, scenario="standard")
    sb3 = envs.make_sb3_vec_env("MagLaunch/Landing-v0", n, seed=seed, scenario="standard",
                                config=SMALL)
    o1, _ = venv.reset(seed=seed)
    o2 = sb3.reset()
    assert np.array_equal(o1, o2)
    rng = np.random.default_rng(2)
    ended = 0
    for _ in range(350):
        a = rng.uniform(-1.2, 1.2, (n, 1))
        o1, r1, te, tr, info = venv.step(a)
        o2, r2, done, infos = sb3.step(a)
        assert np.array_equal(o1, o2)
        assert np.array_equal(r1.astype(np.float32), r2)
        assert np.array_equal(te | tr, done)
        for i in np.flatnonzero(done):
            ended += 1
            assert np.array_equal(infos[i]["terminal_observation"], info["final_obs"][i])
            assert infos[i]["TimeLimit.truncated"] == bool(tr[i] and not te[i])
            assert set(SECTION5) <= set(infos[i]["metrics"])
        for i in np.flatnonzero(~done):
            assert "terminal_observation" not in infos[i]
    assert ended >= 2


def test_reward_terms_sum_to_the_reward_and_metrics_are_complete():
    env = landing(scenario="nominal").unwrapped
    obs, _ = env.reset(seed=0)
    total = task_total = 0.0
    for _ in range(2000):
        obs, r, te, tr, info = env.step(intercept(obs)[0])
        task_total += r - info["reward_terms"]["align_position"] - \
            info["reward_terms"]["align_speed"]
        assert set(info["reward_terms"]) == {"align_position", "align_speed", "force",
                                             "peak_force", "effort", "time", "capture",
                                             "box_contact", "success", "failure"}
        assert sum(info["reward_terms"].values()) == pytest.approx(r, abs=1e-12)
        total += r
        if te or tr:
            break
    m = info["metrics"]
    assert set(METRICS) <= set(m)
    assert m["return"] == pytest.approx(total, abs=1e-9)
    assert m["task_return"] == pytest.approx(task_total, abs=1e-9)
    assert m["task_return"] != pytest.approx(m["return"])
    assert m["failure_reason"] in (None, *FAILURES)


def test_scripted_controller_captures_on_nominal():
    env = landing(scenario="nominal").unwrapped
    obs, _ = env.reset(seed=0)
    for _ in range(2000):
        obs, r, te, tr, info = env.step(intercept(obs)[0])
        if te or tr:
            break
    m = info["metrics"]
    assert m["captured"]
    assert m["touchdown_rel_speed_along_mps"] < 0.3
    assert m["touchdown_offset_m"] < 0.1
    assert m["failure_reason"] in (None, "box_contact")  # nominal sinks at 4.4 m/s
    assert abs(obs[10] * 20) < 0.2 and te  # and the cart stopped with the UAV on it
    assert info["reward_terms"]["success"] == 0.0  # (not a success: the boxes touched)


# ---- bad input -----------------------------------------------------------------------------


def test_bad_actions():
    env = landing(scenario="nominal").unwrapped
    env.reset(seed=0)
    for bad in (np.array([np.nan]), np.array([np.inf])):
        with pytest.raises(ValueError, match="actions must be finite"):
            env.step(bad)
    with pytest.raises(ValueError, match=r"action shape \(2,\).*\(1,\)"):
        env.step(np.zeros(2))
    venv = landing_vec(3, scenario="nominal")
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"action shape \(2, 1\).*\(3, 1\)"):
        venv.step(np.zeros((2, 1)))


def test_out_of_range_actions_are_clipped():
    a, b = landing(scenario="nominal").unwrapped, landing(scenario="nominal").unwrapped
    oa, _ = a.reset(seed=4)
    ob, _ = b.reset(seed=4)
    for _ in range(30):
        oa, ra, *_ = a.step(np.array([7.5]))
        ob, rb, *_ = b.step(np.array([1.0]))
        assert np.array_equal(oa, ob) and ra == rb


def test_unknown_scenario_config_key_and_bad_values():
    with pytest.raises(ConfigError, match=r"'nomnal'.*Did you mean 'nominal'"):
        landing(scenario="nomnal")
    with pytest.raises(ConfigError, match=r"random:SEED:N"):
        landing(scenario="random:x:3")
    with pytest.raises(ConfigError, match=r"unknown config key 'rewrd'.*Did you mean 'reward'"):
        landing(scenario="nominal", config={"rewrd": {}})
    with pytest.raises(ConfigError, match=r"unknown config key reward.'sucess'"):
        landing(scenario="nominal", config={"reward": {"sucess": 1.0}})
    with pytest.raises(ConfigError, match=r"control.action_mode = 'torque'.*\['speed', 'force'\]"):
        landing(scenario="nominal", action_mode="torque")
    good = {"ahead_m": 10.0, "altitude_m": 10.0, "airspeed_mps": 20.0, "flight_path_rad": -0.03,
            "pitch_rad": 0.0, "thrust_N": 1.5}
    for key, value, rule in (("airspeed_mps", -5.0, r"\[5.0, 60.0\]"),
                             ("altitude_m", 0.0, r"\[0.5, 200.0\]"),
                             ("thrust_N", float("nan"), "finite")):
        with pytest.raises(ConfigError, match=rf"uav.{key} = .* is not allowed.*{rule}"):
            build(Scenario, {"name": "x", "uav": {**good, key: value}})
    with pytest.raises(ValueError, match=r"scenario_index.*\[0, 8\]"):
        env = landing(scenario="standard").unwrapped
        env.reset(seed=0, options={"scenario_index": 42})
    with pytest.raises(ConfigError, match="Takeoff-v0"):
        gymnasium.make("MagLaunch/Takeoff-v0", scenario="nominal")


def test_step_before_reset_raises():
    env = LandingEnv(scenario="nominal", config=SMALL)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1))


# ---- take-off -------------------------------------------------------------------------------


def test_takeoff_paper_contexts_reproduce_the_gabriel_liftoffs():
    venv = gymnasium.make_vec("MagLaunch/Takeoff-v0", num_envs=3, scenario="paper")
    venv.reset(seed=0, options={"scenario_index": np.array([0, 1, 2])})
    thrust, pitch = np.array([0.0, 3.0, 3.0]), np.array([0.0, 0.03, 0.043])
    a = np.stack([2 * thrust / 5 - 1, 2 * pitch / 0.08 - 1, np.full(3, 2 * 40 / 160 - 1)], 1)
    _, r, te, tr, info = venv.step(a)
    m = info["final_info"]["metrics"]
    assert te.all() and not tr.any()
    assert m["liftoff_time_s"] == pytest.approx([3.130, 1.2945, 1.1076], abs=2e-3)
    assert m["liftoff_speed_mps"] == pytest.approx([59.57, 27.65, 23.75], abs=0.05)
    assert m["sinks"].tolist() == [False, False, True]
    assert m["peak_load_factor"][0] > m["peak_load_factor"][1] > 1.0
    assert sum(info["reward_terms"].values()) == pytest.approx(r)
    assert r[1] > r[0]  # thrust and pitch shorten the run: a better take-off


def test_takeoff_that_sinks_to_the_ground_is_a_crash():
    """Issue 22: a short track with a weak motor, full thrust and pitch: the UAV lifts off at
    about 21 m/s, sinks 0.3 m to the ground. A failure with its name and its penalty; the
    stop on the ground is no flight load (it read 121 g before)."""
    from envs.takeoff import FAILURES, TakeoffTask

    t = TakeoffTask(num_envs=2)
    t.reset(np.arange(2), [0, 1], None)
    t.context[:] = [[1.612, 2.635, 15.007, 44.952], [1.5, 0.0, 250.0, 60.0]]
    _, r, done, _, info = t.step(np.array([[1.0, 0.992, -0.154], [0.2, -0.25, -0.75]]))
    m = t.episode_metrics(np.arange(2))
    assert done.all() and FAILURES == ("no_liftoff", "crashed", "box_contact", "sank")
    assert m["crashed"].tolist() == [True, False] and m["sinks"][0]
    assert m["failure_reason"].tolist() == ["crashed", None] and m["success"].tolist() == \
        [False, True]
    assert m["liftoff_speed_mps"][0] == pytest.approx(21.07, abs=0.05)
    assert m["min_clearance_m"][0] < -0.25
    assert 1.0 < m["peak_load_factor"][0] < 3.0
    assert info["reward_terms"]["crash"].tolist() == [-t.cfg.reward.crash, 0.0]
    assert info["reward_terms"]["sink"][0] == -t.cfg.reward.sink
    assert sum(info["reward_terms"].values()) == pytest.approx(r)


def test_takeoff_contexts_are_seeded_per_copy():
    venv = gymnasium.make_vec("MagLaunch/Takeoff-v0", num_envs=4)
    o, _ = venv.reset(seed=9)
    single = TakeoffEnv()
    for i in range(4):
        s, _ = single.reset(seed=9 + i)
        assert np.array_equal(s, o[i])
    assert len({tuple(r) for r in o}) == 4


def test_sensor_delay_and_noise():
    """'noisy' = nominal seen one control step late through Gaussian noise."""
    a = landing(scenario="nominal").unwrapped
    b = landing(scenario="noisy").unwrapped
    oa, _ = a.reset(seed=2)
    ob, _ = b.reset(seed=2)
    prev = oa
    lag, now = [], []
    for _ in range(60):
        oa, *_ = a.step(np.array([0.6]))
        ob, *_ = b.step(np.array([0.6]))
        lag.append(ob - prev)
        now.append(ob - oa)
        prev = oa
    lag, now = np.array(lag[1:]), np.array(now[1:])
    std = np.array([b.task.cfg.observation.noise_std[k] for k in OBS_NAMES])
    scaled = std / envs.landing.OBS_SCALE
    moving = OBS_NAMES.index("cart_speed_mps")
    # against the previous step the difference is pure noise of the configured size ...
    assert lag[:, moving].std() == pytest.approx(scaled[moving], rel=0.35)
    assert np.all(np.abs(lag.mean(axis=0)) <= 4 * scaled / np.sqrt(len(lag)) + 1e-7)
    # ... against the same step it also carries the step's change (the cart accelerates)
    assert np.abs(now[:, moving]).mean() > 3 * np.abs(lag[:, moving]).mean()


def test_rgb_array_frames_on_every_face():
    from envs.sb3 import make_sb3_vec_env

    env = gymnasium.make("MagLaunch/Landing-v0", scenario="nominal", render_mode="rgb_array",
                         config={"scenario_pool": {"size": 48}})
    assert "rgb_array" in env.metadata["render_modes"] and env.metadata["render_fps"] == 50
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (400, 640, 3) and first.dtype == np.uint8
    for _ in range(25):
        env.step(np.array([0.3], dtype=np.float32))
    later = env.render()
    assert np.mean(np.any(later != first, axis=2)) > 0.01  # the scene moved
    np.testing.assert_array_equal(env.render(), later)  # same state, same frame
    plain = gymnasium.make("MagLaunch/Landing-v0", scenario="nominal",
                           config={"scenario_pool": {"size": 48}})
    plain.reset(seed=0)
    assert plain.render() is None
    vec = gymnasium.make_vec("MagLaunch/Landing-v0", num_envs=2, scenario="nominal",
                             render_mode="rgb_array", config={"scenario_pool": {"size": 48}})
    vec.reset(seed=0)
    frames = vec.render()
    assert len(frames) == 2 and all(f.shape == (400, 640, 3) for f in frames)
    take = make_sb3_vec_env("MagLaunch/Takeoff-v0", 2, render_mode="rgb_array")
    take.reset()
    assert take.render(mode="rgb_array").shape == (800, 640, 3)  # SB3 tiles the copies
    with pytest.raises(ValueError, match=r"render_mode = 'human' is not allowed.*rgb_array"):
        TakeoffEnv(render_mode="human")


def test_leaving_the_track_ends_the_episode_even_after_a_box_contact():
    """After capture with box contact the landing runs on; a runaway cart must still stop
    at the track end (it used to run off the rails until the state went non-finite)."""
    from agents.policies import make_policy

    n = 16
    task = LandingTask(n, "default", {"scenario_pool": {"size": 48}})
    policy = make_policy("intercept", task, "MagLaunch/Landing-v0")
    obs = task.reset(np.arange(n), list(range(n)), {"scenario_index": np.arange(n)})
    policy.reset(np.arange(n), task.reset_info(np.arange(n)))
    ended = np.zeros(n, dtype=bool)
    reason = np.empty(n, dtype=object)
    x_end = np.zeros(n)
    for _ in range(int(task.cfg.time_limit_s / task.dt)):
        act, _ = policy.predict(obs)
        act = np.where((task.sim.phase == 2)[:, None], 1.0, act)  # full speed once caught
        obs, _, term, trunc, _ = task.step(act)
        new = (term | trunc) & ~ended
        if new.any():
            e = np.flatnonzero(new)
            reason[e] = task.episode_metrics(e)["failure_reason"]
            x_end[e] = task.sim.state[0, e]
            assert not trunc[e].any()  # every runaway ends before the time limit
        ended |= new
        if ended.all():
            break
    assert ended.all()
    boxed = reason == "box_contact"  # caught, box contact (recorded first), then the runaway
    assert boxed.sum() >= 3
    end = task.cfg.track.end_x
    assert np.all((x_end[boxed] > end) & (x_end[boxed] < end + 60.0 * task.dt))


def test_loading_takeoff_does_not_load_the_landing_world():
    # the task-config and reset-option helpers live in envs.config, not in envs.landing
    import subprocess
    import sys
    from pathlib import Path

    code = ("import sys, envs.takeoff; print(sorted(m for m in ('envs.landing', "
            "'envs.scenarios', 'envs.passive', 'envs.wind', 'envs.autopilot', "
            "'envs.approaches') "
            "if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=Path(__file__).resolve().parents[2], timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr
