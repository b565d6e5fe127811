"""Classical cart controllers for Landing-v0 (``docs/tasks.md``, "Baselines").

All act on batches of observations with the ``predict(obs, state, episode_start,
deterministic) -> (actions, state)`` interface of a trained SB3 model, and command the
cart's speed (``action_mode="speed"``). Each keeps per-copy memory (its clock, filters,
the moment of capture) that ``episode_start`` or :meth:`LandingController.reset` clears.

``uncontrolled``
    the papers' case: drive to the calm-air touchdown point (the prediction is in the
    reset ``info``), wait there at rest with no feedback from the UAV; after capture brake
    at a fixed rate.
``follow``
    keep the cart beneath the UAV's current along-track position, then brake at a fixed rate.
``intercept``
    the classical predictive controller: filters the relative position and velocity,
    predicts the time to touchdown from the UAV's height, climb rate and vertical
    acceleration, closes the along-track offset before then while matching the UAV's speed,
    and after capture brakes with the deceleration the track left allows.
``oracle``
    not deployable: the physical floor. Its plan is the UAV's own flight with the episode's
    gusts (``LandingTask.replay_touchdown``): it tracks the line that passes the touchdown
    point at the touchdown time with the UAV's along-track speed, reading the true cart
    state, and brakes as gently as the track allows.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.estimation import CAFilter
from envs.landing import LandingConfig, decode, speed_action
from envs.physics.state import CART_VX, CART_X
from envs.physics.stateful import Stateful


def _speed_loop_lag(config: LandingConfig) -> float:
    """Time constant of the PI speed loop on the free cart: mass / kp."""
    import warnings

    from envs.physics import load_params

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        m = load_params(config.physics).cart.mass_kg
    return m / max(config.control.kp_Nspm, 1e-6)


class LandingController(Stateful):
    """Shared machinery: per-copy clock and capture memory, speed-command output.

    Its per-copy memory is declared ``STATE`` (``envs.physics.stateful``): a residual
    policy's checkpoint keeps its base's.
    """

    STATE: tuple[str, ...] = ("t", "t_capture", "v_capture", "action_lo", "action_hi")

    name = "controller"
    needs: tuple[str, ...] = ()  #: privileged inputs: "calm" (reset info), "task" (oracle)

    def __init__(self, config: LandingConfig, num_envs: int):
        if config.control.action_mode != "speed":
            raise ValueError(f"{self.name} commands the cart speed: the environment must use "
                             f"action_mode='speed', not {config.control.action_mode!r}")
        self.cfg = config
        self.n = num_envs
        self.dt = config.control_period_s
        #: Landing-v1: the largest braking deceleration once the latch holds the UAV
        self.latched_decel = 4.5
        self.t = np.zeros(num_envs)
        self.t_capture = np.full(num_envs, np.nan)
        self.v_capture = np.zeros(num_envs)
        #: the envelope of the last command (action units): where a residual correction on
        #: this controller may take the action (``agents.residual``, ``envelope: true``)
        self.action_lo = np.full((num_envs, 1), -1.0)
        self.action_hi = np.full((num_envs, 1), 1.0)

    def reset(self, idx: Any, info: dict[str, np.ndarray] | None = None) -> None:
        """Forget copies ``idx`` (a new episode); ``info``: the reset info of those copies."""
        self.t[idx] = 0.0
        self.t_capture[idx] = np.nan
        self.v_capture[idx] = 0.0

    def predict(self, observation: np.ndarray, state: Any = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True
                ) -> tuple[np.ndarray, Any]:
        obs = np.atleast_2d(np.asarray(observation, dtype=np.float64))
        if obs.shape[0] != self.n:
            raise ValueError(f"observation batch of {obs.shape[0]} is not allowed: this "
                             f"{self.name} controller was built for {self.n} copies")
        if episode_start is not None and np.any(episode_start):
            self.reset(np.flatnonzero(episode_start))
        o = decode(obs)
        captured = o["contact"] > 0.5
        new = captured & np.isnan(self.t_capture)
        self.t_capture[new] = self.t[new]
        self.v_capture[new] = o["cart_speed_mps"][new]
        v = self.command(o, captured)
        lo, hi = self.envelope(o, captured, v)
        self.action_lo = speed_action(lo, self.cfg.control)
        self.action_hi = speed_action(hi, self.cfg.control)
        self.t += self.dt
        return speed_action(v, self.cfg.control).astype(np.float32), None

    def command(self, o: dict[str, np.ndarray], captured: np.ndarray) -> np.ndarray:
        """The speed command per copy (to implement)."""
        raise NotImplementedError

    def envelope(self, o: dict[str, np.ndarray], captured: np.ndarray, v: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Speed commands a correction may reach: any before capture, none after it."""
        v_lo, v_hi = self.cfg.control.speed_range_mps
        return np.where(captured, v, v_lo), np.where(captured, v, v_hi)

    def cart_x(self, o: dict[str, np.ndarray]) -> np.ndarray:
        """Cart position along the track (``f``) from the observed track left."""
        return self.cfg.track.end_x - o["track_left_m"]

    def brake_fixed(self, rate_mps2: float = 5.0) -> np.ndarray:
        """Speed that falls at a fixed rate from the speed at capture."""
        since = np.where(np.isnan(self.t_capture), 0.0, self.t - self.t_capture)
        v = np.abs(self.v_capture) - rate_mps2 * since
        return np.sign(self.v_capture) * np.maximum(v, 0.0)

    def brake_to_track(self, o: dict[str, np.ndarray], margin_m: float = 5.0,
                       lo: float = 1.0, hi: float = 15.0) -> np.ndarray:
        """Speed one step on along the deceleration that stops the cart before the end.

        On Landing-v1's platform (the observation says whether the latch holds) the cart
        holds its speed at capture until the latch has closed, so that friction alone never
        has to hold the UAV, and then brakes no harder than ``latched_decel`` (a gentle
        stop, as P2's 4.6 m/s^2).
        """
        v = o["cart_speed_mps"]
        room = np.maximum(o["track_left_m"] - margin_m, 1.0)
        if "latched" not in o:
            decel = np.clip(v * v / (2.0 * room), lo, hi)
            return np.sign(v) * np.maximum(np.abs(v) - decel * self.dt * 2.0, 0.0)
        decel = np.clip(v * v / (2.0 * room), lo, max(lo, self.latched_decel))
        braked = np.sign(v) * np.maximum(np.abs(v) - decel * self.dt * 2.0, 0.0)
        return np.where(o["latched"] > 0.5, braked, self.v_capture)


class Uncontrolled(LandingController):
    """Wait at rest beneath the calm-air touchdown point; brake at a fixed rate after capture.

    As in P2 the cart is placed there before the episode (``start_beneath``: the evaluation
    starts the cart at the calm-air touchdown point); started elsewhere it drives there.
    """

    name = "uncontrolled"
    STATE = (*LandingController.STATE, "target")
    needs = ("calm",)
    start_beneath = True

    def __init__(self, config: LandingConfig, num_envs: int, approach_decel: float = 12.0,
                 v_max: float = 30.0):
        super().__init__(config, num_envs)
        self.target = np.zeros(num_envs)
        self.approach_decel, self.v_max = approach_decel, v_max

    def reset(self, idx: Any, info: dict[str, np.ndarray] | None = None) -> None:
        super().reset(idx, info)
        if info is not None:
            self.target[idx] = info["calm_touchdown_x_m"]

    def command(self, o: dict[str, np.ndarray], captured: np.ndarray) -> np.ndarray:
        d = self.target - self.cart_x(o)
        go = np.sign(d) * np.minimum(self.v_max, np.sqrt(2.0 * self.approach_decel * np.abs(d)))
        return np.where(captured, self.brake_fixed(), go)


class Follow(LandingController):
    """Stay beneath the UAV's current along-track position; brake at a fixed rate after."""

    name = "follow"

    def __init__(self, config: LandingConfig, num_envs: int, gain: float = 2.0):
        super().__init__(config, num_envs)
        self.gain = gain

    def command(self, o: dict[str, np.ndarray], captured: np.ndarray) -> np.ndarray:
        v_uav = o["cart_speed_mps"] + o["rel_vx_mps"]
        return np.where(captured, self.brake_fixed(), v_uav + self.gain * o["rel_x_m"])


class Intercept(LandingController):
    """Predict the touchdown, arrive there matching the UAV's speed, brake to the track left.

    Guidance: with ``T`` the predicted time to touchdown, ``e`` the along-track offset of the
    UAV's contact point from the platform centre, ``de`` the relative speed and ``a_t`` the
    UAV's along-track acceleration, the minimum-effort acceleration that brings both ``e``
    and ``de`` to zero at ``T`` is ``u = 6 e / T^2 + 4 de / T + a_t`` (the zero-effort-miss /
    zero-effort-velocity law). It is turned into a speed command through the speed loop's
    response time, kept within the braking distance of both track ends, and ``T`` comes from
    ``h + climb t + a_z t^2 / 2 = 0`` with filtered height, climb rate and vertical
    acceleration (first-order filters against sensor noise).
    """

    name = "intercept"
    STATE = (*LandingController.STATE, "est", "v_uav", "az", "ax", "age", "since", "last")

    def __init__(self, config: LandingConfig, num_envs: int, smoothing: float = 0.6,
                 t_min_s: float = 0.12, accel_max: float = 80.0, brake_decel: float = 40.0,
                 latency_horizon: float = 2.5):
        super().__init__(config, num_envs)
        self.smoothing, self.t_min = smoothing, t_min_s
        self.latency_horizon = latency_horizon
        self.accel_max, self.brake_decel = accel_max, brake_decel
        self.t_resp = _speed_loop_lag(config)
        self.est = np.full((4, num_envs), np.nan)  # dx, dvx, height, climb (filtered)
        self.v_uav = np.full(num_envs, np.nan)
        self.az = np.zeros(num_envs)
        self.ax = np.zeros(num_envs)
        # Landing-v1's telemetry: the age of the last sample, and at the last new sample the
        # time since the one before, the climb rate and the UAV's speed
        self.age = np.full(num_envs, np.inf)
        self.since = np.zeros(num_envs)
        self.last = np.full((2, num_envs), np.nan)

    def reset(self, idx: Any, info: dict[str, np.ndarray] | None = None) -> None:
        super().reset(idx, info)
        self.est[:, idx] = np.nan
        self.v_uav[idx] = np.nan
        self.az[idx] = 0.0
        self.ax[idx] = 0.0
        self.age[idx] = np.inf
        self.since[idx] = 0.0
        self.last[:, idx] = np.nan

    def time_to_touchdown(self, h: np.ndarray, climb: np.ndarray, az: np.ndarray) -> np.ndarray:
        """Smallest positive root of ``h + climb t + az t^2 / 2`` (linear when it has none).

        In Landing-v1's flare this straight-line estimate is short (the sink decays); a
        flare-aware estimate (the exponential ``dh/dt = -(h + h0)/tau`` fitted to the
        filtered climb rate and vertical acceleration) was measured and left out: it
        brought the along-track speed at touchdown from 0.30 to 0.34 m/s (p95 over
        ``random:2026:200``) and the telemetry scenario's force from 76 to 94 N, the law
        with the shorter horizon converging earlier (docs/agents.md).
        """
        acc = np.minimum(az, 0.0)
        disc = climb * climb - 2.0 * acc * h
        with np.errstate(invalid="ignore", divide="ignore"):
            t_quad = np.where(acc < -1e-6, (climb + np.sqrt(np.maximum(disc, 0.0))) / -acc,
                              np.inf)
        t_lin = np.where(climb < -0.05, h / np.maximum(-climb, 0.05), 30.0)
        t = np.where(np.isfinite(t_quad) & (disc >= 0.0), np.minimum(t_quad, t_lin), t_lin)
        return np.clip(t, self.t_min, 30.0)

    def estimate(self, o: dict[str, np.ndarray]) -> tuple[np.ndarray, ...]:
        """Filtered ``(e, de, a_t, t_go)`` from the observations."""
        if "telemetry_age_s" in o:
            return self.estimate_telemetry(o)
        z = np.stack([o["rel_x_m"], o["rel_vx_mps"], o["rel_z_m"], o["rel_vz_mps"]])
        v_cart = o["cart_speed_mps"]
        fresh = np.isnan(self.est[0])
        prev = np.where(fresh, z, self.est)
        pred = prev.copy()
        pred[0] += prev[1] * self.dt
        pred[2] += prev[3] * self.dt
        a = self.smoothing
        est = np.where(fresh, z, a * z + (1.0 - a) * pred)
        v_uav = v_cart + est[1]
        prev_v = np.where(np.isnan(self.v_uav), v_uav, self.v_uav)
        self.az = np.where(fresh, 0.0, 0.7 * self.az + 0.3 * (est[3] - prev[3]) / self.dt)
        self.ax = np.where(fresh, 0.0, 0.9 * self.ax + 0.1 * (v_uav - prev_v) / self.dt)
        self.est, self.v_uav = est, v_uav
        e, de, h, climb = est
        return e, de, self.ax, self.time_to_touchdown(np.maximum(h, 0.0), climb, self.az)

    def estimate_telemetry(self, o: dict[str, np.ndarray]) -> tuple[np.ndarray, ...]:
        """:meth:`estimate` for Landing-v1, whose UAV quantities come through a link.

        They are ``telemetry_age_s`` old and held between updates: P is carried forward by
        the UAV's own velocity over that age; the filters take a measurement only when a
        new sample has arrived (the age fell) and predict in between; the UAV's
        accelerations come from successive samples over the time between them. The
        guidance horizon is never shorter than ``latency_horizon`` times the age: the
        zero-effort law's gain grows as ``1 / t_go^2``, and with a delay in the loop it
        must stop growing at a few delays (with 0.1 s of latency and 15 Hz updates the
        cart otherwise oscillates in the last 0.1 s, 2-3 m/s at touchdown).
        """
        age = o["telemetry_age_s"]
        v_cart = o["cart_speed_mps"]
        z = np.stack([o["rel_x_m"] + (o["rel_vx_mps"] + v_cart) * age, o["rel_vx_mps"],
                      o["rel_z_m"] + o["rel_vz_mps"] * age, o["rel_vz_mps"]])
        fresh = np.isnan(self.est[0])
        new = fresh | (age < self.age + 0.5 * self.dt)
        self.age = age
        self.since += self.dt
        prev = np.where(fresh, z, self.est)
        pred = prev.copy()
        pred[0] += prev[1] * self.dt
        pred[2] += prev[3] * self.dt
        a = self.smoothing
        est = np.where(fresh, z, np.where(new, a * z + (1.0 - a) * pred, pred))
        v_uav = v_cart + est[1]
        old = new & ~fresh & ~np.isnan(self.last[0])
        gap = np.maximum(self.since, self.dt)
        self.az = np.where(fresh, 0.0, np.where(old, 0.7 * self.az + 0.3 * (
            est[3] - self.last[0]) / gap, self.az))
        self.ax = np.where(fresh, 0.0, np.where(old, 0.9 * self.ax + 0.1 * (
            v_uav - self.last[1]) / gap, self.ax))
        self.last = np.where(new, np.stack([est[3], v_uav]), self.last)
        self.since = np.where(new, 0.0, self.since)
        self.est, self.v_uav = est, v_uav
        e, de, h, climb = est
        t_go = self.time_to_touchdown(np.maximum(h, 0.0), climb, self.az)
        return e, de, self.ax, np.maximum(t_go, self.latency_horizon * age)

    def guide(self, e: np.ndarray, de: np.ndarray, a_t: np.ndarray, t_go: np.ndarray,
              x: np.ndarray, v_cart: np.ndarray) -> np.ndarray:
        """Speed command of the zero-effort-miss/velocity law, within the track's limits."""
        t_go = np.maximum(t_go, self.t_min)
        u = np.clip(6.0 * e / t_go**2 + 4.0 * de / t_go + a_t, -self.accel_max, self.accel_max)
        v = v_cart + u * self.t_resp
        return np.clip(v, *self.track_limits(x))

    def track_limits(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The speeds from which the cart can still stop before either track end."""
        tr = self.cfg.track
        room_fwd = np.maximum(tr.end_x - 2.0 - x, 0.0)
        room_back = np.maximum(x - tr.begin_x - 2.0, 0.0)
        return (-np.sqrt(2 * self.brake_decel * room_back),
                np.sqrt(2 * self.brake_decel * room_fwd))

    def envelope(self, o: dict[str, np.ndarray], captured: np.ndarray, v: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Within the track's braking limits before capture, none after it."""
        lo, hi = self.track_limits(self.cart_x(o))
        return np.where(captured, v, lo), np.where(captured, v, hi)

    def command(self, o: dict[str, np.ndarray], captured: np.ndarray) -> np.ndarray:
        e, de, a_t, t_go = self.estimate(o)
        v = self.guide(e, de, a_t, t_go, self.cart_x(o), o["cart_speed_mps"])
        return np.where(captured, self.brake_to_track(o), v)


class Kalman(Intercept):
    """Intercept's guidance on a Kalman estimate of the UAV, latency compensated.

    The strongest deployable classical controller of the suite (docs/agents.md, "The
    kalman baseline"). Per axis (along the track, height) a constant-acceleration Kalman
    filter (``agents.estimation.CAFilter``) tracks the UAV's contact point P in the track
    frame from the telemetry samples: each sample is taken at its own time (now less the
    sensor delay less its age, observation row 15), the filter is predicted to that time
    and updated with the sampled position and velocity; between samples and through
    dropouts it is only predicted. The along-track measurement is P's offset from the
    platform centre plus the cart's own position, which a one-state filter estimates from
    the cart's odometry (its speed, integrated) and its track position; the cart's estimate
    cancels again when the offset is formed, so its error does not reach the guidance.
    Where the observation is delayed, the cart's position and speed are carried through
    the delay with the speed commands sent since and the speed loop's model (the cart's
    nominal mass and the loop's gain). For the guidance both are predicted to now plus
    ``lead_s``: the along-track offset, the relative speed and the UAV's acceleration
    enter intercept's zero-effort-miss/velocity law, and the time to go comes from the
    height filter at its last sample (straight-line, or quadratic where the UAV accelerates
    downwards) less the time since and less ``margin_s`` (the law converges that long
    before the touchdown and then holds the UAV's speed), never shorter than
    ``horizon_ages`` times the data's age nor than ``min_time_to_go_s``. The law tracks a
    reference that brings P to ``aim_m`` from the platform centre at the touchdown with the
    UAV ``aim_speed_mps`` faster than the cart (so ``aim_speed_mps`` times the time to
    touchdown behind the aim before it).

    Settings: ``kalman`` in the task config (process noise as white-jerk spectral
    densities, measurement noise: "link", the episode's configured telemetry noise plus the
    sensor noise where the scenario turns it on, as the reset ``info`` says). Without a
    reset ``info`` a copy keeps the sensors it had (at first: an ideal link, no sensor noise).
    """

    name = "kalman"
    STATE = (*Intercept.STATE, "cart", "cart_v", "cart_now", "commands", "r", "r_cart",
             "noisy", "link", "delay", "age_prev")
    PARTS = ("fx", "fz")
    #: the cart's odometry error per control step (the integration of its speed) [m]
    ODOMETRY_M = 1e-3
    #: the longest sensor delay carried through (control steps; a scenario allows 10)
    MAX_DELAY = 10

    def __init__(self, config: LandingConfig, num_envs: int, **kw: Any):
        super().__init__(config, num_envs, **kw)
        kc = config.kalman
        if kc is None:
            raise ValueError("kalman needs the task config's 'kalman' settings (Landing-v1's "
                             "configs/tasks/landing-v1.yaml)")
        self.kc = kc
        n = num_envs
        self.t_min = kc.min_time_to_go_s
        self.fx = CAFilter(n, kc.jerk_psd_along_m2ps5)
        self.fz = CAFilter(n, kc.jerk_psd_height_m2ps5)
        self.lead = self.t_resp if kc.lead_s == "lag" else float(kc.lead_s)
        #: the speed loop's share of a speed error closed in one control step (free cart)
        self.loop_gain = min(self.dt / self.t_resp, 1.0)
        noise = config.observation.noise_std
        #: the cart's sensor noise (variances) where a scenario turns it on: P's offset,
        #: height, the two relative velocities, the cart's position and speed
        self.sensor_var = np.array([noise.get(k, 0.0) ** 2 for k in (
            "rel_x_m", "rel_z_m", "rel_vx_mps", "rel_vz_mps", "track_left_m",
            "cart_speed_mps")])
        self.link = np.zeros((3, n))  # the telemetry's position, height, velocity noise [m, m/s]
        self.noisy = np.zeros(n, dtype=bool)
        self.r = np.zeros((4, n))  # measurement variances: along p, v; height p, v
        self.r_cart = np.zeros((2, n))  # the cart's position and speed measurement variances
        self.delay = np.zeros(n, dtype=int)  # the observation's delay [control steps]
        self.cart = np.full((2, n), np.nan)  # the cart's position (observed time), variance
        self.cart_v = np.zeros(n)  # the cart's last measured speed
        self.cart_now = np.zeros((2, n))  # the cart's position and speed now
        self.commands = np.zeros((self.MAX_DELAY, n))  # speed commands sent, newest first
        self.age_prev = np.full(n, np.inf)
        self._set_noise(np.arange(n))

    def reset(self, idx: Any, info: dict[str, np.ndarray] | None = None) -> None:
        super().reset(idx, info)
        idx = np.atleast_1d(np.arange(self.n)[idx])
        if info is not None:
            if "sensor_noise" in info:
                self.noisy[idx] = np.asarray(info["sensor_noise"], dtype=bool)
                delay = np.asarray(info["sensor_delay_steps"], dtype=int)
                if np.any((delay < 0) | (delay > self.MAX_DELAY)):
                    raise ValueError(f"kalman: sensor_delay_steps = {delay.max()} is not "
                                     f"allowed: must lie in [0, {self.MAX_DELAY}]")
                self.delay[idx] = delay
            for j, key in enumerate(("position_noise_m", "height_noise_m",
                                     "velocity_noise_mps")):
                if f"telemetry_{key}" in info:
                    self.link[j, idx] = info[f"telemetry_{key}"]
            self._set_noise(idx)
        self.fx.ready[idx] = False
        self.fz.ready[idx] = False
        self.cart[:, idx] = np.nan
        self.cart_v[idx] = 0.0
        self.cart_now[:, idx] = 0.0
        self.commands[:, idx] = 0.0
        self.age_prev[idx] = np.inf

    def _set_noise(self, idx: np.ndarray) -> None:
        """The measurement variances of copies ``idx`` from their link and sensors."""
        kc, sv = self.kc, self.sensor_var
        on = self.noisy[idx].astype(float)

        def sigma(setting: Any, link: np.ndarray) -> np.ndarray:
            return link if setting == "link" else np.full(idx.size, float(setting))

        pos = sigma(kc.position_noise_m, self.link[0, idx])
        hgt = sigma(kc.height_noise_m, self.link[1, idx])
        vel = sigma(kc.velocity_noise_mps, self.link[2, idx])
        fm, fv = kc.noise_floor_m ** 2, kc.noise_floor_mps ** 2
        self.r[0, idx] = np.maximum(pos**2 + on * sv[0], fm)
        self.r[1, idx] = np.maximum(vel**2 + on * (sv[2] + sv[5]), fv)
        self.r[2, idx] = np.maximum(hgt**2 + on * sv[1], fm)
        self.r[3, idx] = np.maximum(vel**2 + on * sv[3], fv)
        self.r_cart[0, idx] = on * sv[4]
        self.r_cart[1, idx] = on * sv[5]

    def _track_cart(self, o: dict[str, np.ndarray]) -> None:
        """The cart at the observation's time (odometry and track position) and now.

        A one-state filter: the position is carried by the measured speed (trapezoidal)
        and corrected by the measured track position. Through the observation's delay
        the cart's speed follows the commands sent since, by the speed loop's model.
        """
        x_m, v_m = self.cart_x(o), o["cart_speed_mps"]
        fresh = np.isnan(self.cart[0])
        var = self.cart[1] + 0.5 * self.r_cart[1] * self.dt**2 + self.ODOMETRY_M**2
        pred = self.cart[0] + 0.5 * (self.cart_v + v_m) * self.dt
        gain = var / (var + self.r_cart[0])
        self.cart[0] = np.where(fresh, x_m, pred + gain * (x_m - pred))
        self.cart[1] = np.where(fresh, self.r_cart[0], (1.0 - gain) * var)
        self.cart_v = v_m
        x, v = self.cart[0].copy(), v_m.copy()
        for j in range(int(self.delay.max(initial=0)) - 1, -1, -1):  # oldest command first
            on = j < self.delay
            v_next = v + self.loop_gain * (self.commands[j] - v)
            x = np.where(on, x + 0.5 * (v + v_next) * self.dt, x)
            v = np.where(on, v_next, v)
        self.cart_now[0], self.cart_now[1] = x, v

    def command(self, o: dict[str, np.ndarray], captured: np.ndarray) -> np.ndarray:
        e, de, a_t, t_go = self.estimate(o)
        x, v_cart = self.cart_now
        v = np.where(captured, self.brake_to_track(dict(o, cart_speed_mps=v_cart)),
                     self.guide(e, de, a_t, t_go, x, v_cart))
        self.commands[1:] = self.commands[:-1]
        self.commands[0] = v
        return v

    def estimate(self, o: dict[str, np.ndarray]) -> tuple[np.ndarray, ...]:
        """``(e, de, a_t, t_go)`` from the filters, predicted to now plus the lead."""
        self._track_cart(o)
        age = o["telemetry_age_s"] if "telemetry_age_s" in o else np.zeros(self.n)
        delay_s = self.delay * self.dt
        t_sample = self.t - delay_s - age
        new = ~self.fx.ready | (age < self.age_prev + 0.5 * self.dt)
        self.age_prev = age
        zx = np.stack([o["rel_x_m"] + self.cart[0], o["rel_vx_mps"] + o["cart_speed_mps"]])
        zz = np.stack([o["rel_z_m"], o["rel_vz_mps"]])
        rx = np.stack([self.r[0] + self.cart[1], self.r[1]])
        rz = self.r[2:]
        upd = np.flatnonzero(new & self.fx.ready)
        first = np.flatnonzero(~self.fx.ready)
        if first.size:
            a0 = self.kc.accel_prior_mps2 ** 2
            self.fx.start(first, t_sample[first], zx[:, first], rx[:, first], a0)
            self.fz.start(first, t_sample[first], zz[:, first], rz[:, first], a0)
        if upd.size:
            self.fx.update(upd, t_sample[upd], zx[:, upd], rx[:, upd])
            self.fz.update(upd, t_sample[upd], zz[:, upd], rz[:, upd])
        t_pred = self.t + self.lead
        sx, _ = self.fx.predicted(t_pred)
        x_cart, v_cart = self.cart_now
        # the time to go from the height filter at its last sample (straight-line, or the
        # quadratic where the UAV accelerates downwards), less the time since: carrying the
        # flare's deceleration forward over a long age would predict the sink away
        t_td = self.time_to_touchdown(np.maximum(self.fz.s[0], 0.0), self.fz.s[1],
                                      self.fz.s[2]) - (t_pred - self.fz.t)
        # the reference the law tracks: P reaching aim_m at the touchdown while the UAV
        # closes at aim_speed_mps, so it is aim_speed_mps x t_td behind the aim now
        ref = self.kc.aim_m - self.kc.aim_speed_mps * np.maximum(t_td, 0.0)
        e = sx[0] - (x_cart + v_cart * self.lead) - ref
        de = sx[1] - v_cart - self.kc.aim_speed_mps
        t_go = t_td - self.kc.margin_s
        return e, de, sx[2], np.maximum(t_go, self.kc.horizon_ages * (age + delay_s))


class Oracle(Intercept):
    """The intercept law fed with the truth: the physical floor, not deployable.

    Its plan is the UAV's own flight with the episode's gusts
    (``LandingTask.replay_touchdown``): the exact touchdown time. Its inputs are the true
    state (no sensor noise, no delay): the contact point's offset from the platform centre,
    the relative speed, the UAV's acceleration. It then flies the same guidance law as
    ``intercept`` and brakes as gently as the track allows.
    """

    name = "oracle"
    STATE = (*Intercept.STATE, "t_td")
    needs = ("task",)

    def __init__(self, config: LandingConfig, num_envs: int, **kw: Any):
        super().__init__(config, num_envs, **kw)
        self.t_td = np.full(num_envs, np.nan)
        self.task: Any = None

    def bind(self, task: Any) -> None:
        """The environment's task: the oracle reads the true state and plans from it."""
        if task.num_envs != self.n:
            raise ValueError("oracle: the task's batch size differs from the controller's")
        self.task = task

    def reset(self, idx: Any, info: dict[str, np.ndarray] | None = None) -> None:
        super().reset(idx, info)
        if self.task is None:
            raise RuntimeError("oracle: call bind(task) before reset (it needs the UAV's "
                               "exact flight)")
        idx = np.atleast_1d(np.arange(self.n)[idx])
        self.t_td[idx] = self.task.replay_touchdown(idx)["time_s"]

    def estimate(self, o: dict[str, np.ndarray]) -> tuple[np.ndarray, ...]:
        raw = self.task._raw_obs(None, true=True)  # noise-free, undelayed, no telemetry
        v_cart = raw[10]
        v_uav = v_cart + raw[3]
        prev_v = np.where(np.isnan(self.v_uav), v_uav, self.v_uav)
        self.ax = np.where(np.isnan(self.v_uav), 0.0, (v_uav - prev_v) / self.dt)
        self.v_uav = v_uav
        t_go = np.where(np.isnan(self.t_td), 30.0, self.t_td - self.t)
        return raw[0], raw[3], self.ax, t_go

    def command(self, o: dict[str, np.ndarray], captured: np.ndarray) -> np.ndarray:
        y = self.task.sim.state
        e, de, a_t, t_go = self.estimate(o)
        v = self.guide(e, de, a_t, t_go, y[CART_X], y[CART_VX])
        o = dict(o, cart_speed_mps=y[CART_VX], track_left_m=self.cfg.track.end_x - y[CART_X])
        return np.where(captured, self.brake_to_track(o), v)


BASELINES = {c.name: c for c in (Uncontrolled, Follow, Intercept, Kalman, Oracle)}
