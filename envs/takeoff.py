"""MagLaunch/Takeoff-v0: choose the launch settings for the shortest safe take-off.

A contextual bandit: one decision per episode. One batched implementation
(:class:`TakeoffTask`) behind :class:`TakeoffEnv`, :class:`TakeoffVecEnv` and the SB3 face.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from envs import registry
from envs import rng as rngs
from envs.config import (
    ConfigError,
    as_dict,
    check_reset_options,
    field_range,
    load_config,
    reset_option,
)
from envs.faces import BatchVectorEnv, SingleEnv, check_actions
from envs.physics import LauncherSim, Phase, load_params, rest_state
from envs.physics import quantities as qty
from envs.physics.state import CART_VX, CART_X, UAV_VEL
from envs.scene import scene_description
from envs.task import RENDER_MODES, Task

CONTEXT_NAMES = ("uav_mass_kg", "wind_along_mps", "track_length_m", "motor_force_limit_N")
CTX_OFFSET = np.array([1.5, 0.0, 60.0, 100.0])
CTX_SCALE = np.array([0.2, 5.0, 60.0, 80.0])
ACTION_NAMES = ("thrust_N", "pitch_rad", "motor_force_N")
REWARD_TERMS = ("run_length", "load_factor", "no_liftoff", "sink", "box_contact", "crash")
#: in this order of precedence: a take-off with several faults is named by the first
FAILURES = ("no_liftoff", "crashed", "box_contact", "sank")
METRICS = ("success", "failure_reason", "liftoff_time_s", "liftoff_speed_mps",
           "liftoff_distance_m", "peak_load_factor", "min_clearance_m", "sinks", "crashed",
           "return",
           "thrust_N", "pitch_rad", "motor_force_N", "scenario")
#: P2's three simulations as contexts (1.5 kg, calm, track long enough, 60 N)
PAPER_CONTEXTS = np.array([[1.5, 0.0, 250.0, 60.0]] * 3)


@dataclass(frozen=True)
class ActionRanges:
    """What the actions in [-1, 1] map to."""

    thrust_N: tuple[float, float] = field_range(0.0, 50.0)
    pitch_rad: tuple[float, float] = field_range(-0.2, 0.3)
    motor_force_N: tuple[float, float] = field_range(0.0, 1000.0)


@dataclass(frozen=True)
class ContextRanges:
    """The context distribution (uniform)."""

    uav_mass_kg: tuple[float, float] = field_range(0.5, 5.0)
    wind_along_mps: tuple[float, float] = field_range(-15.0, 15.0)
    track_length_m: tuple[float, float] = field_range(1.0, 1000.0)
    motor_force_limit_N: tuple[float, float] = field_range(1.0, 1000.0)


@dataclass(frozen=True)
class TakeoffReward:
    """Weights (documented in :class:`TakeoffEnv`)."""

    run_length: float = field_range(0.0, 1e3)
    load_factor: float = field_range(0.0, 1e3)
    no_liftoff: float = field_range(0.0, 1e4)
    sink: float = field_range(0.0, 1e4)
    box_contact: float = field_range(0.0, 1e4)
    crash: float = field_range(0.0, 1e4)


@dataclass(frozen=True)
class TakeoffConfig:
    """Everything the take-off task needs besides the context source."""

    physics: str
    physics_dt_s: float = field_range(1e-5, 0.1)
    control_period_s: float = field_range(1e-4, 1.0)
    after_liftoff_s: float = field_range(0.1, 30.0)
    max_run_s: float = field_range(0.5, 120.0)
    action: ActionRanges
    context: ContextRanges
    reward: TakeoffReward


class TakeoffTask(Task):
    """N take-off decisions simulated as one batch."""

    STATE = (*Task.STATE, "context", "context_idx")
    TRANSIENT = (*Task.TRANSIENT, "last")  # the last step's results, for its metrics

    def __init__(self, num_envs: int = 1, scenario: str = "default",
                 config: str | Path | dict[str, Any] | None = None,
                 render_mode: str | None = None):
        super().__init__(num_envs, render_mode)
        self.cfg = cfg = load_config(TakeoffConfig, "takeoff", config)
        self.env_id = registry.TAKEOFF_V0
        n = self.num_envs
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            self.params = load_params(cfg.physics, {
                "numerics.dt_s": cfg.physics_dt_s,
                "numerics.control_period_s": cfg.control_period_s,
                "motor.force_limit_N": 180.0})
        self.contexts = self._contexts(scenario)
        self.scenario = scenario
        self.sim = LauncherSim(self.params, n)
        self.context = np.zeros((n, len(CONTEXT_NAMES)))
        self.context_idx = np.full(n, -1)
        self.last: dict[str, np.ndarray] = {}
        self.single_observation_space = spaces.Box(-10.0, 10.0, (len(CONTEXT_NAMES),), np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (len(ACTION_NAMES),), np.float32)
        self.metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}

    def scene(self) -> dict[str, Any]:
        """The drawable geometry of this task (``envs.scene``): the longest track drawn."""
        length = max(float(self.cfg.context.track_length_m[1]),
                     float(np.max(self.contexts[:, 2], initial=0.0)) if self.contexts is not
                     None else 0.0)
        return scene_description(self.params, length, (0.0, length))

    def action_names(self) -> tuple[str, ...]:
        """The chosen settings in physical units (one sample per control period)."""
        return ACTION_NAMES

    def frame_time(self, i: int) -> float:
        """The simulated time: 0 after reset, the take-off's end after the step."""
        return float(self.sim.t[i])

    def _contexts(self, scenario: str) -> np.ndarray | None:
        """Fixed contexts of a named set, or ``None`` for draws from the ranges."""
        if scenario == "default":
            return None
        if scenario == "paper":
            return PAPER_CONTEXTS.copy()
        if isinstance(scenario, str) and scenario.startswith("random:"):
            parts = scenario.split(":")
            try:
                seed, k = int(parts[1]), int(parts[2])
                if len(parts) != 3 or seed < 0 or k < 1:
                    raise ValueError
            except (ValueError, IndexError):
                raise ConfigError(f"scenario = {scenario!r} is not allowed: 'random:SEED:N' with "
                                  "SEED >= 0, N >= 1") from None
            rng = np.random.default_rng(seed)
            return np.stack([rng.uniform(*getattr(self.cfg.context, c), k)
                             for c in CONTEXT_NAMES], axis=1)
        raise ConfigError(f"scenario = {scenario!r} is not allowed for Takeoff-v0: choose "
                          "'default', 'paper' or 'random:SEED:N'")

    def reset(self, idx: np.ndarray, seeds: list[int | None] | None,
              options: dict[str, Any] | None) -> np.ndarray:
        """Draw (or pick) the contexts of copies ``idx``; returns their observations."""
        idx = np.asarray(idx, dtype=int)
        keys = rngs.reseed(self.keys, self._keys_set, idx, seeds)
        u = rngs.uniform(rngs.derive(keys, 2), np.zeros(idx.size, dtype=np.uint64),
                         len(CONTEXT_NAMES) + 1)
        check_reset_options(options, ("scenario_index",))
        pick = reset_option(options, "scenario_index", idx.size)
        if self.contexts is None:
            if pick is not None:
                raise ValueError("options['scenario_index'] is not allowed with scenario "
                                 "'default' (contexts are drawn)")
            lo = np.array([getattr(self.cfg.context, c)[0] for c in CONTEXT_NAMES])
            hi = np.array([getattr(self.cfg.context, c)[1] for c in CONTEXT_NAMES])
            ctx = lo + u[:-1].T * (hi - lo)
            self.context_idx[idx] = -1
        else:
            k = len(self.contexts)
            if pick is None:
                pick = np.minimum((u[-1] * k).astype(int), k - 1)
            elif np.any((pick < 0) | (pick >= k)):
                raise ValueError(f"options['scenario_index'] = {pick} is not allowed: must lie "
                                 f"in [0, {k - 1}]")
            ctx = self.contexts[pick]
            self.context_idx[idx] = pick
        self.context[idx] = ctx
        return self._obs(idx)

    def _obs(self, idx: Any) -> np.ndarray:
        return ((self.context[idx] - CTX_OFFSET) / CTX_SCALE).astype(np.float32)

    def actions_to_settings(self, actions: np.ndarray) -> dict[str, np.ndarray]:
        """Physical settings of (clipped) actions ``(N, 3)``."""
        out = {}
        for j, name in enumerate(ACTION_NAMES):
            lo, hi = getattr(self.cfg.action, name)
            out[name] = lo + 0.5 * (actions[:, j] + 1.0) * (hi - lo)
        out["motor_force_N"] = np.minimum(out["motor_force_N"], self.context[:, 3])
        return out

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        """Simulate every copy's take-off with its chosen settings (one-step episodes)."""
        n = self.num_envs
        space = self.single_action_space
        a = check_actions(actions, (n, *space.shape), space.low, space.high)
        res = self.simulate(self.actions_to_settings(a), self.context)
        w = self.cfg.reward
        terms = {
            "run_length": -w.run_length * res["run_m"] / 100.0,
            "load_factor": -w.load_factor * np.maximum(res["peak_load_factor"] - 1.0, 0.0),
            "no_liftoff": np.where(res["no_liftoff"], -w.no_liftoff, 0.0),
            "sink": np.where(res["sinks"], -w.sink, 0.0),
            "box_contact": np.where(res["box_contact"], -w.box_contact, 0.0),
            "crash": np.where(res["crashed"], -w.crash, 0.0),
        }
        reward = sum(terms.values())
        res["return"] = reward
        self.last = res
        obs = self._obs(slice(None))
        done = np.ones(n, dtype=bool)
        return obs, reward, done, np.zeros(n, dtype=bool), {"reward_terms": terms}

    def simulate(self, settings: dict[str, np.ndarray], context: np.ndarray) -> dict[str, Any]:
        """Take-offs of all copies: motor force until lift-off, then braking.

        Runs until every copy is ``after_liftoff_s`` past lift-off, has failed to lift off
        within its usable track (or ``max_run_s``), and returns per-copy results.
        """
        cfg, sim, n = self.cfg, self.sim, self.num_envs
        sim.set_params(np.arange(n), {
            "uav.thrust_N": settings["thrust_N"], "uav.mount_pitch_rad": settings["pitch_rad"],
            "uav.mass_kg": context[:, 0], "motor.force_limit_N": context[:, 3]})
        rec = self.recorder
        if rec is not None:
            rec.finish()
        sim.set_state(rest_state(sim.model, 0.0, loaded=True), Phase.ATTACHED)
        wind = np.zeros((3, n))
        wind[0] = context[:, 1]
        if rec is not None:
            rec.start(None, [{"scenario": "drawn" if k < 0 else f"{self.scenario}#{k}",
                              "context": dict(zip(CONTEXT_NAMES, map(float, c), strict=True))}
                             for k, c in zip(self.context_idx, context, strict=True)], wind)
            acts = np.stack([settings[a] for a in ACTION_NAMES], axis=1)
        limit = context[:, 3]
        track = context[:, 2]
        g = self.params.environment.gravity_mps2
        chunk = self.params.substeps
        dt = cfg.control_period_s
        ev = sim.events
        no_lift = np.zeros(n, dtype=bool)
        active = np.ones(n, dtype=bool)
        peak_n = np.zeros(n)
        h_lo = np.full(n, np.nan)
        min_h = np.full(n, np.inf)
        min_clear = np.full(n, np.inf)
        v_prev = sim.state[UAV_VEL].copy()
        t_end = cfg.max_run_s + cfg.after_liftoff_s
        while active.any() and sim.t[0] < t_end:
            attached = sim.phase == Phase.ATTACHED
            motor = np.where(attached, settings["motor_force_N"],
                             -limit * np.clip(sim.state[CART_VX] / 0.5, -1.0, 1.0))
            sim.step(motor, wind, substeps=chunk)
            if rec is not None:
                rec.sample(motor, acts, wind)
            y = sim.state
            # a UAV on the ground has crashed and lies still (envs.physics): its take-off ends
            # there, and the stop itself (the velocity set to zero) is no flight load
            active &= np.isnan(ev.crash_time_s)
            acc = (y[UAV_VEL] - v_prev) / dt
            v_prev = y[UAV_VEL].copy()
            load = np.sqrt(acc[0] ** 2 + acc[1] ** 2 + (acc[2] - g) ** 2) / g
            peak_n = np.where(active, np.maximum(peak_n, load), peak_n)
            lifted = ~np.isnan(ev.liftoff_time_s)
            h = qty.uav_height_m(y, sim.model)
            first = lifted & np.isnan(h_lo)
            h_lo = np.where(first, h, h_lo)
            after = lifted & active
            min_h = np.where(after, np.minimum(min_h, h), min_h)
            p_alt = qty.contact_height_m(y, sim.model)
            min_clear = np.where(after, np.minimum(min_clear, p_alt), min_clear)
            no_lift |= active & ~lifted & ((y[CART_X] >= track) | (sim.t >= cfg.max_run_s))
            active &= ~no_lift
            active &= ~(lifted & (sim.t >= ev.liftoff_time_s + cfg.after_liftoff_s))
        lifted = ~np.isnan(ev.liftoff_time_s) & ~no_lift
        run = np.where(lifted, ev.liftoff_distance_m, track)
        h_at = np.where(lifted, h_lo, np.nan)
        sinks = lifted & (min_h < h_at - 1e-4)
        box = ~np.isnan(ev.box_contact_time_s)
        crashed = lifted & ~np.isnan(ev.crash_time_s)
        fail = np.select([~lifted, crashed, box, sinks], [0, 1, 2, 3], -1)
        return {
            "success": lifted & ~sinks & ~box & ~crashed,
            "failure_reason": np.array([None if f < 0 else FAILURES[f] for f in fail],
                                       dtype=object),
            "liftoff_time_s": np.where(lifted, ev.liftoff_time_s, np.nan),
            "liftoff_speed_mps": np.where(lifted, ev.liftoff_speed_mps, np.nan),
            "liftoff_distance_m": np.where(lifted, ev.liftoff_distance_m, np.nan),
            "run_m": run,
            "peak_load_factor": peak_n,
            "min_clearance_m": np.where(lifted, min_clear, np.nan),
            "sinks": sinks,
            "crashed": crashed,
            "no_liftoff": ~lifted,
            "box_contact": box,
            **{k: v.copy() for k, v in settings.items()},
        }

    def episode_metrics(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        """Take-off metrics of copies ``idx`` after their (one-step) episode."""
        r = self.last
        out = {k: np.asarray(r[k])[idx] for k in METRICS if k in r}
        out["scenario"] = np.array(
            ["drawn" if k < 0 else f"{self.scenario}#{k}" for k in self.context_idx[idx]],
            dtype=object)
        return out

    def resolved_config(self) -> dict[str, Any]:
        """The task config as a plain mapping."""
        return as_dict(self.cfg)


class TakeoffEnv(SingleEnv):
    """Pick UAV thrust, UAV pitch on the platform and motor force for a short, safe take-off.

    ## Description
    The cart, carrying the UAV, accelerates from rest with a constant motor force until the
    platform stops pushing the UAV (lift-off), then brakes. The agent chooses the settings
    once per episode, from the context; the episode simulates from rest to
    ``after_liftoff_s`` (2 s) after lift-off, or until lift-off has failed, in one ``step``.

    ## Action Space
    ``Box(-1, 1, (3,), float32)``, each mapped linearly to its range in
    ``configs/tasks/takeoff.yaml``: UAV thrust (0-5 N), UAV pitch on the platform
    (0-0.08 rad), motor force (20-180 N, then clipped to the context's motor limit).
    Finite actions outside [-1, 1] are clipped; NaN, infinite or wrongly shaped actions raise.

    ## Observation Space
    ``Box(-10, 10, (4,), float32)``, the context ``(raw - offset) / scale``:

    | # | quantity | unit | offset | scale |
    |---|---|---|---|---|
    | 0 | UAV mass | kg | 1.5 | 0.2 |
    | 1 | steady wind along the direction of travel (negative: headwind) | m/s | 0 | 5 |
    | 2 | usable track length | m | 60 | 60 |
    | 3 | motor force limit | N | 100 | 80 |

    ## Rewards
    Terms in ``info["reward_terms"]`` (they sum to the reward): ``run_length``
    ``-w x / 100 m`` (the run to lift-off; the whole track without lift-off);
    ``load_factor`` ``-w (n_peak - 1)`` with ``n`` the UAV's specific force over g, peak over
    the episode; penalties ``no_liftoff`` (no lift-off within the usable track), ``sink``
    (the UAV falls below its lift-off height afterwards: rail-strike risk),
    ``box_contact`` (a support box touches the rails) and ``crash`` (the UAV touches the
    ground after lift-off: it is lost; its take-off ends there).

    ## Starting State
    Cart and UAV at rest on the track at the equilibrium gap. The context is drawn from
    ``context`` ranges (``scenario="default"``), picked from ``random:SEED:N`` contexts, or
    one of P2's three (``"paper"``: 1.5 kg, calm, 250 m, 60 N).

    ## Episode End
    Always terminated after the one step; ``info["metrics"]`` holds lift-off time, speed and
    distance, ``peak_load_factor``, ``min_clearance_m`` (the UAV's belly point above the rails
    after lift-off), ``success`` and ``failure_reason``.

    ## Arguments
    ``scenario`` (``"default"``, ``"paper"``, ``"random:SEED:N"``), ``config`` (mapping or YAML
    path merged over ``configs/tasks/takeoff.yaml``), ``render_mode`` (``None`` or
    ``"rgb_array"``: a frame of the current state, as Landing-v0's; the take-off itself
    happens inside ``step``, so for a video record it, :meth:`TakeoffTask.record`, and
    draw the trajectory's samples).

    ## Version History
    - v0: first version.
    """

    def __init__(self, scenario: str = "default", config: Any = None,
                 render_mode: str | None = None):
        super().__init__(TakeoffTask(1, scenario, config, render_mode))


class TakeoffVecEnv(BatchVectorEnv):
    """N copies of :class:`TakeoffEnv` as one native vector environment."""

    def __init__(self, num_envs: int = 1, scenario: str = "default", config: Any = None,
                 render_mode: str | None = None):
        super().__init__(TakeoffTask(num_envs, scenario, config, render_mode))
