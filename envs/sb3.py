"""The stable-baselines3 ``VecEnv`` face of a batched task (no subprocesses).

SB3's contract (``stable_baselines3.common.vec_env``): ``step_wait`` returns the batch's
observations, rewards, dones and a list of per-copy info dicts; a copy that is done is
reset in the same step, its returned observation is the first of the next episode, and
``infos[i]["terminal_observation"]`` holds copy ``i``'s own last observation;
``infos[i]["TimeLimit.truncated"]`` says whether the episode was cut by the time limit
(SB3 bootstraps those). ``seed(s)`` seeds copy ``i`` with ``s + i`` at the next reset.

The info list is the one per-copy structure SB3 requires; it holds fresh dicts each step
(copies that ended also carry their episode ``metrics``). The per-step reward terms are on
the adapter as arrays (``last_reward_terms``) for loggers.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from envs.faces import vector_seeds
from envs.plain import info_scalar
from envs.task import Task


class BatchSB3VecEnv(VecEnv):
    """A batched task (:class:`envs.task.Task`) as an SB3 ``VecEnv``."""

    def __init__(self, task: Task):
        self.task = task
        self.render_mode = task.render_mode
        super().__init__(task.num_envs, task.single_observation_space, task.single_action_space)
        self._actions: np.ndarray | None = None
        self.last_reward_terms: dict[str, np.ndarray] = {}

    # ---- SB3 API ----------------------------------------------------------------------------
    def reset(self) -> np.ndarray:
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        if seeds is None and self.task.keys_unset(slice(None)):
            base = int(np.random.SeedSequence().generate_state(1, np.uint32)[0])
            seeds = [base + i for i in range(self.num_envs)]
        opts = self._options[0] if self._options and self._options[0] else None
        obs = self.task.reset(np.arange(self.num_envs), seeds, opts)
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        obs, rew, term, trunc, info = self.task.step(self._actions)
        self._actions = None
        self.last_reward_terms = info.get("reward_terms", {})
        done = term | trunc
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if done.any():
            idx = np.flatnonzero(done)
            metrics = self.task.episode_metrics(idx)
            final = obs[idx].copy()
            for j, i in enumerate(idx):
                infos[i]["terminal_observation"] = final[j]
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                infos[i]["metrics"] = {k: info_scalar(v[j]) for k, v in metrics.items()}
            obs[idx] = self.task.reset(idx, None, None)
        return obs, rew.astype(np.float32), done, infos

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        if seed is None:
            return [None] * self.num_envs
        self._seeds = vector_seeds(int(seed), self.num_envs)  # type: ignore[assignment]
        return self._seeds

    def close(self) -> None:
        """Nothing to release: no subprocesses."""

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One RGB frame per copy (``render_mode="rgb_array"``); SB3's ``render`` tiles them."""
        if self.render_mode != "rgb_array":
            return [None] * self.num_envs
        return [self.task.render_frame(i) for i in range(self.num_envs)]

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        value = getattr(self.task, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        raise AttributeError(f"set_attr({attr_name!r}) is not allowed: the copies share one "
                             "batched task; configure it when building the environment")

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                   **method_kwargs: Any) -> list[Any]:
        raise AttributeError(f"env_method({method_name!r}) is not allowed: the copies are "
                             "one batched task, not separate environments")

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


def make_sb3_vec_env(env_id: str, num_envs: int, seed: int | None = None,
                     **env_kwargs: Any) -> BatchSB3VecEnv:
    """The SB3 ``VecEnv`` of one of :data:`envs.registry.ENV_IDS`."""
    from envs.registry import env_spec

    spec = env_spec(env_id)
    if spec.task == "landing":
        from envs.landing import LandingTask

        task = LandingTask(num_envs, **env_kwargs, version=spec.version)
    else:
        from envs.takeoff import TakeoffTask

        task = TakeoffTask(num_envs, **env_kwargs)
    venv = BatchSB3VecEnv(task)
    if seed is not None:
        venv.seed(seed)
    return venv
