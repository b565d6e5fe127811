"""maglaunch environments: the physics core (``envs.physics``) and the tasks on it.

Importing ``envs`` registers ``MagLaunch/Landing-v0`` and ``MagLaunch/Takeoff-v0`` with
Gymnasium (``gymnasium.make`` and ``gymnasium.make_vec``); ``make_sb3_vec_env`` builds the
stable-baselines3 ``VecEnv`` face of either.
"""

from __future__ import annotations

from typing import Any

ENV_IDS = ("MagLaunch/Landing-v0", "MagLaunch/Takeoff-v0")

try:  # the physics core (envs.physics) works without Gymnasium installed
    import gymnasium
except ImportError:  # pragma: no cover - exercised by a test with gymnasium blocked
    gymnasium = None

if gymnasium is not None:
    if "MagLaunch/Landing-v0" not in gymnasium.registry:
        gymnasium.register(id="MagLaunch/Landing-v0", entry_point="envs.landing:LandingEnv",
                           vector_entry_point="envs.landing:LandingVecEnv")
    if "MagLaunch/Takeoff-v0" not in gymnasium.registry:
        gymnasium.register(id="MagLaunch/Takeoff-v0", entry_point="envs.takeoff:TakeoffEnv",
                           vector_entry_point="envs.takeoff:TakeoffVecEnv")


def make_sb3_vec_env(env_id: str, num_envs: int, seed: int | None = None, **env_kwargs: Any):
    """The stable-baselines3 ``VecEnv`` face of ``env_id`` with ``num_envs`` copies."""
    from envs.sb3 import make_sb3_vec_env as _make

    return _make(env_id, num_envs, seed=seed, **env_kwargs)


__all__ = ["ENV_IDS", "make_sb3_vec_env"]
