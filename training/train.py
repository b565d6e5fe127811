"""Train a cart policy with SB3 PPO or SAC on the batched SB3 face of a maglaunch task.

``python -m training.train --config configs/<file>.yaml [--total-timesteps N] [--seed S]
[--run-dir DIR] [--resume DIR] [--num-envs N] [--set KEY=VALUE ...]``; ``--seeds 0,1,2,3,4
[--jobs J]`` trains one run folder per seed in parallel processes (:func:`seed_runs`).

The run folder holds ``config.yaml`` (resolved), ``command.txt``, ``tb/`` (tensorboard:
SB3's losses plus every reward term and the task metrics), ``checkpoints/step_*/`` (model,
observation-normaliser statistics as plain arrays, and the exact training state),
``best_model.zip`` (by the periodic evaluation's mean return), ``final_model.zip``, each
model with ``.json`` (algorithm, environment) and ``.norm.npz`` beside it. ``--resume DIR``
continues from the last checkpoint exactly as the uninterrupted run would have: the
environments' states, the normaliser, the RNGs and (SAC) the replay buffer are restored.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.model_files import ModelFileError, load_model, read_json, read_npz
from agents.policies import PolicyError
from envs.config import ConfigError
from envs.files import atomic_write
from envs.registry import LANDING_IDS
from training.config import TrainConfig, load_train_config, parse_sets, to_dict
from training.state import (
    episode_log_state,
    load_episode_log_state,
    load_normalizer_state,
    load_replay_state,
    load_rng_state,
    normalizer_state,
    replay_state,
    rng_state,
    save_npz,
)


def build_env(cfg: TrainConfig, num_envs: int | None = None) -> Any:
    """The SB3 batch face of the configured task, monitored and normalised."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from envs import make_sb3_vec_env

    n = num_envs or cfg.env.num_envs
    base = make_sb3_vec_env(cfg.env.id, n, seed=cfg.seed, **cfg.env.kwargs)
    task = base.task
    if cfg.residual.base is not None:
        from agents.policies import make_base
        from agents.residual import ResidualVecEnv

        base = ResidualVecEnv(base, make_base(str(cfg.residual.base), base.task, cfg.env.id),
                              cfg.residual.scale, cfg.residual.envelope,
                              cfg.residual.approach)
    gamma = float(cfg.algo_kwargs.get("gamma", 0.99))
    shaping = getattr(getattr(task.cfg, "reward", None), "gamma", None)
    if shaping is not None and shaping != gamma:
        raise ConfigError(
            f"reward.gamma = {shaping} (the task's shaping discount) is not allowed with "
            f"algo_kwargs.gamma = {gamma}: potential-based shaping keeps the optimal policy "
            "only with the learner's own discount; set both to the same value")
    return VecNormalize(VecMonitor(base), norm_obs=cfg.normalize.obs,
                        norm_reward=cfg.normalize.reward, clip_obs=cfg.normalize.clip_obs,
                        clip_reward=cfg.normalize.clip_reward, gamma=gamma)


def base_env(venv: Any) -> Any:
    """The maglaunch batch face under the SB3 wrappers."""
    while hasattr(venv, "venv"):
        venv = venv.venv
    return venv


def residual_env(venv: Any) -> Any:
    """The residual wrapper in the stack, or ``None``."""
    while venv is not None:
        if hasattr(venv, "base_action"):
            return venv
        venv = getattr(venv, "venv", None)
    return None


def _train_freq(algo_kwargs: dict[str, Any]) -> int | tuple[int, str] | None:
    """The config's ``train_freq`` as SB3 takes it (YAML gives a list for a tuple)."""
    tf = algo_kwargs.get("train_freq")
    return tuple(tf) if isinstance(tf, list) else tf


def build_model(cfg: TrainConfig, venv: Any, tb_dir: Path | None) -> Any:
    """A fresh PPO or SAC model for ``venv``."""
    import torch
    from stable_baselines3 import PPO

    from agents.sac import DelayedActorSAC

    act = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[cfg.policy.activation]
    policy_kwargs: dict[str, Any] = {"net_arch": list(cfg.policy.net_arch), "activation_fn": act}
    if cfg.policy.log_std_init is not None:
        policy_kwargs["log_std_init"] = cfg.policy.log_std_init
    algo = PPO if cfg.algo == "ppo" else DelayedActorSAC
    kwargs = dict(cfg.algo_kwargs)
    if "train_freq" in kwargs:
        kwargs["train_freq"] = _train_freq(kwargs)
    model = algo("MlpPolicy", venv, seed=cfg.seed, device="cpu", verbose=0,
                 tensorboard_log=None if tb_dir is None else str(tb_dir),
                 policy_kwargs=policy_kwargs, **kwargs)
    if tb_dir is None:  # SB3 would otherwise make an empty log folder in the system tmp
        from stable_baselines3.common.logger import Logger

        model.set_logger(Logger(folder=None, output_formats=[]))
    if cfg.residual.base is not None and cfg.residual.approach == "correction":
        # start exactly at the base: a zero correction
        head = model.policy.actor.mu if cfg.algo == "sac" else model.policy.action_net
        with torch.no_grad():
            head.weight.zero_()
            head.bias.zero_()
            if cfg.algo == "sac" and cfg.policy.log_std_init is not None and \
                    not kwargs.get("use_sde", False):  # small exploration around the base
                model.policy.actor.log_std.weight.zero_()
                model.policy.actor.log_std.bias.fill_(cfg.policy.log_std_init)
    return model


def pretrain(model: Any, venv: Any, cfg: TrainConfig) -> dict[str, float]:
    """Behaviour cloning: fit the policy's deterministic action to a baseline's.

    The baseline drives the training environments for ``pretrain.steps`` steps (the
    normaliser's statistics update as in training); the actor is then fitted by mean
    squared error on the normalised observations for ``epochs`` passes. RL starts from
    there. Deterministic given the seed.
    """
    import torch

    from agents.policies import make_policy

    p = cfg.pretrain
    base = base_env(venv)
    expert = make_policy(p.expert, base.task, cfg.env.id)
    if expert.needs:
        raise ConfigError(f"pretrain.expert = {p.expert!r} is not allowed: it needs privileged "
                          f"inputs {expert.needs}; use a deployable baseline")
    n = venv.num_envs
    obs_norm = venv.reset()
    raw = venv.get_original_obs()
    starts = np.ones(n, dtype=bool)
    xs, ys = [], []
    for _ in range(max(1, p.steps // n)):
        act, _ = expert.predict(raw, episode_start=starts)
        xs.append(np.array(obs_norm, dtype=np.float32))
        ys.append(np.array(act, dtype=np.float32))
        obs_norm, _, dones, _ = venv.step(act)
        raw = venv.get_original_obs()
        starts = dones
    model._last_obs = obs_norm
    model._last_episode_starts = starts
    x = torch.as_tensor(np.concatenate(xs))
    y = torch.as_tensor(np.concatenate(ys))
    policy = model.policy
    params = list(policy.actor.parameters()) if hasattr(policy, "actor") else [
        q for name, q in policy.named_parameters() if not name.startswith(("value_net",
                                                                             "mlp_extractor.value"))]
    opt = torch.optim.Adam(params, lr=p.learning_rate)
    gen = torch.Generator().manual_seed(cfg.seed)
    loss = torch.tensor(0.0)
    for _ in range(p.epochs):
        perm = torch.randperm(len(x), generator=gen)
        for i in range(0, len(x), p.batch_size):
            j = perm[i:i + p.batch_size]
            if hasattr(policy, "actor"):  # SAC: the squashed deterministic action
                pred = policy.actor(x[j], deterministic=True)
            else:  # PPO: the Gaussian's mean
                pred = policy.get_distribution(x[j]).distribution.mean
            loss = torch.mean((pred - y[j]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
    return {"pretrain/samples": float(len(x)), "pretrain/final_mse": float(loss.item())}


def save_policy(model: Any, venv: Any, cfg: TrainConfig, path: Path) -> None:
    """``path`` (.zip) with its ``.json`` metadata and ``.norm.npz`` statistics."""
    atomic_write(path, model.save, "wb")
    save_npz(path.with_suffix(".norm.npz"), normalizer_state(venv))
    meta = {"algo": cfg.algo, "env_id": cfg.env.id, "env_kwargs": cfg.env.kwargs,
            "num_timesteps": int(model.num_timesteps), "seed": cfg.seed,
            "observation_shape": list(venv.observation_space.shape),
            "action_shape": list(venv.action_space.shape)}
    if cfg.residual.base is not None:
        meta["residual"] = {"base": cfg.residual.base, "scale": cfg.residual.scale,
                            "envelope": cfg.residual.envelope}
        if cfg.residual.approach != "correction":
            meta["residual"]["approach"] = cfg.residual.approach
    _write_text(path.with_suffix(".json"), json.dumps(meta, indent=2) + "\n")


def _write_text(path: Path, text: str) -> None:
    atomic_write(path, lambda fh: fh.write(text))


def _task_settings(task: Any, run: Path, resume: bool) -> None:
    """Write every task setting, resolved, to ``run/task.yaml``; a resume must find them.

    ``config.yaml`` names the task config and its overrides; the task file it builds on may
    change later. A resumed run whose resolved settings differ from the ones it started
    with is refused (naming the first setting that changed) rather than silently following
    the edit.
    """
    path = run / "task.yaml"
    now = yaml.safe_load(yaml.safe_dump(task.resolved_config(), sort_keys=False))
    if resume and path.is_file():
        before = yaml.safe_load(path.read_text(encoding="utf-8"))
        if before != now:
            key = _first_difference(before, now)
            raise ConfigError(f"--resume {run}: the task setting {key} changed since the run "
                              f"started ({path.name}); resume with the settings it started "
                              "with, or start a new run")
        return
    _write_text(path, yaml.safe_dump(now, sort_keys=False))


def _first_difference(a: Any, b: Any, where: str = "") -> str:
    """The dotted key of the first value that differs between two nested mappings."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in list(a) + [k for k in b if k not in a]:
            if a.get(key) != b.get(key):
                return _first_difference(a.get(key), b.get(key), f"{where}.{key}".lstrip("."))
    return f"{where or '(all)'} = {b!r} (was {a!r})"


def evaluate_model(model: Any, venv: Any, cfg: TrainConfig) -> dict[str, float]:
    """Mean return and task metrics of the current model on the evaluation scenarios."""
    from agents.policies import Normalizer

    norm = Normalizer(venv.obs_rms.mean, venv.obs_rms.var, venv.clip_obs, venv.epsilon) \
        if cfg.normalize.obs else None

    class Current:
        needs: tuple[str, ...] = ()
        name = "current"

        def reset(self, idx: Any, info: Any = None) -> None:
            return None

        def predict(self, obs: np.ndarray, deterministic: bool = True, **_: Any) -> Any:
            o = norm(obs) if norm is not None else obs.astype(np.float32)
            return model.predict(o, deterministic=True)

    e = cfg.eval
    if cfg.env.id in LANDING_IDS:
        from agents.rollout import run_landing

        policy: Any = Current()
        if cfg.residual.base is not None:
            from agents.policies import make_base
            from agents.residual import ResidualPolicy

            learned = policy

            def policy(task: Any) -> Any:  # built on the evaluation's own task
                base = make_base(str(cfg.residual.base), task, cfg.env.id)
                return ResidualPolicy(base, learned, cfg.residual.scale, name="current",
                                      envelope=cfg.residual.envelope,
                                      approach=cfg.residual.approach)
        rows, _ = run_landing(policy, e.scenario, e.episodes_per_scenario, e.seed,
                              cfg.env.kwargs.get("config"), version=cfg.env.id[-2:])
        out = {"return": float(np.mean([r["return"] for r in rows])),
               "task_return": float(np.mean([r["task_return"] for r in rows])),
               "capture_rate": float(np.mean([bool(r["captured"]) for r in rows])),
               "success_rate": float(np.mean([bool(r["success"]) for r in rows]))}
        f = np.array([r["peak_reaction_force_N"] for r in rows if r["captured"]], dtype=float)
        out["peak_reaction_force_p95_N"] = float(np.percentile(f, 95)) if f.size else float("nan")
        return out
    from agents.rollout import run_takeoff

    rows = run_takeoff(Current(), e.scenario if e.scenario.startswith("random:") else
                       "random:123:64", 1, e.seed, cfg.env.kwargs.get("config"))
    return {"return": float(np.mean([r["return"] for r in rows])),
            "success_rate": float(np.mean([bool(r["success"]) for r in rows]))}


def make_callback(run: Path, cfg: TrainConfig, venv: Any, state: dict[str, Any],
                  on_eval: Any = None) -> Any:
    """Checkpoints, evaluation, and logging of the reward terms and task metrics.

    ``on_eval(step, score, results)`` is called after every evaluation (``training.sweep``
    reports the score to its pruner there; an exception it raises stops the run).
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class RunCallback(BaseCallback):
        def _on_training_start(self) -> None:
            self.terms: dict[str, float] = {}
            self.term_steps = 0
            self.metrics: dict[str, list[float]] = {}

        def _on_rollout_start(self) -> None:
            if self.model.num_timesteps >= state["next_eval"]:  # from step 0 on
                while state["next_eval"] <= self.model.num_timesteps:
                    state["next_eval"] += cfg.eval.every
                self.evaluate()
            if self.model.num_timesteps >= state["next_checkpoint"]:
                while state["next_checkpoint"] <= self.model.num_timesteps:
                    state["next_checkpoint"] += cfg.checkpoint_every
                save_checkpoint(run, self.model, venv, cfg, state)

        def _on_step(self) -> bool:
            terms = base_env(venv).last_reward_terms
            for k, v in terms.items():
                self.terms[k] = self.terms.get(k, 0.0) + float(np.mean(v))
            self.term_steps += 1
            for info in self.locals.get("infos", []):
                m = info.get("metrics")
                if not m:
                    continue
                for k, v in m.items():
                    if isinstance(v, bool | int | float) and not isinstance(v, str):
                        self.metrics.setdefault(k, []).append(float(v))
            return True

        def _on_rollout_end(self) -> None:
            for k, v in self.terms.items():
                self.logger.record(f"reward_terms/{k}", v / max(self.term_steps, 1))
            for k, v in self.metrics.items():
                vals = np.array(v, dtype=float)
                vals = vals[np.isfinite(vals)]
                if vals.size:
                    self.logger.record(f"task/{k}", float(vals.mean()))
            self.terms, self.term_steps, self.metrics = {}, 0, {}

        def evaluate(self) -> None:
            res = evaluate_model(self.model, venv, cfg)
            for k, v in res.items():
                self.logger.record(f"eval/{k}", v)
            self.logger.dump(self.model.num_timesteps)  # at the step the model had
            # landing: the return without the shaping terms (their undiscounted sum rewards
            # lingering misaligned, see docs/agents.md); take-off: the return
            score = res.get("task_return", res["return"])
            if score > state["best_return"]:
                state["best_return"] = score
                state["best_step"] = int(self.model.num_timesteps)
                save_policy(self.model, venv, cfg, run / "best_model.zip")
                clean = {k: (None if v != v else v) for k, v in res.items()}
                _write_text(run / "best_model.eval.json",
                            json.dumps({"step": state["best_step"], **clean}, indent=2) + "\n")
            if on_eval is not None:
                on_eval(int(self.model.num_timesteps), float(score), res)


    return RunCallback()


def checkpoint_dir(run: Path, step: int) -> Path:
    """Where the checkpoint at ``step`` agent steps lives (zero-padded: sorts by step)."""
    return run / "checkpoints" / f"step_{step:012d}"


def save_checkpoint(run: Path, model: Any, venv: Any, cfg: TrainConfig,
                    state: dict[str, Any]) -> Path:
    """``checkpoints/step_<N>/``: model, normaliser and the exact training state."""
    step = int(model.num_timesteps)
    final = checkpoint_dir(run, step)
    tmp = Path(tempfile.mkdtemp(dir=run / "checkpoints", prefix=".tmp_"))
    save_policy(model, venv, cfg, tmp / "model.zip")
    arrays = {f"task.{k}": v for k, v in base_env(venv).task.state_dict().items()}
    arrays.update(rng_state())
    arrays.update(episode_log_state(model, venv))
    arrays.update({f"norm.{k}": v for k, v in normalizer_state(venv).items()})
    arrays["last_obs"] = np.asarray(model._last_obs)
    arrays["last_episode_starts"] = np.asarray(model._last_episode_starts)
    if getattr(model, "_last_original_obs", None) is not None:
        arrays["last_original_obs"] = np.asarray(model._last_original_obs)
    if getattr(model, "replay_buffer", None) is not None:
        arrays.update(replay_state(model.replay_buffer))
    if residual_env(venv) is not None:
        arrays.update(residual_env(venv).state_dict())
    save_npz(tmp / "state.npz", arrays)
    _write_text(tmp / "callback.json", json.dumps({**state, "step": step}) + "\n")
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)
    return final


def restore_state(model: Any, venv: Any, arrays: dict[str, np.ndarray]) -> None:
    """Put a checkpoint's ``state.npz`` back into the loaded model and its environments."""
    base_env(venv).task.load_state_dict(
        {k[5:]: v for k, v in arrays.items() if k.startswith("task.")})
    load_normalizer_state(venv, {k[5:]: v for k, v in arrays.items() if k.startswith("norm.")})
    model._last_obs = arrays["last_obs"]
    model._last_episode_starts = arrays["last_episode_starts"]
    if "last_original_obs" in arrays:
        model._last_original_obs = arrays["last_original_obs"]
    if getattr(model, "replay_buffer", None) is not None:
        load_replay_state(model.replay_buffer, arrays)
    if residual_env(venv) is not None:
        residual_env(venv).load_state_dict(arrays)
    if "log.ep_r" in arrays:  # checkpoints before 0.2 lack them: the statistics start afresh
        load_episode_log_state(model, venv, arrays)
    load_rng_state(arrays)


def last_checkpoint(run: Path) -> Path | None:
    """The newest complete checkpoint folder of a run."""
    ckpts = sorted(p for p in (run / "checkpoints").glob("step_*") if (p / "state.npz").is_file())
    return ckpts[-1] if ckpts else None


def train(cfg: TrainConfig, run: Path, resume: bool = False, progress: bool = True,
          command: str | None = None, on_eval: Any = None) -> Any:
    """Train (or resume) into ``run``; returns the model.

    ``on_eval``: called after every periodic evaluation (:func:`make_callback`).

    ``config.yaml`` (and ``command``, appended to ``command.txt``) are written once the run
    can go ahead: a refused resume leaves the run folder as it was.
    """
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import set_random_seed

    from agents.sac import DelayedActorSAC

    torch.set_num_threads(cfg.torch_threads)
    (run / "checkpoints").mkdir(parents=True, exist_ok=True)
    venv = build_env(cfg)
    _task_settings(base_env(venv).task, run, resume)
    state = {"next_checkpoint": cfg.checkpoint_every, "next_eval": 0,
             "best_return": -float("inf"), "best_step": -1}
    ckpt = last_checkpoint(run) if resume else None
    if ckpt is not None:
        algo = PPO if cfg.algo == "ppo" else DelayedActorSAC
        model = load_model(ckpt / "model.zip", algo, venv.observation_space,
                           venv.action_space, env=venv, tensorboard_log=str(run / "tb"),
                           train_freq=_train_freq(cfg.algo_kwargs))
        arrays = read_npz(ckpt / "state.npz", "checkpoint state")
        try:
            restore_state(model, venv, arrays)
        except (KeyError, ValueError) as e:
            raise ModelFileError(f"checkpoint state {str(ckpt / 'state.npz')!r} does not fit "
                                 f"this run: {e}") from e
        saved = read_json(ckpt / "callback.json", "checkpoint counters")
        if not isinstance(saved, dict) or not set(state) <= set(saved):
            raise ModelFileError(f"checkpoint counters {str(ckpt / 'callback.json')!r} must "
                                 f"be an object with {sorted(state)}")
        state.update({k: saved[k] for k in state})
        reset = False
    else:
        if resume:
            raise FileNotFoundError(f"--resume {run}: no checkpoint to resume from")
        set_random_seed(cfg.seed)
        model = build_model(cfg, venv, run / "tb")
        reset = True
        if cfg.pretrain.expert is not None:
            info = pretrain(model, venv, cfg)
            _write_text(run / "pretrain.json", json.dumps(info, indent=2) + "\n")
            reset = False  # keep the environments where the expert left them
    _write_text(run / "config.yaml", yaml.safe_dump(to_dict(cfg), sort_keys=False))
    if command is not None:
        with open(run / "command.txt", "a", encoding="utf-8") as fh:
            fh.write(command + "\n")
    remaining = cfg.total_timesteps - int(model.num_timesteps)
    if remaining > 0:
        callback = make_callback(run, cfg, venv, state, on_eval)
        model.learn(remaining, callback=callback, reset_num_timesteps=reset,
                    progress_bar=progress, tb_log_name="run")
        if state["next_eval"] - cfg.eval.every < model.num_timesteps:
            state["next_eval"] = model.num_timesteps + cfg.eval.every
            callback.evaluate()  # the final model competes for best_model too
        save_checkpoint(run, model, venv, cfg, state)  # the end is a checkpoint too
    save_policy(model, venv, cfg, run / "final_model.zip")
    if not (run / "best_model.zip").exists():
        save_policy(model, venv, cfg, run / "best_model.zip")
    return model


def seed_runs(argv: list[str], seeds: list[int], jobs: int, config: Path,
              run_dir: Path | None) -> int:
    """Train one run folder per seed, ``jobs`` processes at a time; 0 when all succeeded.

    Each seed is the single-seed command (``--seed S --run-dir DIR``) in its own process,
    its output in ``DIR/train.log``; a seed whose folder holds ``final_model.zip`` is done
    and skipped, one with checkpoints but no final model resumes (``--resume DIR``), so
    the same command run again after an interruption finishes what is missing. The physics
    kernel's threads are shared out (``NUMBA_NUM_THREADS``: the cores over ``jobs``); the
    learner keeps the config's ``torch_threads``. A run's results do not depend on either.
    """
    import subprocess

    rest = _without(argv, ("--seeds", "--jobs", "--run-dir", "--config", "--seed"))
    plan = []
    for seed in seeds:
        run = (run_dir / f"seed{seed}") if run_dir is not None else \
            Path("runs") / f"{config.stem}_seed{seed}"
        if (run / "final_model.zip").is_file():
            print(f"seed {seed}: {run} is done (final_model.zip), skipped")
            continue
        if last_checkpoint(run) is not None:
            cmd = ["--resume", str(run), "--no-progress"]
        else:
            cmd = ["--config", str(config), "--seed", str(seed), "--run-dir", str(run),
                   "--no-progress", *rest]
        plan.append((seed, run, [sys.executable, "-m", "training.train", *cmd]))
    env = {**os.environ, "NUMBA_NUM_THREADS": str(max(1, (os.cpu_count() or 1) // jobs))}
    running: list[tuple[int, Path, Any, float, Any]] = []
    failed = []
    while plan or running:
        while plan and len(running) < jobs:
            seed, run, cmd = plan.pop(0)
            run.mkdir(parents=True, exist_ok=True)
            log = open(run / "train.log", "a", encoding="utf-8")  # noqa: SIM115 - closed below
            print(f"seed {seed}: {' '.join(shlex.quote(c) for c in cmd[1:])}", flush=True)
            running.append((seed, run, subprocess.Popen(cmd, stdout=log, stderr=log, env=env),
                            time.perf_counter(), log))
        time.sleep(0.2)
        for item in list(running):
            seed, run, proc, t0, log = item
            if proc.poll() is None:
                continue
            running.remove(item)
            log.close()
            took = time.perf_counter() - t0
            if proc.returncode == 0:
                print(f"seed {seed}: done in {took:.0f} s: {run}", flush=True)
            else:
                failed.append(seed)
                print(f"seed {seed}: failed (exit {proc.returncode}) after {took:.0f} s; its "
                      f"output: {run / 'train.log'}", file=sys.stderr, flush=True)
    return 1 if failed else 0


def _without(argv: list[str], flags: tuple[str, ...]) -> list[str]:
    """``argv`` less ``flags`` and their values (``--flag V`` or ``--flag=V``)."""
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
            continue
        name = a.split("=", 1)[0]
        if name in flags:
            skip = "=" not in a
            continue
        out.append(a)
    return [a for a in out if a != "--no-progress"]


def _seed_list(text: str) -> list[int]:
    try:
        seeds = [int(x) for x in text.split(",")]
    except ValueError:
        seeds = []
    if not seeds or any(x < 0 for x in seeds) or len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds {text!r} is not allowed: distinct integers >= 0, "
                         "comma-separated, e.g. 0,1,2,3,4")
    return seeds


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(prog="python -m training.train",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, help="training config (YAML)")
    ap.add_argument("--total-timesteps", type=int)
    ap.add_argument("--seed", type=int)
    ap.add_argument("--seeds", help="train one run folder per seed (comma-separated, e.g. "
                    "0,1,2,3,4): runs/CONFIG_seedS, or DIR/seedS under --run-dir DIR; run "
                    "again, it skips finished seeds and resumes interrupted ones")
    ap.add_argument("--jobs", type=int, help="with --seeds: processes at once (default: the "
                    "number of cores, at most the number of seeds)")
    ap.add_argument("--run-dir", type=Path)
    ap.add_argument("--resume", type=Path, help="continue the run in this folder")
    ap.add_argument("--num-envs", type=int)
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config key (dotted, e.g. eval.scenario=nominal; the "
                    "value is read as YAML); repeatable")
    args = ap.parse_args(argv)
    try:
        overrides = parse_sets(args.set)
    except ConfigError as e:
        ap.error(str(e))
    if args.total_timesteps is not None:
        overrides["total_timesteps"] = args.total_timesteps
    if args.seed is not None:
        overrides["seed"] = args.seed
    if args.num_envs is not None:
        overrides["env.num_envs"] = args.num_envs
    if args.jobs is not None and args.seeds is None:
        ap.error("--jobs goes with --seeds")
    if args.seeds is not None:
        try:
            seeds = _seed_list(args.seeds)
        except ValueError as e:
            ap.error(str(e))
        if args.seed is not None or args.resume is not None:
            ap.error("--seeds trains (or resumes) each seed's folder itself: drop --seed and "
                     "--resume")
        if args.config is None:
            ap.error("--config is required with --seeds")
        if args.jobs is not None and args.jobs < 1:
            ap.error(f"--jobs = {args.jobs} is not allowed: at least 1")
        jobs = args.jobs or min(len(seeds), os.cpu_count() or 1)
        try:
            load_train_config(args.config, overrides)  # a bad config fails here, once
        except (ConfigError, FileNotFoundError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        return seed_runs(list(argv if argv is not None else sys.argv[1:]), seeds, jobs,
                         args.config, args.run_dir)
    try:
        if args.resume is not None:
            run = args.resume
            if not (run / "config.yaml").is_file():
                ap.error(f"--resume {run}: no config.yaml there (not a run folder)")
            if args.config is not None or args.run_dir is not None:
                ap.error("--resume takes the run's own config; drop --config and --run-dir")
            cfg = load_train_config(run / "config.yaml", overrides)
        else:
            if args.config is None:
                ap.error("--config is required (or --resume DIR)")
            cfg = load_train_config(args.config, overrides)
            run = args.run_dir or Path("runs") / f"{args.config.stem}_seed{cfg.seed}"
            if last_checkpoint(run) is not None:
                ap.error(f"--run-dir {run} already holds checkpoints: use --resume {run} or "
                         "another --run-dir")
        run.mkdir(parents=True, exist_ok=True)
        cmd = " ".join(shlex.quote(a) for a in [sys.executable, "-m", "training.train",
                                                  *(argv if argv is not None else sys.argv[1:])])
        t0 = time.perf_counter()
        model = train(cfg, run, resume=args.resume is not None, progress=not args.no_progress,
                      command=cmd)
    except (ConfigError, PolicyError, ModelFileError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"trained {model.num_timesteps} steps in {time.perf_counter() - t0:.0f} s: "
          f"{run}/final_model.zip")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
