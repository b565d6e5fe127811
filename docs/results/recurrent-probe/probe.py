"""Issue 22, part 1: RecurrentPPO (sb3-contrib) as the residual on kalman.

Measured beside the telemetry-history observation. A probe, not a product path: it builds
the same training environment as ``training.train`` (residual wrapper, VecNormalize, the
config's overrides), trains ``RecurrentPPO("MlpLstmPolicy")`` and evaluates the
deterministic policy with its LSTM state per copy through ``agents.rollout.run_landing``,
as the periodic evaluation does.

    python docs/results/recurrent-probe/probe.py --steps 786432 --seed 0 --out DIR

Needs ``sb3-contrib`` (``pip install "sb3-contrib>=2.9,<2.10"``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from agents.policies import make_base
from agents.residual import ResidualPolicy
from agents.rollout import run_landing
from training.config import load_train_config
from training.train import build_env

OVERRIDES = {"residual.base": "kalman", "residual.envelope": True,
             "env.kwargs.scenario": "degraded-train", "eval.scenario": "degraded-train:123:128",
             "env.kwargs.config.reward.peak_force": 100.0}


class Recurrent:
    """The LSTM policy with one state per copy; ``reset`` starts copies afresh."""

    needs: tuple[str, ...] = ()
    name = "recurrent"

    def __init__(self, model, venv, n: int | None = None):
        self.model, self.venv, self.state, self.start = model, venv, None, None

    def reset(self, idx, info=None):
        if self.start is None or self.start.size <= int(np.max(idx)):
            self.start = np.ones(int(np.max(idx)) + 1, dtype=bool)
        self.start[idx] = True

    def predict(self, obs, deterministic=True, **_):
        o = self.venv.normalize_obs(np.asarray(obs, np.float64)).astype(np.float32)
        action, self.state = self.model.predict(o, state=self.state,
                                                episode_start=self.start, deterministic=True)
        self.start = np.zeros(len(o), dtype=bool)
        return action, None


def evaluate(model, venv, cfg, scenario: str, episodes: int, seed: int) -> dict[str, float]:
    """The periodic evaluation's numbers of the deterministic residual on kalman."""
    learned = Recurrent(model, venv)

    def policy(task):
        return ResidualPolicy(make_base("kalman", task, cfg.env.id), learned, cfg.residual.scale,
                              envelope=True)
    rows, _ = run_landing(policy, scenario, episodes, seed, cfg.env.kwargs.get("config"),
                          version="v1")
    caught = [r for r in rows if r["captured"]]
    force = np.array([r["peak_reaction_force_N"] for r in caught])
    return {"task_return": float(np.mean([r["task_return"] for r in rows])),
            "capture_rate": len(caught) / len(rows),
            "success_rate": float(np.mean([bool(r["success"]) for r in rows])),
            "peak_reaction_force_p95_N": float(np.percentile(force, 95))}


def main() -> None:
    """Train and evaluate (see the module docstring)."""
    from sb3_contrib import RecurrentPPO

    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=786432)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--every", type=int, default=262144)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    torch.set_num_threads(1)
    cfg = load_train_config("configs/landing_ppo.yaml", {**OVERRIDES, "seed": args.seed})
    venv = build_env(cfg)
    kw = dict(cfg.algo_kwargs)
    model = RecurrentPPO("MlpLstmPolicy", venv, seed=args.seed, device="cpu", verbose=0,
                         policy_kwargs={"net_arch": [64, 64], "activation_fn": torch.nn.Tanh,
                                        "log_std_init": cfg.policy.log_std_init,
                                        "lstm_hidden_size": 64},
                         **kw)
    with torch.no_grad():  # start exactly at the base, as training.train's residuals do
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.zero_()
    args.out.mkdir(parents=True, exist_ok=True)
    log, t0 = [], time.time()
    e = cfg.eval
    log.append({"step": 0, **evaluate(model, venv, cfg, e.scenario, e.episodes_per_scenario,
                                      e.seed)})
    print(log[-1], flush=True)
    while model.num_timesteps < args.steps:
        model.learn(args.every, reset_num_timesteps=False)
        venv.training = False
        log.append({"step": int(model.num_timesteps), "wall_s": time.time() - t0,
                    **evaluate(model, venv, cfg, e.scenario, e.episodes_per_scenario, e.seed)})
        venv.training = True
        print(log[-1], flush=True)
        (args.out / f"seed{args.seed}.json").write_text(json.dumps(log, indent=2) + "\n")


if __name__ == "__main__":
    main()
