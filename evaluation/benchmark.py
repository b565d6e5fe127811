"""Throughput of the physics core and of the environments.

``python -m evaluation.benchmark [--num-envs 1,64,1024,4096] [--json FILE]``
(``--env-num-envs``, ``--no-envs``, ``--ppo`` for the environment part;
``--soak SUBSTEPS [--soak-num-envs N]`` runs the soak check of ``evaluation.soak`` instead)

Physics: N copies of a landing approach (random per copy, seeded: UAV at 18-27 m/s on a
-0.03 to -0.08 rad glide that meets the resting cart 0.1-1.0 s after the start), stepped
for 1 s simulated with fixed-step RK4 at the default 2 ms, so the timed window mixes free
flight, first contacts (events) and captured copies as a landing episode does. Reported
per N: physics substeps per second summed over copies (env.substeps/s) and simulated
copy-seconds per wall-clock second.

Reference: one copy of the same scenario integrated with ``scipy.integrate.solve_ivp``
(RK45, rtol 1e-6, atol 1e-9, the papers' ode45 way, on the same right-hand side and with
the same events), measured in the same run; the ratio is batch sim-s/s over reference
sim-s/s.

Environments: agent steps per second (summed over copies) of Landing-v0 and Landing-v1
(training distributions, random actions, 10 physics steps per action; v1's UAV flies its
autopilot at every physics step and reports through the telemetry link, and the ratio of
the two is printed, measured in the same run) and Takeoff-v0 (one take-off per step) at
N = 1, 64, 256, 1024, 4096, with finished copies reset as SB3 does.
``--ppo``: a PPO run of the shipped ``configs/landing_ppo.yaml`` (1024 copies, its
minibatch and epochs, the residual base, one torch thread) for 131,072 steps, and the share
of its wall-clock time spent inside the environment's ``step`` (base controller included).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import sys
import time
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from envs.physics import LauncherSim, Phase, kernel, load_params, rest_state, uav_flight_state
from envs.physics.prediction import predict_touchdown
from envs.physics.reference import simulate_reference
from envs.physics.state import CART_Z, UAV
from envs.registry import LANDING_V1
from evaluation.io import write_json

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_N = (1, 64, 1024, 4096)
DEFAULT_ENV_N = (1, 64, 256, 1024, 4096)


def landing_batch(n: int, seed: int = 0) -> tuple[LauncherSim, np.ndarray]:
    """N seeded landing approaches, each touching down on the cart 0.1-1.0 s from the start."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        params = load_params("gabriel", {"uav.thrust_N": 1.5})
    rng = np.random.default_rng(seed)
    sim = LauncherSim(params, n)
    y = rest_state(sim.model, 0.0, loaded=False)
    speed = rng.uniform(18.0, 27.0, n)
    gamma = rng.uniform(-0.08, -0.03, n)
    tau = rng.uniform(0.1, 1.0, n)  # time to touchdown (straight-line estimate)
    plane = float(-sim.model.platform_z - y[CART_Z, 0]) + 0.04
    alt = plane + speed * np.sin(-gamma) * tau
    x0 = -speed * np.cos(gamma) * tau
    uav = uav_flight_state(alt, speed, gamma, gamma + rng.uniform(0.0, 0.03, n), x0,
                           rng.uniform(-0.03, 0.03, n))
    pred = predict_touchdown(sim.model.params, uav, t_max_s=1.5)
    uav[0] -= np.where(pred.reached, pred.x_m, 0.0)  # touch down on the cart centre
    y[UAV] = uav
    sim.set_state(y, Phase.FREE)
    return sim, y


@contextlib.contextmanager
def backend(name: str | None) -> Iterator[None]:
    """Simulators built inside use the physics backend ``name`` (``None``: the default)."""
    old = os.environ.get("MAGLAUNCH_BACKEND")
    if name is not None:
        os.environ["MAGLAUNCH_BACKEND"] = name
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MAGLAUNCH_BACKEND", None)
        else:
            os.environ["MAGLAUNCH_BACKEND"] = old


def backends() -> tuple[str, ...]:
    """The physics backends of this installation, NumPy first."""
    return ("numpy", "compiled") if kernel.AVAILABLE else ("numpy",)


def bench_physics(n: int, substeps: int | None = None, repeats: int = 3,
                  backend_name: str | None = None) -> dict[str, Any]:
    """Time ``substeps`` physics steps of N copies (best of ``repeats``)."""
    substeps = substeps or 500  # 1 s simulated: copies are free, then captured
    best = np.inf
    for r in range(repeats):
        with backend(backend_name):
            sim, y = landing_batch(n, seed=r)
        sim.step(0.0, substeps=10)  # warm-up: first allocations
        t0 = time.perf_counter()
        sim.step(0.0, substeps=substeps)
        best = min(best, time.perf_counter() - t0)
    captured = float(np.mean(~np.isnan(sim.events.touchdown_time_s)))
    rate = n * substeps / best
    return {"num_envs": n, "backend": sim.backend, "substeps_per_s": rate,
            "sim_s_per_s": rate * sim.dt, "wall_s": best, "substeps": substeps,
            "captured_fraction": captured}


def bench_reference(t_end: float = 1.0, rtol: float = 1e-6, atol: float = 1e-9
                    ) -> dict[str, Any]:
    """One copy of the same scenario with ``solve_ivp`` (RK45)."""
    sim, y = landing_batch(1, seed=0)
    t0 = time.perf_counter()
    res = simulate_reference(sim.params, y[:, 0], Phase.FREE, t_end, 0.0, rtol=rtol, atol=atol,
                             method="RK45")
    wall = time.perf_counter() - t0
    return {"sim_s_per_s": t_end / wall, "wall_s": wall, "method": "RK45", "rtol": rtol,
            "atol": atol, "nfev": res.nfev, "sim_s": t_end,
            "touchdown_time_s": res.events.get("touchdown_time_s")}


def bench_env(task_name: str, n: int, seconds: float = 3.0,
              backend_name: str | None = None) -> dict[str, Any]:
    """Agent steps per second of a task's batch (random actions, autoreset as SB3 does)."""
    from envs.landing import LandingTask
    from envs.takeoff import TakeoffTask

    with backend(backend_name):
        task = LandingTask(n) if task_name == "landing" else LandingTask(n, version="v1") \
            if task_name == "landing-v1" else TakeoffTask(n)
    rng = np.random.default_rng(0)
    obs = task.reset(np.arange(n), list(range(n)), None)

    def one() -> None:
        a = rng.uniform(-1.0, 1.0, (n, *task.single_action_space.shape))
        _, _, term, trunc, _ = task.step(a)
        done = term | trunc
        if done.any():
            idx = np.flatnonzero(done)
            task.episode_metrics(idx)
            obs[idx] = task.reset(idx, None, None)

    one()  # warm-up
    steps, t0 = 0, time.perf_counter()
    while True:
        one()
        steps += 1
        wall = time.perf_counter() - t0
        if wall >= seconds or (task_name == "takeoff" and steps >= 1):
            break
    return {"num_envs": n, "backend": task.sim.backend, "steps_per_s": n * steps / wall,
            "wall_s": wall, "steps": steps}


def bench_gym(env_id: str = LANDING_V1, seconds: float = 3.0,
              backend_name: str | None = None) -> dict[str, Any]:
    """Steps per second of one ``gymnasium.make`` environment (all its wrappers)."""
    import gymnasium as gym

    import envs  # noqa: F401  (registers the ids)

    with backend(backend_name):
        env = gym.make(env_id)
    space = env.action_space
    space.seed(0)
    env.reset(seed=0)
    steps, episodes, t0 = 0, 0, time.perf_counter()
    while True:
        _, _, term, trunc, _ = env.step(space.sample())
        steps += 1
        if term or trunc:
            episodes += 1
            env.reset()
        wall = time.perf_counter() - t0
        if wall >= seconds:
            break
    used = env.unwrapped.task.sim.backend
    env.close()
    return {"env_id": env_id, "backend": used, "steps_per_s": steps / wall, "wall_s": wall,
            "steps": steps, "episodes": episodes}


def bench_ppo(config: str | Path = ROOT / "configs" / "landing_ppo.yaml",
              timesteps: int = 131_072, backend_name: str | None = None) -> dict[str, Any]:
    """Fraction of a PPO run's wall-clock time spent inside the landing environment.

    The run is the shipped config's (copies, rollout length, minibatch, epochs, residual
    base, normalisation, one torch thread); the environment's time is the batch face's
    ``step_wait`` together with the residual base controller, everything under SB3's
    ``VecMonitor``/``VecNormalize`` wrappers counts as the learner's.
    """
    import torch

    from training.config import load_train_config
    from training.train import base_env, build_env, build_model, residual_env

    cfg = load_train_config(config)
    torch.set_num_threads(cfg.torch_threads)
    with backend(backend_name):
        venv = build_env(cfg)
    spent = _time_step_wait(residual_env(venv) or base_env(venv))
    model = build_model(cfg, venv, None)
    t0 = time.perf_counter()
    model.learn(timesteps)
    wall = time.perf_counter() - t0
    kw = cfg.algo_kwargs
    return {"config": str(config), "num_envs": cfg.env.num_envs,
            "timesteps": model.num_timesteps, "wall_s": wall, "env_s": spent[0],
            "env_fraction": spent[0] / wall, "steps_per_s": model.num_timesteps / wall,
            "n_steps": kw.get("n_steps"), "batch_size": kw.get("batch_size"),
            "n_epochs": kw.get("n_epochs"), "residual": cfg.residual.base,
            "backend": base_env(venv).task.sim.backend}


def _time_step_wait(venv: Any) -> list[float]:
    """Add the wall time of every ``venv.step_wait`` into the returned one-element list."""
    spent = [0.0]
    inner = venv.step_wait

    def timed() -> Any:
        t = time.perf_counter()
        out = inner()
        spent[0] += time.perf_counter() - t
        return out

    venv.step_wait = timed
    return spent


def bench_ppo_single(timesteps: int = 4096, backend_name: str | None = None,
                     env_id: str = LANDING_V1) -> dict[str, Any]:
    """SB3's ``PPO("MlpPolicy", env)`` on one ``gymnasium.make`` environment (DummyVecEnv).

    SB3's default hyperparameters (2048 steps per rollout, minibatch 64, 10 epochs), one
    torch thread; the environment's share is the time inside ``DummyVecEnv.step_wait``
    (the environment's steps and resets) over the whole ``learn`` call.
    """
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    import envs  # noqa: F401  (registers the ids)

    torch.set_num_threads(1)
    with backend(backend_name):
        venv = DummyVecEnv([lambda: gym.make(env_id)])
    used = venv.envs[0].unwrapped.task.sim.backend
    spent = _time_step_wait(venv)
    model = PPO("MlpPolicy", venv, seed=0, device="cpu")
    t0 = time.perf_counter()
    model.learn(timesteps)
    wall = time.perf_counter() - t0
    venv.close()
    return {"env_id": env_id, "backend": used, "num_envs": 1, "timesteps": model.num_timesteps,
            "wall_s": wall, "env_s": spent[0], "env_fraction": spent[0] / wall,
            "steps_per_s": model.num_timesteps / wall, "n_steps": model.n_steps,
            "batch_size": model.batch_size, "n_epochs": model.n_epochs}


def bench_decision(model: str = "pretrained:landing-ppo", calls: int = 2000
                   ) -> dict[str, Any]:
    """One decision of a saved policy at batch 1 on one thread, medians.

    SB3's predict against the exported ONNX graph (``agents.export``), with the 20 ms
    control period beside them.
    """
    import tempfile

    import torch

    from agents.export import CONTROL_PERIOD_S, export, latency, load_saved, median_time
    from agents.policies import read_metadata, resolve_model_path

    torch.set_num_threads(1)
    path = resolve_model_path(model)
    policy = load_saved(path, read_metadata(path), model)
    obs = np.zeros((1, policy.model.observation_space.shape[0]))
    sb3_s = median_time(lambda: policy.predict(obs), calls)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "policy.onnx"
        export(model, out, check=1000)
        onnx_s = latency(out, calls)
    return {"model": model, "sb3_predict_us": sb3_s * 1e6,
            "onnx_us": onnx_s * 1e6, "control_period_ms": CONTROL_PERIOD_S * 1e3}


def machine() -> dict[str, Any]:
    """What the numbers were measured on."""
    return {"python": sys.version.split()[0], "numpy": np.__version__,
            "platform": platform.platform(), "cpu_count": os.cpu_count()}


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(prog="python -m evaluation.benchmark",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--num-envs", default=",".join(map(str, DEFAULT_N)),
                    help="comma-separated batch sizes (default %(default)s)")
    ap.add_argument("--env-num-envs", default=",".join(map(str, DEFAULT_ENV_N)),
                    help="batch sizes for the environments (default %(default)s)")
    ap.add_argument("--no-envs", action="store_true", help="skip the environment part")
    ap.add_argument("--ppo", action="store_true",
                    help="also measure the share of PPO runs spent in Landing-v1 (one "
                    "gymnasium.make environment with SB3's defaults, and the shipped config)")
    ap.add_argument("--decision", metavar="MODELS",
                    help="also time one decision of these saved models (comma-separated, "
                    "e.g. pretrained:landing-ppo) at batch 1 on one thread: SB3's predict "
                    "and the exported ONNX graph")
    ap.add_argument("--json", type=Path, help="also write the results to this JSON file")
    ap.add_argument("--soak", type=float, metavar="SUBSTEPS",
                    help="instead: the soak check (evaluation.soak) for this many copy-"
                    "substeps, e.g. 1e8")
    ap.add_argument("--soak-num-envs", type=int, default=1024,
                    help="copies per soak family (default %(default)s)")
    args = ap.parse_args(argv)
    if args.soak is not None:
        return _soak(ap, args)
    sizes = _sizes(ap, "--num-envs", args.num_envs)
    env_sizes = _sizes(ap, "--env-num-envs", args.env_num_envs)

    kinds = backends()
    physics = []
    print("physics, copy-substeps/s (" + " | ".join(kinds) + ")")
    print(f"{'N':>6} " + " ".join(f"{k:>14}" for k in kinds) + f" {'ratio':>7} {'captured':>9}")
    for n in sizes:
        rows = [bench_physics(n, backend_name=k) for k in kinds]
        physics.extend(rows)
        print(f"{n:>6} " + " ".join(f"{r['substeps_per_s']:>14,.0f}" for r in rows)
              + f" {rows[-1]['substeps_per_s'] / rows[0]['substeps_per_s']:>7.1f}"
              f" {rows[-1]['captured_fraction']:>9.2f}")
    ref = bench_reference()
    print(f"reference solve_ivp (RK45, rtol {ref['rtol']:g}), one copy: "
          f"{ref['sim_s_per_s']:.3f} sim s/s ({ref['nfev']} evaluations for {ref['sim_s']} s)")
    for r in physics:
        r["ratio_to_reference"] = r["sim_s_per_s"] / ref["sim_s_per_s"]
    print("  " + ", ".join(f"N = {r['num_envs']} {r['backend']}: "
                           f"{r['ratio_to_reference']:,.0f} x" for r in physics)
          + " the reference")
    out: dict[str, Any] = {"physics": physics, "reference": ref, "machine": machine()}
    if not args.no_envs:
        out["envs"] = {}
        print("environments, agent steps/s (" + " | ".join(kinds) + ")")
        for task_name in ("landing", "landing-v1", "takeoff"):
            rows = []
            for n in env_sizes:
                pair = [bench_env(task_name, n, backend_name=k) for k in kinds]
                rows.extend(pair)
                print(f"{task_name:>10} N = {n:>5}: " + " ".join(
                    f"{_rate(r['steps_per_s']):>10}" for r in pair)
                    + f" {pair[-1]['steps_per_s'] / pair[0]['steps_per_s']:>7.1f}")
            out["envs"][task_name] = rows
        gym_rows = [bench_gym(backend_name=k) for k in kinds]
        out["envs"]["gymnasium.make"] = gym_rows
        print(f"gymnasium.make({LANDING_V1!r}), one env: " + " ".join(
            f"{_rate(r['steps_per_s']):>10}" for r in gym_rows)
            + f" {gym_rows[-1]['steps_per_s'] / gym_rows[0]['steps_per_s']:>7.1f}")
    if args.ppo:
        single = [bench_ppo_single(backend_name=k) for k in kinds]
        shipped = [bench_ppo(backend_name=k) for k in kinds]
        out["ppo"] = {"single": single, "shipped": shipped}
        for r in single:
            print(f"PPO('MlpPolicy', one gymnasium.make({r['env_id']!r})), SB3 defaults, "
                  f"{r['backend']}: {r['steps_per_s']:,.0f} steps/s, "
                  f"{100 * r['env_fraction']:.1f} % of the wall-clock time in the environment")
        for r in shipped:
            print(f"PPO, shipped {Path(r['config']).name} ({r['num_envs']} copies, n_steps "
                  f"{r['n_steps']}, batch {r['batch_size']}, {r['n_epochs']} epochs), "
                  f"{r['backend']}: {r['steps_per_s']:,.0f} steps/s, "
                  f"{100 * r['env_fraction']:.1f} % of the wall-clock time in the environment")
    if args.decision:
        out["decision"] = [bench_decision(m) for m in args.decision.split(",")]
        for r in out["decision"]:
            print(f"one decision of {r['model']}, batch 1, one thread: SB3 predict "
                  f"{r['sb3_predict_us']:.0f} us, ONNX (onnxruntime) {r['onnx_us']:.1f} us; "
                  f"control period {r['control_period_ms']:.0f} ms")
    if args.json:
        write_json(args.json, out)
        print(f"wrote {args.json}")
    return 0


def _rate(rate: float) -> str:
    return f"{rate:,.0f}" if rate >= 100 else f"{rate:.2f}"


def _soak(ap: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    from evaluation.soak import SoakFailure, soak

    if not args.soak >= 1 or args.soak_num_envs < 1:
        ap.error(f"--soak = {args.soak:g} and --soak-num-envs = {args.soak_num_envs} are not "
                 "allowed: both >= 1")
    try:
        r = soak(args.soak, args.soak_num_envs)
    except SoakFailure as e:
        print(f"soak failed: {e}", file=sys.stderr)
        return 1
    r["machine"] = machine()
    print(f"soak passed: {r['substeps']:,} copy-substeps, {r['episodes']:,} episodes ended, "
          f"{len(r['families'])} scenario families, {r['wall_s']:.0f} s")
    if args.json:
        write_json(args.json, r)
        print(f"wrote {args.json}")
    return 0


def _sizes(ap: argparse.ArgumentParser, flag: str, text: str) -> list[int]:
    try:
        sizes = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        ap.error(f"{flag} = {text!r} is not allowed: comma-separated integers")
    if not sizes or min(sizes) < 1:
        ap.error(f"{flag} = {text!r} is not allowed: batch sizes must be >= 1")
    return sizes


if __name__ == "__main__":
    raise SystemExit(main())
