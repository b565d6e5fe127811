"""Policies by name: baselines, saved SB3 models, and the models shipped in the repository.

A policy spec is a baseline name (``uncontrolled``, ``follow``, ``intercept``, ``oracle``
for landing; ``optimizer`` for take-off), a path to a saved SB3 model (``.zip``), or
``pretrained:NAME`` for ``agents/pretrained/NAME.zip``, or ``onnx:FILE`` for a policy
exported by ``agents.export`` (run by onnxruntime; a residual's base runs beside it). Every
policy here answers
``predict(obs, state, episode_start, deterministic) -> (actions, state)`` on a batch and
``reset(idx, info)`` when copies start a new episode.

A saved model travels with two files beside it (written by ``training.train``):
``NAME.json`` (algorithm, environment id, observation and action shapes) and
``NAME.norm.npz`` (the observation normaliser's mean, variance, clip and epsilon, as plain
arrays). Loading checks the environment id against the task it is asked to drive.
"""

from __future__ import annotations

import difflib
import json
from pathlib import Path
from typing import Any

import numpy as np

from envs import registry

PRETRAINED = Path(__file__).resolve().parent / "pretrained"
LANDING_BASELINES = ("uncontrolled", "follow", "intercept", "kalman", "oracle")
LANDING_IDS = registry.LANDING_IDS
TAKEOFF_BASELINES = ("optimizer",)
META_KEY = "maglaunch"  # the metadata entry of an exported ONNX file (agents.export)


class PolicyError(ValueError):
    """A policy spec or model file that cannot be used."""


class Normalizer:
    """Observation normalisation as SB3's ``VecNormalize`` does it, from plain arrays."""

    def __init__(self, mean: np.ndarray, var: np.ndarray, clip: float, epsilon: float):
        self.mean, self.var = np.asarray(mean, np.float64), np.asarray(var, np.float64)
        self.clip, self.epsilon = float(clip), float(epsilon)

    @classmethod
    def load(cls, path: str | Path, shape: tuple[int, ...] | None = None) -> Normalizer:
        """Statistics written by ``training.train`` (plain arrays, no pickles), checked."""
        from agents.model_files import ModelFileError, read_npz

        z = read_npz(path, "normaliser statistics")
        need = ("mean", "var", "clip_obs", "epsilon")
        missing = [k for k in need if k not in z]
        if missing:
            raise ModelFileError(f"normaliser statistics {str(path)!r} lack {missing}")
        mean, var = z["mean"], z["var"]
        bad = [k for k in need if z[k].dtype.kind not in "fi"
               or not np.all(np.isfinite(z[k]) | (k == "clip_obs"))]
        if bad or np.any(var < 0) or not float(z["clip_obs"]) > 0 or float(z["epsilon"]) < 0:
            raise ModelFileError(f"normaliser statistics {str(path)!r}: {bad or need} must be "
                                 "numbers, finite but for clip_obs (variance >= 0, clip_obs > "
                                 "0, epsilon >= 0)")
        if z["clip_obs"].shape != () or z["epsilon"].shape != () or mean.shape != var.shape \
                or (shape is not None and mean.shape != tuple(shape)):
            raise ModelFileError(f"normaliser statistics {str(path)!r}: mean {mean.shape} and "
                                 f"var {var.shape} must match the observation {shape}, clip_obs "
                                 "and epsilon be scalars")
        return cls(mean, var, float(z["clip_obs"]), float(z["epsilon"]))

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        out = (obs - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(out, -self.clip, self.clip).astype(np.float32)


class SB3Policy:
    """A saved SB3 model (PPO or SAC) with its observation normaliser, deterministic."""

    needs: tuple[str, ...] = ()

    def __init__(self, path: str | Path, env_id: str, observation_space: Any,
                 action_space: Any, name: str | None = None):
        from agents.model_files import load_model

        path = Path(path)
        if not path.is_file():
            raise PolicyError(f"policy model file {str(path)!r} does not exist")
        meta = read_metadata(path)
        if meta["env_id"] != env_id:
            raise PolicyError(f"policy {str(path)!r} was trained for {meta['env_id']!r} and "
                              f"cannot drive {env_id!r}")
        from stable_baselines3 import PPO, SAC

        algo = {"ppo": PPO, "sac": SAC}[meta["algo"]]
        self.model = load_model(path, algo, observation_space, action_space)
        norm = path.with_suffix(".norm.npz")
        self.normalizer = Normalizer.load(norm, observation_space.shape) \
            if norm.is_file() else None
        self.name = name or path.stem
        self.meta = meta

    def reset(self, idx: Any, info: dict[str, np.ndarray] | None = None) -> None:
        """Stateless: nothing to forget."""

    def predict(self, observation: np.ndarray, state: Any = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True
                ) -> tuple[np.ndarray, Any]:
        obs = np.asarray(observation, dtype=np.float64)
        if self.normalizer is not None:
            obs = self.normalizer(obs)
        action, _ = self.model.predict(obs.astype(np.float32), deterministic=deterministic)
        return action, None


def onnx_session(path: str | Path) -> Any:
    """An onnxruntime session on one thread for ``path`` (an error naming the file)."""
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    try:
        return ort.InferenceSession(str(path), sess_options=opts,
                                    providers=["CPUExecutionProvider"])
    except Exception as e:  # noqa: BLE001 - onnxruntime's own error types: the file is unusable
        reason = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise PolicyError(f"ONNX file {str(path)!r} cannot be loaded: {reason}") from None


def onnx_metadata(session: Any, path: str | Path) -> dict[str, Any]:
    """The maglaunch metadata an exported file carries, checked."""
    text = session.get_modelmeta().custom_metadata_map.get(META_KEY)
    where = f"ONNX file {str(path)!r}"
    if text is None:
        raise PolicyError(f"{where} was not written by agents.export: it has no "
                          f"{META_KEY!r} metadata")
    try:
        info = json.loads(text)
    except json.JSONDecodeError as e:
        raise PolicyError(f"{where}: its {META_KEY!r} metadata is not valid JSON: {e}") \
            from None
    if not isinstance(info, dict) or not isinstance(info.get("env_id"), str):
        raise PolicyError(f"{where}: its {META_KEY!r} metadata names no env_id")
    return info


class OnnxPolicy:
    """An exported policy run by onnxruntime on one thread; ``predict`` as SB3Policy's."""

    needs: tuple[str, ...] = ()

    def __init__(self, path: str | Path, env_id: str, observation_space: Any,
                 action_space: Any, name: str | None = None):
        path = Path(path)
        if not path.is_file():
            raise PolicyError(f"ONNX policy file {str(path)!r} does not exist")
        self.session = onnx_session(path)
        self.meta = onnx_metadata(self.session, path)
        if self.meta["env_id"] != env_id:
            raise PolicyError(f"policy {str(path)!r} was exported for {self.meta['env_id']!r} "
                              f"and cannot drive {env_id!r}")
        shapes = (self.meta.get("obs_dim"), self.meta.get("act_dim"))
        want = (observation_space.shape[0], action_space.shape[0])
        if shapes != want:
            raise PolicyError(f"policy {str(path)!r} maps observations of {shapes[0]} to "
                              f"actions of {shapes[1]}; {env_id} has {want[0]} and {want[1]}")
        self.name = name or path.stem

    def reset(self, idx: Any, info: dict[str, np.ndarray] | None = None) -> None:
        """Stateless: nothing to forget."""

    def predict(self, observation: np.ndarray, state: Any = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True
                ) -> tuple[np.ndarray, Any]:
        if not deterministic:
            raise PolicyError(f"policy {self.name!r} is an exported deterministic policy: "
                              "it has no stochastic mode")
        obs = np.ascontiguousarray(np.atleast_2d(observation), dtype=np.float64)
        (action,) = self.session.run(None, {"obs": obs})
        return action, None


def read_metadata(path: Path) -> dict[str, Any]:
    """A model's ``.json`` (written by ``training.train``), every field checked."""
    from agents.model_files import ModelFileError, read_json

    meta_path = path.with_suffix(".json")
    if not meta_path.is_file():
        raise PolicyError(f"policy {str(path)!r}: its metadata {meta_path.name} is missing "
                          "(models are saved by training.train)")
    meta = read_json(meta_path, "model metadata")
    where = f"model metadata {str(meta_path)!r}"
    if not isinstance(meta, dict):
        raise ModelFileError(f"{where} is a JSON {type(meta).__name__}, not an object")
    if not isinstance(meta.get("env_id"), str):
        raise ModelFileError(f"{where}: env_id = {meta.get('env_id')!r} must be a string")
    if meta.get("algo") not in ("ppo", "sac"):
        raise ModelFileError(f"{where}: algo = {meta.get('algo')!r} is not allowed: 'ppo' or "
                             "'sac'")
    res = meta.get("residual")
    if res is not None:
        if not isinstance(res, dict) or not set(res) <= {"base", "scale", "envelope",
                                                         "approach"}:
            raise ModelFileError(f"{where}: residual = {res!r} must be an object with keys "
                                 "base, scale and (optionally) envelope and approach")
        scale = res.get("scale")
        if not isinstance(res.get("base"), str) or isinstance(scale, bool) or \
                not isinstance(scale, (int, float)) or not 0 < scale <= 2 or \
                not isinstance(res.get("envelope", False), bool) or \
                res.get("approach", "correction") not in ("correction", "learned"):
            raise ModelFileError(f"{where}: residual = {res!r}: base must be a string, scale "
                                 "a number in (0, 2], envelope true or false, approach "
                                 "'correction' or 'learned'")
    return meta


def resolve_model_path(spec: str) -> Path:
    """The ``.zip`` behind ``pretrained:NAME`` or a path."""
    if spec.startswith("pretrained:"):
        name = spec.split(":", 1)[1]
        names = sorted(p.stem for p in PRETRAINED.glob("*.zip"))
        if name not in names:
            hint = difflib.get_close_matches(name, names, n=1)
            extra = f" Did you mean {hint[0]!r}?" if hint else ""
            raise PolicyError(f"policy {spec!r} is not allowed: the shipped models are "
                              f"{['pretrained:' + n for n in names]}.{extra}")
        return PRETRAINED / f"{name}.zip"
    return Path(spec)


def make_policy(spec: str, task: Any, env_id: str) -> Any:
    """A batched policy for ``task`` (a ``LandingTask`` or ``TakeoffTask``)."""
    if env_id in LANDING_IDS:
        from agents.landing_baselines import BASELINES

        if spec in BASELINES:
            policy = BASELINES[spec](task.cfg, task.num_envs)
            if "task" in policy.needs:
                policy.bind(task)
            return policy
        allowed = LANDING_BASELINES
    else:
        if spec == "optimizer":
            from agents.takeoff_optimizer import TakeoffOptimizer

            return TakeoffOptimizer(task.cfg)
        allowed = TAKEOFF_BASELINES
    if spec.endswith(".zip") or spec.startswith(("pretrained:", "onnx:")):
        if spec.startswith("onnx:"):
            learned = OnnxPolicy(spec.split(":", 1)[1], env_id, task.single_observation_space,
                                 task.single_action_space, name=spec)
        else:
            learned = SB3Policy(resolve_model_path(spec), env_id,
                                task.single_observation_space, task.single_action_space,
                                name=spec)
        res = learned.meta.get("residual")
        if res is None:
            return learned
        from agents.residual import ResidualPolicy

        return ResidualPolicy(make_base(res["base"], task, env_id), learned,
                              float(res["scale"]), name=spec,
                              envelope=bool(res.get("envelope", False)),
                              approach=res.get("approach", "correction"))
    if spec == "hindsight":
        raise PolicyError("policy 'hindsight' is not allowed here: it searches each episode "
                          "anew (agents.hindsight.run_hindsight), a policy of "
                          "evaluation.evaluate on Landing-v1, not one that acts step by step")
    hint = difflib.get_close_matches(spec, list(allowed), n=1)
    extra = f" Did you mean {hint[0]!r}?" if hint else ""
    raise PolicyError(f"policy {spec!r} is not allowed for {env_id}: choose a baseline "
                      f"{list(allowed)}, a saved model '.zip', 'pretrained:NAME' or an exported "
                      f"'onnx:FILE'.{extra}")


def observation_config(spec: Any, env_id: str, config: dict[str, Any] | None
                       ) -> dict[str, Any] | None:
    """The task ``config`` that gives the learned policy ``spec`` the observation it was made on.

    A Landing-v1 model trained with ``observation.telemetry_history = k`` maps ``17 + 5 k``
    observations, with ``observation.guidance`` 4 more; its width (the ``.json``'s
    ``observation_shape``, an ONNX file's ``obs_dim``) sets both in the evaluation's task.
    Baselines and other tasks: ``config`` as it is. A ``config`` that sets them otherwise
    raises :class:`PolicyError`.
    """
    from envs.landing import observation_of_width
    from envs.registry import LANDING_V1

    if env_id != LANDING_V1 or not isinstance(spec, str) or not (
            spec.endswith(".zip") or spec.startswith(("pretrained:", "onnx:"))):
        return config
    if spec.startswith("onnx:"):
        path = Path(spec.split(":", 1)[1])
        if not path.is_file():
            raise PolicyError(f"ONNX policy file {str(path)!r} does not exist")
        width = onnx_metadata(onnx_session(path), path).get("obs_dim")
    else:
        path = resolve_model_path(spec)
        if not path.is_file():
            raise PolicyError(f"policy model file {str(path)!r} does not exist")
        width = (read_metadata(path).get("observation_shape") or [None])[0]
    if not isinstance(width, int):
        return config
    want = observation_of_width(width)
    obs = dict((config or {}).get("observation") or {})
    have = {"telemetry_history": obs.get("telemetry_history", 0),
            "guidance": obs.get("guidance", False)}
    if have == want:
        return config
    clash = [k for k in want if k in obs and obs[k] != want[k]]
    if clash:
        raise PolicyError(f"policy {spec!r} maps {width} observations (observation."
                          f"{clash[0]} = {want[clash[0]]}); the task config sets observation."
                          f"{clash[0]} = {obs[clash[0]]}")
    return {**(config or {}), "observation": {**obs, **want}}


def make_base(spec: str, task: Any, env_id: str) -> Any:
    """A deployable baseline to add residual corrections to (privileged ones are refused)."""
    if env_id not in LANDING_IDS or spec not in LANDING_BASELINES:
        raise PolicyError(f"residual base {spec!r} is not allowed for {env_id}: residual "
                          f"learning runs on a landing baseline {list(LANDING_BASELINES)}")
    base = make_policy(spec, task, env_id)
    if base.needs:
        raise PolicyError(f"residual base {spec!r} is not allowed: it needs privileged inputs "
                          f"{base.needs}; choose a deployable baseline such as 'intercept'")
    return base
