"""Hyperparameter sweeps on Optuna: ``python -m training.sweep``.

Each trial is a ``training.train`` run folder, ``DIR/trials/trial_NNNN``, whose config is the
sweep's config with the trial's sampled values applied as ``--set`` overrides (so any config
key can be searched). Its objective is the periodic evaluation's score that ``best_model`` is
chosen by (landing: the task return, take-off: the return), reported to Optuna at every
evaluation so that a pruner (median by default) stops poor trials; a trial's value is its
best score. The best trial's config is written as ``DIR/best.yaml``, a training config that
``training.train --config`` runs as it is, and Optuna's plots of the study as
``DIR/history.png`` and ``DIR/intermediate.png`` (``optuna-dashboard`` on the storage shows
the same live).

Storage: by default a journal file ``DIR/journal.log`` (Optuna's ``JournalStorage`` on a
``JournalFileBackend``: many processes on one machine, no server); ``--storage`` takes another
journal path or a database URL (``postgresql+psycopg://USER@HOST/DB``) for workers on many
machines.

The study's trials are a queue: the first process to run a study enqueues ``--n-trials``
trials (the study's total, not this worker's share; a larger number later enqueues the
difference), and workers take them one at a time until none is waiting, so that a restarted
or second worker runs only what is missing and no trial runs twice. A trial whose worker is
gone is failed and a copy with the same values enqueued again: with a database by Optuna's
heartbeat (``RetryHeartbeatStaleTrialCallback``), with the journal (which has no heartbeat)
by the next worker that starts on this machine, which finds a running trial whose process
(host and pid in its user attributes) no longer exists.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import socket
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml

from envs.config import ConfigError, build, field_range, read_yaml
from training.config import TrainConfig, load_train_config, parse_sets, to_dict

SURPLUS = "surplus"  # user attribute of a trial made when the queue had run dry
HEARTBEAT_S = 10  # database heartbeat interval [s] (--heartbeat); a worker silent for three
#: intervals is taken as gone


@dataclass(frozen=True)
class ParamSpec:
    """One searched key: a ``float``, an ``int`` or a ``categorical``.

    Numbers lie in ``[low, high]`` (``log``, ``step``), categoricals among ``choices``.
    """

    type: Literal["float", "int", "categorical"]
    low: float | None = None
    high: float | None = None
    log: bool = False
    step: float | None = None
    choices: tuple[Any, ...] | None = None


@dataclass(frozen=True)
class SamplerSpec:
    """The sampler: TPE (Optuna's default, multivariate) with its seed, or random."""

    type: Literal["tpe", "random"] = "tpe"
    seed: int = field_range(0, 2**31 - 1, default=0)
    n_startup_trials: int = field_range(0, 10**6, default=8)


@dataclass(frozen=True)
class PrunerSpec:
    """The pruner: ``median`` (below the others' median at the same step) or ``none``."""

    type: Literal["median", "none"] = "median"
    n_startup_trials: int = field_range(0, 10**6, default=4)
    n_warmup_steps: int = field_range(0, 10**12, default=0)


@dataclass(frozen=True)
class SpaceFile:
    """A search space file (``configs/sweeps/*.yaml``)."""

    params: dict[str, ParamSpec]
    sampler: SamplerSpec = field(default_factory=SamplerSpec)
    pruner: PrunerSpec = field(default_factory=PrunerSpec)


def load_space(path: str | Path) -> SpaceFile:
    """The search space in ``path``, every entry checked (``ConfigError`` naming it)."""
    data = read_yaml(path)
    raw = data.get("params")
    if not isinstance(raw, dict) or not raw:
        raise ConfigError(f"{path}: params must map config keys to distributions, e.g. "
                          "'algo_kwargs.learning_rate: {type: float, low: 1.0e-5, high: "
                          "1.0e-3, log: true}'")
    params = {}
    for key, spec in raw.items():
        if not isinstance(spec, dict):
            raise ConfigError(f"{path}: params.{key} = {spec!r} is not allowed: a mapping "
                              "with type and its range")
        p = build(ParamSpec, spec, f"{path}: params.{key}.")
        _check_param(f"{path}: params.{key}", p)
        params[str(key)] = p
    rest = {k: v for k, v in data.items() if k != "params"}
    space = build(SpaceFile, {**rest, "params": {}}, f"{path}: ")
    return SpaceFile(params=params, sampler=space.sampler, pruner=space.pruner)


def _check_param(where: str, p: ParamSpec) -> None:
    if p.type == "categorical":
        if not p.choices or p.low is not None or p.high is not None:
            raise ConfigError(f"{where}: a categorical needs a non-empty choices list and no "
                              "low/high")
        return
    if p.choices is not None or p.low is None or p.high is None:
        raise ConfigError(f"{where}: type {p.type} needs low and high (and no choices)")
    if not (math.isfinite(p.low) and math.isfinite(p.high)):
        raise ConfigError(f"{where}: low = {p.low}, high = {p.high} must be finite")
    if p.low > p.high:
        raise ConfigError(f"{where}: low = {p.low} > high = {p.high} is not allowed")
    if p.log and p.low <= 0:
        raise ConfigError(f"{where}: log = true needs low > 0, not {p.low}")
    if p.log and p.step is not None:
        raise ConfigError(f"{where}: log and step together are not allowed")
    if p.type == "int" and (p.low != int(p.low) or p.high != int(p.high)):
        raise ConfigError(f"{where}: type int needs integer low and high, not {p.low}, "
                          f"{p.high}")


def suggest(trial: Any, space: SpaceFile) -> dict[str, Any]:
    """The trial's values of every searched key."""
    out: dict[str, Any] = {}
    for key, p in space.params.items():
        if p.type == "categorical":
            out[key] = trial.suggest_categorical(key, p.choices)
        elif p.type == "int":
            out[key] = trial.suggest_int(key, int(p.low), int(p.high), log=p.log,
                                         step=int(p.step or 1))
        else:
            out[key] = trial.suggest_float(key, p.low, p.high, log=p.log, step=p.step)
    return out


def check_space_against(config: Path, space: SpaceFile, overrides: dict[str, Any]) -> None:
    """Every searched key exists in the training config (its ends tried), or ConfigError."""
    for key, p in space.params.items():
        for value in (p.choices if p.type == "categorical" else (p.low, p.high)):
            v = int(value) if p.type == "int" else value
            load_train_config(config, {**overrides, key: v})


# ---- storage ------------------------------------------------------------------------------

def is_url(storage: str) -> bool:
    """A database URL (``dialect[+driver]://...``), not a journal file path."""
    return "://" in storage


def open_storage(storage: str, create_tables: bool, heartbeat_s: int = HEARTBEAT_S) -> Any:
    """Optuna storage for a journal path or a database URL (errors name the storage)."""
    import optuna
    from optuna.storages import JournalStorage, RDBStorage, RetryHeartbeatStaleTrialCallback
    from optuna.storages.journal import JournalFileBackend, JournalFileOpenLock

    if not is_url(storage):
        path = Path(storage)
        path.parent.mkdir(parents=True, exist_ok=True)
        return JournalStorage(JournalFileBackend(str(path),
                                                 lock_obj=JournalFileOpenLock(str(path))))
    import warnings

    try:
        with _quiet_optuna(optuna), warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return RDBStorage(storage, engine_kwargs={"pool_pre_ping": True},
                              heartbeat_interval=heartbeat_s, grace_period=3 * heartbeat_s,
                              heartbeat_stale_trial_callback=RetryHeartbeatStaleTrialCallback(
                                  max_retry=3),
                              skip_table_creation=not create_tables)
    except Exception as e:  # noqa: BLE001 - SQLAlchemy's errors: the storage is unusable
        reason = str(getattr(e, "orig", None) or e).strip().splitlines()[0]
        raise ConfigError(f"--storage {_redact(storage)} cannot be used: {reason}") from None


def _redact(url: str) -> str:
    """``url`` without a password."""
    head, sep, tail = url.partition("://")
    if sep and "@" in tail:
        cred, _, host = tail.rpartition("@")
        return f"{head}://{cred.split(':', 1)[0]}@{host}"
    return url


@contextlib.contextmanager
def _quiet_optuna(optuna: Any) -> Any:
    level = optuna.logging.get_verbosity()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        yield
    finally:
        optuna.logging.set_verbosity(level)


def make_sampler(space: SpaceFile) -> Any:
    """The space file's sampler."""
    import optuna

    s = space.sampler
    if s.type == "random":
        return optuna.samplers.RandomSampler(seed=s.seed)
    return optuna.samplers.TPESampler(seed=s.seed, n_startup_trials=s.n_startup_trials)


def make_pruner(space: SpaceFile) -> Any:
    """The space file's pruner."""
    import optuna

    p = space.pruner
    if p.type == "none":
        return optuna.pruners.NopPruner()
    return optuna.pruners.MedianPruner(n_startup_trials=p.n_startup_trials,
                                       n_warmup_steps=p.n_warmup_steps)


def open_study(storage: Any, name: str, space: SpaceFile, n_trials: int) -> Any:
    """Create or load the study and top its queue up to ``n_trials`` trials in all."""
    import optuna

    with _quiet_optuna(optuna):
        study = optuna.create_study(storage=storage, study_name=name, direction="maximize",
                                    sampler=make_sampler(space), pruner=make_pruner(space),
                                    load_if_exists=True)
    queued = int(study.user_attrs.get("queued", 0))
    if n_trials > queued:
        for _ in range(n_trials - queued):
            study.enqueue_trial({}, user_attrs={})
        study.set_user_attr("queued", n_trials)
    return study


def recover_journal(study: Any) -> list[int]:
    """Fail and enqueue again the running trials whose process on this host is gone.

    The journal has no heartbeat (``docs/agents.md``, "Sweeps"); returns the numbers failed.
    """
    from optuna.trial import TrialState

    host, failed = socket.gethostname(), []
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        if t.user_attrs.get("host") != host or _alive(int(t.user_attrs.get("pid", -1))):
            continue
        study.tell(t.number, state=TrialState.FAIL)
        study.add_trial(_retry_of(t))
        failed.append(t.number)
    return failed


def _retry_of(t: Any) -> Any:
    import optuna

    attrs = {**t.system_attrs, "failed_trial": t.number,
             "retry_history": [*t.system_attrs.get("retry_history", []), t.number]}
    user = {k: v for k, v in t.user_attrs.items() if k not in ("host", "pid", "run")}
    return optuna.create_trial(state=optuna.trial.TrialState.WAITING, params=t.params,
                               distributions=t.distributions, user_attrs=user,
                               system_attrs=attrs)


def _alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


# ---- trials -------------------------------------------------------------------------------

class Surplus(Exception):  # noqa: N818 - a state, not an error
    """The queue ran dry between a worker's check and its ask: the trial is not run."""


def objective(config: Path, space: SpaceFile, overrides: dict[str, Any], out: Path,
              progress: bool) -> Any:
    """The trial function: one ``training.train`` run, its evaluations reported."""
    import optuna

    from training.train import train

    def run(trial: Any) -> float:
        sys_attrs = trial.study.get_trials(deepcopy=False)[trial.number].system_attrs
        if "fixed_params" not in sys_attrs and "failed_trial" not in sys_attrs:
            trial.set_user_attr(SURPLUS, True)
            raise Surplus(f"trial {trial.number}: the queue was empty")
        values = suggest(trial, space)
        folder = out / "trials" / f"trial_{trial.number:04d}"
        trial.set_user_attr("host", socket.gethostname())
        trial.set_user_attr("pid", os.getpid())
        trial.set_user_attr("run", str(folder))
        cfg = load_train_config(config, {**overrides, **values})
        folder.mkdir(parents=True, exist_ok=True)

        best = [-math.inf]  # the score best_model is chosen by: higher is better

        def report(step: int, score: float, _: dict[str, Any]) -> None:
            best[0] = max(best[0], score)
            trial.report(score, step)
            if trial.should_prune():
                raise optuna.TrialPruned(f"pruned at step {step}: {score:.4g}")

        train(cfg, folder, progress=progress, command=_trial_command(config, values),
              on_eval=report)
        return float(best[0])

    return run


def _trial_command(config: Path, values: dict[str, Any]) -> str:
    sets = " ".join(f"--set {k}={yaml.safe_dump(v, default_flow_style=True).strip()}"
                    for k, v in values.items())
    return f"python -m training.train --config {config} {sets}  # training.sweep trial"


def _waiting(study: Any) -> int:
    from optuna.trial import TrialState

    return len(study.get_trials(deepcopy=False, states=(TrialState.WAITING,)))


def work(study: Any, config: Path, space: SpaceFile, overrides: dict[str, Any], out: Path,
         progress: bool, storage: str, poll_s: float = 1.0) -> int:
    """Run waiting trials until none is waiting or running; the number this worker ran.

    While another worker's trial runs this one waits: if that worker dies, its trial is
    failed and enqueued again (database: its heartbeat went stale; journal: its process on
    this machine is gone), and one of the workers still running takes it.
    """
    import optuna
    from optuna.trial import TrialState

    fn = objective(config, space, overrides, out, progress)
    done = 0
    with _quiet_optuna(optuna):
        while True:
            if is_url(storage):
                optuna.storages.fail_stale_trials(study)
            else:
                with _setup_lock(storage):
                    recover_journal(study)
            if _waiting(study):
                study.optimize(fn, n_trials=1, catch=(Surplus,))
                done += 1
            elif study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
                time.sleep(poll_s)
            else:
                return done


def write_best(study: Any, config: Path, overrides: dict[str, Any], out: Path) -> Path | None:
    """``DIR/best.yaml``: the best trial's whole training config (None: no trial finished)."""
    from optuna.trial import TrialState

    from envs.files import atomic_write

    if not study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        return None
    best = study.best_trial
    cfg: TrainConfig = load_train_config(config, {**overrides, **best.params})
    data = to_dict(cfg)
    head = (f"# training.sweep {study.study_name}: trial {best.number}, score {best.value:.6g}"
            f" (from {config} with {best.params})\n")
    path = out / "best.yaml"
    atomic_write(path, lambda fh: fh.write(head + yaml.safe_dump(data, sort_keys=False)))
    return path


def write_figures(study: Any, out: Path) -> list[Path]:
    """Optuna's matplotlib plots of the study; ``[]`` before any trial has finished.

    ``DIR/history.png``: each trial's value and the best so far; ``DIR/intermediate.png``:
    every trial's evaluations over its steps, the pruned ones stopping early.
    """
    import warnings

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import optuna
    from optuna.trial import TrialState

    from envs.files import atomic_write

    if not study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED)):
        return []
    paths = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        for name, plot in (("history", optuna.visualization.matplotlib.plot_optimization_history),
                           ("intermediate",
                            optuna.visualization.matplotlib.plot_intermediate_values)):
            ax = plot(study)
            fig = ax.figure
            fig.set_size_inches(8, 5)
            fig.tight_layout()
            path = out / f"{name}.png"
            atomic_write(path, lambda fh, fig=fig: fig.savefig(fh, format="png", dpi=100), "wb")
            paths.append(path)
            plt.close(fig)
    return paths


def summary(study: Any) -> dict[str, int]:
    """Trials by state, surplus ones apart."""
    out: dict[str, int] = {}
    for t in study.get_trials(deepcopy=False):
        key = SURPLUS if t.user_attrs.get(SURPLUS) else t.state.name.lower()
        out[key] = out.get(key, 0) + 1
    return out


def main(argv: list[str] | None = None) -> int:
    """The command line; 0 when the study ran, 2 on bad input."""
    ap = argparse.ArgumentParser(prog="python -m training.sweep", description=(
        "Search a training config's keys with Optuna (TPE, median pruning on the periodic "
        "evaluations); each trial is a training.train run folder."))
    ap.add_argument("--config", type=Path, required=True, help="training config (YAML)")
    ap.add_argument("--space", type=Path, required=True, help="search space (YAML)")
    ap.add_argument("--out", type=Path, help="sweep folder (default: sweeps/CONFIG)")
    ap.add_argument("--storage", help="journal file path (default: OUT/journal.log) or a "
                    "database URL, e.g. postgresql+psycopg://USER@HOST/DB")
    ap.add_argument("--study", help="study name (default: the config's name)")
    ap.add_argument("--n-trials", type=int, default=16, help="the study's total trials")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes on this machine")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="fixed config override for every trial (as training.train's)")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--heartbeat", type=int, default=HEARTBEAT_S, help="database storage: "
                    "heartbeat interval [s]; a trial silent for three is failed and retried")
    ap.add_argument("--init-only", action="store_true", help="create the study and its "
                    "queue of --n-trials trials, then exit (once, before workers on several "
                    "machines start)")
    ap.add_argument("--worker", action="store_true", help="only run waiting trials of an "
                    "existing study (no set-up: its tables, study and queue exist)")
    args = ap.parse_args(argv)
    if args.n_trials < 1:
        ap.error(f"--n-trials = {args.n_trials} is not allowed: at least 1")
    if args.jobs < 1:
        ap.error(f"--jobs = {args.jobs} is not allowed: at least 1")
    if args.heartbeat < 1:
        ap.error(f"--heartbeat = {args.heartbeat} is not allowed: at least 1 s")
    try:
        overrides = parse_sets(args.set)
        space = load_space(args.space)
        load_train_config(args.config, overrides)
        check_space_against(args.config, space, overrides)
        out = args.out or Path("sweeps") / args.config.stem
        storage_name = args.storage or str(out / "journal.log")
        name = args.study or args.config.stem
        storage = open_storage(storage_name, create_tables=not args.worker,
                               heartbeat_s=args.heartbeat)
        with _setup_lock(storage_name):
            if args.worker:
                study = _load(storage, name, space)
            else:
                study = open_study(storage, name, space, args.n_trials)
            gone = [] if is_url(storage_name) else recover_journal(study)
    except (ConfigError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if gone:
        print(f"trials {gone}: their worker is gone; failed and enqueued again", flush=True)
    if args.init_only:
        print(f"study {name}: {summary(study)} in {_redact(storage_name)}")
        return 0
    if args.jobs == 1 or args.worker:
        work(study, args.config, space, overrides, out, not args.no_progress, storage_name)
    else:
        _spawn(args, storage_name)
    if not args.worker:
        best = write_best(study, args.config, overrides, out)
        figures = write_figures(study, out)
        print(f"study {name}: {summary(study)}; best config: {best}; figures: "
              f"{[str(p) for p in figures]}")
    return 0


@contextlib.contextmanager
def _setup_lock(storage: str) -> Any:
    """Study set-up and journal recovery one process at a time on this machine.

    A journal's processes share a lock file beside it. With a database the queue is set up
    by the one process that runs without ``--worker`` (or ``--init-only``, before workers
    on other machines start), so no lock is needed there.
    """
    if is_url(storage):
        yield
        return
    import fcntl

    lock = Path(f"{storage}.setup.lock")
    lock.parent.mkdir(parents=True, exist_ok=True)
    with open(lock, "a", encoding="utf-8") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _load(storage: Any, name: str, space: SpaceFile) -> Any:
    import optuna

    with _quiet_optuna(optuna):
        try:
            return optuna.load_study(study_name=name, storage=storage,
                                     sampler=make_sampler(space), pruner=make_pruner(space))
        except KeyError:
            raise ConfigError(f"--study {name}: no such study in the storage") from None


def _spawn(args: argparse.Namespace, storage: str) -> None:
    """``--jobs`` worker processes on the study, waited for."""
    import subprocess

    rest = _argv(args, storage)
    procs = [subprocess.Popen([sys.executable, "-m", "training.sweep", *rest, "--worker"])
             for _ in range(args.jobs)]
    for p in procs:
        p.wait()


def _argv(args: argparse.Namespace, storage: str) -> list[str]:
    out = ["--config", str(args.config), "--space", str(args.space), "--storage", storage,
           "--n-trials", str(args.n_trials), "--heartbeat", str(args.heartbeat),
           "--no-progress"]
    if args.out is not None:
        out += ["--out", str(args.out)]
    if args.study is not None:
        out += ["--study", args.study]
    for item in args.set:
        out += ["--set", item]
    return out


if __name__ == "__main__":
    sys.exit(main())
