"""Exact training state as plain arrays: normaliser, RNGs, replay buffer, episode log.

A checkpoint must let a stopped run continue exactly as the uninterrupted run would have:
besides the model (SB3's zip: parameters, optimiser, counters, last observation), that
takes the batched task's state (``Task.state_dict``: what each of its owners declares,
``envs.physics.stateful``), the observation and return normaliser, the global RNGs that
SB3 draws from (torch for actions, NumPy for minibatches) and, for SAC, the replay buffer.
All of it is stored with ``numpy.savez`` (``allow_pickle=False`` on load), as are the episode
statistics that SB3 and ``VecMonitor`` log.
"""

from __future__ import annotations

import json
import random
from pathlib import Path
from typing import Any

import numpy as np


def rng_state() -> dict[str, np.ndarray]:
    """Global RNG states that SB3 draws from (torch, NumPy, Python), as arrays."""
    import torch

    kind, keys, pos, has_gauss, cached = np.random.get_state()
    return {
        "rng.torch": torch.get_rng_state().numpy().copy(),
        "rng.numpy_keys": np.asarray(keys), "rng.numpy_pos": np.asarray(pos),
        "rng.numpy_gauss": np.asarray([has_gauss, cached], dtype=float),
        "rng.python": np.frombuffer(json.dumps(random.getstate()).encode(), dtype=np.uint8),
    }


def load_rng_state(state: dict[str, np.ndarray]) -> None:
    """Restore :func:`rng_state`."""
    import torch

    torch.set_rng_state(torch.from_numpy(np.array(state["rng.torch"], dtype=np.uint8)))
    gauss = state["rng.numpy_gauss"]
    np.random.set_state(("MT19937", np.array(state["rng.numpy_keys"], dtype=np.uint32),
                         int(state["rng.numpy_pos"]), int(gauss[0]), float(gauss[1])))
    py = json.loads(bytes(np.asarray(state["rng.python"], dtype=np.uint8)).decode())
    random.setstate((py[0], tuple(py[1]), py[2]))


def normalizer_state(venv: Any) -> dict[str, np.ndarray]:
    """A ``VecNormalize``'s running statistics and per-copy discounted returns."""
    normalized = bool(venv.norm_obs)
    out = {"clip_obs": np.asarray(venv.clip_obs if normalized else np.inf),
           "clip_reward": np.asarray(venv.clip_reward), "epsilon": np.asarray(venv.epsilon),
           "gamma": np.asarray(venv.gamma), "returns": np.asarray(venv.returns).copy(),
           "obs_normalized": np.asarray(normalized)}
    for name in ("obs_rms", "ret_rms"):
        rms = getattr(venv, name, None)
        if rms is None:  # observations left as they are: identity statistics
            shape = venv.observation_space.shape
            out[f"{name}.mean"], out[f"{name}.var"] = np.zeros(shape), np.ones(shape)
            out[f"{name}.count"] = np.asarray(0.0)
            continue
        out[f"{name}.mean"] = np.asarray(rms.mean).copy()
        out[f"{name}.var"] = np.asarray(rms.var).copy()
        out[f"{name}.count"] = np.asarray(rms.count)
    # the plain statistics a policy needs at run time (agents.policies.Normalizer);
    # identity (mean 0, var 1 - epsilon, no clip) when observations are not normalised
    out["mean"] = out["obs_rms.mean"]
    out["var"] = out["obs_rms.var"] if normalized else np.ones_like(out["obs_rms.var"]) - float(
        venv.epsilon)
    return out


def load_normalizer_state(venv: Any, state: dict[str, np.ndarray]) -> None:
    """Restore :func:`normalizer_state` into a ``VecNormalize``."""
    for name in ("obs_rms", "ret_rms"):
        rms = getattr(venv, name, None)
        if rms is None:
            continue
        rms.mean = np.array(state[f"{name}.mean"])
        rms.var = np.array(state[f"{name}.var"])
        rms.count = float(state[f"{name}.count"])
    venv.returns = np.array(state["returns"])


def replay_state(buffer: Any) -> dict[str, np.ndarray]:
    """An SB3 ``ReplayBuffer``'s arrays and position."""
    out = {f"replay.{k}": getattr(buffer, k).copy() for k in
           ("observations", "actions", "rewards", "dones", "timeouts")}
    if getattr(buffer, "next_observations", None) is not None:
        out["replay.next_observations"] = buffer.next_observations.copy()
    out["replay.pos"] = np.asarray(buffer.pos)
    out["replay.full"] = np.asarray(buffer.full)
    return out


def load_replay_state(buffer: Any, state: dict[str, np.ndarray]) -> None:
    """Restore :func:`replay_state`."""
    for k, v in state.items():
        if not k.startswith("replay."):
            continue
        name = k.split(".", 1)[1]
        if name == "pos":
            buffer.pos = int(v)
        elif name == "full":
            buffer.full = bool(v)
        else:
            setattr(buffer, name, np.array(v))


def save_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Atomic ``np.savez`` (no pickled objects)."""
    from envs.files import atomic_write

    atomic_write(path, lambda fh: np.savez(fh, **arrays), "wb")


def episode_log_state(model: Any, venv: Any) -> dict[str, np.ndarray]:
    """What SB3 and ``VecMonitor`` keep for the episode statistics they log.

    SB3's episode buffers (the last ``stats_window_size`` episodes' return and length:
    ``rollout/ep_rew_mean``) and the monitor's per-copy running return and length, so that
    the logged curves continue after a resume. Wall-clock times are not kept.
    """
    from stable_baselines3.common.vec_env import VecMonitor

    monitor = venv
    while not isinstance(monitor, VecMonitor):
        monitor = monitor.venv
    infos = list(model.ep_info_buffer or [])
    return {
        "log.ep_r": np.asarray([e["r"] for e in infos], dtype=monitor.episode_returns.dtype),
        "log.ep_l": np.asarray([e["l"] for e in infos], dtype=monitor.episode_lengths.dtype),
        "log.success": np.asarray(list(model.ep_success_buffer or []), dtype=bool),
        "log.monitor_returns": monitor.episode_returns.copy(),
        "log.monitor_lengths": monitor.episode_lengths.copy(),
        "log.monitor_count": np.asarray(monitor.episode_count),
    }


def load_episode_log_state(model: Any, venv: Any, state: dict[str, np.ndarray]) -> None:
    """Restore :func:`episode_log_state` (times unknown: NaN)."""
    from collections import deque

    from stable_baselines3.common.vec_env import VecMonitor

    monitor = venv
    while not isinstance(monitor, VecMonitor):
        monitor = monitor.venv
    window = model._stats_window_size
    model.ep_info_buffer = deque(({"r": r, "l": n, "t": float("nan")} for r, n in
                                  zip(state["log.ep_r"], state["log.ep_l"], strict=True)),
                                 maxlen=window)
    model.ep_success_buffer = deque((bool(b) for b in state["log.success"]), maxlen=window)
    monitor.episode_returns = np.array(state["log.monitor_returns"],
                                       dtype=monitor.episode_returns.dtype)
    monitor.episode_lengths = np.array(state["log.monitor_lengths"],
                                       dtype=monitor.episode_lengths.dtype)
    monitor.episode_count = int(state["log.monitor_count"])
