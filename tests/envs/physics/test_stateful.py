"""Checkpointed state is declared by its owners (envs.physics.stateful), and it is all of it.

Every attribute anywhere below a task that stepping changes must come back from a save and
restore, unless its owner declares it ``TRANSIENT``; a restored task (the same object, or a
new one built with the same settings) then steps on bit for bit as the original did.
"""

from __future__ import annotations

import numpy as np
import pytest

from envs.faces import BatchVectorEnv
from envs.landing import LandingTask
from envs.physics.stateful import Stateful, declared
from envs.takeoff import TakeoffTask

SHORT = {"time_limit_s": 1.5, "scenario_pool": {"size": 8}}  # episodes end and restart
TASKS = {
    "landing-v0": lambda: LandingTask(6, "default", config=SHORT),
    "landing-v1": lambda: LandingTask(6, "default", config=SHORT, version="v1"),
    # the degraded world: per-copy plant and gust draws, sensor delay, poor links
    "landing-v1-degraded": lambda: LandingTask(6, "degraded-train", config=SHORT, version="v1"),
    "takeoff": lambda: TakeoffTask(3),
}


def snapshot(obj, path="task", out=None, seen=None):
    """Every value reachable from ``obj`` by path: arrays and scalars, through the project's
    objects (all their attributes but the ``TRANSIENT`` ones), dicts, lists and tuples."""
    out = {} if out is None else out
    seen = set() if seen is None else seen
    if isinstance(obj, np.ndarray):
        out[path] = obj.copy()
    elif isinstance(obj, bool | int | float | str | np.generic) or obj is None:
        out[path] = obj
    elif id(obj) in seen:
        return out
    elif isinstance(obj, dict):
        seen.add(id(obj))
        for k, v in obj.items():
            snapshot(v, f"{path}[{k!r}]", out, seen)
    elif isinstance(obj, list | tuple):
        seen.add(id(obj))
        for i, v in enumerate(obj):
            snapshot(v, f"{path}[{i}]", out, seen)
    elif isinstance(obj, Stateful) or type(obj).__module__.partition(".")[0] in ("envs", "agents"):
        seen.add(id(obj))
        skip = set(getattr(type(obj), "TRANSIENT", ()))
        attrs = dict(vars(obj)) if hasattr(obj, "__dict__") else {}
        attrs.update({s: getattr(obj, s) for s in getattr(type(obj), "__slots__", ())})
        for k, v in attrs.items():
            if k not in skip:
                snapshot(v, f"{path}.{k}", out, seen)
    return out


def differences(a, b):
    """Paths whose values differ (NaN equals NaN), or that only one snapshot has."""
    def same(x, y):
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            return (isinstance(x, np.ndarray) and isinstance(y, np.ndarray) and x.shape == y.shape
                    and np.array_equal(x, y, equal_nan=x.dtype.kind in "fc"))
        return x == y or (x != x and y != y)
    return sorted(k for k in a.keys() | b.keys()
                  if k not in a or k not in b or not same(a[k], b[k]))


def actions(task, k):
    """A fixed, varied action sequence."""
    shape = (task.num_envs, *task.single_action_space.shape)
    phase = np.arange(np.prod(shape)).reshape(shape)
    return [np.sin(0.7 * s + phase) * 0.9 for s in range(k)]


def run(env, acts):
    out = []
    for a in acts:
        obs, rew, term, trunc, _ = env.step(a)
        out += [obs.copy(), rew.copy(), term.copy(), trunc.copy()]
    return out


@pytest.mark.parametrize("name", list(TASKS))
def test_a_save_and_restore_brings_back_everything_stepping_changes(name):
    env = BatchVectorEnv(TASKS[name]())
    env.reset(seed=11)
    run(env, actions(env.task, 25))
    saved = env.task.state_dict()
    before = snapshot(env.task)
    acts = actions(env.task, 40)
    first = run(env, acts)
    moved = differences(before, snapshot(env.task))
    assert len(moved) > 10  # stepping changed the state (the check below can fail)
    env.task.load_state_dict(saved)
    assert differences(before, snapshot(env.task)) == []  # no undeclared state
    again = run(env, acts)
    assert all(np.array_equal(x, y) for x, y in zip(first, again, strict=True))
    # a new task built with the same settings continues the same way
    other = BatchVectorEnv(TASKS[name]())
    other.reset(seed=99)
    other.task.load_state_dict(saved)
    assert differences(before, snapshot(other.task)) == []
    assert all(np.array_equal(x, y) for x, y in zip(first, run(other, acts), strict=True))


def test_the_check_sees_state_an_owner_leaves_out():
    """An attribute that stepping changes and no owner declares is reported by its path."""
    class Leaky(LandingTask):
        def step(self, actions):
            self.counter = getattr(self, "counter", 0) + 1
            self.sim.events.hidden = self.sim.t.copy()  # a part's undeclared array
            return super().step(actions)

    env = BatchVectorEnv(Leaky(2, "default", config=SHORT))
    env.reset(seed=1)
    run(env, actions(env.task, 3))
    saved, before = env.task.state_dict(), snapshot(env.task)
    run(env, actions(env.task, 3))
    env.task.load_state_dict(saved)
    assert differences(before, snapshot(env.task)) == ["task.counter", "task.sim.events.hidden"]


def test_every_declared_name_exists_and_a_bad_state_is_refused():
    task = TASKS["landing-v1"]()
    task.reset(np.arange(6), list(range(6)), None)
    for owner in (task, task.sim, task.sim.modes, task.sim.events, task.sim.actuators,
                  task.dryden, task.dryden.streams, task.noise, task.autopilot, task.telemetry):
        missing = [k for k in declared(owner) if not hasattr(owner, k)]
        assert missing == [], type(owner).__name__
    state = task.state_dict()
    assert {"sim._y", "sim.modes.phase", "sim.actuators.position", "telemetry.buf_value",
            "autopilot.memory", "autopilot.k.flare_height_m", "dryden.streams.counters",
            "sim.params.uav.thrust_N"} <= set(state)
    bad = dict(state)
    bad.pop("telemetry.held")
    with pytest.raises(ValueError, match=r"missing \['telemetry.held'\]"):
        task.load_state_dict(bad)
    bad = {**state, "sim._y": state["sim._y"][:, :2]}
    with pytest.raises(ValueError, match=r"sim._y of shape \(26, 2\)"):
        task.load_state_dict(bad)
    with pytest.raises(ValueError, match=r"unknown \['sim.extra'\]"):
        task.load_state_dict({**state, "sim.extra": np.zeros(1)})
    with pytest.raises(ValueError, match=r"params.numerics.dt_s of shape \(6,\) is not allowed"):
        task.load_state_dict({**state, "sim.params.numerics.dt_s": np.ones(6)})


@pytest.mark.parametrize("name", ["uncontrolled", "follow", "intercept", "oracle"])
def test_a_baseline_controller_declares_its_memory(name):
    """A residual policy's checkpoint keeps its base's memory: all of it."""
    from agents.policies import make_policy

    env = BatchVectorEnv(TASKS["landing-v1"]())
    policy = make_policy(name, env.task, env.task.env_id)
    obs, _ = env.reset(seed=5)
    start = np.ones(env.num_envs, dtype=bool)

    def fly(k):
        nonlocal obs, start
        out = []
        for _ in range(k):
            a, _ = policy.predict(obs, episode_start=start)
            obs, _, term, trunc, _ = env.step(a)
            start = term | trunc
            out.append(a.copy())
        return out

    fly(30)
    saved, before, task_saved = policy.state_dict(), snapshot(policy), env.task.state_dict()
    kept = obs.copy(), start.copy()
    first = fly(40)
    assert differences(before, snapshot(policy)) != []
    policy.load_state_dict(saved)
    env.task.load_state_dict(task_saved)
    assert differences(before, snapshot(policy)) == []
    obs, start = kept
    assert all(np.array_equal(x, y) for x, y in zip(first, fly(40), strict=True))
