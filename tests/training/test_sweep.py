"""training.sweep: the space file, the storage, the trial queue, kill and restart."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from envs.config import ConfigError
from training.sweep import load_space, main

ROOT = Path(__file__).resolve().parents[2]
TINY = {"algo": "ppo", "env": {"id": "MagLaunch/Landing-v1", "num_envs": 4,
                               "kwargs": {"scenario": "nominal"}},
        "seed": 0, "total_timesteps": 384, "checkpoint_every": 128,
        "policy": {"net_arch": [8], "activation": "tanh", "log_std_init": -3.0},
        "residual": {"base": "intercept", "scale": 0.2},
        "algo_kwargs": {"learning_rate": 1e-4, "n_steps": 32, "batch_size": 64, "n_epochs": 1,
                        "gamma": 0.99},
        "eval": {"every": 128, "scenario": "nominal", "episodes_per_scenario": 1,
                 "seed": 10000},
        "torch_threads": 1}
SPACE = {"params": {"algo_kwargs.learning_rate": {"type": "float", "low": 1e-5, "high": 1e-2,
                                                  "log": True},
                    "policy.log_std_init": {"type": "float", "low": -4.0, "high": 0.0}},
         "sampler": {"type": "tpe", "seed": 0, "n_startup_trials": 2},
         "pruner": {"type": "median", "n_startup_trials": 2, "n_warmup_steps": 0}}


def write(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


@pytest.mark.parametrize(("params", "message"), [
    ({"algo_kwargs.learning_rate": {"type": "float", "low": 1e-2, "high": 1e-5}},
     r"params.algo_kwargs.learning_rate: low = 0.01 > high = 1e-05 is not allowed"),
    ({"algo_kwargs.learning_rate": {"type": "float", "low": 1e-5, "hihg": 1e-2}},
     r"unknown config key .*params.algo_kwargs.learning_rate.'hihg'"),
    ({"x": {"type": "float", "low": 0.0, "high": 1.0, "log": True}}, r"log = true needs low > 0"),
    ({"x": {"type": "categorical", "choices": []}}, r"a categorical needs a non-empty choices"),
    ({"x": {"type": "normal", "low": 0, "high": 1}}, r"params.x.type = 'normal' is not allowed"),
])
def test_bad_space_files_name_the_entry(tmp_path, params, message):
    with pytest.raises(ConfigError, match=message):
        load_space(write(tmp_path / "s.yaml", {"params": params}))


def test_bad_input_ends_in_one_error_line_and_exit_2(tmp_path, capsys):
    cfg = write(tmp_path / "c.yaml", TINY)
    unknown = write(tmp_path / "u.yaml", {"params": {"algo_kwargs.learnin_rate": {
        "type": "float", "low": 1e-5, "high": 1e-3}}})
    # a searched key the training config does not have
    assert main(["--config", str(cfg), "--space", str(unknown), "--out", str(tmp_path / "o")]) \
        == 2
    assert "learnin_rate" in capsys.readouterr().err
    # a space file that is not valid YAML
    typo = write(tmp_path / "t.yaml", "params: {x: {type: float, low: 0\n")
    assert main(["--config", str(cfg), "--space", str(typo), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"{typo}, line 2, column 1: not valid YAML" in err and "Traceback" not in err
    # an unreachable database: the error names it (no password), nothing is created
    space = write(tmp_path / "s.yaml", SPACE)
    url = "postgresql+psycopg://nobody:secret@127.0.0.1:1/none"
    assert main(["--config", str(cfg), "--space", str(space), "--storage", url,
                 "--out", str(tmp_path / "o2")]) == 2
    err = capsys.readouterr().err
    assert "--storage postgresql+psycopg://nobody@127.0.0.1:1/none cannot be used" in err
    assert "secret" not in err and "Traceback" not in err
    assert not (tmp_path / "o2").exists()


@pytest.mark.slow
def test_a_sweep_writes_a_best_config_that_training_runs_as_it_is(tmp_path):
    from training.config import load_train_config

    cfg, space = write(tmp_path / "c.yaml", TINY), write(tmp_path / "s.yaml", SPACE)
    out = tmp_path / "sw"
    args = ["--config", str(cfg), "--space", str(space), "--out", str(out), "--n-trials", "3",
            "--no-progress"]
    assert main(args) == 0
    study = _study(out)
    done = [t for t in study.trials if t.state.name in ("COMPLETE", "PRUNED")]
    assert len(done) == 3 and len(study.trials) == 3
    assert sorted(p.name for p in (out / "trials").iterdir()) == [
        "trial_0000", "trial_0001", "trial_0002"]
    best = load_train_config(out / "best.yaml")
    assert best.algo_kwargs["learning_rate"] == study.best_trial.params[
        "algo_kwargs.learning_rate"]
    assert best.policy.log_std_init == study.best_trial.params["policy.log_std_init"]
    # each trial's value is the best periodic evaluation of its run (best_model's)
    import json
    for t in done:
        if t.state.name == "COMPLETE":
            ev = json.loads((out / "trials" / f"trial_{t.number:04d}" /
                             "best_model.eval.json").read_text())
            assert t.value == pytest.approx(ev["task_return"], rel=0, abs=1e-12)
    assert (out / "history.png").stat().st_size > 1000
    assert (out / "intermediate.png").stat().st_size > 1000
    # the same command again runs nothing: the study's total is reached
    assert main(args) == 0
    assert len(_study(out).trials) == 3


def _study(out: Path):
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    storage = JournalStorage(JournalFileBackend(str(out / "journal.log")))
    names = optuna.get_all_study_names(storage)
    return optuna.load_study(study_name=names[0], storage=storage)


def _launch(args: list[str], log: Path) -> subprocess.Popen:
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    fh = open(log, "a", encoding="utf-8")  # noqa: SIM115 - the child keeps it
    return subprocess.Popen([sys.executable, "-m", "training.sweep", *args], cwd=ROOT,
                            stdout=fh, stderr=fh, env=env)


@pytest.mark.slow
def test_two_journal_workers_one_killed_mid_trial_every_trial_accounted_for(tmp_path):
    """Two sweeps start at once on one journal (one of them with two worker processes); one
    is SIGKILLed in a trial and restarted:
    the study ends with its 6 trials finished, the killed one failed and retried once, no
    trial run twice."""
    tiny = {**TINY, "total_timesteps": 1024}
    cfg, space = write(tmp_path / "c.yaml", tiny), write(tmp_path / "s.yaml", SPACE)
    out = tmp_path / "sw"
    args = ["--config", str(cfg), "--space", str(space), "--out", str(out), "--n-trials", "6",
            "--no-progress"]
    # worker a runs its trials itself; b with --jobs 2 in two processes of its own
    a, b = _launch(args, tmp_path / "a.log"), _launch([*args, "--jobs", "2"], tmp_path / "b.log")
    victim = None
    deadline = time.time() + 300
    while victim is None and time.time() < deadline:
        time.sleep(0.5)
        if not (out / "journal.log").exists():
            continue
        for t in _study(out).trials:
            if t.state.name == "RUNNING" and t.user_attrs.get("pid") == a.pid:
                victim = t.number
    assert victim is not None, (tmp_path / "a.log").read_text()
    os.kill(a.pid, signal.SIGKILL)  # inside the trial: it trains for several seconds
    a.wait()
    a2 = _launch(args, tmp_path / "a2.log")
    assert a2.wait(timeout=600) == 0, (tmp_path / "a2.log").read_text()
    assert b.wait(timeout=600) == 0, (tmp_path / "b.log").read_text()
    trials = _study(out).trials
    states = [t.state.name for t in trials]
    finished = [t for t in trials if t.state.name in ("COMPLETE", "PRUNED")]
    surplus = [t for t in trials if t.user_attrs.get("surplus")]
    assert len(finished) == 6, states
    assert [t.number for t in trials if t.state.name == "FAIL" and not
            t.user_attrs.get("surplus")] == [victim]
    retries = [t for t in trials if t.system_attrs.get("failed_trial") == victim]
    assert len(retries) == 1 and retries[0].state.name in ("COMPLETE", "PRUNED")
    assert retries[0].params == trials[victim].params  # the same values, run again
    assert "RUNNING" not in states and "WAITING" not in states
    # none ran twice: one run folder per trial that trained, none for a surplus one
    ran = sorted(p.name for p in (out / "trials").iterdir())
    assert ran == sorted(f"trial_{t.number:04d}" for t in trials if t not in surplus)
    assert (out / "best.yaml").is_file()


def _pg_bin(name: str) -> str | None:
    import glob
    import shutil

    found = sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}"),
                   key=lambda p: int(p.split("/")[4]) if p.split("/")[4].isdigit() else 0)
    return found[-1] if found else shutil.which(name)


@pytest.fixture
def postgres():
    """A PostgreSQL server of its own (Debian's ``postgresql``; CI installs it), or the one
    ``MAGLAUNCH_POSTGRES_URL`` names. Without either the test is skipped, unless
    ``MAGLAUNCH_REQUIRE_POSTGRES`` is set (CI), where it fails."""
    import socket as so

    url = os.environ.get("MAGLAUNCH_POSTGRES_URL")
    if url:
        yield url
        return
    initdb, pg_ctl = _pg_bin("initdb"), _pg_bin("pg_ctl")
    if initdb is None or pg_ctl is None:
        msg = "PostgreSQL (initdb, pg_ctl) is not installed: apt-get install postgresql"
        if os.environ.get("MAGLAUNCH_REQUIRE_POSTGRES"):
            pytest.fail(msg)
        pytest.skip(msg)
    import shutil
    import tempfile

    base = Path(tempfile.mkdtemp(prefix="maglaunch-pg-"))  # under /tmp: reachable by postgres
    data, sock = base / "data", base / "sock"
    sock.mkdir()
    as_user: list[str] = []
    if os.geteuid() == 0:  # initdb refuses root: the server runs as the postgres user
        shutil.chown(base, "postgres")
        shutil.chown(sock, "postgres")
        as_user = ["runuser", "-u", "postgres", "--"]
    with so.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]

    def run(*cmd: str) -> None:
        subprocess.run([*as_user, *cmd], check=True, capture_output=True, cwd=base)

    run(initdb, "-D", str(data), "-A", "trust", "-U", "sweep")
    run(pg_ctl, "-D", str(data), "-w", "-l", str(base / "server.log"), "-o",
        f"-p {port} -k {sock} -c listen_addresses=127.0.0.1", "start")
    try:
        import psycopg

        with psycopg.connect(f"host=127.0.0.1 port={port} user=sweep dbname=postgres",
                             autocommit=True) as conn:
            conn.execute("CREATE DATABASE sweeps")
        yield f"postgresql+psycopg://sweep@127.0.0.1:{port}/sweeps"
    finally:
        run(pg_ctl, "-D", str(data), "-m", "immediate", "stop")
        shutil.rmtree(base, ignore_errors=True)


def _db_study(url: str, name: str):
    import optuna

    return optuna.load_study(study_name=name, storage=url)


@pytest.mark.slow
def test_two_postgres_workers_one_killed_mid_trial_every_trial_accounted_for(tmp_path,
                                                                            postgres):
    """The study set up once (``--init-only``: tables, study, queue of 6), two workers start
    at the same moment, one is SIGKILLed in a trial and restarted: its trial's heartbeat
    goes stale, it is failed and retried once, and the study ends with 6 trials finished,
    none run twice."""
    tiny = {**TINY, "total_timesteps": 1024}
    cfg, space = write(tmp_path / "c.yaml", tiny), write(tmp_path / "s.yaml", SPACE)
    out = tmp_path / "sw"
    args = ["--config", str(cfg), "--space", str(space), "--out", str(out), "--n-trials", "6",
            "--storage", postgres, "--study", "pg", "--heartbeat", "1", "--no-progress"]
    init = subprocess.run([sys.executable, "-m", "training.sweep", *args, "--init-only"],
                          cwd=ROOT, capture_output=True, text=True)
    assert init.returncode == 0, init.stderr
    assert [t.state.name for t in _db_study(postgres, "pg").trials] == ["WAITING"] * 6
    a = _launch([*args, "--worker"], tmp_path / "a.log")
    b = _launch([*args, "--worker"], tmp_path / "b.log")
    victim, deadline = None, time.time() + 300
    while victim is None and time.time() < deadline:
        time.sleep(0.5)
        for t in _db_study(postgres, "pg").trials:
            if t.state.name == "RUNNING" and t.user_attrs.get("pid") == a.pid:
                victim = t.number
    assert victim is not None, (tmp_path / "a.log").read_text()
    os.kill(a.pid, signal.SIGKILL)
    a.wait()
    a2 = _launch([*args, "--worker"], tmp_path / "a2.log")
    assert a2.wait(timeout=600) == 0, (tmp_path / "a2.log").read_text()
    assert b.wait(timeout=600) == 0, (tmp_path / "b.log").read_text()
    trials = _db_study(postgres, "pg").trials
    states = [t.state.name for t in trials]
    finished = [t for t in trials if t.state.name in ("COMPLETE", "PRUNED")]
    assert len(finished) == 6, states
    assert [t.number for t in trials if t.state.name == "FAIL"] == [victim], states
    retries = [t for t in trials if t.system_attrs.get("failed_trial") == victim]
    assert len(retries) == 1 and retries[0].state.name in ("COMPLETE", "PRUNED")
    assert retries[0].params == trials[victim].params
    assert "RUNNING" not in states and "WAITING" not in states
    assert not any(t.user_attrs.get("surplus") for t in trials)  # a database pops atomically
    ran = sorted(p.name for p in (out / "trials").iterdir())
    assert ran == sorted(f"trial_{t.number:04d}" for t in trials)
    # the plain command afterwards runs nothing and writes the best config
    last = subprocess.run([sys.executable, "-m", "training.sweep", *args], cwd=ROOT,
                          capture_output=True, text=True)
    assert last.returncode == 0 and (out / "best.yaml").is_file(), last.stderr
    assert len(_db_study(postgres, "pg").trials) == len(trials)


def test_every_shipped_config_loads_and_every_space_file_fits_its_config():
    from training.config import load_train_config
    from training.sweep import check_space_against

    configs = sorted((ROOT / "configs").glob("*.yaml"))
    assert {"landing_ppo.yaml", "landing_sac.yaml", "landing_ppo_scratch.yaml",
            "landing_sac_scratch.yaml"} <= {p.name for p in configs}
    for path in configs:
        load_train_config(path)
    spaces = sorted((ROOT / "configs" / "sweeps").glob("*.yaml"))
    assert [p.stem for p in spaces] == ["landing_ppo", "landing_sac"]
    for path in spaces:
        check_space_against(ROOT / "configs" / path.name, load_space(path), {})
