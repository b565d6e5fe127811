"""training.train: run folders, kill and resume, seeds, bad input."""

from __future__ import annotations

import io
import json
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from training.train import checkpoint_dir

ROOT = Path(__file__).resolve().parents[2]
SMALL_PPO = {
    "algo": "ppo",
    "env": {"id": "MagLaunch/Landing-v0", "num_envs": 32,
            "kwargs": {"scenario": "default", "config": {"scenario_pool": {"size": 48}}}},
    "seed": 3, "total_timesteps": 4096, "checkpoint_every": 2048,
    "policy": {"net_arch": [16, 16]},
    "algo_kwargs": {"n_steps": 32, "batch_size": 256, "n_epochs": 2},
    "eval": {"every": 2048, "scenario": "random:123:4"},
}
SMALL_PPO["env"]["kwargs"]["config"]["time_limit_s"] = 2.0  # short episodes: quick evaluations
SMALL_PPO["eval"]["scenario"] = "random:123:2"
QUICK_EVAL = ["--set", "eval.scenario=random:123:4"]
SHORT = ["--set", "env.kwargs.config.time_limit_s=3.0",  # landing only; a small pool of
         "--set", "env.kwargs.config.scenario_pool.size=48"]  # screened draws


def train(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "training.train", "--no-progress", *args],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def torch_state(path):
    """Every torch file SB3 saved in a model: parameters, optimisers, entropy coefficient."""
    with zipfile.ZipFile(path) as z:
        return {n: torch.load(io.BytesIO(z.read(n)), map_location="cpu")
                for n in z.namelist() if n.endswith(".pth")}


def same_tree(a, b):
    if isinstance(a, torch.Tensor) or isinstance(b, torch.Tensor):
        return isinstance(a, torch.Tensor) and isinstance(b, torch.Tensor) and torch.equal(a, b)
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(
            same_tree(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(map(same_tree, a, b))
    return a == b


def same_params(a, b):
    return same_tree(torch_state(a)["policy.pth"], torch_state(b)["policy.pth"])


def write(tmp_path, name, data):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def check_run_folder(run: Path):
    assert (run / "config.yaml").is_file() and (run / "command.txt").is_file()
    task = yaml.safe_load((run / "task.yaml").read_text())  # every task setting, resolved
    assert {"physics_dt_s", "control_period_s", "physics"} <= set(task)
    assert any((run / "tb").rglob("events.out.tfevents.*"))
    ckpts = sorted((run / "checkpoints").glob("step_*"))
    assert ckpts and all((c / f).is_file() for c in ckpts for f in (
        "model.zip", "model.json", "model.norm.npz", "state.npz", "callback.json"))
    for name in ("best_model", "final_model"):
        assert (run / f"{name}.zip").is_file()
        meta = json.loads((run / f"{name}.json").read_text())
        assert meta["env_id"].startswith("MagLaunch/")
        with np.load(run / f"{name}.norm.npz", allow_pickle=False) as z:
            assert {"mean", "var", "clip_obs", "epsilon"} <= set(z.files)


@pytest.mark.parametrize("config, extra", [
    ("landing_ppo.yaml", [*QUICK_EVAL, *SHORT, "--num-envs", "64", "--total-timesteps", "4096"]),
    pytest.param("landing_sac.yaml",
                 [*QUICK_EVAL, *SHORT, "--num-envs", "16", "--total-timesteps", "320"],
                 marks=pytest.mark.slow),
    pytest.param("takeoff_sac.yaml", [*QUICK_EVAL, "--set", "algo_kwargs.learning_starts=8",
                                      "--set", "algo_kwargs.gradient_steps=8",
                                      "--num-envs", "8", "--total-timesteps", "32"],
                 marks=pytest.mark.slow),
])
def test_smoke_run_of_each_shipped_config_writes_the_run_folder(tmp_path, config, extra):
    run = tmp_path / "run"
    r = train("--config", str(ROOT / "configs" / config), "--run-dir", str(run), *extra)
    assert r.returncode == 0, r.stderr[-3000:]
    check_run_folder(run)
    resolved = yaml.safe_load((run / "config.yaml").read_text())
    assert resolved["total_timesteps"] == int(extra[-1])
    assert resolved["eval"]["scenario"] == "random:123:4"  # --set reached the config
    assert "training.train" in (run / "command.txt").read_text()
    png = tmp_path / "curves.png"
    r = subprocess.run([sys.executable, "-m", "evaluation.plots", "learning-curves",
                        f"smoke={run}", "--reference", "base=-1.0", "--out", str(png)],
                       capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert png.read_bytes()[:4] == b"\x89PNG"


# residual SAC as landing_sac.yaml has it (envelope, critic warm-up that ends after the first
# checkpoint, slower actor), with a learned entropy coefficient: the replay buffer, both
# optimisers' and the entropy coefficient's state must come back from a checkpoint
SMALL_SAC = {
    "algo": "sac",
    "env": SMALL_PPO["env"],
    "seed": 3, "total_timesteps": 1024, "checkpoint_every": 512,
    "policy": {"net_arch": [16, 16], "log_std_init": -1.0},
    "residual": {"base": "intercept", "scale": 0.02, "envelope": True},
    "algo_kwargs": {"buffer_size": 2048, "learning_starts": 128, "batch_size": 64,
                    "gradient_steps": 2, "ent_coef": "auto", "actor_warmup_steps": 640,
                    "actor_lr_factor": 0.1},
    "eval": {"every": 512, "scenario": "random:123:2"},
}


@pytest.mark.parametrize("data", [  # PPO on Landing-v1: its telemetry link and autopilot too
    pytest.param({**SMALL_PPO, "env": {**SMALL_PPO["env"], "id": "MagLaunch/Landing-v1"}},
                 marks=pytest.mark.slow),
    pytest.param({**SMALL_PPO, "residual": {"base": "intercept", "scale": 0.2}},
                 marks=pytest.mark.slow),
    SMALL_SAC,
], ids=["ppo-v1", "residual-ppo", "residual-sac"])
def test_kill_and_resume_loses_nothing_and_same_seed_same_checkpoint(tmp_path, data):
    cfg = write(tmp_path, "small.yaml", data)
    step, total = data["checkpoint_every"], data["total_timesteps"]
    a = tmp_path / "a"
    r = train("--config", str(cfg), "--run-dir", str(a))
    assert r.returncode == 0, r.stderr[-3000:]
    # run b: killed hard right after its first checkpoint, then resumed
    b = tmp_path / "b"
    proc = subprocess.Popen([sys.executable, "-m", "training.train", "--no-progress",
                             "--config", str(cfg), "--run-dir", str(b)], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    first = checkpoint_dir(b, step)
    deadline = time.time() + 300
    while not (first / "state.npz").exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert (first / "state.npz").exists() and not (b / "final_model.zip").exists()
    r = train("--resume", str(b))
    assert r.returncode == 0, r.stderr[-3000:]
    # same seed, same checkpoint; resumed = uninterrupted, bit for bit
    for n in (step, total):
        ca, cb = checkpoint_dir(a, n), checkpoint_dir(b, n)
        sa, sb = torch_state(ca / "model.zip"), torch_state(cb / "model.zip")
        assert "policy.pth" in sa and sa.keys() == sb.keys()
        assert [n for n in sa if not same_tree(sa[n], sb[n])] == []
        with np.load(ca / "state.npz") as za, np.load(cb / "state.npz") as zb:
            assert za.files == zb.files
            bad = [k for k in za.files if not np.array_equal(
                za[k], zb[k], equal_nan=za[k].dtype.kind in "fc")]
            assert not bad
    assert same_params(a / "final_model.zip", b / "final_model.zip")
    assert json.loads((b / "final_model.json").read_text())["num_timesteps"] == total
    # and a different seed gives a different policy
    c = tmp_path / "c"
    r = train("--config", str(cfg), "--run-dir", str(c), "--seed", "4", "--total-timesteps",
              str(step))
    assert r.returncode == 0
    assert not same_params(checkpoint_dir(a, step) / "model.zip",
                           c / "final_model.zip")


@pytest.mark.slow
def test_seeds_train_one_folder_each_in_parallel_and_finish_what_is_missing(tmp_path):
    cfg = write(tmp_path, "small.yaml", {**SMALL_PPO, "total_timesteps": 2048,
                                         "checkpoint_every": 1024})
    runs = tmp_path / "runs"
    r = train("--config", str(cfg), "--seeds", "3,4", "--jobs", "2", "--run-dir", str(runs))
    assert r.returncode == 0, r.stderr[-3000:]
    for s in (3, 4):
        assert yaml.safe_load((runs / f"seed{s}" / "config.yaml").read_text())["seed"] == s
        assert (runs / f"seed{s}" / "train.log").is_file()
    assert not same_params(runs / "seed3" / "final_model.zip", runs / "seed4" / "final_model.zip")
    # a seed of the set is the single-seed run, bit for bit (its own process, shared threads)
    one = tmp_path / "one"
    assert train("--config", str(cfg), "--seed", "3", "--run-dir", str(one)).returncode == 0
    assert same_params(runs / "seed3" / "final_model.zip", one / "final_model.zip")
    # run again: a finished seed is skipped, an interrupted one resumes from its checkpoint
    (runs / "seed4" / "final_model.zip").unlink()
    r = train("--config", str(cfg), "--seeds", "3,4", "--run-dir", str(runs))
    assert r.returncode == 0, r.stderr[-3000:]
    assert "seed 3: " in r.stdout and "skipped" in r.stdout.split("seed 3: ")[1].split("\n")[0]
    lines = (runs / "seed4" / "command.txt").read_text().splitlines()
    assert len(lines) == 2 and "--resume" in lines[1]
    assert len((runs / "seed3" / "command.txt").read_text().splitlines()) == 1
    assert (runs / "seed4" / "final_model.zip").is_file()
    # bad input
    for bad, msg in ((["--seeds", "1,1"], "distinct"), (["--seeds", "a"], "not allowed"),
                     (["--seeds", "1", "--seed", "2"], "drop --seed"),
                     (["--jobs", "2"], "goes with --seeds"),
                     (["--seeds", "1", "--jobs", "0"], "at least 1")):
        r = train("--config", str(cfg), *bad)
        assert r.returncode == 2 and msg in r.stderr, (bad, r.stderr)


def test_bad_training_input(tmp_path):
    bad = write(tmp_path, "bad.yaml", {**SMALL_PPO, "algo_kwargs": {"n_step": 32}})
    r = train("--config", str(bad), "--run-dir", str(tmp_path / "x"))
    assert r.returncode == 2 and "algo_kwargs.'n_step'" in r.stderr and "n_steps" in r.stderr
    bad = write(tmp_path, "bad2.yaml", {**SMALL_PPO, "learning_rate": 0.1})
    r = train("--config", str(bad), "--run-dir", str(tmp_path / "y"))
    assert r.returncode == 2 and "unknown config key 'learning_rate'" in r.stderr
    r = train("--resume", str(tmp_path))
    assert r.returncode == 2 and "not a run folder" in r.stderr
    r = train()
    assert r.returncode == 2 and "--config is required" in r.stderr
    r = train("--config", str(bad), "--set", "seed")
    assert r.returncode == 2 and "--set 'seed' is not allowed" in r.stderr
    good = write(tmp_path, "good.yaml", SMALL_PPO)
    r = train("--config", str(good), "--run-dir", str(tmp_path / "z"), "--set", "evl.every=5")
    assert r.returncode == 2 and "unknown config key" in r.stderr and "evl" in r.stderr


def test_the_shaping_discount_is_the_learners_and_a_resume_keeps_the_task_settings(
        tmp_path, capsys):
    from training.train import main

    bad = write(tmp_path, "gamma.yaml", {**SMALL_PPO, "algo_kwargs": {
        **SMALL_PPO["algo_kwargs"], "gamma": 0.95}})
    assert main(["--no-progress", "--config", str(bad), "--run-dir", str(tmp_path / "g")]) == 2
    err = capsys.readouterr().err
    assert "reward.gamma = 0.99" in err and "algo_kwargs.gamma = 0.95" in err
    run = tmp_path / "run"
    tiny = write(tmp_path, "tiny.yaml", {**SMALL_PPO, "total_timesteps": 1024,
                                         "checkpoint_every": 1024})
    assert main(["--no-progress", "--config", str(tiny), "--run-dir", str(run)]) == 0
    task = yaml.safe_load((run / "task.yaml").read_text())
    assert task["time_limit_s"] == 2.0 and task["reward"]["effort"] == 0.05
    capsys.readouterr()
    assert main(["--no-progress", "--resume", str(run), "--set",
                 "env.kwargs.config.reward.effort=0.5"]) == 2
    err = capsys.readouterr().err
    assert "reward.effort = 0.5 (was 0.05)" in err and "changed since the run started" in err
    assert "effort: 0.5" not in (run / "config.yaml").read_text()  # a refused resume: no trace
    # a checkpoint whose task state does not fit the declared state (e.g. written before it
    # was declared: other names) is refused, naming the names, instead of resuming inexactly
    ckpt = sorted((run / "checkpoints").glob("step_*"))[-1] / "state.npz"
    with np.load(ckpt) as z:
        arrays = {("task.modes.phase" if k == "task.sim.modes.phase" else k): z[k]
                  for k in z.files}
    np.savez(ckpt, **arrays)
    assert main(["--no-progress", "--resume", str(run)]) == 2
    err = capsys.readouterr().err
    assert "does not fit this run" in err and "missing ['sim.modes.phase']" in err
    assert "unknown ['modes.phase']" in err


def test_a_config_that_is_not_valid_yaml_names_the_file_line_and_column(tmp_path, capsys):
    """An unclosed brace (a new user's typo) ends in one error line and exit 2, not a scanner
    traceback; a --set value likewise."""
    from training.train import main

    bad = tmp_path / "typo.yaml"
    bad.write_text("algo: ppo\nenv: {id: MagLaunch/Landing-v1\nseed: 0\n")
    assert main(["--no-progress", "--config", str(bad), "--run-dir", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}, line 3, column 5: not valid YAML" in err and "Traceback" not in err
    assert not (tmp_path / "r").exists()
    with pytest.raises(SystemExit) as ex:
        main(["--config", "configs/landing_ppo.yaml", "--set", "eval.every=[1,"])
    assert ex.value.code == 2
    assert "--set eval.every, line 1, column 4: not valid YAML" in capsys.readouterr().err
