"""The take-off baseline: solve each context from scratch with a numerical optimiser.

For every context the optimiser searches the three settings (UAV thrust, UAV pitch on the
platform, motor force; the task's actions in [-1, 1]) for the largest take-off reward, by
simulating candidate take-offs: a coarse grid, then ``rounds`` of finer grids centred on
the best point so far (pattern search with a shrinking step). All candidates of all
contexts of a round run as one batch of the take-off task, so the cost per context is the
batch's wall time over the number of contexts.
"""

from __future__ import annotations

import itertools
import time
from typing import Any

import numpy as np

from envs.takeoff import CTX_OFFSET, CTX_SCALE, TakeoffConfig, TakeoffTask


class TakeoffOptimizer:
    """Per-context grid and pattern search over the take-off settings."""

    name = "optimizer"
    needs: tuple[str, ...] = ()

    def __init__(self, config: TakeoffConfig, grid: int = 5, rounds: int = 3,
                 shrink: float = 0.4):
        self.cfg = config
        self.grid, self.rounds, self.shrink = grid, rounds, shrink
        self.last_cost_s = float("nan")
        self.last_objective: np.ndarray | None = None

    def reset(self, idx: Any, info: Any = None) -> None:
        """Stateless between contexts."""

    def solve(self, contexts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Best actions ``(K, 3)`` and their rewards ``(K,)`` for contexts ``(K, 4)``."""
        t0 = time.perf_counter()
        contexts = np.atleast_2d(np.asarray(contexts, dtype=float))
        k = contexts.shape[0]
        axis = np.linspace(-1.0, 1.0, self.grid)
        cand = np.array(list(itertools.product(axis, axis, axis)))  # (G, 3)
        best_a = np.zeros((k, 3))
        best_r = np.full(k, -np.inf)
        step = 2.0 / (self.grid - 1)
        centres = None
        for r in range(self.rounds + 1):
            if r == 0:
                acts = np.broadcast_to(cand, (k, *cand.shape))
            else:
                step *= self.shrink
                local = np.array(list(itertools.product((-1, 0, 1), repeat=3))) * step
                acts = np.clip(centres[:, None, :] + local[None], -1.0, 1.0)
            g = acts.shape[1]
            rew = self._evaluate(np.repeat(contexts, g, axis=0), acts.reshape(-1, 3))
            rew = rew.reshape(k, g)
            j = np.argmax(rew, axis=1)
            better = rew[np.arange(k), j] > best_r
            best_r = np.where(better, rew[np.arange(k), j], best_r)
            best_a = np.where(better[:, None], acts[np.arange(k), j], best_a)
            centres = best_a
        self.last_cost_s = (time.perf_counter() - t0) / k
        self.last_objective = best_r
        return best_a, best_r

    def _evaluate(self, contexts: np.ndarray, actions: np.ndarray) -> np.ndarray:
        task = TakeoffTask(len(contexts), "default", _as_overrides(self.cfg))
        task.context[:] = contexts
        _, reward, *_ = task.step(actions)
        return reward

    def predict(self, observation: np.ndarray, state: Any = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True
                ) -> tuple[np.ndarray, Any]:
        obs = np.atleast_2d(np.asarray(observation, dtype=np.float64))
        contexts = obs * CTX_SCALE + CTX_OFFSET
        actions, _ = self.solve(contexts)
        return actions.astype(np.float32), None


def _as_overrides(cfg: TakeoffConfig) -> dict[str, Any]:
    from envs.config import as_dict

    return as_dict(cfg)
