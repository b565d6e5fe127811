"""Training configuration: YAML into typed dataclasses, unknown keys rejected.

Algorithm hyperparameters (``algo_kwargs``, ``policy``) are kept apart from the environment
(``env``). Example: ``configs/landing_ppo.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from envs.config import ConfigError, as_dict, build, field_range, load_yaml_text, read_yaml
from envs.registry import ENV_IDS, LANDING_V0

PPO_KEYS = ("learning_rate", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda",
            "clip_range", "ent_coef", "vf_coef", "max_grad_norm", "target_kl", "use_sde",
            "sde_sample_freq")
SAC_KEYS = ("learning_rate", "buffer_size", "learning_starts", "batch_size", "tau", "gamma",
            "train_freq", "gradient_steps", "ent_coef", "target_update_interval",
            "target_entropy", "use_sde", "sde_sample_freq",
            "actor_warmup_steps", "actor_lr_factor")  # the last two: agents.sac


@dataclass(frozen=True)
class EnvSection:
    """Which environment, how many copies, and its keyword arguments."""

    id: Literal[ENV_IDS] = LANDING_V0
    num_envs: int = field_range(1, 65536, default=1024)
    kwargs: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class NormalizeSection:
    """SB3 ``VecNormalize`` settings (statistics saved as plain arrays)."""

    obs: bool = True
    reward: bool = True
    clip_obs: float = field_range(0.1, 1e6, default=10.0)
    clip_reward: float = field_range(0.1, 1e6, default=10.0)


@dataclass(frozen=True)
class PolicySection:
    """Network of the policy (and critic)."""

    net_arch: tuple[int, ...] = (64, 64)
    activation: Literal["tanh", "relu"] = "tanh"
    log_std_init: float | None = field_range(-5.0, 2.0, default=None)


@dataclass(frozen=True)
class EvalSection:
    """Periodic evaluation that picks ``best_model.zip``."""

    every: int = field_range(1, 10**10, default=100_000)
    scenario: str = "random:123:64"
    episodes_per_scenario: int = field_range(1, 1000, default=1)
    seed: int = field_range(0, 2**31 - 1, default=10_000)


@dataclass(frozen=True)
class PretrainSection:
    """Behaviour cloning of a baseline before RL (``expert: null`` = learn from scratch)."""

    expert: str | None = None
    steps: int = field_range(1, 10**9, default=262_144)
    epochs: int = field_range(1, 1000, default=10)
    batch_size: int = field_range(1, 10**6, default=1024)
    learning_rate: float = field_range(1e-6, 1.0, default=1e-3)


@dataclass(frozen=True)
class ResidualSection:
    """Residual learning on a baseline (``base: null`` = the policy acts alone).

    The action sent to the environment is ``clip(base + scale * learned, -1, 1)``
    (``agents.residual``); ``scale`` is the largest correction in action units.
    ``envelope: true`` clips it to the base's envelope instead: for ``intercept`` within the
    track's braking limits, and no correction after capture. ``approach: learned`` (with
    ``scale: 1`` and ``envelope: true``): the learner commands the whole approach alone and
    the base only brakes after capture (the from-scratch configs).
    """

    base: str | None = None
    scale: float = field_range(1e-3, 2.0, default=0.2)
    envelope: bool = False
    approach: Literal["correction", "learned"] = "correction"

    def __post_init__(self) -> None:
        if self.approach == "learned":
            from agents.residual import check_approach

            try:
                check_approach(self.approach, self.scale, self.envelope)
            except ValueError as e:
                raise ConfigError(str(e)) from None


@dataclass(frozen=True)
class TrainConfig:
    """A training run."""

    algo: Literal["ppo", "sac"]
    env: EnvSection = field(default_factory=EnvSection)
    seed: int = field_range(0, 2**31 - 1, default=0)
    total_timesteps: int = field_range(1, 10**11, default=200_000)
    checkpoint_every: int = field_range(1, 10**11, default=100_000)
    normalize: NormalizeSection = field(default_factory=NormalizeSection)
    policy: PolicySection = field(default_factory=PolicySection)
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    eval: EvalSection = field(default_factory=EvalSection)
    pretrain: PretrainSection = field(default_factory=PretrainSection)
    residual: ResidualSection = field(default_factory=ResidualSection)
    torch_threads: int = field_range(1, 64, default=1)
    description: str = ""

    def __post_init__(self) -> None:
        if self.residual.base is not None and self.pretrain.expert is not None:
            raise ConfigError(f"pretrain.expert = {self.pretrain.expert!r} together with "
                              f"residual.base = {self.residual.base!r} is not allowed: a "
                              "residual policy starts from its base already; set one of them")
        allowed = PPO_KEYS if self.algo == "ppo" else SAC_KEYS
        for key in self.algo_kwargs:
            if key not in allowed:
                import difflib

                hint = difflib.get_close_matches(key, list(allowed), n=1)
                extra = f" Did you mean {hint[0]!r}?" if hint else ""
                raise ConfigError(f"unknown config key algo_kwargs.{key!r} for {self.algo}: "
                                  f"allowed keys are {list(allowed)}.{extra}")


def parse_sets(items: list[str]) -> dict[str, Any]:
    """``--set KEY=VALUE`` arguments as overrides (each value read as YAML).

    Raises ``ConfigError`` naming the item: no ``=`` or no key, or a value that is not
    valid YAML (its line and column).
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--set {item!r} is not allowed: give KEY=VALUE, e.g. "
                              "eval.every=4096")
        out[key] = load_yaml_text(value, f"--set {key}")
    return out


def load_train_config(path: str | Path, overrides: dict[str, Any] | None = None) -> TrainConfig:
    """Read a training config (unknown keys fail) and apply command-line overrides."""
    data = read_yaml(path)
    for key, value in (overrides or {}).items():
        node = data
        parts = key.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = value
    return build(TrainConfig, data, "")


def to_dict(cfg: TrainConfig) -> dict[str, Any]:
    """The resolved config as plain data (for ``config.yaml``)."""
    return as_dict(cfg)
