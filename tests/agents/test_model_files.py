"""Model files load without running code from them (agents.model_files), on every entry point."""

from __future__ import annotations

import base64
import csv
import io
import json
import pickle
import re
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

import agents.policies as policies
from agents import rollout
from agents.model_files import SUPPLIED, ModelFileError, load_model
from agents.policies import PolicyError, make_policy
from envs.landing import LandingTask
from evaluation import evaluate
from training import train as training

LANDING = "MagLaunch/Landing-v0"
SMALL = {"scenario_pool": {"size": 48}}


class Touch:
    """Unpickling this creates ``path``: the stand-in for an arbitrary command."""

    def __init__(self, path: Path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def payload(marker: Path) -> dict:
    return {":type:": "<class 'object'>",
            ":serialized:": base64.b64encode(pickle.dumps(Touch(marker))).decode()}


def rewrite(src: Path, dst: Path, data=None, entries=None) -> Path:
    """Copy an SB3 zip (and its .json/.norm.npz), editing ``data`` and replacing entries."""
    with zipfile.ZipFile(src) as z:
        items = {n: z.read(n) for n in z.namelist()}
    if data is not None:
        items["data"] = json.dumps(data(json.loads(items["data"]))).encode()
    items.update(entries or {})
    dst.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(dst, "w") as z:
        for n, b in items.items():
            z.writestr(n, b)
    for suffix in (".json", ".norm.npz"):
        if src.with_suffix(suffix) != dst.with_suffix(suffix):
            shutil.copyfile(src.with_suffix(suffix), dst.with_suffix(suffix))
    return dst


def with_payload(key: str, marker: Path):
    """Put the payload under ``key`` (keeping the readable summary SB3 wrote beside it)."""
    def edit(data):
        old = data.get(key)
        data[key] = {**payload(marker), **old, ":serialized:": payload(marker)[":serialized:"]} \
            if isinstance(old, dict) else payload(marker)
        return data
    return edit


SHIPPED = policies.PRETRAINED / "landing-ppo-v0.zip"  # a Landing-v0 model (15 observations)


def test_the_payload_would_run(tmp_path):
    # the control: SB3's own loader executes it
    from stable_baselines3.common.save_util import json_to_data

    marker = tmp_path / "ran"
    json_to_data(json.dumps({"x": payload(marker)}))
    assert marker.exists()


def test_evaluate_cli_ignores_supplied_payloads_and_refuses_others(tmp_path, capsys):
    marker = tmp_path / "ran"
    crafted = tmp_path / "crafted.zip"
    edits = [with_payload(k, marker) for k in ("policy_class", "observation_space",
                                               "policy_kwargs", "lr_schedule", "clip_range")]

    def all_edits(data):
        for e in edits:
            data = e(data)
        return data

    rewrite(SHIPPED, crafted, all_edits)
    out = tmp_path / "eval"
    rc = evaluate.main(["--env", "landing-v0", "--suite", "nominal", "--episodes-per-scenario",
                        "1", "--policies", str(crafted), "--out", str(out)])
    assert rc == 0 and not marker.exists()
    # the payload is ignored: the shipped model's episode, to the printed digit
    with open(out / "episodes.csv", newline="") as fh:
        (row,) = list(csv.DictReader(fh))
    ref, _ = rollout.run_landing("pretrained:landing-ppo-v0", "nominal", 1, 0)
    assert float(row["peak_reaction_force_N"]) == ref[0]["peak_reaction_force_N"]
    assert float(row["return"]) == ref[0]["return"]
    # a payload under a key the project does not supply: refused, named, never run
    evil = rewrite(SHIPPED, tmp_path / "evil.zip", with_payload("action_noise", marker))
    capsys.readouterr()
    rc = evaluate.main(["--env", "landing-v0", "--suite", "nominal", "--episodes-per-scenario",
                        "1", "--policies", str(evil), "--out", str(tmp_path / "e2")])
    err = capsys.readouterr().err
    assert rc == 2 and not marker.exists()
    assert "['action_noise']" in err and str(evil) in err and "Traceback" not in err


def test_pretrained_resolution_never_unpickles(tmp_path, monkeypatch):
    marker = tmp_path / "ran"
    shelf = tmp_path / "shelf"
    rewrite(SHIPPED, shelf / "quiet.zip", with_payload("_last_obs", marker))
    rewrite(SHIPPED, shelf / "loud.zip", with_payload("my_object", marker))
    monkeypatch.setattr(policies, "PRETRAINED", shelf)
    task = LandingTask(2, "nominal", SMALL)
    quiet = make_policy("pretrained:quiet", task, LANDING)
    ref = make_policy(str(SHIPPED), task, LANDING)
    obs = np.random.default_rng(0).normal(size=(8, 15))
    assert np.array_equal(quiet.learned.predict(obs)[0], ref.learned.predict(obs)[0])
    with pytest.raises(ModelFileError, match=r"loud\.zip.*\['my_object'\]"):
        make_policy("pretrained:loud", task, LANDING)
    assert not marker.exists()


def test_weights_only_for_every_pth(tmp_path):
    marker = tmp_path / "ran"
    buf = io.BytesIO()
    torch.save({"w": torch.zeros(2), "x": Touch(marker)}, buf)
    task = LandingTask(2, "nominal", SMALL)
    for entry in ("policy.pth", "policy.optimizer.pth", "pytorch_variables.pth", "extra.pth"):
        bad = rewrite(SHIPPED, tmp_path / f"{entry}.zip", entries={entry: buf.getvalue()})
        with pytest.raises(ModelFileError, match=rf"'{entry}' is not a weights-only torch "
                                                 r"file: it refers to the Python object"):
            make_policy(str(bad), task, LANDING)
    assert not marker.exists()


def test_supplied_keys_cover_what_sb3_serializes_here():
    # every key that SB3 serializes in the shipped models is supplied by the project
    from agents.model_files import read_archive, serialized_keys

    for path in sorted(policies.PRETRAINED.glob("*.zip")):
        data, _ = read_archive(path)
        assert set(serialized_keys(data)) <= set(SUPPLIED), path.name


def test_shipped_models_predict_as_sb3_loads_them(tmp_path):
    # the reference: SB3's own (unpickling) load of our own shipped files
    from stable_baselines3 import PPO, SAC

    from envs.takeoff import TakeoffTask

    tasks = {LANDING: LandingTask(1, "nominal", SMALL),
             "MagLaunch/Landing-v1": LandingTask(1, "nominal", SMALL, version="v1"),
             "MagLaunch/Takeoff-v0": TakeoffTask(1)}
    assert {json.loads(p.with_suffix(".json").read_text())["env_id"]
            for p in policies.PRETRAINED.glob("*.zip")} <= set(tasks)
    for path in sorted(policies.PRETRAINED.glob("*.zip")):
        meta = json.loads(path.with_suffix(".json").read_text())
        task = tasks[meta["env_id"]]
        algo = {"ppo": PPO, "sac": SAC}[meta["algo"]]
        ours = load_model(path, algo, task.single_observation_space, task.single_action_space)
        theirs = algo.load(path, device="cpu")
        assert ours.policy_kwargs == theirs.policy_kwargs, path.name
        a, b = ours.policy.state_dict(), theirs.policy.state_dict()
        assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
        obs = np.random.default_rng(1).normal(size=(64, *task.single_observation_space.shape))
        obs = obs.astype(np.float32)
        assert np.array_equal(ours.predict(obs, deterministic=True)[0],
                              theirs.predict(obs, deterministic=True)[0]), path.name
        for key in ("clip_range", "lr_schedule"):
            if hasattr(theirs, key):
                assert getattr(ours, key)(0.5) == getattr(theirs, key)(0.5)


def _edit_data(fn):
    def edit(data):
        fn(data)
        return data
    return edit


def _meta(path: Path, **change) -> None:
    meta = json.loads(path.with_suffix(".json").read_text())
    meta.update(change)
    path.with_suffix(".json").write_text(json.dumps(meta))


TAMPERED = {
    "not-a-zip": (lambda p: p.write_bytes(b"PK not really"), r"is not an SB3 model \(a zip"),
    "no-data": (lambda p: _drop(p, "data"), "it has no 'data' entry"),
    "data-not-json": (lambda p: rewrite(p, p, entries={"data": b"{nope"}),
                      "its 'data' entry is not valid JSON"),
    "no-policy": (lambda p: _drop(p, "policy.pth"), "it has no 'policy.pth' entry"),
    "pth-garbage": (lambda p: rewrite(p, p, entries={"policy.pth": b"\x00garbage"}),
                    "'policy.pth' is not a weights-only torch file"),
    "wrong-weights": (lambda p: rewrite(p, p, entries={"policy.pth": _takeoff_policy()}),
                      "does not load as a PPO model for this task: RuntimeError"),
    "activation": (lambda p: rewrite(p, p, _edit_data(lambda d: d["policy_kwargs"].update(
        activation_fn="<class 'os.system'>"))), r"policy_kwargs.activation_fn = .*os.system"),
    "policy-option": (lambda p: rewrite(p, p, _edit_data(lambda d: d["policy_kwargs"].update(
        features_extractor_class="<class 'x.Y'>"))), "features_extractor_class"),
    "obs-shape": (lambda p: rewrite(p, p, _edit_data(lambda d: d["observation_space"].update(
        _shape=[17]))), r"observation_space has shape \[17\] .* the task gives shape \[15\]"),
    "schedule": (lambda p: rewrite(p, p, _edit_data(lambda d: d["clip_range"].update(
        value_schedule="LinearSchedule(start=0.2)"))), "only constant schedules"),
    "lr": (lambda p: rewrite(p, p, _edit_data(lambda d: d.update(learning_rate="0.1"))),
           "only a constant learning rate"),
    "meta-not-json": (lambda p: p.with_suffix(".json").write_text("{"),
                      "model metadata .* is not valid JSON"),
    "meta-algo": (lambda p: _meta(p, algo="dqn"), "algo = 'dqn' is not allowed"),
    "meta-residual": (lambda p: _meta(p, residual={"base": "intercept", "scale": "big"}),
                      "residual = .*scale a number"),
    "norm-pickle": (lambda p: np.savez(p.with_suffix(".norm.npz"),
                                       mean=np.array([{"x": 1}], dtype=object)),
                    "normaliser statistics .* pickled Python objects"),
    "norm-shape": (lambda p: np.savez(p.with_suffix(".norm.npz"), mean=np.zeros(3),
                                      var=np.ones(3), clip_obs=10.0, epsilon=1e-8),
                   r"must match the observation \(15,\)"),
}


def _drop(path: Path, entry: str) -> None:
    with zipfile.ZipFile(path) as z:
        items = {n: z.read(n) for n in z.namelist() if n != entry}
    with zipfile.ZipFile(path, "w") as z:
        for n, b in items.items():
            z.writestr(n, b)


def _takeoff_policy() -> bytes:
    with zipfile.ZipFile(policies.PRETRAINED / "takeoff-sac.zip") as z:
        return z.read("policy.pth")


@pytest.mark.parametrize("case", sorted(TAMPERED))
def test_tampered_model_files_get_a_clear_error(tmp_path, case):
    path = rewrite(SHIPPED, tmp_path / "m.zip")
    tamper, message = TAMPERED[case]
    tamper(path)
    task = LandingTask(1, "nominal", SMALL)
    with pytest.raises((ModelFileError, PolicyError), match=message) as e:
        make_policy(str(path), task, LANDING)
    assert str(tmp_path) in str(e.value)


TINY = {
    "algo": "ppo",
    "env": {"id": LANDING, "num_envs": 16,
            "kwargs": {"scenario": "default",
                       "config": {"scenario_pool": {"size": 48}, "time_limit_s": 2.0}}},
    "seed": 5, "total_timesteps": 1024, "checkpoint_every": 512,
    "policy": {"net_arch": [8, 8]},
    "algo_kwargs": {"n_steps": 32, "batch_size": 256, "n_epochs": 1},
    "eval": {"every": 100_000, "scenario": "random:123:2"},
}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """A finished tiny run: ``a`` (checkpoints at 512 and 1024 steps)."""
    root = tmp_path_factory.mktemp("tiny")
    cfg = root / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(TINY))
    assert training.main(["--no-progress", "--config", str(cfg), "--run-dir",
                          str(root / "a")]) == 0
    return root / "a"


def same_params(a: Path, b: Path) -> bool:
    with zipfile.ZipFile(a) as za, zipfile.ZipFile(b) as zb:
        pa, pb = (torch.load(io.BytesIO(z.read("policy.pth")), weights_only=True)
                  for z in (za, zb))
    return pa.keys() == pb.keys() and all(torch.equal(pa[k], pb[k]) for k in pa)


def _cut_back(run: Path, dst: Path) -> Path:
    """A copy of ``run`` stopped after its first checkpoint."""
    shutil.copytree(run, dst)
    shutil.rmtree(training.checkpoint_dir(dst, 1024))
    for name in ("final_model", "best_model"):
        for f in dst.glob(f"{name}.*"):
            f.unlink()
    return dst


def test_resume_ignores_supplied_payloads_and_refuses_others(tiny_run, tmp_path, capsys):
    marker = tmp_path / "ran"
    b = _cut_back(tiny_run, tmp_path / "b")
    ckpt = training.checkpoint_dir(b, 512) / "model.zip"
    edits = [with_payload(k, marker) for k in ("policy_class", "_last_obs", "ep_info_buffer",
                                               "rollout_buffer_class", "action_space")]

    def all_edits(data):
        for e in edits:
            data = e(data)
        return data

    rewrite(ckpt, ckpt, all_edits)
    assert training.main(["--no-progress", "--resume", str(b)]) == 0
    assert not marker.exists()
    # the resumed run ends where the uninterrupted one did, bit for bit
    assert same_params(tiny_run / "final_model.zip", b / "final_model.zip")
    c = _cut_back(tiny_run, tmp_path / "c")
    ckpt = training.checkpoint_dir(c, 512) / "model.zip"
    rewrite(ckpt, ckpt, with_payload("exploration_schedule", marker))
    capsys.readouterr()
    assert training.main(["--no-progress", "--resume", str(c)]) == 2
    err = capsys.readouterr().err
    assert "['exploration_schedule']" in err and str(ckpt) in err and not marker.exists()


@pytest.mark.parametrize("case", ["state-pickle", "state-missing", "counters"])
def test_tampered_checkpoint_gets_a_clear_error(tiny_run, tmp_path, capsys, case):
    b = _cut_back(tiny_run, tmp_path / "b")
    ckpt = training.checkpoint_dir(b, 512)
    if case == "state-pickle":
        np.savez(ckpt / "state.npz", last_obs=np.array([None], dtype=object))
        message = "checkpoint state .* holds pickled Python objects"
    elif case == "state-missing":
        with np.load(ckpt / "state.npz") as z:
            arrays = {k: z[k] for k in z.files if k != "last_obs"}
        np.savez(ckpt / "state.npz", **arrays)
        message = "checkpoint state .* does not fit this run: 'last_obs'"
    else:
        (ckpt / "callback.json").write_text("[1, 2]")
        message = "checkpoint counters .* must be an object"
    capsys.readouterr()
    assert training.main(["--no-progress", "--resume", str(b)]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err) and "Traceback" not in err, err
