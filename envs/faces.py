"""Gymnasium faces of one batched task: a single ``Env`` and a native ``VectorEnv``.

A *task* (:class:`envs.task.Task`: ``envs.landing.LandingTask``, ``envs.takeoff.TakeoffTask``)
steps N copies as arrays and knows nothing of Gymnasium's API; its contract is in code there.

:class:`SingleEnv` is a batch of one; :class:`BatchVectorEnv` resets finished copies in the
same step (``AutoresetMode.SAME_STEP``): the returned observation of a finished copy is the
first of its next episode, its last one is in ``info["final_obs"]`` and its episode
metrics in ``info["final_info"]["metrics"]``, each with the usual ``_key`` mask.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from envs.plain import info_scalar
from envs.task import RENDER_MODES, Task


def vector_seeds(seed: int | list[int | None] | None, n: int) -> list[int | None] | None:
    """Per-copy seeds: ``seed + i`` for an int (as Gymnasium and SB3 do), a list as given."""
    if seed is None:
        return None
    if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed = list of {len(seeds)} is not allowed: need {n} (one per copy)")
    return seeds


def check_actions(actions: Any, shape: tuple[int, ...], low: np.ndarray, high: np.ndarray
                  ) -> np.ndarray:
    """Actions as float64 of ``shape``, finite, clipped to the action space."""
    a = np.asarray(actions, dtype=np.float64)
    if a.shape != shape:
        if a.size == int(np.prod(shape)) and a.ndim <= len(shape):
            a = a.reshape(shape)
        else:
            raise ValueError(f"action shape {a.shape} is not allowed: must be {shape}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))
        raise ValueError(f"action = {a[tuple(bad[0])]!r} at index {tuple(int(i) for i in bad[0])} "
                         f"is not allowed: actions must be finite (within [{low.min()}, "
                         f"{high.max()}]; finite values outside are clipped)")
    return np.clip(a, low, high)


class SingleEnv(gym.Env):
    """One copy of a batched task behind the ``gymnasium.Env`` API."""

    metadata: dict[str, Any] = {"render_modes": list(RENDER_MODES), "render_fps": 50}

    def __init__(self, task: Task):
        self.task = task
        self.render_mode = task.render_mode
        self.metadata = {**type(self).metadata, **task.metadata}
        self.observation_space = task.single_observation_space
        self.action_space = task.single_action_space
        self._needs_reset = True

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is None and self.task.keys_unset(0):
            seed = int(self.np_random.integers(0, 2**62))
        obs = self.task.reset(np.array([0]), None if seed is None else [seed],
                              _single_options(options))
        self._needs_reset = False
        info = self.task.reset_info(np.array([0]))
        return obs[0], {k: info_scalar(v[0]) for k, v in info.items()}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("step() called before reset() or after the episode ended: "
                               "call reset() first")
        space = self.action_space
        a = check_actions(action, space.shape, space.low, space.high)
        obs, rew, term, trunc, info = self.task.step(a.reshape((1, *space.shape)))
        out = {k: ({kk: float(vv[0]) for kk, vv in v.items()} if isinstance(v, dict)
                   else info_scalar(v[0])) for k, v in info.items()}
        done = bool(term[0] or trunc[0])
        if done:  # missing values (NaN in the arrays) are None here
            out["metrics"] = {k: info_scalar(v[0]) for k, v in
                              self.task.episode_metrics(np.array([0])).items()}
            self._needs_reset = True
        return obs[0], float(rew[0]), bool(term[0]), bool(trunc[0]), out


    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """The current frame (``render_mode="rgb_array"``), else ``None``."""
        return self.task.render_frame(0) if self.render_mode == "rgb_array" else None


def _single_options(options: dict[str, Any] | None) -> dict[str, Any] | None:
    if not options:
        return None
    return {k: np.atleast_1d(v) for k, v in options.items()}


class BatchVectorEnv(VectorEnv):
    """N copies of a batched task behind ``gymnasium.vector.VectorEnv`` (same-step autoreset)."""

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.SAME_STEP,
                                "render_modes": list(RENDER_MODES)}

    def __init__(self, task: Task):
        self.task = task
        self.render_mode = task.render_mode
        self.num_envs = task.num_envs
        self.single_observation_space = task.single_observation_space
        self.single_action_space = task.single_action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.metadata = dict(type(self).metadata)
        self.autoreset_mode = AutoresetMode.SAME_STEP

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        n = self.num_envs
        seeds = vector_seeds(seed, n)
        if seeds is None and self.task.keys_unset(slice(None)):
            base = int(np.random.SeedSequence().generate_state(1, np.uint32)[0])
            seeds = [base + i for i in range(n)]
        obs = self.task.reset(np.arange(n), seeds, options)
        info = self.task.reset_info(np.arange(n))
        return obs, info

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        obs, rew, term, trunc, info = self.task.step(actions)
        done = term | trunc
        if done.any():
            idx = np.flatnonzero(done)
            final_obs = np.empty(self.num_envs, dtype=object)
            final_obs[idx] = list(obs[idx].copy())
            metrics = self.task.episode_metrics(idx)
            full = {}
            for k, v in metrics.items():
                arr = np.zeros(self.num_envs, dtype=v.dtype) if v.dtype != object else \
                    np.empty(self.num_envs, dtype=object)
                arr[idx] = v
                full[k] = arr
            info["final_obs"] = final_obs
            info["_final_obs"] = done.copy()
            info["final_info"] = {"metrics": full, "_metrics": done.copy()}
            info["_final_info"] = done.copy()
            obs[idx] = self.task.reset(idx, None, None)
        return obs, rew, term, trunc, info

    def render(self) -> tuple[np.ndarray, ...] | None:  # type: ignore[override]
        """One frame per copy (``render_mode="rgb_array"``), else ``None``."""
        if self.render_mode != "rgb_array":
            return None
        return tuple(self.task.render_frame(i) for i in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release: no subprocesses."""
