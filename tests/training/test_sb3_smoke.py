"""SB3 trains on the batch face end to end (smoke): PPO, 20,000 steps, 64 copies."""

from __future__ import annotations

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecMonitor

import envs


def test_ppo_runs_on_the_sb3_face():
    torch.set_num_threads(1)
    venv = VecMonitor(envs.make_sb3_vec_env("MagLaunch/Landing-v0", 64, seed=0,
                                            config={"scenario_pool": {"size": 48}}))
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=512, n_epochs=2, seed=0,
                device="cpu", verbose=0)
    model.learn(20_000)
    assert model.num_timesteps >= 20_000
    assert len(model.ep_info_buffer) > 10  # episodes ended and were reset in the batch
    lengths = [e["l"] for e in model.ep_info_buffer]
    assert min(lengths) > 10 and max(lengths) <= 1000
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (64, 1) and np.all(np.abs(action) <= 1.0 + 1e-6)
