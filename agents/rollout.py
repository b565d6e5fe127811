"""Batched rollouts: every episode of a policy on a suite in one batch of copies.

:func:`run_landing` and :func:`run_takeoff` play a policy (a name for
:func:`~agents.policies.make_policy`, a policy object, or a callable that builds one for the
rollout's task) on every scenario of a suite, ``episodes`` times each, copy ``j`` with seed
``seed + j``, and return one row of the task's metrics per episode. ``evaluation.evaluate``
(the comparison of policies) and ``training.train`` (the periodic evaluation that picks the
best model) both run their episodes here.
"""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import Any

import numpy as np

from envs.landing import METRICS, METRICS_V1
from envs.plain import info_scalar, python_scalar
from envs.recording import SUFFIX, Trajectory, save_trajectory
from envs.registry import LANDING_V0, LANDING_V1, TAKEOFF_V0

#: the numeric landing metrics an evaluation summarises: the task's, less the outcome
#: (``success``, ``failure_reason``, ``captured``), the length and the scenario's name
LANDING_METRICS = tuple(m for m in METRICS if m not in (
    "success", "failure_reason", "captured", "episode_length_s", "scenario"))
TAKEOFF_METRICS = ("liftoff_time_s", "liftoff_speed_mps", "liftoff_distance_m",
                   "peak_load_factor", "min_clearance_m", "decision_time_s", "return")
#: ``--env``: ``landing`` is the current landing world (Landing-v1: the UAV flies its own
#: approach and lands on the platform), ``landing-v0`` the first release's (its shipped
#: models are ``pretrained:landing-ppo-v0`` and ``pretrained:landing-sac-v0``)
ENV_IDS = {"landing": LANDING_V1, "landing-v1": LANDING_V1, "landing-v0": LANDING_V0,
           "takeoff": TAKEOFF_V0}
#: Landing-v1's further metrics (the UAV's touchdown attitude and its autopilot's errors)
LANDING_V1_METRICS = METRICS_V1[len(METRICS):]


def run_landing(spec: Any, suite: str, episodes: int, seed: int,
                config: dict[str, Any] | None = None, history: bool = False,
                record: Path | None = None, version: str = "v0"
                ) -> tuple[list[dict[str, Any]], dict[str, np.ndarray] | None]:
    """All episodes of ``suite`` for policy ``spec`` in one batch.

    ``spec``: a policy name (``make_policy``), a policy object, or a callable that builds
    the policy for the evaluation's task. ``record``: a folder; every episode's trajectory
    is saved there as ``SCENARIO_SEED.traj.npz`` (``docs/replay.md``). ``history``: also
    return :func:`history_of` the recorded episodes. ``version``: the landing world,
    ``"v0"`` or ``"v1"``.
    """
    from agents.policies import make_policy, observation_config
    from envs.landing import ENV_IDS as LANDING_ENV_IDS
    from envs.landing import LandingTask, speed_action

    config = observation_config(spec, LANDING_ENV_IDS[version], config)
    probe = LandingTask(1, suite, config, version=version)
    k = len(probe.scenarios)
    n = k * episodes
    task = LandingTask(n, suite, config, version=version)
    if isinstance(spec, str):
        policy = make_policy(spec, task, task.env_id)
    elif not hasattr(spec, "predict") and callable(spec):
        policy = spec(task)
    else:
        policy = spec
    name = spec if isinstance(spec, str) else getattr(policy, "name", "policy")
    idx = np.arange(n)
    options: dict[str, Any] = {"scenario_index": idx // episodes}
    if getattr(policy, "start_beneath", False):  # the papers' case: the cart waits beneath
        options["cart_x_m"] = task.scenarios.touchdown_x_m[idx // episodes]
    rec = None if record is None and not history else task.record(
        {"source": "evaluation", "policy": name}, keep=False)
    ends = np.zeros(n, dtype=int)
    obs = task.reset(idx, [seed + j for j in range(n)], options)
    policy.reset(idx, task.reset_info(idx))
    done = np.zeros(n, dtype=bool)
    metrics: dict[str, np.ndarray] = {}
    peaks: list[np.ndarray] = []  # each step's peak reaction force (episodes sample its end)
    steps = int(round(task.cfg.time_limit_s / task.dt)) + 1
    # copies whose episode has ended are held (cart speed command 0, or no force) while the
    # others run on: the policy never drives a finished copy further
    hold = np.zeros((n, 1)) if task.cfg.control.action_mode == "force" else \
        np.full((n, 1), speed_action(np.zeros(1), task.cfg.control)[0])
    for _ in range(steps):
        action, _ = policy.predict(obs, deterministic=True)
        action = np.where(done[:, None], hold, action)
        obs, _, term, trunc, _ = task.step(action)
        if history:
            peaks.append(task.sim.events.step_peak_reaction_force_N.copy())
        ended = (term | trunc) & ~done
        if ended.any():
            e = np.flatnonzero(ended)
            ends[e] = task.steps[e]
            m = task.episode_metrics(e)
            for key, v in m.items():
                if key not in metrics:
                    metrics[key] = np.empty(n, dtype=v.dtype) if v.dtype != object else \
                        np.empty(n, dtype=object)
                metrics[key][e] = v
            done |= ended
            task.sim.freeze(e)  # a finished copy is held where it ended (its record is complete)
        if done.all():
            break
    if not done.all():  # pragma: no cover - the time limit ends every episode
        raise RuntimeError("evaluation: some episodes did not end within the time limit")
    recorded = [] if rec is None else [rec.episode(j, exact=True) for j in range(n)]
    if record is not None:
        _save([tr.head(e + 1) for tr, e in zip(recorded, ends, strict=True)], record, name,
              metrics, seed)
    rows = []
    for j in range(n):
        row = {"policy": name, "suite": suite, "scenario": metrics["scenario"][j],
               "seed": seed + j}
        extra = LANDING_V1_METRICS if version == "v1" else ()
        for key in ("success", "failure_reason", "captured", *LANDING_METRICS, *extra,
                    "episode_length_s"):
            row[key] = python_scalar(metrics[key][j])
        rows.append(row)
    return rows, history_of(recorded, task.dt, task.sim.uav_x0, np.array(peaks)) \
        if history else None


def history_of(episodes: list[Trajectory], dt: float, uav_x0: np.ndarray,
               force: np.ndarray) -> dict[str, np.ndarray]:
    """A batch's history from its copies' recorded episodes (exact, equally long).

    One row per control step after the reset (a finished copy held where it ended), one
    column per copy: ``t`` (the batch's clock, s), ``cart_x`` and ``uav_x`` (the UAV's
    reference point; ``uav_x0``: where it started) along the track, ``uav_height`` (its
    centre of mass above the rails' plane), ``cart_speed``, and ``force``, the reaction
    force's peak over each step (given: the episodes sample it at the steps' ends), SI units.
    """
    def col(get: Any) -> np.ndarray:
        return np.stack([get(e)[1:] for e in episodes], axis=1)

    t = np.arange(1, len(episodes[0])) * dt
    return {"t": np.tile(t[:, None], (1, len(episodes))),
            "cart_x": col(lambda e: e["cart_pos_f"][:, 0]),
            "uav_x": col(lambda e: e["uav_distance_m"]) + uav_x0,
            "uav_height": col(lambda e: -e["uav_pos_f"][:, 2]),
            "cart_speed": col(lambda e: e["cart_speed_mps"]), "force": force}


def run_takeoff(spec: Any, suite: str, episodes: int, seed: int,
                config: dict[str, Any] | None = None, record: Path | None = None
                ) -> list[dict[str, Any]]:
    """All take-off contexts of ``suite`` for policy ``spec`` (a name or policy), one batch.

    ``record``: a folder for every take-off's trajectory (``SCENARIO_SEED.traj.npz``).
    """
    from agents.policies import make_policy
    from envs.takeoff import TakeoffTask

    probe = TakeoffTask(1, suite, config)
    k = 1 if probe.contexts is None else len(probe.contexts)
    n = k * episodes
    task = TakeoffTask(n, suite, config)
    policy = make_policy(spec, task, ENV_IDS["takeoff"]) if isinstance(spec, str) else spec
    name = spec if isinstance(spec, str) else getattr(policy, "name", "policy")
    idx = np.arange(n)
    opts = None if probe.contexts is None else {"scenario_index": idx // episodes}
    obs = task.reset(idx, [seed + j for j in range(n)], opts)
    policy.reset(idx, None)
    t0 = time.perf_counter()
    action, _ = policy.predict(obs, deterministic=True)
    decision = (time.perf_counter() - t0) / n
    rec = None if record is None else task.record({"source": "evaluation", "policy": name},
                                                  keep=False)
    task.step(action)
    m = task.episode_metrics(idx)
    if rec is not None and record is not None:
        _save([rec.episode(j) for j in range(n)], record, name, m, seed)
    rows = []
    for j in range(n):
        row = {"policy": name, "suite": suite, "scenario": m["scenario"][j], "seed": seed + j,
               "decision_time_s": decision}
        for key in ("success", "failure_reason", "crashed", *TAKEOFF_METRICS[:-2], "return",
                    "thrust_N", "pitch_rad", "motor_force_N"):
            row[key] = python_scalar(m[key][j])
        rows.append(row)
    return rows


def _save(trajs: list[Trajectory], folder: Path, name: str, metrics: dict[str, np.ndarray],
          seed: int) -> None:
    """Copy ``j``'s trajectory as ``folder/SCENARIO_SEED.traj.npz``, labelled, its metrics."""
    for j, traj in enumerate(trajs):
        traj.meta["label"] = f"{name} on {metrics['scenario'][j]}, seed {seed + j}"
        traj.meta["metrics"] = {k: info_scalar(metrics[k][j]) for k in metrics}
        save_trajectory(folder / f"{slug(metrics['scenario'][j])}_{seed + j}{SUFFIX}", traj)


def slug(text: str) -> str:
    """A file-name-safe form of a policy or scenario name."""
    return re.sub(r"[^A-Za-z0-9._-]+", "-", str(text)).strip("-") or "x"
