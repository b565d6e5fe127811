"""ONNX export (agents.export): parity with SB3's predict, the file's metadata, onnx:FILE in
evaluate giving the .zip's table, and clear errors."""

from __future__ import annotations

import csv
import json

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401 - registers the ids
from agents.export import export, load_saved, main, observations, parity
from agents.policies import OnnxPolicy, PolicyError, read_metadata, resolve_model_path
from evaluation.evaluate import main as evaluate_main

pytest.importorskip("onnxruntime")


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("onnx")
    return {name: (export(f"pretrained:{name}", out / f"{name}.onnx", check=10), out)
            for name in ("landing-ppo", "landing-sac", "takeoff-sac")}


@pytest.mark.parametrize("name", ["landing-ppo", "landing-sac", "takeoff-sac"])
def test_parity_with_sb3_predict_on_10000_observations(exported, name):
    info, out = exported[name]
    path = resolve_model_path(f"pretrained:{name}")
    sb3 = load_saved(path, read_metadata(path), name)
    env = gym.make(info["env_id"])
    onnx_policy = OnnxPolicy(out / f"{name}.onnx", info["env_id"], env.observation_space,
                             env.action_space)
    err = parity(sb3, onnx_policy, n=10_000, seed=3)
    assert err <= 1e-5
    # the draws reach beyond the normaliser's clip, where the clip must act in both
    obs = observations(sb3, 10_000, 3)
    if sb3.normalizer is not None and np.isfinite(sb3.normalizer.clip):
        z = np.abs((obs - sb3.normalizer.mean) / np.sqrt(sb3.normalizer.var + 1e-8))
        assert np.mean(np.any(z > sb3.normalizer.clip, axis=1)) > 0.05
    a, _ = onnx_policy.predict(obs[:1])
    assert a.shape == (1, env.action_space.shape[0]) and a.dtype == np.float32
    assert np.all(a >= env.action_space.low) and np.all(a <= env.action_space.high)


def test_metadata_travels_in_the_file(exported):
    info, out = exported["landing-ppo"]
    meta = read_metadata(resolve_model_path("pretrained:landing-ppo"))
    env = gym.make(info["env_id"])
    p = OnnxPolicy(out / "landing-ppo.onnx", info["env_id"], env.observation_space,
                   env.action_space)
    assert p.meta["residual"] == meta["residual"] and p.meta["algo"] == "ppo"
    assert p.meta["env_id"] == meta["env_id"] == "MagLaunch/Landing-v1"
    assert info["parity_max_abs"] <= 1e-5 and 0 < info["latency_us"] < 20_000


def test_onnx_in_evaluate_gives_the_zip_table(exported, tmp_path):
    _, out = exported["landing-ppo"]
    onnx_spec = f"onnx:{out / 'landing-ppo.onnx'}"
    assert evaluate_main(["--env", "landing", "--suite", "random:2026:16", "--policies",
                          f"pretrained:landing-ppo,{onnx_spec}", "--out",
                          str(tmp_path / "ev")]) == 0
    rows = list(csv.DictReader(open(tmp_path / "ev" / "episodes.csv")))
    zip_rows = [r for r in rows if r["policy"] == "pretrained:landing-ppo"]
    onnx_rows = [r for r in rows if r["policy"] == onnx_spec]
    assert len(zip_rows) == len(onnx_rows) == 16
    for a, b in zip(zip_rows, onnx_rows, strict=True):
        for k, v in a.items():
            if k == "policy":
                continue
            try:
                x, y = float(v), float(b[k])
            except ValueError:
                assert v == b[k], k  # outcomes and reasons: identical
                continue
            # float32 sums in another order (onnxruntime's kernels), carried through the
            # episode: measured on random:2026:200 up to 1e-5 relative in the peak force
            # and 4e-6 m/s in the along-track speed; the table prints 4 digits
            assert x == pytest.approx(y, rel=1e-4, abs=1e-5), k
    summary = json.loads((tmp_path / "ev" / "summary.json").read_text())["policies"]
    for k in ("capture_rate", "success_rate"):
        assert summary["pretrained:landing-ppo"][k] == summary[onnx_spec][k]


def test_bad_input_names_what_is_wrong(exported, tmp_path):
    _, out = exported["landing-ppo"]
    env = gym.make("MagLaunch/Takeoff-v0")
    with pytest.raises(PolicyError, match="exported for 'MagLaunch/Landing-v1'"):
        OnnxPolicy(out / "landing-ppo.onnx", "MagLaunch/Takeoff-v0", env.observation_space,
                   env.action_space)
    with pytest.raises(PolicyError, match="does not exist"):
        OnnxPolicy(tmp_path / "none.onnx", "MagLaunch/Takeoff-v0", env.observation_space,
                   env.action_space)
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"not an onnx graph")
    with pytest.raises(PolicyError, match="cannot be loaded"):
        OnnxPolicy(junk, "MagLaunch/Takeoff-v0", env.observation_space, env.action_space)
    p = OnnxPolicy(out / "takeoff-sac.onnx", "MagLaunch/Takeoff-v0", env.observation_space,
                   env.action_space)
    with pytest.raises(PolicyError, match="no stochastic mode"):
        p.predict(np.zeros((1, 4)), deterministic=False)
    assert main(["pretrained:no-such-model", "--out", str(tmp_path / "x.onnx")]) == 2
    assert not (tmp_path / "x.onnx").exists()
