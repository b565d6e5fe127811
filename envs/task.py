"""The batched task contract: what every face (``envs.faces``, ``envs.sb3``) relies on.

A *task* steps N copies as arrays and knows nothing of Gymnasium's API
(``envs.landing.LandingTask``, ``envs.takeoff.TakeoffTask``). :class:`Task` holds the
contract in code: the attributes a face reads, the methods it calls (abstract where each
task has its own), and the parts every task shares (seeds, recording, frames). A task is
:class:`~envs.physics.stateful.Stateful`: its ``STATE`` and ``PARTS`` are what a
checkpoint keeps of it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from envs.physics import LauncherSim
from envs.physics.stateful import Stateful
from envs.recording import TrajectoryRecorder, frame_sample, reaction_force_f

RENDER_MODES = ("rgb_array",)


def check_render_mode(render_mode: str | None) -> None:
    """Raise unless ``render_mode`` is ``None`` or one of :data:`RENDER_MODES`."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode = {render_mode!r} is not allowed: use None or one of "
                         f"{list(RENDER_MODES)}")


class Task(Stateful, ABC):
    """N episodes of one task stepped together; see the module docstring.

    Subclasses set ``sim`` (the :class:`~envs.physics.LauncherSim` of the N copies),
    ``single_observation_space``, ``single_action_space`` and ``metadata``, and implement the
    abstract methods. ``reset`` and ``step`` take and return arrays over copies:

    - ``reset(idx, seeds, options) -> obs[idx]``: ``seeds`` a list of ints (or ``None``
      items: that copy continues its own stream from its previous episode) or ``None``;
    - ``step(actions) -> (obs, reward, terminated, truncated, info)`` for all copies, no
      autoreset, ``info`` a dict of per-copy arrays;
    - ``episode_metrics(idx)``: the metrics (``docs/envs.md``) of copies whose episode ended.
    """

    STATE: ClassVar[tuple[str, ...]] = ("keys", "_keys_set")
    PARTS: ClassVar[tuple[str, ...]] = ("sim",)
    TRANSIENT: ClassVar[tuple[str, ...]] = ("recorder", "_renderer")

    sim: LauncherSim
    single_observation_space: spaces.Box
    single_action_space: spaces.Box
    metadata: dict[str, Any]

    def __init__(self, num_envs: int, render_mode: str | None):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or \
                num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r} is not allowed: must be an int >= 1")
        check_render_mode(render_mode)
        self.num_envs = n = int(num_envs)
        self.render_mode = render_mode
        self.keys = np.zeros(n, dtype=np.uint64)  # every copy's episode key (envs.rng)
        self._keys_set = np.zeros(n, dtype=bool)
        self.recorder: TrajectoryRecorder | None = None
        self._renderer: Any = None

    # ---- the contract ---------------------------------------------------------------------
    @abstractmethod
    def reset(self, idx: np.ndarray, seeds: list[int | None] | None,
              options: dict[str, Any] | None) -> np.ndarray:
        """Start new episodes of copies ``idx``; their first observations."""

    @abstractmethod
    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        """Advance every copy by one control period (no autoreset)."""

    @abstractmethod
    def episode_metrics(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        """The metrics of copies ``idx``, whose episode has just ended."""

    @abstractmethod
    def resolved_config(self) -> dict[str, Any]:
        """Every task setting, defaults filled in (a run folder's ``task.yaml``)."""

    @abstractmethod
    def scene(self) -> dict[str, Any]:
        """The drawable geometry of this task (``envs.scene``)."""

    @abstractmethod
    def action_names(self) -> tuple[str, ...]:
        """The recorded action columns (``docs/replay.md``)."""

    @abstractmethod
    def frame_time(self, i: int) -> float:
        """The time shown on copy ``i``'s frame [s]."""

    def reset_info(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        """The ``info`` of a reset of copies ``idx`` (per-copy arrays; none by default)."""
        return {}

    # ---- shared ---------------------------------------------------------------------------
    def keys_unset(self, idx: Any) -> bool:
        """Whether any of these copies never received a seed."""
        return bool(np.any(~self._keys_set[idx]))

    def render_frame(self, i: int = 0) -> np.ndarray:
        """An RGB frame ``(400, 640, 3)`` of copy ``i`` now (``render_mode="rgb_array"``)."""
        from envs.render import FrameRenderer

        if self._renderer is None:
            self._renderer = FrameRenderer(self.scene())
        sample = frame_sample(self.sim, i, reaction_force_f(self.sim))
        sample["t"] = self.frame_time(i)
        return self._renderer.render(sample)

    def record(self, meta: dict[str, Any] | None = None, keep: bool = True
               ) -> TrajectoryRecorder:
        """Record every copy's episodes from the next reset on (``docs/replay.md``).

        One sample per control step; returns the recorder (``recorder.finished`` holds the
        completed episodes when ``keep``, ``recorder.episode(i)`` copy i's current one).
        """
        self.recorder = TrajectoryRecorder(self.sim, self.action_names(), {
            "source": "environment", "env_id": self.env_id, "scene": self.scene(),
            **(meta or {})}, keep=keep)
        return self.recorder
