"""MagLaunch/Landing: meet the landing UAV on the cart and bring both to rest.

Two worlds on one batched implementation (:class:`LandingTask`):

``Landing-v0``
    the first release: an uncontrolled UAV with the papers' fixed controls, drawn off trim
    (configs/tasks/landing.yaml, configs/scenarios/);
``Landing-v1``
    the UAV flies its own stabilised approach under its autopilot (``envs.autopilot``):
    trimmed on a glide path, flare, centreline; turbulence that follows the mean wind;
    the cart learns the UAV's state through a telemetry link (``envs.telemetry``);
    configs/tasks/landing-v1.yaml, configs/scenarios/v1/ (``envs.approaches``).

Each behind three faces: :class:`LandingEnv` / :class:`LandingEnvV1` (``gymnasium.Env``),
:class:`LandingVecEnv` / :class:`LandingVecEnvV1` (``gymnasium.vector.VectorEnv``) and
the SB3 ``VecEnv`` of :mod:`envs.sb3`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from gymnasium import spaces

from envs import registry
from envs import rng as rngs
from envs.approaches import GUST, PLANT
from envs.autopilot import Autopilot, AutopilotConfig
from envs.config import (
    ConfigError,
    as_dict,
    check_reset_options,
    field_range,
    load_config,
    merge,
    read_yaml,
    reset_option,
)
from envs.faces import BatchVectorEnv, SingleEnv, check_actions
from envs.passive import ScenarioSet, resolve_passive
from envs.physics import LauncherSim, Phase, kernel, load_params, rest_state, uav_flight_state
from envs.physics import quantities as qty
from envs.physics.kernel import CAPTURED, jit
from envs.physics.prediction import UavFlight
from envs.physics.state import (
    CART_QUAT,
    CART_VX,
    CART_X,
    UAV,
    UAV_QUAT,
    UAV_VX,
    UAV_X,
    UAV_Z,
)
from envs.scenarios import Track
from envs.scene import scene_description
from envs.task import RENDER_MODES, Task
from envs.wind import DrydenBatch

OBS_NAMES = ("rel_x_m", "rel_y_m", "rel_z_m", "rel_vx_mps", "rel_vy_mps", "rel_vz_mps",
             "uav_pitch_rad", "uav_pitch_rate_radps", "airspeed_mps", "alpha_rad",
             "cart_speed_mps", "cart_pitch_rad", "min_gap_m", "contact", "track_left_m")
#: observation = (raw - OFFSET) / SCALE, component by component
OBS_OFFSET = np.array([0, 0, 0, 0, 0, 0, 0, 0, 21.0, 0, 0, 0, 0.006, 0, 0])
OBS_SCALE = np.array([30.0, 0.1, 10.0, 10.0, 1.0, 5.0, 0.1, 1.0, 5.0, 0.1, 20.0, 0.005,
                      0.003, 1.0, 250.0])
#: Landing-v1 adds the age of the telemetry sample the UAV quantities come from and whether
#: the platform's latch holds the UAV (the cart's own sensor)
OBS_NAMES_V1 = (*OBS_NAMES, "telemetry_age_s", "latched")
OBS_OFFSET_V1 = np.append(OBS_OFFSET, [0.0, 0.0])
OBS_SCALE_V1 = np.append(OBS_SCALE, [0.1, 1.0])
#: ``observation.telemetry_history`` (Landing-v1): per older sample held before the current
#: one (newest first), its along-track position, height, along-track and vertical speed less
#: the current sample's (the older sample minus the newest, track frame, height and climb up)
#: and its age; rows 17.. of the observation, ``hist{j}_...`` for j = 1..k
HISTORY_ROWS = ("dx_m", "dh_m", "dvx_mps", "dvh_mps", "age_s")
HISTORY_SCALE = np.array([10.0, 1.0, 1.0, 1.0, 0.1])
#: ``observation.guidance`` (Landing-v1): guidance quantities computed from the observation
#: the cart sees (rows 0-16, after its sensor noise and delay), appended last: the time to
#: go ``t = min(h / max(-climb, 0.5 m/s), 10 s)`` from P's height and climb rate relative to
#: the platform, the predicted along-track miss ``x_P + v_rel t`` if the cart holds its
#: speed, the speed change that closes it in the time left ``miss / max(t, 0.5 s)``, and the
#: UAV's ground speed along the track ``v_cart + v_rel`` (the reward's shaping uses the
#: same ``t`` and miss). Functions of the observation, no controller: what a from-scratch
#: learner's network would otherwise have to divide out itself.
GUIDANCE_NAMES = ("time_to_go_s", "predicted_miss_m", "closing_speed_mps", "uav_ground_speed_mps")
GUIDANCE_OFFSET = np.array([0.0, 0.0, 0.0, 21.0])
GUIDANCE_SCALE = np.array([10.0, 30.0, 10.0, 5.0])
#: the UAV's quantities the telemetry link reports (observations 0-9 use them)
UAV_SAMPLE = ("p_x_m", "p_y_m", "p_z_m", "v_x_mps", "v_y_mps", "v_z_mps", "pitch_rad",
              "pitch_rate_radps", "airspeed_mps", "alpha_rad")
ENV_IDS = {s.version: s.id for s in registry.SPECS if s.task == "landing"}
CONFIG_NAMES = {"v0": "landing", "v1": "landing-v1"}
#: the reward terms, in the order they are summed (``info["reward_terms"]``)
REWARD_TERMS = ("align_position", "align_speed", "force", "peak_force", "effort", "time",
                "capture", "box_contact", "success", "failure")
FAILURES = ("missed_platform", "hit_track", "box_contact", "track_end", "structural_limit",
            "crashed", "tipped")
METRICS = ("success", "failure_reason", "captured", "peak_reaction_force_N",
           "touchdown_rel_speed_mps", "touchdown_rel_speed_along_mps", "touchdown_sink_rate_mps",
           "touchdown_offset_m", "crossing_offset_m", "crossing_lateral_m",
           "min_support_gap_mm", "max_cart_pitch_rad", "track_used_m",
           "motor_energy_J", "time_to_capture_s", "return", "task_return", "episode_length_s",
           "scenario")
#: Landing-v1's further metrics: the UAV's attitude and offset at touchdown, its autopilot's
#: tracking errors over the approach, and every load of the catch
METRICS_V1 = (*METRICS, "touchdown_lateral_offset_m", "touchdown_bank_rad",
              "touchdown_pitch_rad", "glide_path_error_m", "airspeed_error_mps",
              "peak_box_force_N", "box_strike", "slide_m", "max_tilt_after_touchdown_rad",
              "latched", "crashed")


@dataclass(frozen=True)
class ControlConfig:
    """Action mapping and the inner speed loop."""

    action_mode: Literal["speed", "force"]
    speed_range_mps: tuple[float, float] = field_range(-60.0, 60.0)
    kp_Nspm: float = field_range(0.0, 1e4)
    ki_Npm: float = field_range(0.0, 1e4)
    force_limit_N: float = field_range(1.0, 1e4)


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the reward terms (documented in :class:`LandingEnv`)."""

    align_position: float = field_range(0.0, 1e3)
    align_speed: float = field_range(0.0, 1e3)
    align_height_m: float = field_range(0.01, 1e3)
    gamma: float = field_range(0.0, 1.0)
    force: float = field_range(0.0, 1e3)
    peak_force: float = field_range(0.0, 1e3)
    effort: float = field_range(0.0, 1e3)
    time: float = field_range(0.0, 1e3)
    capture: float = field_range(0.0, 1e4)
    box_contact: float = field_range(0.0, 1e4)
    success: float = field_range(0.0, 1e4)
    failure: float = field_range(0.0, 1e4)
    miss_per_m: float = field_range(0.0, 1e3)
    touchdown_speed_per_mps: float = field_range(0.0, 1e3)


@dataclass(frozen=True)
class ObservationConfig:
    """Observation clipping and sensor noise."""

    clip: float = field_range(1.0, 1e6)
    noise_std: dict[str, float]
    telemetry_history: int = field_range(0, 16)
    guidance: bool

    def __post_init__(self) -> None:
        bad = [k for k in self.noise_std if k not in OBS_NAMES]
        if bad:
            raise ConfigError(f"unknown config key observation.noise_std.{bad[0]!r}: allowed "
                              f"keys are {list(OBS_NAMES)}")
        neg = [k for k, v in self.noise_std.items() if v < 0]
        if neg:
            raise ConfigError(f"observation.noise_std.{neg[0]} = {self.noise_std[neg[0]]} is not "
                              "allowed: must be >= 0")


@dataclass(frozen=True)
class KalmanConfig:
    """Settings of the ``kalman`` baseline's estimator (``agents.landing_baselines.Kalman``).

    The filter (``agents.estimation``) tracks the UAV's contact point per axis, along the
    track and in height, as a constant-acceleration model driven by white jerk; what each
    value means is said beside it in ``configs/tasks/landing-v1.yaml``.
    """

    jerk_psd_along_m2ps5: float = field_range(0.0, 1e6)
    jerk_psd_height_m2ps5: float = field_range(0.0, 1e6)
    accel_prior_mps2: float = field_range(0.0, 100.0)
    #: measurement noise (1 sigma); "link": the episode's telemetry link's configured noise
    position_noise_m: float | Literal["link"] = field_range(0.0, 10.0)
    height_noise_m: float | Literal["link"] = field_range(0.0, 10.0)
    velocity_noise_mps: float | Literal["link"] = field_range(0.0, 10.0)
    noise_floor_m: float = field_range(1e-6, 1.0)
    noise_floor_mps: float = field_range(1e-6, 1.0)
    #: the estimate is predicted this far past now; "lag": the speed loop's time constant
    lead_s: float | Literal["lag"] = field_range(0.0, 1.0)
    horizon_ages: float = field_range(0.0, 20.0)
    min_time_to_go_s: float = field_range(0.02, 2.0)
    margin_s: float = field_range(0.0, 2.0)
    aim_m: float = field_range(-0.25, 0.25)
    aim_speed_mps: float = field_range(-2.0, 2.0)


@dataclass(frozen=True)
class PoolConfig:
    """The training distribution as a screened pool of draws."""

    seed: int = field_range(0, 2**62)
    size: int = field_range(1, 10**6)


@dataclass(frozen=True)
class LandingConfig:
    """Everything the landing task needs besides the scenario."""

    world: Literal["v0", "v1"]
    physics: str
    physics_dt_s: float = field_range(1e-5, 0.1)
    control_period_s: float = field_range(1e-4, 1.0)
    time_limit_s: float = field_range(0.1, 600.0)
    success_speed_mps: float = field_range(0.0, 10.0)
    motor_force_limit_N: float = field_range(1.0, 1e4)
    box_contact_ends: Literal["before_capture", "always"]
    #: the catch: "point", the papers' capture spring at P (Landing-v0); "platform", the skid
    #: pads on the compliant platform with friction and a latch (Landing-v1)
    contact: Literal["point", "platform"]
    #: the UAV counts as upright while its tilt on the platform stays below this
    upright_limit_rad: float = field_range(0.01, 3.2)
    track: Track
    control: ControlConfig
    reward: RewardConfig
    observation: ObservationConfig
    scenario_pool: PoolConfig
    #: Landing-v1: the autopilot's settings that scenarios do not override (v0: none)
    autopilot: AutopilotConfig | None
    #: Landing-v1: the ``kalman`` baseline's estimator (v0: none)
    kalman: KalmanConfig | None


class LandingTask(Task):
    """N landing episodes stepped as arrays (the shared implementation of every face)."""

    STATE = (*Task.STATE, "scenario_idx", "integral", "steps", "delay", "noisy", "_obs_hist",
             "_hist_pos", "ret", "task_ret", "max_cart_pitch", "max_track", "energy",
             "prev_peak", "failure", "succeeded", "caught", "phi", "last_force", "slide0",
             "slide", "max_tilt", "_uav0", "_dryden_init", "_wind", "plant", "kp", "ki",
             "gust", "_gusting")
    PARTS = (*Task.PARTS, "dryden", "noise", "autopilot", "telemetry")
    TRANSIENT = (*Task.TRANSIENT, "last_reward_terms")

    def __init__(self, num_envs: int = 1, scenario: str = "default",
                 config: str | Path | dict[str, Any] | None = None,
                 action_mode: str | None = None, render_mode: str | None = None,
                 version: Literal["v0", "v1"] = "v0"):
        super().__init__(num_envs, render_mode)
        if version not in CONFIG_NAMES:
            raise ValueError(f"version = {version!r} is not allowed: choose {list(CONFIG_NAMES)}")
        if action_mode is not None:
            config = merge(_as_mapping(config), {"control": {"action_mode": action_mode}})
        cfg = load_config(LandingConfig, CONFIG_NAMES[version], config)
        if cfg.world != version:
            raise ConfigError(f"world = {cfg.world!r} is not allowed in a {ENV_IDS[version]} "
                              f"config: this task is world {version!r}")
        self.cfg = cfg
        self.version = version
        self.env_id = ENV_IDS[version]
        n = self.num_envs
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            params = load_params(cfg.physics, {"numerics.dt_s": cfg.physics_dt_s,
                                               "numerics.control_period_s": cfg.control_period_s,
                                               "motor.force_limit_N": cfg.motor_force_limit_N})
        if cfg.control.force_limit_N > params.motor.force_limit_N:
            raise ConfigError(f"control.force_limit_N = {cfg.control.force_limit_N} is not "
                              f"allowed: must be <= motor.force_limit_N = "
                              f"{params.motor.force_limit_N}")
        self.params = params
        self.dt = cfg.control_period_s
        from envs.approaches import ApproachSet

        if isinstance(scenario, ScenarioSet | ApproachSet):  # a set resolved by the caller
            if isinstance(scenario, ApproachSet) != (version == "v1"):
                raise ConfigError(f"scenario set {scenario.spec!r} is not allowed: it is a "
                                  f"{'Landing-v1' if version == 'v0' else 'Landing-v0'} set")
            self.scenarios: Any = scenario
        elif version == "v0":
            self.scenarios = resolve_passive(scenario, params, cfg.track,
                                             cfg.scenario_pool.seed, cfg.scenario_pool.size)
        else:
            from envs.approaches import resolve_approaches

            self.scenarios = resolve_approaches(scenario, params, cfg.track,
                                                cfg.scenario_pool.seed, cfg.scenario_pool.size,
                                                defaults=cfg.autopilot, contact=cfg.contact)
        self.sim = LauncherSim(params, n, contact_model=cfg.contact)
        self.substeps = params.substeps
        self.dryden = DrydenBatch(n)
        self.noise = rngs.Streams(n)
        self._wind = np.zeros((3, n))  # the wind of the last step (steady + gust) [m/s]
        self.scenario_idx = np.zeros(n, dtype=int)
        self.integral = np.zeros(n)
        self.steps = np.zeros(n, dtype=int)
        self.delay = np.zeros(n, dtype=int)
        self.noisy = np.zeros(n, dtype=bool)
        max_delay = int(self.scenarios.delay_steps.max(initial=0))
        self._obs_hist = np.zeros((max_delay + 1, n, len(OBS_NAMES)))
        self._hist_pos = 0
        noise = np.array([cfg.observation.noise_std.get(k, 0.0) for k in OBS_NAMES])
        self._noise_scaled = noise / OBS_SCALE
        # episode accumulators
        self.ret = np.zeros(n)
        self.task_ret = np.zeros(n)  # the return without the shaping terms
        self.max_cart_pitch = np.zeros(n)
        self.max_track = np.zeros(n)
        self.energy = np.zeros(n)
        self.prev_peak = np.zeros(n)
        self.failure = np.full(n, -1, dtype=int)
        self.succeeded = np.zeros(n, dtype=bool)
        self.caught = np.zeros(n, dtype=bool)
        self.phi = np.zeros((2, n))  # shaping potentials of the current state
        self.last_force = np.zeros(n)
        self.last_reward_terms: dict[str, np.ndarray] = {}
        # the catch on the platform (Landing-v1): the UAV's centre of mass on the platform at
        # the first control step after touchdown, the largest slide and tilt since
        self.slide0 = np.full((2, n), np.nan)
        self.slide = np.zeros(n)
        self.max_tilt = np.zeros(n)
        self._uav0 = np.zeros((13, n))
        self._dryden_init = np.zeros((2, n))
        # the degraded world (Landing-v1): each copy's plant factors (PLANT order, 1 =
        # nominal), the speed loop's gains, and its discrete gust: start along the track,
        # length, along-track and vertical amplitude, on (0/1)
        self.plant = np.ones((len(PLANT), n))
        self.kp = np.full(n, cfg.control.kp_Nspm)
        self.ki = np.full(n, cfg.control.ki_Npm)
        self.gust = np.zeros((5, n))
        self._gusting = False
        k_hist = cfg.observation.telemetry_history
        if k_hist and version == "v0":
            raise ConfigError(f"observation.telemetry_history = {k_hist} is not allowed in "
                              f"{ENV_IDS['v0']}: it has no telemetry link (0 only)")
        self.guidance = cfg.observation.guidance
        if self.guidance and version == "v0":
            raise ConfigError(f"observation.guidance = true is not allowed in {ENV_IDS['v0']}: "
                              "a Landing-v1 option (false only)")
        self.obs_names, self._obs_scale, self._obs_offset = (
            (OBS_NAMES, OBS_SCALE, OBS_OFFSET) if version == "v0" else v1_layout(k_hist))
        self.autopilot: Autopilot | None = None
        self.telemetry: Any = None
        if version == "v1":
            from envs.physics.prediction import platform_altitude_m
            from envs.telemetry import Telemetry

            m = self.sim.model
            self.autopilot = Autopilot(n, platform_altitude_m(m), m.contact_rel, m.m_b, m.g)
            self.telemetry = Telemetry(n, len(UAV_SAMPLE), self.dt, history=k_hist)
            self._obs_hist = np.zeros((max_delay + 1, n, len(self.obs_names)))
            noise = np.append(noise, np.zeros(len(self.obs_names) - len(OBS_NAMES)))
            self._noise_scaled = noise / self._obs_scale
        clip = cfg.observation.clip
        self._n_raw = len(self.obs_names)  # the rows the delay line carries
        if self.guidance:
            self.obs_names = (*self.obs_names, *GUIDANCE_NAMES)
        self.single_observation_space = spaces.Box(-clip, clip, (len(self.obs_names),),
                                                   np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.metadata = {"render_modes": list(RENDER_MODES), "render_fps": round(1.0 / self.dt)}

    def scene(self) -> dict[str, Any]:
        """The drawable geometry of this task (``envs.scene``)."""
        tr = self.cfg.track
        return scene_description(self.params, tr.length_m, (tr.begin_x + tr.start_margin_m,
                                                            tr.end_x - tr.end_margin_m),
                                 start_x_m=tr.begin_x)

    def action_names(self) -> tuple[str, ...]:
        """The recorded action: the motor force or the speed command, as the agent chose."""
        return ("motor_force" if self.cfg.control.action_mode == "force" else "speed_command",)

    def frame_time(self, i: int) -> float:
        """Copy ``i``'s time in its episode [s]."""
        return float(self.steps[i] * self.dt)

    # ---- resets ---------------------------------------------------------------------------
    def reset(self, idx: np.ndarray, seeds: list[int | None] | None,
              options: dict[str, Any] | None) -> np.ndarray:
        """Start new episodes in copies ``idx``; returns their first observations."""
        idx = np.asarray(idx, dtype=int)
        k = idx.size
        keys = rngs.reseed(self.keys, self._keys_set, idx, seeds)
        sc = self.scenarios
        if self.recorder is not None:
            self.recorder.finish(idx)
        check_reset_options(options, RESET_OPTIONS)
        pick = reset_option(options, "scenario_index", k)
        cart_x = reset_option(options, "cart_x_m", k, kind="f")
        if pick is None:
            u = rngs.uniform(rngs.derive(keys, 2), np.zeros(k, dtype=np.uint64), 1)[0]
            pick = np.minimum((u * len(sc)).astype(int), len(sc) - 1)
        elif np.any((pick < 0) | (pick >= len(sc))):
            raise ValueError(f"options['scenario_index'] = {pick} is not allowed: must lie in "
                             f"[0, {len(sc) - 1}] for scenario set {sc.spec!r}")
        self.scenario_idx[idx] = pick
        u = {f: v[pick] for f, v in sc.uav.items()}
        cd0 = np.where(np.isnan(sc.drag_coefficient_0[pick]), self.params.aero.drag_coefficient_0,
                       sc.drag_coefficient_0[pick])
        sim = self.sim
        over = {"uav.thrust_N": u["thrust_N"], "aero.drag_coefficient_0": cd0}
        flying = None
        if self.version == "v1":
            flying = sc.autopilot[pick]
            over["uav.thrust_N"] = np.where(flying, 0.0, u["thrust_N"])
            over["aero.induced_drag_factor"] = np.where(
                np.isnan(sc.induced_drag_factor[pick]), self.params.aero.induced_drag_factor,
                sc.induced_drag_factor[pick])
            over.update(self._draw_plant(idx, pick, keys))
            self._draw_gust(idx, pick, keys)
        sim.set_params(idx, over)
        sub = sim.model.take(idx)
        if cart_x is not None:
            tr = self.cfg.track
            if np.any((cart_x < tr.begin_x) | (cart_x > tr.end_x)):
                raise ValueError(f"options['cart_x_m'] = {cart_x} is not allowed: must lie on "
                                 f"the track [{tr.begin_x}, {tr.end_x}] m")
        y = rest_state(sub, 0.0 if cart_x is None else cart_x, loaded=False)
        wind = sc.wind_mps[:, pick]
        y[UAV] = uav_flight_state(u["altitude_m"], u["airspeed_mps"], u["flight_path_rad"],
                                  u["pitch_rad"], u["ahead_m"], u["lateral_m"],
                                  u["heading_rad"], wind)
        if flying is not None and flying.any():
            y[UAV, flying] = sc.uav_rows[:, pick[flying]]
        sim.set_state(y, Phase.FREE, idx)
        if flying is not None:
            self._reset_autopilot(idx, pick, flying, u["thrust_N"])
        self._uav0[:, idx] = y[UAV]
        alt0, speed0 = u["altitude_m"], u["airspeed_mps"]
        if flying is not None:
            alt0 = np.where(flying, -y[UAV_Z], alt0)
            speed0 = np.where(flying, sc.airspeed_mps[pick], speed0)
        self._dryden_init[:, idx] = (alt0, speed0)
        self.dryden.reset(idx, rngs.derive(keys, 3), sc.w20_mps[pick], alt0, speed0)
        self.noise.seed(idx, rngs.derive(keys, 4))
        self.noisy[idx] = sc.noise[pick]
        self.delay[idx] = sc.delay_steps[pick]
        for name in ("integral", "ret", "task_ret", "max_cart_pitch", "max_track", "energy",
                     "prev_peak", "last_force", "slide", "max_tilt"):
            getattr(self, name)[idx] = 0.0
        self.slide0[:, idx] = np.nan
        self.steps[idx] = 0
        self.failure[idx] = -1
        self.succeeded[idx] = False
        self.caught[idx] = False
        if self.recorder is not None:
            meta = [{"scenario": sc.names[p], "seed": None if seeds is None else seeds[j]}
                    for j, p in enumerate(pick)]
            if self.version == "v1" and (sc.mismatched or sc.gust_on.any()):
                drawn = self.world_draws(idx)
                for j, m in enumerate(meta):
                    m["world"] = {key: float(v[j]) for key, v in drawn.items()}
            self.recorder.start(idx, meta, wind_f=self.scenarios.wind_mps[:, self.scenario_idx])
        if self.telemetry is not None:
            self._reset_telemetry(idx, pick, keys)
        raw = self._raw_obs(idx)
        self.phi[:, idx] = np.stack(self._potentials(raw, np.ones(k, dtype=bool)))
        obs = self._noisy(raw, idx)
        self._obs_hist[:, idx] = obs  # fill the delay line with the first observation
        return self._guided(self._delayed(obs, idx))

    def _draw_plant(self, idx: np.ndarray, pick: np.ndarray, keys: np.ndarray
                    ) -> dict[str, np.ndarray]:
        """The plant's factors of copies ``idx`` (``mismatch``), drawn from their streams.

        Returns the physics parameters they change (none where the scenario set's plant is
        nominal throughout); the speed loop's gains are the task's own (:attr:`kp`,
        :attr:`ki`). What each factor scales: docs/envs.md, "The degraded world".
        """
        sc = self.scenarios
        if not sc.mismatched:
            return {}
        u = rngs.uniform(rngs.derive(keys, 6), np.zeros(idx.size, dtype=np.uint64), len(PLANT))
        f = {name: sc.plant[name][0, pick] + u[j] * (sc.plant[name][1, pick]
                                                   - sc.plant[name][0, pick])
             for j, name in enumerate(PLANT)}
        self.plant[:, idx] = np.stack([f[name] for name in PLANT])
        c = self.cfg.control
        self.kp[idx] = c.kp_Nspm / f["speed_loop_lag"]
        self.ki[idx] = c.ki_Npm / f["speed_loop_lag"]
        p, s = self.params, f["levitation_stiffness"]
        lev = p.levitation
        decay = lev.decay_length_m / s
        gap = p.motor.equilibrium_gap_m  # the Meissner force still carries the unloaded cart
        return {
            "uav.mass_kg": p.uav.mass_kg * f["uav_mass"],
            "cart.mass_kg": p.cart.mass_kg * f["cart_mass"],
            "motor.force_limit_N": p.motor.force_limit_N * f["motor_force"],
            "cart.drag_area_m2": p.cart.drag_area_m2 * f["cart_drag"],
            "levitation.decay_length_m": decay,
            "levitation.meissner_force_N": lev.meissner_force_N * np.exp(
                gap / decay - gap / lev.decay_length_m),
            "motor.vertical_stiffness_Npm": p.motor.vertical_stiffness_Npm * s,
            "levitation.vertical_stiffness_per_box_Npm": lev.vertical_stiffness_per_box_Npm * s,
            "levitation.lateral_stiffness_per_box_Npm": lev.lateral_stiffness_per_box_Npm * s,
            "levitation.roll_stiffness_Nmprad": lev.roll_stiffness_Nmprad * s,
            "levitation.pitch_stiffness_Nmprad": lev.pitch_stiffness_Nmprad * s,
        }

    def _draw_gust(self, idx: np.ndarray, pick: np.ndarray, keys: np.ndarray) -> None:
        """The discrete gust of copies ``idx`` (``gust-front``), drawn from their streams."""
        sc = self.scenarios
        self.gust[:, idx] = 0.0
        on = sc.gust_on[pick]
        if not on.any():
            self._gusting = bool(self.gust[4].any())
            return
        u = rngs.uniform(rngs.derive(keys, 7), np.zeros(idx.size, dtype=np.uint64), 6)
        g = {name: sc.gust[name][0, pick] + u[j] * (sc.gust[name][1, pick]
                                                  - sc.gust[name][0, pick])
             for j, name in enumerate(GUST)}
        sign = np.where(u[4:6] < 0.5, -1.0, 1.0)
        start = sc.touchdown_x_m[pick] - sc.ground_speed_mps[pick] * g["lead_s"]
        self.gust[:, idx] = np.where(on, np.stack([start, g["length_m"], sign[0] * g["along_mps"],
                                                   sign[1] * g["down_mps"], np.ones(idx.size)]),
                                     0.0)
        self._gusting = bool(self.gust[4].any())

    def discrete_gust(self, x_m: np.ndarray, idx: Any = None) -> np.ndarray:
        """The discrete gust's wind ``(3, k)`` at UAV positions ``x_m`` along the track.

        ``V/2 (1 - cos(pi x / d))`` over the gust length ``d`` past its start, ``V`` beyond
        (MIL-F-8785C); zero where a copy has none. ``idx``: the copies (default all).
        """
        g = self.gust if idx is None else self.gust[:, idx]
        into = np.clip((x_m - g[0]) / np.maximum(g[1], 1e-9), 0.0, 1.0)
        shape = g[4] * 0.5 * (1.0 - np.cos(np.pi * into))
        return np.stack([g[2] * shape, np.zeros_like(shape), g[3] * shape])

    def _reset_autopilot(self, idx: np.ndarray, pick: np.ndarray, flying: np.ndarray,
                         thrust_N: np.ndarray) -> None:
        """Arm the autopilot of copies flying an approach; the others keep fixed controls."""
        self.sim.set_actuators(idx, self._arm(self.autopilot, idx, pick, flying, thrust_N))

    def _arm(self, ap: Autopilot, slots: np.ndarray, pick: np.ndarray, flying: np.ndarray,
             thrust_N: np.ndarray) -> np.ndarray:
        """Reset ``ap``'s copies ``slots`` for scenarios ``pick``; their actuators' start."""
        sc = self.scenarios
        settings = {g: v[pick] for g, v in sc.settings.items()}
        start = np.zeros((3, slots.size))
        start[2] = np.where(flying, 0.0, thrust_N)
        rest = ~flying
        if rest.any():
            ap.reset(slots[rest], None, {g: v[rest] for g, v in settings.items()},
                     thrust0=thrust_N[rest])
        if flying.any():
            ap.reset(slots[flying], sc.approach(pick[flying]),
                     {g: v[flying] for g, v in settings.items()})
            start[:, flying] = sc.controls0[:, pick[flying]]
        return start

    def _reset_telemetry(self, idx: np.ndarray, pick: np.ndarray, keys: np.ndarray) -> None:
        tel = self.scenarios.telemetry
        noise = np.zeros((idx.size, len(UAV_SAMPLE)))
        noise[:, 0:2] = tel["position_noise_m"][pick, None]
        noise[:, 2] = tel["height_noise_m"][pick]
        noise[:, 3:6] = tel["velocity_noise_mps"][pick, None]
        self.telemetry.reset(idx, rngs.derive(keys, 5), self._uav_sample(idx).T,
                             tel["rate_hz"][pick], tel["latency_s"][pick], tel["dropout"][pick],
                             noise)

    # ---- stepping ------------------------------------------------------------------------
    def motor_command(self, actions: np.ndarray) -> np.ndarray:
        """Motor force per copy from the (clipped) actions."""
        c = self.cfg.control
        a = actions[:, 0]
        if c.action_mode == "force":
            return a * c.force_limit_N
        lo, hi = c.speed_range_mps
        v_cmd = lo + 0.5 * (a + 1.0) * (hi - lo)
        err = v_cmd - self.sim.state[CART_VX]
        force = self.kp * err + self.ki * self.integral
        # integrate unless saturated and pushing further into saturation (anti-windup)
        sat = np.abs(force) >= c.force_limit_N
        self.integral += np.where(sat & (np.sign(err) == np.sign(force)), 0.0, err * self.dt)
        return np.clip(force, -c.force_limit_N, c.force_limit_N)

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        """Advance every copy by one control period (no autoreset)."""
        n = self.num_envs
        space = self.single_action_space
        a = check_actions(actions, (n, *space.shape), space.low, space.high)
        force = self.motor_command(a)
        sim = self.sim
        y = sim.state
        height = -y[UAV_Z]
        airspeed = qty.uav_speed_mps(y)  # ground speed: the gust filters' scale
        wind = self.scenarios.wind_mps[:, self.scenario_idx] + self.dryden.gust(height, airspeed)
        if self._gusting:
            wind = wind + self.discrete_gust(y[UAV_X])
        v_before = y[CART_VX].copy()
        sim.step(force, wind, substeps=self.substeps, controls=self.autopilot)
        self.dryden.step(self.dt, height, airspeed)
        self._wind = wind
        if self.telemetry is not None:
            self.telemetry.step(self._uav_sample(None).T)
        self.steps += 1
        if self.recorder is not None:
            self.recorder.sample(force, a, wind)
        reward, terminated, truncated, terms, raw = self._settle(force, v_before)
        self.last_reward_terms = terms
        obs = self._guided(self._delayed(self._noisy(raw, slice(None)), slice(None)))
        return obs, reward, terminated, truncated, {"reward_terms": terms}

    def _settle(self, force: np.ndarray, v_before: np.ndarray) -> tuple[Any, ...]:
        """Episode bookkeeping, termination and reward after the physics of a step.

        One compiled loop over copies (:func:`_settle_kernel`). Returns the reward,
        terminated, truncated, the reward terms and the raw observation.
        """
        sim, cfg, w = self.sim, self.cfg, self.cfg.reward
        ev = sim.events
        raw = self._raw_obs(None)
        n = self.num_envs
        terms = np.empty((len(REWARD_TERMS), n))
        out = np.empty((3, n))
        c = np.array([self.dt, cfg.track.end_x, cfg.track.begin_x,
                      self.params.reaction.structural_limit_N, float(self.version == "v1"),
                      float(cfg.box_contact_ends == "before_capture"), cfg.success_speed_mps,
                      cfg.time_limit_s, cfg.upright_limit_rad, cfg.control.force_limit_N,
                      w.gamma, w.force, w.peak_force, w.effort, w.time, w.capture, w.box_contact,
                      w.success, w.failure, w.align_position, w.align_speed, w.align_height_m,
                      w.miss_per_m, w.touchdown_speed_per_mps])
        force = np.ascontiguousarray(force, dtype=float)
        _settle_kernel(sim.state, sim.kernel_rows(), raw, force, v_before, sim.phase,
                       sim.modes.latched, ev.miss_time_s,
                       np.ascontiguousarray(ev.crossing_point_s[0]),
                       np.ascontiguousarray(ev.touchdown_velocity_s[0]), ev.box_contact_time_s,
                       ev.touchdown_time_s, ev.crash_time_s, ev.peak_reaction_force_N,
                       ev.step_peak_reaction_force_N, self.steps, c, self.energy,
                       self.max_track, self.max_cart_pitch, self.failure, self.caught,
                       self.succeeded, self.prev_peak, self.phi, self.ret, self.task_ret,
                       self.slide0, self.slide, self.max_tilt, terms, out)
        self.last_force = force
        return (out[0], out[1] != 0.0, out[2] != 0.0,
                {name: terms[k] for k, name in enumerate(REWARD_TERMS)}, raw)

    def _potentials(self, raw: np.ndarray, pre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Shaping potentials: the predicted along-track miss at touchdown, the speed mismatch.

        ``t_go = h / max(-climb, 0.5)`` (capped at 10 s) from P's height above the platform
        and the relative climb rate; the predicted miss is ``x_P + (v_uav - v_cart) t_go``.
        Both are zero once the UAV has touched down (or the episode ends).
        """
        w = self.cfg.reward
        h = np.maximum(raw[2], 0.0)
        t_go = np.minimum(h / np.maximum(-raw[5], 0.5), 10.0)
        miss = np.abs(raw[0] + raw[3] * t_go)
        close = w.align_height_m / (w.align_height_m + h)
        phi_p = -w.align_position * np.minimum(miss, 50.0) / 10.0
        phi_v = -w.align_speed * close * np.minimum(np.abs(raw[3]), 20.0) / 5.0
        return np.where(pre, phi_p, 0.0), np.where(pre, phi_v, 0.0)

    # ---- observations ---------------------------------------------------------------------
    def _uav_sample(self, idx: Any) -> np.ndarray:
        """The UAV's own quantities :data:`UAV_SAMPLE`, true values, ``(10, len(idx))``.

        The contact point P and the centre-of-mass velocity in ``f``, pitch, pitch rate,
        airspeed and angle of attack (the air data with the current wind; at a reset the
        scenario's steady wind). ``idx=None``: every copy.
        """
        y, rows = self._rows(idx)
        wind = self._wind if idx is None else self.scenarios.wind_mps[:, self.scenario_idx[idx]]
        out = np.empty((len(UAV_SAMPLE), y.shape[1]))
        kernel.uav_sample(y, rows, np.ascontiguousarray(wind, dtype=float), out)
        return out

    def _rows(self, idx: Any) -> tuple[np.ndarray, np.ndarray]:
        """The state and the packed parameters of copies ``idx`` (``None``: all)."""
        sim = self.sim
        if idx is None:
            return sim.state, sim.kernel_rows()
        return sim.state[:, idx], sim.kernel_rows()[idx]

    def _raw_obs(self, idx: Any, true: bool = False) -> np.ndarray:
        """Noise-free observation quantities in physical units, ``(len(obs), len(idx))``.

        The UAV's quantities come from :meth:`_uav_sample`: true (Landing-v0, or ``true``:
        what the oracle reads), or the telemetry link's held sample (Landing-v1), combined
        with the cart's own state now.
        """
        sim = self.sim
        y, rows = self._rows(idx)
        if self.telemetry is None or true:
            uav, age = self._uav_sample(idx), np.zeros(y.shape[1])
        else:
            tel = self.telemetry
            uav = (tel.held if idx is None else tel.held[idx]).T
            age = tel.age_s if idx is None else tel.age_s[idx]
        pick = slice(None) if idx is None else idx
        out = np.empty((self._n_raw, y.shape[1]))
        n_base = self._n_raw if self.telemetry is None else len(OBS_NAMES_V1)
        kernel.landing_obs(y, rows, np.ascontiguousarray(uav), sim.phase[pick],
                           sim.modes.latched[pick], age, float(self.cfg.track.end_x),
                           out[:n_base])
        if n_base < out.shape[0]:  # observation.telemetry_history: the older samples
            if true:
                out[n_base:] = 0.0
            else:
                self._history_rows(pick, uav, out[n_base:])
        return out

    def _history_rows(self, pick: Any, uav: np.ndarray, out: np.ndarray) -> None:
        """:data:`HISTORY_ROWS` of the samples held before the current one, into ``out``.

        ``true`` observations (the oracle's) have no link: their history is the current
        sample's, differences 0 and age 0.
        """
        tel = self.telemetry
        prev = tel.prev[pick]  # (k, hist, 10)
        rows = out.reshape(tel.history, len(HISTORY_ROWS), -1)
        rows[:, 0] = prev[:, :, 0].T - uav[0]
        rows[:, 1] = -(prev[:, :, 2].T - uav[2])
        rows[:, 2] = prev[:, :, 3].T - uav[3]
        rows[:, 3] = -(prev[:, :, 5].T - uav[5])
        rows[:, 4] = tel.prev_age_s[pick].T

    def _noisy(self, raw: np.ndarray, idx: Any) -> np.ndarray:
        """Scaled observation ``(k, 15)`` with sensor noise where the scenario turns it on."""
        obs = ((raw - self._obs_offset[:, None]) / self._obs_scale[:, None]).T
        noisy = self.noisy[idx]
        if np.any(noisy):  # rows 0-16 (v0: 0-14) only: the history has the link's own noise
            rows = len(OBS_NAMES) if self.version == "v0" else len(OBS_NAMES_V1)
            z = self.noise.normal(rows, idx).T
            noise = np.where(noisy[:, None], z * self._noise_scaled[:rows], 0.0)
            obs[:, :rows] += noise
        clip = self.cfg.observation.clip
        return np.clip(obs, -clip, clip)

    def _delayed(self, obs: np.ndarray, idx: Any) -> np.ndarray:
        """Push ``obs`` into the delay line and return what each copy sees now."""
        hist = self._obs_hist
        depth = hist.shape[0]
        if depth == 1:
            return obs.astype(np.float32)
        if isinstance(idx, slice):
            self._hist_pos = (self._hist_pos + 1) % depth
            hist[self._hist_pos] = obs
            rows = (self._hist_pos - self.delay) % depth
            out = hist[rows, np.arange(self.num_envs)]
        else:
            out = obs  # right after a reset the line holds the first observation only
        return out.astype(np.float32)

    def _guided(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` with :data:`GUIDANCE_NAMES` appended where ``observation.guidance`` is on."""
        if not self.guidance:
            return obs
        return np.concatenate([obs, guidance_rows(obs, self.cfg.observation.clip)], axis=1)

    # ---- privileged information (baselines that need it) -----------------------------------
    def reset_info(self, idx: Any) -> dict[str, np.ndarray]:
        """Per-copy facts of the current episodes known before they start (reset ``info``).

        ``calm_touchdown_x_m``/``calm_touchdown_time_s``: where and when the UAV would come
        down on the platform plane of a resting cart in the scenario's steady wind without
        gusts (the papers' prediction, used by the ``uncontrolled`` baseline);
        ``scenario_index``; the cart's sensors as specified (``sensor_noise``: the
        observation carries ``observation.noise_std``; ``sensor_delay_steps``) and, in
        Landing-v1, the telemetry link's configured noise (``telemetry_position_noise_m``,
        ``telemetry_height_noise_m``, ``telemetry_velocity_noise_mps``): what a filter is
        told of its sensors (the ``kalman`` baseline).
        """
        k = self.scenario_idx[idx]
        out = {"calm_touchdown_x_m": self.scenarios.touchdown_x_m[k].copy(),
               "calm_touchdown_time_s": self.scenarios.touchdown_time_s[k].copy(),
               "scenario_index": k.copy(),
               "sensor_noise": self.noisy[idx].copy(),
               "sensor_delay_steps": self.delay[idx].copy()}
        if self.telemetry is not None:
            for name in ("position_noise_m", "height_noise_m", "velocity_noise_mps"):
                out[f"telemetry_{name}"] = self.scenarios.telemetry[name][k].copy()
            out.update(self.world_draws(idx))
        return out

    def world_draws(self, idx: Any) -> dict[str, np.ndarray]:
        """What copies ``idx`` drew of the degraded world at their reset (Landing-v1).

        ``plant_<factor>`` (:data:`~envs.approaches.PLANT`, 1 = nominal) and the discrete
        gust (``gust_start_x_m``, ``gust_length_m``, ``gust_along_mps``, ``gust_down_mps``:
        signed amplitudes, zero without a gust). In the reset ``info`` and in every
        recorded episode's metadata; the baselines do not read them.
        """
        out = {f"plant_{name}": self.plant[j, idx].copy() for j, name in enumerate(PLANT)}
        for j, name in enumerate(("start_x_m", "length_m", "along_mps", "down_mps")):
            out[f"gust_{name}"] = self.gust[j, idx] * self.gust[4, idx]
        return out

    def replay_touchdown(self, idx: np.ndarray, t_max_s: float | None = None
                         ) -> dict[str, np.ndarray]:
        """The UAV's own flight of copies ``idx`` from their episode's start, gusts included.

        Before first contact the UAV does not depend on the cart, so flying it alone with the
        same integrator, step and gust stream gives the time, place and velocity at which
        its contact point reaches the platform plane of a resting cart (the oracle's plan;
        with the platform contact, the time its lowest skid pad does).
        Returns ``time_s``, ``x_m``, ``y_m``, ``vx_mps`` (UAV centre of mass, along the
        track) and ``sink_mps`` per copy (NaN where it does not come down within the limit),
        and of P itself ``p_y_m`` (lateral) and ``p_sink_mps``, the UAV's ``bank_rad`` and
        ``pitch_rad`` there and (Landing-v1) its autopilot's ``glide_path_error_m`` and
        ``airspeed_error_mps`` over the approach; ``crashed`` where it touched the ground
        first. In Landing-v1 the UAV flies its autopilot
        as in the episode (same settings, same actuator start).
        """
        from envs.physics.actuators import Actuators
        from envs.physics.prediction import platform_altitude_m

        idx = np.asarray(idx, dtype=int)
        k = idx.size
        model = self.sim.model.take(idx)
        dry = DrydenBatch(k)
        dry.reset(np.arange(k), rngs.derive(self.keys[idx], 3),
                  self.scenarios.w20_mps[self.scenario_idx[idx]], self._dryden_init[0, idx],
                  self._dryden_init[1, idx])
        steady = self.scenarios.wind_mps[:, self.scenario_idx[idx]]
        plane = platform_altitude_m(model)
        pilot, controls0 = None, None
        if self.autopilot is not None:  # the UAV's own autopilot, as in the episode
            pick = self.scenario_idx[idx]
            pilot = Autopilot(k, plane, model.contact_rel, model.m_b, model.g)
            controls0 = Actuators(model).position
            controls0[:] = self._arm(pilot, np.arange(k), pick, self.scenarios.autopilot[pick],
                                     model.params["uav.thrust_N"] * np.ones(k))
        flight = UavFlight(model, self._uav0[:, idx], self.params.numerics.dt_s, plane,
                           self.cfg.contact == "platform", pilot, controls0)
        res = {key: np.full(k, np.nan) for key in (
            "time_s", "x_m", "y_m", "vx_mps", "sink_mps", "p_y_m", "p_sink_mps", "bank_rad",
            "pitch_rad", "glide_path_error_m", "airspeed_error_mps")}
        res["crashed"] = np.zeros(k, dtype=bool)
        done = np.zeros(k, dtype=bool)
        y = flight.uav  # the state's UAV rows (13-25): position 0-2, velocity 7-9
        limit = self.cfg.time_limit_s if t_max_s is None else t_max_s
        for _ in range(int(round(limit / self.dt))):
            height, speed = -y[2], np.sqrt(y[7] ** 2 + y[8] ** 2 + y[9] ** 2)
            wind = steady + dry.gust(height, speed)
            if self._gusting:
                wind = wind + self.discrete_gust(y[0], idx)
            hit = flight.fly(wind, self.substeps)
            if hit.size:
                at = flight.crossing(hit)
                for key, name in (("time_s", "time_s"), ("x_m", "x_m"), ("com_y_m", "y_m"),
                                  ("y_m", "p_y_m")):
                    res[name][hit] = at[key]
                res["vx_mps"][hit], res["sink_mps"][hit] = at["velocity_f"][[0, 2]]
                res["p_sink_mps"][hit] = at["velocity_p_f"][2]
                res["bank_rad"][hit], res["pitch_rad"][hit] = at["attitude_rad"]
                if pilot is not None:
                    flown = pilot.active[hit]
                    res["glide_path_error_m"][hit] = np.where(flown, pilot.glide_err[hit], np.nan)
                    res["airspeed_error_mps"][hit] = np.where(flown, pilot.speed_err[hit], np.nan)
                done[hit] = True
            dry.step(self.dt, height, speed)
            ground = ~done & flight.on_ground()
            res["crashed"] |= ground  # a wing tip or skid on the ground before the plane
            done |= ground
            flight.live &= ~ground
            if done.all():
                break
        return res

    # ---- metrics ----------------------------------------------------------------------------
    def episode_metrics(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        """The metrics (``docs/tasks.md``) of copies ``idx``, whose episode just ended."""
        ev = self.sim.events
        vel = ev.touchdown_velocity_s[:, idx]
        point = ev.touchdown_point_s[:, idx]
        reason = np.array([None if f < 0 else FAILURES[f] for f in self.failure[idx]],
                          dtype=object)
        captured = ~np.isnan(ev.touchdown_time_s[idx])
        out = {
            "success": self.succeeded[idx].copy(),
            "failure_reason": reason,
            "captured": captured,
            # like the other touchdown metrics, undefined (NaN) for a UAV that was not caught
            "peak_reaction_force_N": np.where(captured, ev.peak_reaction_force_N[idx], np.nan),
            "touchdown_rel_speed_mps": np.sqrt(np.sum(vel**2, axis=0)),
            "touchdown_rel_speed_along_mps": np.abs(vel[0]),
            "touchdown_sink_rate_mps": vel[2].copy(),
            "touchdown_offset_m": np.abs(point[0] - self.sim.model.r_gs[0]),
            # where P came down through the platform plane, captured or missed
            "crossing_offset_m": np.abs(ev.crossing_point_s[0, idx]),
            "crossing_lateral_m": np.abs(ev.crossing_point_s[1, idx]),
            "min_support_gap_mm": 1e3 * ev.min_support_gap_m[idx],
            "max_cart_pitch_rad": self.max_cart_pitch[idx].copy(),
            "track_used_m": self.max_track[idx].copy(),
            "motor_energy_J": self.energy[idx].copy(),
            "time_to_capture_s": ev.touchdown_time_s[idx].copy(),
            "return": self.ret[idx].copy(),
            "task_return": self.task_ret[idx].copy(),
            "episode_length_s": self.steps[idx] * self.dt,
            "scenario": np.array([self.scenarios.names[k] for k in self.scenario_idx[idx]],
                                 dtype=object),
        }
        if self.version == "v1":
            euler = ev.touchdown_uav_euler_rad[:, idx]
            ap = self.autopilot
            flown = ap.active[idx]
            com = ev.touchdown_com_s[:, idx]  # the UAV's centre, not the skid that touched
            out.update({
                "touchdown_offset_m": np.abs(com[0] - self.sim.model.r_gs[0]),
                "touchdown_lateral_offset_m": np.abs(com[1] - self.sim.model.r_gs[1]),
                "touchdown_bank_rad": euler[0].copy(),
                "touchdown_pitch_rad": euler[1].copy(),
                "glide_path_error_m": np.where(flown, ap.glide_err[idx], np.nan),
                "airspeed_error_mps": np.where(flown, ap.speed_err[idx], np.nan),
                "peak_box_force_N": ev.peak_box_force_N[idx].copy(),
                "box_strike": ~np.isnan(ev.box_contact_time_s[idx]),
                "slide_m": np.where(captured, self.slide[idx], np.nan),
                "max_tilt_after_touchdown_rad": np.where(captured, self.max_tilt[idx], np.nan),
                "latched": self.sim.modes.latched[idx].copy(),
                "crashed": ~np.isnan(ev.crash_time_s[idx]),
            })
        return out

    def resolved_config(self) -> dict[str, Any]:
        """The task config as a plain mapping (for run folders)."""
        return as_dict(self.cfg)


(_MISSED, _HIT_TRACK, _BOX, _TRACK_END, _LIMIT, _CRASHED, _TIPPED) = (FAILURES.index(f) for f in (
    "missed_platform", "hit_track", "box_contact", "track_end", "structural_limit", "crashed",
    "tipped"))
_QS, _QB = CART_QUAT.start, UAV_QUAT.start  # the cart's and the UAV's quaternion rows


@jit
def _settle_kernel(y, P, raw, force, v_before, phase, latched, miss_t, cross_x, td_vx, box_t,
                   td_t,
                   crash_t, peak, step_peak, steps, c, energy, max_track, max_cart_pitch,
                   failure, caught, succeeded, prev_peak, phi, ret, task_ret, slide0, slide,
                   max_tilt, terms, out):
    """``LandingTask._settle`` per copy: bookkeeping, termination, reward (its arithmetic).

    ``c``: dt, track end, track begin, structural limit, v1 (0/1), box contact ends only
    before capture (0/1), success speed, time limit, upright limit, force limit, then the
    reward weights gamma, force, peak_force, effort, time, capture, box_contact, success,
    failure, align_position, align_speed, align_height_m, miss_per_m, touchdown_speed_per_mps;
    ``cross_x``: where P crossed the platform plane, along the platform from its centre;
    ``td_vx``: the UAV's along-track speed over the cart's at touchdown. ``out``: reward,
    terminated,
    truncated (0/1); ``terms`` ``(10, N)`` in :data:`REWARD_TERMS` order.
    """
    dt, end_x, begin_x, limit, v1, before_capture = c[0], c[1], c[2], c[3], c[4], c[5]
    speed_ok, t_limit, upright, f_limit = c[6], c[7], c[8], c[9]
    gamma, w_force, w_peak, w_effort, w_time, w_capture = c[10], c[11], c[12], c[13], c[14], c[15]
    w_box, w_success, w_failure, w_pos, w_speed, w_height = (c[16], c[17], c[18], c[19], c[20],
                                                             c[21])
    w_miss, w_td = c[22], c[23]
    for i in range(y.shape[1]):
        p = P[i]
        energy[i] += abs(force[i]) * 0.5 * abs(v_before[i] + y[CART_VX, i]) * dt
        max_track[i] = max(max_track[i], abs(y[CART_X, i]))
        max_cart_pitch[i] = max(max_cart_pitch[i], abs(raw[11, i]))
        captured = phase[i] == CAPTURED
        box = not np.isnan(box_t[i])
        rb = kernel._mat(y[_QB, i], y[_QB + 1, i], y[_QB + 2, i], y[_QB + 3, i])
        # the failures in FAILURES order; the first that holds is the copy's
        missed = not np.isnan(miss_t[i])
        hit_track = False
        if not captured and v1 == 0.0:  # Landing-v1 has the ground instead (crashed)
            c0, c1, c2 = p[kernel.CONTACT_REL], p[kernel.CONTACT_REL + 1], \
                p[kernel.CONTACT_REL + 2]
            hit_track = -(((y[UAV_Z, i] + rb[6] * c0) + rb[7] * c1) + rb[8] * c2) <= 0.0
        off_track = y[CART_X, i] > end_x or y[CART_X, i] < begin_x
        over_limit = peak[i] > limit
        crashed = tipped = False
        if v1 != 0.0:
            if captured and not np.isnan(td_t[i]):  # the slide and tilt since touchdown
                rs = kernel._mat(y[_QS, i], y[_QS + 1, i], y[_QS + 2, i], y[_QS + 3, i])
                com = kernel._com_in_cart(p, y[:, i])
                if np.isnan(slide0[0, i]):
                    slide0[0, i], slide0[1, i] = com[0], com[1]
                slide[i] = max(slide[i], np.hypot(com[0] - slide0[0, i], com[1] - slide0[1, i]))
                cz = (rs[2] * rb[2] + rs[5] * rb[5]) + rs[8] * rb[8]
                max_tilt[i] = max(max_tilt[i], np.arccos(min(max(cz, -1.0), 1.0)))
            crashed = not np.isnan(crash_t[i])
            tipped = max_tilt[i] > upright
        fail = -1  # the failure that comes first in FAILURES, of those that hold
        for holds, code in ((missed, _MISSED), (hit_track, _HIT_TRACK), (box, _BOX),
                            (off_track, _TRACK_END), (over_limit, _LIMIT), (crashed, _CRASHED),
                            (tipped, _TIPPED)):
            if holds and (fail < 0 or code < fail):
                fail = code
        new_fail = fail >= 0 and failure[i] < 0
        if new_fail:
            failure[i] = fail
        is_box = fail == _BOX
        # a box contact after capture (a sink rate no cart motion can absorb) is recorded but
        # lets the landing finish (unless box_contact_ends says "always"), and so does a UAV
        # tipped on the platform; leaving the track always ends the episode, whatever came
        # before (a cart that ran on after such a box contact left the rails and the model)
        runs_on = (box and captured and is_box and before_capture != 0.0) or fail == _TIPPED
        ends = (fail >= 0 and not runs_on) or off_track
        # at rest: the cart, and the UAV on it (not still sliding in; on the platform: latched)
        v_cart = y[CART_VX, i]
        stopped = captured and abs(v_cart) < speed_ok and abs(y[UAV_VX, i] - v_cart) < speed_ok
        if v1 != 0.0:
            stopped = stopped and latched[i]
        success = stopped and failure[i] < 0
        terminated = ends or stopped
        truncated = not terminated and steps[i] * dt >= t_limit - 1e-9
        new_catch = not np.isnan(td_t[i]) and not caught[i]
        caught[i] = caught[i] or new_catch
        succeeded[i] = succeeded[i] or success
        pre = not captured and np.isnan(td_t[i]) and not terminated
        phi_p = phi_v = 0.0
        if pre:  # the shaping potentials (LandingTask._potentials)
            h = max(raw[2, i], 0.0)
            t_go = min(h / max(-raw[5, i], 0.5), 10.0)
            miss = abs(raw[0, i] + raw[3, i] * t_go)
            close = w_height / (w_height + h)
            phi_p = -w_pos * min(miss, 50.0) / 10.0
            phi_v = -w_speed * close * min(abs(raw[3, i]), 20.0) / 5.0
        # potential-based shaping (Ng et al. 1999): gamma phi(s') - phi(s); a box contact
        # (typically the unavoidable hard touchdown) costs w_box, the other failures w_failure
        terms[0, i] = gamma * phi_p - phi[0, i]
        terms[1, i] = gamma * phi_v - phi[1, i]
        terms[2, i] = -w_force * dt * step_peak[i] / limit
        terms[3, i] = -w_peak * (peak[i] - prev_peak[i]) / limit
        terms[4, i] = -w_effort * dt * (force[i] / f_limit) ** 2
        terms[5, i] = -w_time * dt
        terms[6, i] = w_capture if new_catch else 0.0
        if new_catch and w_td != 0.0:  # a catch graded by its along-track speed mismatch
            terms[6, i] -= w_td * min(abs(td_vx[i]), 10.0)
        terms[7, i] = -w_box if new_fail and is_box else 0.0
        terms[8, i] = w_success if success else 0.0
        terms[9, i] = -w_failure if new_fail and not is_box else 0.0
        if new_fail and fail == _MISSED and w_miss != 0.0:  # graded by how far it missed
            terms[9, i] -= w_miss * min(abs(cross_x[i]), 50.0)
        prev_peak[i] = peak[i]
        phi[0, i], phi[1, i] = phi_p, phi_v
        reward = 0.0
        for k in range(10):
            reward = reward + terms[k, i]
        ret[i] += reward
        task_ret[i] += reward - terms[0, i] - terms[1, i]
        out[0, i] = reward
        out[1, i] = 1.0 if terminated else 0.0
        out[2, i] = 1.0 if truncated else 0.0


def v1_layout(k: int) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """Names, scales and offsets of Landing-v1's rows 0-16 and ``k`` history samples."""
    return ((*OBS_NAMES_V1, *history_names(k)), np.append(OBS_SCALE_V1, np.tile(HISTORY_SCALE, k)),
            np.append(OBS_OFFSET_V1, np.zeros(k * len(HISTORY_ROWS))))


def history_names(k: int) -> tuple[str, ...]:
    """The names of ``observation.telemetry_history = k``'s rows (17..)."""
    return tuple(f"hist{j}_{row}" for j in range(1, k + 1) for row in HISTORY_ROWS)


def guidance_rows(obs: np.ndarray, clip: float) -> np.ndarray:
    """:data:`GUIDANCE_NAMES` of Landing-v1 observations ``(k, 17 + ...)``, scaled, float32."""
    o = decode(np.asarray(obs)[:, :len(OBS_NAMES_V1)])
    h = np.maximum(o["rel_z_m"], 0.0)
    t_go = np.minimum(h / np.maximum(-o["rel_vz_mps"], 0.5), 10.0)
    miss = o["rel_x_m"] + o["rel_vx_mps"] * t_go
    raw = np.stack([t_go, miss, miss / np.maximum(t_go, 0.5),
                    o["cart_speed_mps"] + o["rel_vx_mps"]], axis=1)
    return np.clip((raw - GUIDANCE_OFFSET) / GUIDANCE_SCALE, -clip, clip).astype(np.float32)


def observation_of_width(width: int) -> dict[str, Any]:
    """The ``observation`` options (``telemetry_history``, ``guidance``) of ``width`` entries."""
    return {"telemetry_history": history_of_width(width),
            "guidance": (width - len(OBS_NAMES_V1)) % len(HISTORY_ROWS) == len(GUIDANCE_NAMES)}


def history_of_width(width: int) -> int:
    """``observation.telemetry_history`` of a Landing-v1 observation of ``width`` entries."""
    n_v1 = len(OBS_NAMES_V1)
    if width >= n_v1 and (width - n_v1) % len(HISTORY_ROWS) == len(GUIDANCE_NAMES):
        width -= len(GUIDANCE_NAMES)  # observation.guidance's rows (4: never a history's 5)
    if width < n_v1 or (width - n_v1) % len(HISTORY_ROWS):
        raise ValueError(f"observation of {width} entries is not allowed for Landing-v1: "
                         f"{n_v1} plus {len(HISTORY_ROWS)} per sample of "
                         "observation.telemetry_history")
    return (width - n_v1) // len(HISTORY_ROWS)


def decode(obs: np.ndarray) -> dict[str, np.ndarray]:
    """Physical values of observations (Landing-v0's 15 or Landing-v1's 17 entries).

    Names: :data:`OBS_NAMES` or :data:`OBS_NAMES_V1`, and with
    ``observation.telemetry_history = k`` (``17 + 5 k`` entries) :func:`history_names`.
    """
    obs = np.asarray(obs, dtype=np.float64)
    width = obs.shape[-1]
    if width == len(OBS_NAMES):
        names, scale, offset = OBS_NAMES, OBS_SCALE, OBS_OFFSET
    else:
        try:
            k = history_of_width(width)
        except ValueError:
            raise ValueError(f"observation of {width} entries is not allowed: Landing-v0 has "
                             f"{len(OBS_NAMES)}, Landing-v1 {len(OBS_NAMES_V1)} (plus "
                             f"{len(HISTORY_ROWS)} per sample of "
                             "observation.telemetry_history)") from None
        names, scale, offset = v1_layout(k)
        if len(names) < width:
            names = (*names, *GUIDANCE_NAMES)
            scale, offset = np.append(scale, GUIDANCE_SCALE), np.append(offset, GUIDANCE_OFFSET)
    raw = obs * scale + offset
    return {name: raw[..., i] for i, name in enumerate(names)}


def speed_action(v_cmd_mps: np.ndarray, control: ControlConfig) -> np.ndarray:
    """The ``action_mode="speed"`` action ``(N, 1)`` that commands ``v_cmd_mps``."""
    lo, hi = control.speed_range_mps
    return np.clip(2.0 * (np.asarray(v_cmd_mps) - lo) / (hi - lo) - 1.0, -1.0, 1.0)[..., None]


def _as_mapping(config: str | Path | dict[str, Any] | None) -> dict[str, Any]:
    if config is None:
        return {}
    if isinstance(config, str | Path):
        return read_yaml(config)
    return dict(config)


RESET_OPTIONS = ("scenario_index", "cart_x_m")


class LandingEnv(SingleEnv):
    """Meet an approaching, uncontrolled UAV with the launcher's cart, then stop.

    ## Description
    A 1.5 kg fixed-wing UAV glides toward the track, uncontrolled, with its engine at constant
    thrust. The cart (levitating on superconductors, pushed by a linear motor) must be
    beneath it when its belly contact point reaches the platform, moving with it, so that
    the capture spring-damper sees little relative velocity; then both brake to rest on
    the track. Physics: ``envs.physics`` (``docs/model.md``), 2 ms RK4 under 50 Hz control.

    ## Action Space
    ``Box(-1, 1, (1,), float32)``. ``action_mode="speed"`` (default): the cart speed command,
    mapped linearly to ``control.speed_range_mps`` (-10 to 45 m/s) and tracked by a PI loop
    (``kp_Nspm`` 60, ``ki_Npm`` 30, run at the control rate, anti-windup) whose force is
    clipped to ``control.force_limit_N`` (180 N, the motor's peak rating: the landing is a
    short burst; the papers' take-offs push the 60 N continuous rating).
    ``action_mode="force"``: the motor force as a fraction of that limit. Finite actions
    outside [-1, 1] are clipped; NaN, infinite or wrongly shaped actions raise ``ValueError``.

    ## Observation Space
    ``Box(-20, 20, (15,), float32)``: ``(raw - offset) / scale``, clipped to the bounds.

    | # | quantity | unit | offset | scale |
    |---|---|---|---|---|
    | 0 | contact point P ahead of the platform centre, along the track | m | 0 | 30 |
    | 1 | P right of the platform centre | m | 0 | 0.1 |
    | 2 | P above the platform plane | m | 0 | 10 |
    | 3 | UAV minus cart velocity, along the track | m/s | 0 | 10 |
    | 4 | UAV minus cart velocity, lateral | m/s | 0 | 1 |
    | 5 | UAV minus cart climb rate (up positive) | m/s | 0 | 5 |
    | 6 | UAV pitch (nose up positive) | rad | 0 | 0.1 |
    | 7 | UAV pitch rate | rad/s | 0 | 1 |
    | 8 | UAV airspeed | m/s | 21 | 5 |
    | 9 | UAV angle of attack | rad | 0 | 0.1 |
    | 10 | cart speed along the track | m/s | 0 | 20 |
    | 11 | cart pitch | rad | 0 | 0.005 |
    | 12 | smallest support gap | m | 0.006 | 0.003 |
    | 13 | contact flag (UAV captured) | - | 0 | 1 |
    | 14 | track left ahead of the cart | m | 0 | 250 |

    Scenarios with sensor noise add Gaussian noise of ``observation.noise_std`` (physical
    units, per quantity) and may delay the observation by whole control steps.

    ## Rewards
    Per control step, each term in ``info["reward_terms"]``; they sum to the reward. Dense
    terms are rates times the control period (or differences of potentials), so the scale
    does not depend on the rate.

    - ``align_position``: potential-based shaping ``gamma phi(s') - phi(s)`` (Ng, Harada &
      Russell 1999: it leaves the optimal policy unchanged) with ``phi = -w miss / 10 m``,
      ``miss`` the predicted along-track offset of P from the platform centre at touchdown
      (``x_P + (v_uav - v_cart) t_go``, ``t_go`` from P's height and climb rate), capped at
      50 m, zero after touchdown: be beneath the UAV when it comes down;
    - ``align_speed``: the same with ``phi = -w c |v_uav - v_cart| / 5 m/s``, weighted by
      closeness ``c = h_ref / (h_ref + h)`` (``h`` P's height above the platform, ``h_ref`` =
      ``align_height_m``): match its speed as it comes down;
    - ``force``: after touchdown, ``-w`` times the step's peak capture force over the
      structural limit (1000 N): keep the loads low throughout;
    - ``peak_force``: ``-w`` times the rise of the episode's peak capture force over the
      limit; over an episode it sums to ``-w peak / limit``: the peak weighted most;
    - ``effort``: ``-w (force / force limit)^2``: motor effort;
    - ``time``: ``-w`` per second;
    - ``capture`` (+w): once, at first contact inside the platform: the UAV is caught; less
      ``touchdown_speed_per_mps`` per m/s of the UAV's along-track speed over the cart's at
      that moment (capped at 10 m/s; default 0): a catch graded by its speed match;
    - ``box_contact`` (-w): once, when a support box touches the rails (after capture this
      is usually a sink rate no cart motion can absorb, so it weighs little);
    - ``success`` (+w): once, at rest with the UAV aboard and no failure;
    - ``failure`` (-w): once, at any other failure; a missed platform costs ``miss_per_m``
      more per metre of P's along-track crossing offset from the platform centre (capped at
      50 m; default 0): a graded miss, so that a near miss is worth more than a far one
      (the shaping's potential is zero at the end, so without it every miss weighs the same).

    The shaping leaves the *discounted* objective's optimum unchanged, but its undiscounted
    sum is ``-phi(s_0)`` plus ``(1 - gamma) |phi|`` for every step spent misaligned: long,
    misaligned episodes collect it. The episode metrics therefore hold ``return`` (all
    terms) and ``task_return`` (without the two shaping terms); training selects its best
    model by ``task_return``.

    Weights in ``configs/tasks/landing.yaml`` (``reward``).

    ## Starting State
    The cart at rest at its equilibrium gap, ``track.cart_start_m`` from the track's
    beginning (the origin);
    the UAV from the scenario (``scenario=`` a name, a suite, ``random:SEED:N`` or
    ``default``, the training distribution, ``docs/tasks.md``). With several scenarios a
    copy draws one per episode from its own stream (``options={"scenario_index": k}``
    picks one; ``{"cart_x_m": x}`` starts the cart elsewhere on the track). Steady wind,
    Dryden turbulence and sensor noise come from the scenario. The reset ``info`` holds the
    calm-air touchdown prediction (``calm_touchdown_x_m``, ``calm_touchdown_time_s``).

    ## Episode End
    Termination: success when the UAV is captured and both the cart's speed and the UAV's
    speed relative to it are below ``success_speed_mps`` with no failure on the
    way (``failure_reason``); failure when P passes the platform
    plane outside the platform (``missed_platform``), the UAV reaches the track
    (``hit_track``), a support box touches the rails (``box_contact``), the cart passes a
    track end (``track_end``) or the capture force exceeds the structural limit
    (``structural_limit``). Truncation at ``time_limit_s``. At the end ``info["metrics"]``
    holds the metrics (``docs/tasks.md``, "Metrics"); the touchdown ones (``peak_reaction_force_N``,
    ``touchdown_*``, ``time_to_capture_s``) are NaN when the UAV was not caught, so that a
    miss never counts as a gentle landing in the statistics.

    ## Arguments
    ``scenario`` (default ``"default"``), ``config`` (a mapping or YAML path merged over
    ``configs/tasks/landing.yaml``; unknown keys fail), ``action_mode`` (``"speed"`` or
    ``"force"``), ``render_mode`` (``None`` or ``"rgb_array"``: ``render()`` returns a
    640x400 RGB frame of the current state, drawn by ``envs.render.FrameRenderer`` from the
    same scene description as the replay viewer; the vector faces return one per copy).

    ## Version History
    - v0: first version. Fixed 2026-12-12: a cart that leaves the track ends the episode
      even after a box contact after capture (it ran on to the time limit, off the rails,
      until the state went non-finite).
    """

    def __init__(self, scenario: str = "default", config: Any = None,
                 action_mode: str | None = None, render_mode: str | None = None):
        super().__init__(LandingTask(1, scenario, config, action_mode, render_mode))


class LandingEnvV1(SingleEnv):
    """MagLaunch/Landing-v1: the UAV flies its own stabilised approach; catch it on the cart.

    The cart's task, action, reward and episode end are :class:`LandingEnv`'s; the world
    differs (``docs/envs.md``, "Landing-v1"):

    - the UAV flies under its autopilot (``envs.autopilot``): it starts trimmed on a glide
      path of 3-6 deg toward an aim point on the track, holds its airspeed by throttle and
      the path by pitch, flares to a target sink rate and holds the track's centreline by
      bank-to-turn, wings level near the platform; at touchdown it cuts its throttle;
    - Dryden turbulence follows the mean wind (``mean_wind``: W20 = gustiness x wind);
    - the UAV's quantities in the observation (rows 0-9) come through a telemetry link
      (``envs.telemetry``: rate, latency, noise, dropouts, from the scenario) and are
      combined with the cart's own state now; row 15 is the age of that sample
      (``telemetry_age_s``, scale 0.1 s). The cart never sees the autopilot's targets;
    - the episode metrics add ``touchdown_lateral_offset_m``, ``touchdown_bank_rad``,
      ``touchdown_pitch_rad``, ``glide_path_error_m``, ``airspeed_error_mps``.

    Scenarios: ``configs/scenarios/v1/`` (``paper-landing`` is the papers' passive UAV, as in
    Landing-v0); config: ``configs/tasks/landing-v1.yaml``. Arguments as
    :class:`LandingEnv`'s.

    ## Version History
    - v1: the UAV flies its own approach (autopilot, trimmed start, consistent turbulence,
      telemetry). v0 stays registered, unchanged, so that its shipped results reproduce.
    """

    def __init__(self, scenario: str = "default", config: Any = None,
                 action_mode: str | None = None, render_mode: str | None = None):
        super().__init__(LandingTask(1, scenario, config, action_mode, render_mode, "v1"))


class LandingVecEnvV1(BatchVectorEnv):
    """N copies of :class:`LandingEnvV1` as one native vector environment."""

    def __init__(self, num_envs: int = 1, scenario: str = "default", config: Any = None,
                 action_mode: str | None = None, render_mode: str | None = None):
        super().__init__(LandingTask(num_envs, scenario, config, action_mode, render_mode,
                                     "v1"))


class LandingVecEnv(BatchVectorEnv):
    """N copies of :class:`LandingEnv` as one native vector environment (same-step autoreset).

    ``gymnasium.make_vec("MagLaunch/Landing-v0", num_envs=N, ...)`` builds it; the keyword
    arguments are those of :class:`LandingEnv`. ``reset(seed=s)`` seeds copy ``i`` with
    ``s + i``, so copy ``i`` reproduces ``LandingEnv`` reset with seed ``s + i``.
    """

    def __init__(self, num_envs: int = 1, scenario: str = "default", config: Any = None,
                 action_mode: str | None = None, render_mode: str | None = None):
        super().__init__(LandingTask(num_envs, scenario, config, action_mode, render_mode))
