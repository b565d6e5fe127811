"""Residual policies: a zero correction gives the base back, bounded corrections, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from agents.policies import PolicyError, make_base
from agents.residual import (
    ResidualPolicy,
    ResidualVecEnv,
    combine,
)
from agents.rollout import run_landing

SMALL = {"scenario_pool": {"size": 48}}
LANDING = "MagLaunch/Landing-v0"


def write(tmp_path, data):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


class Constant:
    """A learned policy stand-in: the same action for every copy."""

    needs: tuple[str, ...] = ()
    name = "constant"

    def __init__(self, value: float):
        self.value = value

    def reset(self, idx, info=None):
        return None

    def predict(self, obs, deterministic=True, **_):
        return np.full((np.atleast_2d(obs).shape[0], 1), self.value, np.float32), None


def test_combine_bounds_the_correction_and_the_action():
    base = np.array([[0.0], [0.9], [-0.95]])
    out = combine(base, np.array([[0.5], [3.0], [-7.0]]), 0.2)
    assert out.dtype == np.float32
    np.testing.assert_allclose(out[:, 0], [0.1, 1.0, -1.0], atol=1e-7)
    assert np.array_equal(combine(base, np.zeros((3, 1)), 0.2), base.astype(np.float32))


@pytest.mark.slow
def test_zero_correction_reproduces_the_base_episode_for_episode():
    def residual(task):
        return ResidualPolicy(make_base("intercept", task, LANDING), Constant(0.0), 0.2)

    ref, _ = run_landing("intercept", "gusty", 3, 0, SMALL)
    got, _ = run_landing(residual, "gusty", 3, 0, SMALL)
    keys = ("captured", "peak_reaction_force_N", "touchdown_rel_speed_along_mps",
            "touchdown_offset_m", "episode_length_s")
    def table(rows):
        return np.array([[np.nan if r[k] is None else r[k] for k in keys] for r in rows], float)

    assert np.array_equal(table(got), table(ref), equal_nan=True)
    # a constant correction changes the episodes
    pushed, _ = run_landing(lambda task: ResidualPolicy(
        make_base("intercept", task, LANDING), Constant(1.0), 0.2), "gusty", 3, 0, SMALL)
    assert not np.array_equal(table(pushed), table(ref), equal_nan=True)


@pytest.mark.slow
def test_the_training_wrapper_adds_the_correction_to_the_base():
    from envs import make_sb3_vec_env

    n = 4
    plain = make_sb3_vec_env(LANDING, n, seed=5, scenario="default", config=SMALL)
    venv = make_sb3_vec_env(LANDING, n, seed=5, scenario="default", config=SMALL)
    wrapped = ResidualVecEnv(venv, make_base("intercept", venv.task, LANDING), 0.2)
    base = make_base("intercept", plain.task, LANDING)
    o1, o2 = plain.reset(), wrapped.reset()
    assert np.array_equal(o1, o2)
    start = np.ones(n, dtype=bool)
    corr = np.linspace(-1, 1, n, dtype=np.float32)[:, None]
    ended = 0
    for _ in range(400):
        a, _ = base.predict(o1, episode_start=start)
        o1, r1, d1, _ = plain.step(combine(a, corr, 0.2))
        o2, r2, d2, _ = wrapped.step(corr)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2)
        start = d1
        ended += int(d1.sum())
    assert ended >= 1  # the base's memory was reset across an autoreset
    # checkpoint state round-trips
    saved = wrapped.state_dict()
    assert {"residual.base_action", "residual.est", "residual.t"} <= set(saved)
    venv9 = make_sb3_vec_env(LANDING, n, seed=9, scenario="default", config=SMALL)
    other = ResidualVecEnv(venv9, make_base("intercept", venv9.task, LANDING), 0.2)
    other.load_state_dict(saved)
    assert all(np.array_equal(v, other.state_dict()[k], equal_nan=True) for k, v in saved.items())


def test_residual_bad_input(tmp_path):
    from envs import make_sb3_vec_env
    from envs.config import ConfigError
    from envs.landing import LandingTask
    from training.config import load_train_config

    task = LandingTask(2, "nominal", SMALL)
    with pytest.raises(PolicyError, match="privileged inputs"):
        make_base("oracle", task, LANDING)
    with pytest.raises(PolicyError, match="'interceptor' is not allowed"):
        make_base("interceptor", task, LANDING)
    venv = make_sb3_vec_env(LANDING, 2, seed=0, scenario="nominal", config=SMALL)
    with pytest.raises(ValueError, match=r"residual.scale = 0.0 is not allowed"):
        ResidualVecEnv(venv, make_base("intercept", venv.task, LANDING), 0.0)
    with pytest.raises(ValueError, match=r"Intercept state is not allowed: missing \['action_hi'"):
        make_base("intercept", task, LANDING).load_state_dict({"t": np.zeros(2)})
    st = make_base("intercept", task, LANDING).state_dict()
    st["t"] = np.zeros(3)
    with pytest.raises(ValueError, match=r"state t of shape \(3,\) is not allowed"):
        make_base("intercept", task, LANDING).load_state_dict(st)
    both = {"algo": "ppo", "residual": {"base": "intercept"},
            "pretrain": {"expert": "intercept"}}
    with pytest.raises(ConfigError, match="together with residual.base"):
        load_train_config(write(tmp_path, both))
    with pytest.raises(ConfigError, match="residual.scale"):
        load_train_config(write(tmp_path, {"algo": "ppo", "residual": {"scale": 5.0}}))


@pytest.mark.slow
def test_the_envelope_keeps_the_correction_within_the_track_and_off_after_capture():
    """``envelope: true``: before capture within intercept's braking limits, after it none."""
    from envs import make_sb3_vec_env
    from envs.landing import decode, speed_action

    n = 6
    plain = make_sb3_vec_env(LANDING, n, seed=3, scenario="default", config=SMALL)
    venv = make_sb3_vec_env(LANDING, n, seed=3, scenario="default", config=SMALL)
    wrapped = ResidualVecEnv(venv, make_base("intercept", venv.task, LANDING), 0.5,
                             envelope=True)
    base = make_base("intercept", plain.task, LANDING)
    o1, o2 = plain.reset(), wrapped.reset()
    corr = np.array([[0.0], [1.0], [0.0], [-1.0], [0.05], [1.0]], np.float32)
    start = np.ones(n, dtype=bool)
    clipped = after_capture = 0
    for _ in range(600):
        a, _ = base.predict(o1, episode_start=start)
        o = decode(o1.astype(np.float64))
        lo, hi = base.track_limits(base.cart_x(o))
        sent = combine(a, corr, 0.5, base.action_lo, base.action_hi)
        captured = o["contact"] > 0.5
        # after capture the base alone; before, never beyond the braking limits
        assert np.array_equal(sent[captured], a[captured])
        free = ~captured
        assert np.all(sent[free, 0] <= speed_action(hi, plain.task.cfg.control)[free, 0] + 1e-6)
        assert np.all(sent[free, 0] >= speed_action(lo, plain.task.cfg.control)[free, 0] - 1e-6)
        clipped += int(np.sum(free & (np.abs(sent[:, 0] - np.clip(a[:, 0] + 0.5 * corr[:, 0],
                                                                   -1, 1)) > 1e-6)))
        after_capture += int(captured.sum())
        o1, r1, d1, _ = plain.step(sent)
        o2, r2, d2, _ = wrapped.step(corr)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2)
        start = d1
    assert after_capture > 0 and clipped > 0, (after_capture, clipped)  # both limits hit
    # without the envelope the same correction is added after capture too
    raw = combine(np.zeros((1, 1)), np.ones((1, 1)), 0.5)
    assert raw[0, 0] == pytest.approx(0.5)


def test_models_name_their_envelope():
    """A residual model's metadata carries ``envelope``; older ones (none) mean off."""
    from agents.policies import make_policy
    from envs.landing import LandingTask

    task = LandingTask(2, "nominal", SMALL)
    policy = make_policy("pretrained:landing-ppo-v0", task, LANDING)
    assert isinstance(policy, ResidualPolicy) and policy.envelope is False
    sac = make_policy("pretrained:landing-sac-v0", task, LANDING)
    assert isinstance(sac, ResidualPolicy) and sac.envelope is True and sac.scale == 0.02


@pytest.mark.parametrize("name", ["landing-ppo", "landing-sac", "takeoff-sac", "landing-ppo-v0",
                                  "landing-sac-v0"])
def test_shipped_models_match_their_configs(name):
    """Each shipped model was made by its shipped config (algorithm, task, residual)."""
    import json
    from pathlib import Path

    from training.config import load_train_config

    root = Path(__file__).resolve().parents[2]
    meta = json.loads((root / "agents" / "pretrained" / f"{name}.json").read_text())
    cfg = load_train_config(root / "configs" / f"{name.replace('-', '_')}.yaml")
    assert meta["algo"] == cfg.algo and meta["env_id"] == cfg.env.id
    assert meta["seed"] == cfg.seed and meta["env_kwargs"] == cfg.env.kwargs
    res = meta.get("residual")
    if cfg.residual.base is None:
        assert res is None
    else:
        assert res["base"] == cfg.residual.base and res["scale"] == cfg.residual.scale
        assert res.get("envelope", False) == cfg.residual.envelope


def test_the_residual_module_does_not_import_the_policy_factory():
    # one way: agents.policies composes ResidualPolicy; agents.residual never imports it back
    import ast
    from pathlib import Path

    import agents.residual

    tree = ast.parse(Path(agents.residual.__file__).read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)} | \
        {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert not {m for m in imported if m and m.startswith("agents")}, imported


def test_the_learned_approach_commands_alone_and_the_base_brakes_after_capture(tmp_path):
    """``approach: learned``: before capture the learned action within the base's envelope,
    after capture the base's braking command; bad combinations are refused."""
    from envs import make_sb3_vec_env
    from envs.config import ConfigError
    from envs.landing import decode
    from training.config import load_train_config

    n = 6
    plain = make_sb3_vec_env(LANDING, n, seed=5, scenario="default", config=SMALL)
    venv = make_sb3_vec_env(LANDING, n, seed=5, scenario="default", config=SMALL)
    wrapped = ResidualVecEnv(venv, make_base("intercept", venv.task, LANDING), 1.0,
                             envelope=True, approach="learned")
    base = make_base("intercept", plain.task, LANDING)
    o1, _ = plain.reset(), wrapped.reset()
    learned = np.array([[0.0], [0.3], [-0.2], [0.9], [0.1], [-1.0]], np.float32)
    start = np.ones(n, dtype=bool)
    own = captured_steps = 0
    for _ in range(600):
        a, _ = base.predict(o1, episode_start=start)
        captured = decode(o1.astype(np.float64))["contact"] > 0.5
        lo, hi = base.action_lo, base.action_hi
        sent = np.where(captured[:, None], a, np.clip(learned, lo, hi)).astype(np.float32)
        assert np.array_equal(sent, combine(a, learned, 1.0, lo, hi, approach="learned"))
        own += int(np.sum(~captured & (np.abs(sent[:, 0] - a[:, 0]) > 1e-3)))
        captured_steps += int(captured.sum())
        o1, r1, d1, _ = plain.step(sent)
        o2, r2, d2, _ = wrapped.step(learned)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2)
        start = d1
    assert own > 1000 and captured_steps > 0, (own, captured_steps)
    with pytest.raises(ValueError, match="needs residual.scale = 1 and residual.envelope"):
        ResidualPolicy(base, Constant(0.0), 0.5, envelope=True, approach="learned")
    with pytest.raises(ValueError, match="residual.approach = 'alone' is not allowed"):
        ResidualPolicy(base, Constant(0.0), 1.0, envelope=True, approach="alone")
    bad = {"algo": "ppo", "residual": {"base": "intercept", "scale": 1.0,
                                       "approach": "learned"}}
    with pytest.raises(ConfigError, match="residual.envelope = true"):
        load_train_config(write(tmp_path, bad))
