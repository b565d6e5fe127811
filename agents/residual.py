"""Residual policies: a classical baseline's action plus a learned, bounded correction.

Residual policy learning (Silver et al. 2018, Johannink et al. 2019): the learner does not
start from nothing but from a controller that already works, and learns only what that
controller gets wrong. With ``scale`` the largest correction in action units, the action sent
to the environment is

    ``a = clip(a_base(obs) + scale * clip(a_learned(obs), -1, 1), -1, 1)``.

With ``approach="learned"`` (and ``envelope=True``, which it needs) the base's approach
command is not used: before capture the learned action is the whole command (``scale`` 1),
within the base's envelope; after capture the base's braking command drives the cart. This
is the "from scratch" learner of issue 22: it must find, place and match the UAV alone,
and a separate, fixed braking program (the baselines' hold-until-latched, then brake
within the track) lands it, as an automatic rollout brake does on a runway.

With ``envelope=True`` the clip is to the base's own envelope for that step instead of the
whole action box (``LandingController.envelope``): for ``intercept`` the speeds from which
the cart can still stop before either track end, and after capture none (the base brakes
alone). The correction then cannot drive the cart off the track or keep it from stopping,
two ways a learned correction lost return without a gain elsewhere (docs/agents.md).

The baseline keeps its own per-copy memory (filters, clock); it sees exactly the observations
the learner sees and is told when copies start a new episode, with their reset ``info``
(``kalman`` learns its sensors' noise from it). A learned action of zero gives
the baseline back unchanged, and SB3 initialises its action head near zero, so training
starts from the baseline's performance.

:class:`ResidualVecEnv` applies this inside training (an SB3 ``VecEnvWrapper`` directly on
the maglaunch SB3 face, under ``VecMonitor``/``VecNormalize``); :class:`ResidualPolicy` does
the same at evaluation for a saved model whose metadata names a residual base.
"""

from __future__ import annotations

from typing import Any

import numpy as np

STATE_PREFIX = "residual."


APPROACHES = ("correction", "learned")


def check_approach(approach: str, scale: float, envelope: bool) -> None:
    """``approach`` (:data:`APPROACHES`) with its scale and envelope, or ``ValueError``."""
    if approach not in APPROACHES:
        raise ValueError(f"residual.approach = {approach!r} is not allowed: choose "
                         f"{list(APPROACHES)}")
    if approach == "learned" and (scale != 1.0 or not envelope):
        raise ValueError(f"residual.approach = 'learned' needs residual.scale = 1 and "
                         f"residual.envelope = true (the base brakes after capture), not "
                         f"scale = {scale}, envelope = {envelope}")


def combine(base_action: np.ndarray, learned_action: np.ndarray, scale: float,
            lo: Any = -1.0, hi: Any = 1.0, approach: str = "correction") -> np.ndarray:
    """Baseline action plus the bounded learned correction, within ``[lo, hi]``.

    ``approach="learned"``: the learned action alone, within ``[lo, hi]``.
    """
    a = scale * np.clip(np.asarray(learned_action, np.float64), -1.0, 1.0)
    if approach == "correction":
        a = np.asarray(base_action, np.float64) + a
    return np.clip(np.clip(a, lo, hi), -1.0, 1.0).astype(np.float32)


def base_envelope(base: Any, envelope: bool) -> tuple[Any, Any]:
    """``(lo, hi)`` of the base's last command, or the action box without ``envelope``."""
    if not envelope:
        return -1.0, 1.0
    return base.action_lo, base.action_hi


def _sb3_wrapper() -> type:
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class ResidualVecEnv(VecEnvWrapper):
        """The learner's action becomes a correction to ``base``'s (training side).

        ``base``: the baseline policy on ``venv``'s task (``agents.policies.make_base``).
        """

        def __init__(self, venv: Any, base: Any, scale: float, envelope: bool = False,
                     approach: str = "correction"):
            super().__init__(venv)
            if not 0.0 < scale <= 2.0:
                raise ValueError(f"residual.scale = {scale} is not allowed: must be in (0, 2]")
            check_approach(approach, scale, envelope)
            self.scale, self.envelope = float(scale), bool(envelope)
            self.approach = approach
            self.base = base
            self.base_action = np.zeros((venv.num_envs, *venv.action_space.shape), np.float32)

        def reset(self) -> Any:
            obs = self.venv.reset()
            self._restart(np.arange(self.num_envs))
            self.base_action, _ = self.base.predict(obs)
            return obs

        def _restart(self, idx: np.ndarray) -> None:
            """The base forgets copies ``idx`` and learns their new episodes' reset info."""
            task = getattr(self.venv, "task", None)
            self.base.reset(idx, None if task is None else task.reset_info(idx))

        def step_async(self, actions: np.ndarray) -> None:
            self.venv.step_async(combine(self.base_action, actions, self.scale,
                                         *base_envelope(self.base, self.envelope),
                                         approach=self.approach))

        def step_wait(self) -> Any:
            obs, rew, done, infos = self.venv.step_wait()
            if np.any(done):
                self._restart(np.flatnonzero(done))
            self.base_action, _ = self.base.predict(obs)
            return obs, rew, done, infos

        def state_dict(self) -> dict[str, np.ndarray]:
            """The base controller's declared state and its last action (checkpoints)."""
            out = {f"{STATE_PREFIX}{k}": v for k, v in self.base.state_dict().items()}
            out[f"{STATE_PREFIX}base_action"] = np.array(self.base_action)
            return out

        def load_state_dict(self, arrays: dict[str, np.ndarray]) -> None:
            """Restore :meth:`state_dict` (a checkpoint's arrays, other keys ignored)."""
            mine = {k[len(STATE_PREFIX):]: v for k, v in arrays.items()
                    if k.startswith(STATE_PREFIX)}
            self.base_action = np.array(mine.pop("base_action"), dtype=np.float32)
            self.base.load_state_dict(mine)

    return ResidualVecEnv


def ResidualVecEnv(venv: Any, base: Any, scale: float,  # noqa: N802
                   envelope: bool = False, approach: str = "correction") -> Any:
    """The residual wrapper over a maglaunch SB3 face (SB3 imported lazily).

    ``base``: the baseline policy on ``venv``'s task (``agents.policies.make_base``).
    """
    return _sb3_wrapper()(venv, base, scale, envelope, approach)


class ResidualPolicy:
    """A learned correction on a baseline (evaluation side); same ``predict`` interface."""

    needs: tuple[str, ...] = ()

    def __init__(self, base: Any, learned: Any, scale: float, name: str | None = None,
                 envelope: bool = False, approach: str = "correction"):
        check_approach(approach, float(scale), bool(envelope))
        self.base, self.learned, self.scale = base, learned, float(scale)
        self.envelope, self.approach = bool(envelope), approach
        self.name = name or getattr(learned, "name", "residual")

    def reset(self, idx: Any, info: dict[str, np.ndarray] | None = None) -> None:
        self.base.reset(idx, info)
        self.learned.reset(idx, info)

    def predict(self, observation: np.ndarray, state: Any = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True
                ) -> tuple[np.ndarray, Any]:
        a_base, _ = self.base.predict(observation, episode_start=episode_start)
        a_learned, _ = self.learned.predict(observation, episode_start=episode_start,
                                            deterministic=deterministic)
        return combine(a_base, a_learned, self.scale,
                       *base_envelope(self.base, self.envelope), approach=self.approach), None
