"""ONNX export of a saved policy, for the real cart's controller.

``python -m agents.export MODEL --out FILE.onnx`` writes the deterministic policy of a saved
SB3 model (``.zip`` or ``pretrained:NAME``; PPO or SAC) as one ONNX graph from the raw
observation to the action that :class:`agents.policies.SB3Policy` would send:

- the observation normaliser folded in, in double precision as maglaunch computes it
  (``clip((obs - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)``, then float32);
- the network's deterministic path only (PPO: the Gaussian's mean; SAC: ``tanh`` of the
  actor's mean), so that no distribution object is traced;
- SB3's own output step: PPO's action clipped to the action box, SAC's squashed action
  rescaled to it.

The graph's input is ``obs`` (float64, ``[batch, obs_dim]``), its output ``action`` (float32,
``[batch, act_dim]``); the batch axis is dynamic. The model's metadata (algorithm,
environment id, residual base and scale) travels inside the file (ONNX ``metadata_props``,
key ``maglaunch``), so that ``onnx:FILE`` in ``evaluate`` runs a residual's base law beside
the network, as the cart's computer would.

Exported with ``torch.onnx.export(..., dynamo=False)``: torch 2.13's default ``dynamo=True``
needs ``onnxscript``, which maglaunch does not depend on. After writing, the export checks
parity against SB3's ``predict`` on observations drawn around the normaliser's statistics
(:func:`parity`) and times one decision at batch 1 on one thread (:func:`latency`) against
the 20 ms control period; both are printed and returned.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from agents.policies import (
    META_KEY,
    OnnxPolicy,
    PolicyError,
    SB3Policy,
    onnx_session,
    read_metadata,
    resolve_model_path,
)

OPSET = 17
CONTROL_PERIOD_S = 0.02


class ExportError(PolicyError):
    """A model that cannot be exported, or an ONNX file that cannot be used."""


def _module(policy: SB3Policy) -> Any:
    """The torch module: raw observation (float64) -> action (float32), deterministic."""
    import torch
    from torch import nn

    model, norm = policy.model, policy.normalizer
    space = model.action_space
    squash = policy.meta["algo"] == "sac"
    if getattr(model, "use_sde", False):
        raise ExportError(f"policy {policy.name!r} uses gSDE exploration, which the export "
                          "does not trace: only PPO's Gaussian and SAC's squashed Gaussian")

    class Deterministic(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            n = space.shape[0]
            d = model.observation_space.shape[0]
            mean = norm.mean if norm is not None else np.zeros(d)
            scale = np.sqrt(norm.var + norm.epsilon) if norm is not None else np.ones(d)
            clip = norm.clip if norm is not None else np.inf
            self.register_buffer("obs_mean", torch.as_tensor(mean, dtype=torch.float64))
            self.register_buffer("obs_scale", torch.as_tensor(scale, dtype=torch.float64))
            self.register_buffer("obs_clip", torch.tensor(clip, dtype=torch.float64))
            self.register_buffer("low", torch.as_tensor(space.low, dtype=torch.float32)
                                 .reshape(n))
            self.register_buffer("high", torch.as_tensor(space.high, dtype=torch.float32)
                                 .reshape(n))
            self.policy = model.policy

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            x = (obs - self.obs_mean) / self.obs_scale
            x = torch.maximum(torch.minimum(x, self.obs_clip), -self.obs_clip).float()
            p = self.policy
            if squash:
                actor = p.actor
                latent = actor.latent_pi(actor.features_extractor(x))
                a = torch.tanh(actor.mu(latent))
                return self.low + 0.5 * (a + 1.0) * (self.high - self.low)
            latent = p.mlp_extractor.forward_actor(p.pi_features_extractor(x))
            a = p.action_net(latent)
            return torch.maximum(torch.minimum(a, self.high), self.low)

    return Deterministic().eval()


def export(spec: str, out: str | Path, check: int = 10_000, seed: int = 0
           ) -> dict[str, Any]:
    """Write ``spec``'s deterministic policy to ``out`` (ONNX); parity and latency measured.

    Returns ``{"out", "env_id", "algo", "residual", "parity_max_abs", "parity_n",
    "latency_us"}``; raises :class:`ExportError` where parity fails (above 1e-5).
    """
    import onnx
    import torch

    from envs.files import atomic_write

    path = resolve_model_path(spec)
    if not path.is_file():
        raise PolicyError(f"policy model file {str(path)!r} does not exist")
    meta = read_metadata(path)
    policy = load_saved(path, meta, spec)
    module = _module(policy)
    d = policy.model.observation_space.shape[0]
    buf = io.BytesIO()
    with torch.no_grad(), warnings.catch_warnings():
        # the TorchScript exporter, chosen (module docstring): its deprecation note is known
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.onnx.export(module, (torch.zeros(1, d, dtype=torch.float64),), buf,
                          input_names=["obs"], output_names=["action"],
                          dynamic_axes={"obs": {0: "batch"}, "action": {0: "batch"}},
                          opset_version=OPSET, dynamo=False)
    graph = onnx.load_from_string(buf.getvalue())
    info = {k: meta[k] for k in ("algo", "env_id") if k in meta}
    info["residual"] = meta.get("residual")
    info["source"] = spec
    info["obs_dim"], info["act_dim"] = d, int(policy.model.action_space.shape[0])
    entry = graph.metadata_props.add()
    entry.key, entry.value = META_KEY, json.dumps(info, sort_keys=True)
    onnx.checker.check_model(graph)
    out = Path(out)
    atomic_write(out, lambda fh: fh.write(graph.SerializeToString()), mode="wb")
    onnx_policy = OnnxPolicy(out, info["env_id"], policy.model.observation_space,
                             policy.model.action_space)
    err = parity(policy, onnx_policy, check, seed)
    if not err <= 1e-5:
        raise ExportError(f"{out}: the ONNX policy differs from SB3's predict by {err:.3g} "
                          "(at most 1e-5 allowed)")
    return {"out": str(out), **{k: info[k] for k in ("env_id", "algo", "residual")},
            "parity_max_abs": err, "parity_n": check, "latency_us": latency(out) * 1e6}


def load_saved(path: Path, meta: dict[str, Any], spec: str) -> SB3Policy:
    """The saved model at ``path`` on its own environment's spaces (``gymnasium.make``)."""
    import gymnasium as gym

    import envs  # noqa: F401 - registers the MagLaunch ids

    env = gym.make(meta["env_id"])
    try:
        return SB3Policy(path, meta["env_id"], env.observation_space, env.action_space,
                         name=spec)
    finally:
        env.close()


def observations(policy: SB3Policy, n: int, seed: int) -> np.ndarray:
    """``n`` raw observations around the normaliser's statistics (1 in 10 beyond its clip)."""
    rng = np.random.default_rng(seed)
    d = policy.model.observation_space.shape[0]
    norm = policy.normalizer
    mean = norm.mean if norm is not None else np.zeros(d)
    std = np.sqrt(norm.var + norm.epsilon) if norm is not None else np.ones(d)
    far = 3.0 * norm.clip if norm is not None and np.isfinite(norm.clip) else 10.0
    wide = np.where(rng.random((n, 1)) < 0.1, far, 1.0)
    return mean + std * wide * rng.standard_normal((n, d))


def parity(policy: SB3Policy, onnx_policy: OnnxPolicy, n: int = 10_000, seed: int = 0
           ) -> float:
    """Largest absolute difference of the two policies' actions on :func:`observations`."""
    obs = observations(policy, n, seed)
    a_sb3, _ = policy.predict(obs)
    a_onnx, _ = onnx_policy.predict(obs)
    return float(np.max(np.abs(np.asarray(a_sb3, np.float64) - a_onnx)))


def median_time(call: Any, calls: int = 2000, warmup: int = 50) -> float:
    """Median seconds of ``call()`` over ``calls`` timed calls after ``warmup`` untimed."""
    for _ in range(warmup):
        call()
    times = np.empty(calls)
    for i in range(calls):
        t = time.perf_counter()
        call()
        times[i] = time.perf_counter() - t
    return float(np.median(times))


def latency(path: str | Path, calls: int = 2000) -> float:
    """Median seconds of one decision at batch 1, onnxruntime on one thread."""
    session = onnx_session(path)
    obs = np.zeros((1, session.get_inputs()[0].shape[1]), np.float64)
    return median_time(lambda: session.run(None, {"obs": obs}), calls)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point (module docstring); exit 2 on a model that cannot be used."""
    ap = argparse.ArgumentParser(
        prog="python -m agents.export",
        description="Export a saved policy (.zip or pretrained:NAME) to ONNX, with its "
                    "observation normaliser and action clipping inside (docs/agents.md).")
    ap.add_argument("model", help="a saved model (.zip) or pretrained:NAME")
    ap.add_argument("--out", required=True, help="the ONNX file to write")
    ap.add_argument("--check", type=int, default=10_000,
                    help="observations of the parity check against SB3's predict")
    args = ap.parse_args(argv)
    if args.check < 1:
        ap.error(f"--check = {args.check} is not allowed: at least 1 observation")
    try:
        r = export(args.model, args.out, check=args.check)
    except PolicyError as e:  # ExportError among them
        print(f"error: {e}", file=sys.stderr)
        return 2
    res = r["residual"]
    print(f"wrote {r['out']}: {r['algo']} for {r['env_id']}"
          + (f", a residual on {res['base']} (scale {res['scale']}): onnx:{r['out']} runs "
             "the base beside it" if res else ""))
    print(f"parity with SB3's predict on {r['parity_n']} observations: max |diff| "
          f"{r['parity_max_abs']:.2e} (at most 1e-5 allowed)")
    print(f"one decision at batch 1, one thread: {r['latency_us']:.1f} us "
          f"({r['latency_us'] * 1e-6 / CONTROL_PERIOD_S:.2%} of the 20 ms control period)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
