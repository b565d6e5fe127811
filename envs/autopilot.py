"""The UAV's own landing autopilot, batched over N copies (Landing-v1).

A successive-loop-closure design of the kind small-UAV autopilots fly (Beard & McLain,
*Small Unmanned Aircraft*, ch. 6; ArduPilot's and PX4's landing logic for the flare), run at
every physics step (500 Hz at the default 2 ms: the roll loop limit-cycles at 50 Hz):

Longitudinal (glide path by pitch, airspeed by throttle)
    The glide path descends at ``glide_rad`` toward the aim point ``aim_x_m`` on the
    platform plane of a cart at rest (the landing surface the UAV knows). ``h`` is the
    height of the UAV's contact point P above that plane. Above the flare height the
    climb-rate command is the path's sink plus ``path_gain_ps`` times the height error;
    below it (latched once entered) it is the exponential flare
    ``dh/dt = -(h + h0) / tau`` with ``tau = h_f / (s - s_td)`` and ``h0 = tau s_td`` (``s``
    the planned sink on the path, ``s_td`` the target touchdown sink), continuous at the
    flare height and reaching ``-s_td`` at ``h = 0``. The climb-rate error (PI) and the
    feedforward ``(dh/dt_cmd + s) / V`` give the pitch command; the pitch loop (PD on
    attitude and rate, plus the trim elevator) gives the elevator. Throttle holds the
    airspeed (PI plus the trim thrust and the energy-rate feedforward
    ``m g (dh/dt_cmd + s) / V``: climbing less than the path costs thrust).
Lateral (track centreline by bank-to-turn)
    Lateral acceleration command ``-omega^2 y - 2 zeta omega dy/dt`` on the cross-track
    position and rate of P, bank command ``atan(a / g)`` within the bank limit, which
    narrows linearly from ``wings_level_height_m`` down to ``wings_level_bank_rad`` at the
    platform (wings level before touchdown: a wing tip 0.42 m out reaches the rails at
    about 16 deg of bank); the roll loop (PD) gives the aileron.
At touchdown (the UAV caught on the cart) the throttle is cut, the ailerons go neutral and
the elevator goes to ``rollout_elevator_rad`` (trailing edge down: the nose is pressed onto
the platform and the wing loses its lift, as a landing roll-out holds the nose down; in a
headwind the UAV on the cart still sees 20 m/s of air, enough to lift it off its pads).

Gains, limits, glide angle, flare height and touchdown sink are per copy (scenario data,
:class:`AutopilotConfig` defaults in the task config). The autopilot reads the UAV's own
state (its INS/GNSS and air data); the cart's policy never sees its internal targets. Per
copy it records its tracking errors over the approach: the largest glide-path height error
before the flare and the largest airspeed error, both while P is within
``error_window_m`` of the platform plane and until touchdown.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from envs.config import ConfigError, field_range, task_defaults
from envs.physics import kernel
from envs.physics.actuators import AILERON, ELEVATOR, THRUST, KernelController
from envs.physics.frames import quat_to_matrix
from envs.physics.model import PhysicsModel
from envs.physics.stateful import Stateful


@dataclass(frozen=True)
class AutopilotConfig:
    """Gains and limits of the landing autopilot (per-copy overrides from scenarios).

    Values and their meaning: ``configs/tasks/landing-v1.yaml`` (``autopilot``).
    """

    flare_height_m: float = field_range(0.2, 10.0)
    touchdown_sink_mps: float = field_range(0.05, 2.0)
    path_gain_ps: float = field_range(0.0, 5.0)
    climb_kp_radspm: float = field_range(0.0, 1.0)
    climb_ki_radpm: float = field_range(0.0, 2.0)
    pitch_kp: float = field_range(0.0, 20.0)
    pitch_kd_s: float = field_range(0.0, 2.0)
    pitch_limit_rad: float = field_range(0.05, 0.8)
    airspeed_kp_Nspm: float = field_range(0.0, 50.0)
    airspeed_ki_Npm: float = field_range(0.0, 50.0)
    lateral_omega_radps: float = field_range(0.1, 10.0)
    lateral_zeta: float = field_range(0.1, 3.0)
    bank_limit_rad: float = field_range(0.0, 0.8)
    roll_kp: float = field_range(0.0, 20.0)
    roll_kd_s: float = field_range(0.0, 2.0)
    wings_level_height_m: float = field_range(0.0, 10.0)
    wings_level_bank_rad: float = field_range(0.0, 0.5)
    rollout_elevator_rad: float = field_range(-0.8, 0.8)
    error_window_m: float = field_range(0.0, 1000.0)


GAINS = tuple(f.name for f in fields(AutopilotConfig))


@functools.cache
def default_settings() -> AutopilotConfig:
    """The settings of ``configs/tasks/landing-v1.yaml`` (their one source)."""
    return task_defaults(AutopilotConfig, "landing-v1", "autopilot")


@dataclass(frozen=True)
class Approach:
    """Per-copy plan of an approach (arrays ``(k,)``)."""

    aim_x_m: np.ndarray  #: where the glide path meets the platform plane, along the track
    glide_rad: np.ndarray  #: glide angle over the ground, positive descending
    airspeed_mps: np.ndarray  #: airspeed to hold
    ground_speed_mps: np.ndarray  #: planned ground speed on the path (trim)
    pitch_rad: np.ndarray  #: trim pitch on the path
    elevator_rad: np.ndarray  #: trim elevator
    thrust_N: np.ndarray  #: trim thrust


def check_settings(settings: dict[str, np.ndarray]) -> None:
    """Raise :class:`ConfigError` for a setting outside its range (names the field)."""
    meta = {f.name: f.metadata for f in fields(AutopilotConfig)}
    for name, value in settings.items():
        if name not in meta:
            raise ConfigError(f"unknown autopilot setting {name!r}: allowed are {list(GAINS)}")
        v = np.asarray(value, dtype=float)
        lo, hi = meta[name]["lo"], meta[name]["hi"]
        bad = ~np.isfinite(v) | (v < lo) | (v > hi)
        if np.any(bad):
            shown = float(np.ravel(v)[np.flatnonzero(np.ravel(bad))[0]])
            raise ConfigError(f"autopilot.{name} = {shown!r} is not allowed: must lie in "
                              f"[{lo}, {hi}]")


class Autopilot(KernelController, Stateful):
    """The landing autopilot of N copies (a :class:`~envs.physics.actuators.Controller`).

    ``plane_alt_m``: height of the platform plane above the rails (the landing surface);
    ``contact_rel``: the contact point P in the body frame, from the centre of mass.
    Copies start inactive (neutral controls: the papers' fixed-control UAV); :meth:`reset`
    arms copies with their approach and settings. The loops' memory is one array
    ``memory`` ``(5, N)``: whether the flare has begun (0/1), the climb-rate and airspeed
    integrators and the two error records (:data:`~envs.physics.kernel.AUTOPILOT_MEMORY`),
    shared with the compiled path, which runs the same law inside the physics step.
    """

    #: checkpointed (``envs.physics.stateful``): the approach and settings of the last
    #: reset, the loops' memory
    STATE = ("active", "thrust0", "k", "aim_x", "glide", "airspeed", "sink", "theta0", "de0",
             "thrust_trim", "tau", "h0", "memory")
    TRANSIENT = ("_rows",)

    def __init__(self, n: int, plane_alt_m: Any, contact_rel: tuple[float, float, float],
                 mass_kg: Any, g: float, thrust0: Any = 0.0):
        self.n = n
        self.plane = np.broadcast_to(np.asarray(plane_alt_m, dtype=float), (n,)).copy()
        self.contact = tuple(float(c) for c in contact_rel)
        self.mg = np.broadcast_to(np.asarray(mass_kg, dtype=float) * g, (n,)).copy()
        self.g = float(g)
        self.active = np.zeros(n, dtype=bool)
        self.thrust0 = np.broadcast_to(np.asarray(thrust0, dtype=float), (n,)).copy()
        defaults = default_settings()
        self.k = {name: np.full(n, float(getattr(defaults, name))) for name in GAINS}
        for name in ("aim_x", "glide", "airspeed", "sink", "theta0", "de0", "thrust_trim",
                     "tau", "h0"):
            setattr(self, name, np.zeros(n))
        self.memory = np.zeros((len(kernel.AUTOPILOT_MEMORY), n))
        self._rows: tuple[np.ndarray] | None = None  # the kernel's rows, until a reset

    # ---- the tracking errors the metrics read (rows of ``memory``) ------------------------
    @property
    def glide_err(self) -> np.ndarray:
        """Largest glide-path height error before the flare, inside the error window [m]."""
        return self.memory[3]

    @property
    def speed_err(self) -> np.ndarray:
        """Largest airspeed error inside the error window [m/s]."""
        return self.memory[4]

    def restored(self) -> None:
        """The kernel's rows are rebuilt from a restored state."""
        self._rows = None

    def kernel_law(self) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``(N, K)`` of :data:`~envs.physics.kernel.AUTOPILOT_SETUP` and gains, memory."""
        if self._rows is None:
            n = self.n
            setup = {"plane": self.plane, "mg": self.mg, "g": self.g,
                     "active": self.active.astype(float), "thrust0": self.thrust0,
                     "aim_x": self.aim_x, "glide": self.glide, "airspeed": self.airspeed,
                     "sink": self.sink, "theta0": self.theta0, "de0": self.de0,
                     "thrust_trim": self.thrust_trim, "tau": self.tau, "h0": self.h0,
                     "c0": self.contact[0], "c1": self.contact[1], "c2": self.contact[2]}
            cols = [setup[name] for name in kernel.AUTOPILOT_SETUP]
            cols += [self.k[name] for name in GAINS]
            self._rows = (np.ascontiguousarray(np.stack(
                [np.broadcast_to(np.asarray(c, dtype=float), (n,)) for c in cols], axis=1)),)
        return self._rows[0], self.memory

    # ---- set-up -------------------------------------------------------------------------
    def reset(self, idx: Any, approach: Approach | None, settings: dict[str, np.ndarray],
              thrust0: Any = 0.0) -> None:
        """Arm copies ``idx`` with an approach and settings ``{gain: (k,)}``.

        ``approach`` ``None``: inactive, fixed controls ``(0, 0, thrust0)``; a setting that
        is not given takes its default.
        """
        idx = np.atleast_1d(np.asarray(idx))
        check_settings(settings)
        defaults = default_settings()
        for name in GAINS:
            self.k[name][idx] = settings.get(name, getattr(defaults, name))
        self.thrust0[idx] = thrust0
        self.memory[:, idx] = 0.0
        self._rows = None
        if approach is None:
            self.active[idx] = False
            return
        a = approach
        if np.any(self.k["flare_height_m"][idx] <= 0):
            raise ConfigError("autopilot.flare_height_m must be > 0")
        self.active[idx] = True
        self.aim_x[idx] = a.aim_x_m
        self.glide[idx] = a.glide_rad
        self.airspeed[idx] = a.airspeed_mps
        self.sink[idx] = a.ground_speed_mps * np.tan(a.glide_rad)
        self.theta0[idx] = a.pitch_rad
        self.de0[idx] = a.elevator_rad
        self.thrust_trim[idx] = a.thrust_N
        s_td = self.k["touchdown_sink_mps"][idx]
        if np.any(s_td >= self.sink[idx]):
            i = int(idx[np.flatnonzero(s_td >= self.sink[idx])[0]])
            raise ConfigError(f"autopilot.touchdown_sink_mps = {self.k['touchdown_sink_mps'][i]}"
                              f" is not allowed for copy {i}: must be below the glide path's "
                              f"sink rate {self.sink[i]:.3g} m/s")
        self.tau[idx] = self.k["flare_height_m"][idx] / (self.sink[idx] - s_td)
        self.h0[idx] = self.tau[idx] * s_td

    def take(self, idx: np.ndarray) -> Autopilot:
        """The autopilot of copies ``idx`` (all per-copy memory copied)."""
        idx = np.asarray(idx)
        sub = object.__new__(Autopilot)
        sub.__dict__.update(self.__dict__)
        sub.n = int(idx.size)
        for key, v in self.__dict__.items():
            if isinstance(v, np.ndarray):
                setattr(sub, key, v[..., idx].copy())  # per copy along the last axis
        sub.k = {name: v[idx].copy() for name, v in self.k.items()}
        sub._rows = None
        return sub

    # ---- measurements -------------------------------------------------------------------
    def height_m(self, uav: np.ndarray) -> tuple[np.ndarray, Any]:
        """Height of P above the platform plane, and the body-to-f matrix."""
        r = quat_to_matrix((uav[3], uav[4], uav[5], uav[6]))
        c = self.contact
        pz = uav[2] + r[6] * c[0] + r[7] * c[1] + r[8] * c[2]
        return -pz - self.plane, r

    def path_height_m(self, x_p: np.ndarray) -> np.ndarray:
        """Height of the glide path above the platform plane at along-track ``x_p``."""
        return (self.aim_x - x_p) * np.tan(self.glide)

    # ---- the control law ----------------------------------------------------------------
    def command(self, t: np.ndarray, uav: np.ndarray, wind_f: np.ndarray | None, dt: Any,
                captured: np.ndarray | None) -> np.ndarray:
        """Actuator commands ``(3, N)`` (module docstring); updates the loops' memory."""
        k = self.k
        h, r = self.height_m(uav)
        c = self.contact
        x_p = uav[0] + r[0] * c[0] + r[1] * c[1] + r[2] * c[2]
        y_p = uav[1] + r[3] * c[0] + r[4] * c[1] + r[5] * c[2]
        v = (uav[7], uav[8], uav[9])
        va = v if wind_f is None else (v[0] - wind_f[0], v[1] - wind_f[1], v[2] - wind_f[2])
        speed = np.sqrt(va[0] * va[0] + va[1] * va[1] + va[2] * va[2])
        climb = -v[2]
        pitch = -np.arcsin(np.clip(r[6], -1.0, 1.0))
        roll = np.arctan2(r[7], r[8])
        p_rate, q_rate = uav[10], uav[11]
        # longitudinal: glide path, then the flare
        mem = self.memory
        mem[0] = np.where(self.active & (h <= k["flare_height_m"]), 1.0, mem[0])
        flaring = mem[0] != 0.0
        err_h = h - self.path_height_m(x_p)
        cmd_path = -self.sink - k["path_gain_ps"] * err_h
        cmd_flare = -(np.maximum(h, 0.0) + self.h0) / np.where(self.tau > 0, self.tau, 1.0)
        climb_cmd = np.where(flaring, cmd_flare, cmd_path)
        e_climb = climb_cmd - climb
        v_ref = np.maximum(self.airspeed, 1.0)
        ff = (climb_cmd + self.sink) / v_ref
        theta_cmd = self.theta0 + ff + k["climb_kp_radspm"] * e_climb + \
            k["climb_ki_radpm"] * mem[1]
        lim = k["pitch_limit_rad"]
        theta_cmd = np.clip(theta_cmd, -lim, lim)
        elevator = self.de0 - k["pitch_kp"] * (theta_cmd - pitch) + k["pitch_kd_s"] * q_rate
        e_speed = self.airspeed - speed
        thrust = self.thrust_trim + self.mg * ff + k["airspeed_kp_Nspm"] * e_speed + \
            k["airspeed_ki_Npm"] * mem[2]
        # lateral: cross-track by bank-to-turn, wings level near the platform
        w = k["lateral_omega_radps"]
        a_cmd = -w * w * y_p - 2.0 * k["lateral_zeta"] * w * v[1]
        frac = np.clip(h / np.maximum(k["wings_level_height_m"], 1e-9), 0.0, 1.0)
        bank_lim = k["wings_level_bank_rad"] + (k["bank_limit_rad"] - k["wings_level_bank_rad"]
                                                ) * frac
        bank_lim = np.minimum(bank_lim, k["bank_limit_rad"])
        bank_cmd = np.clip(np.arctan(a_cmd / self.g), -bank_lim, bank_lim)
        aileron = k["roll_kp"] * (bank_cmd - roll) - k["roll_kd_s"] * p_rate
        # integrators (clamped: anti-windup), error records
        on = self.active if captured is None else self.active & ~captured
        mem[1] = np.where(on, np.clip(mem[1] + e_climb * dt, -2.0, 2.0), mem[1])
        mem[2] = np.where(on, np.clip(mem[2] + e_speed * dt, -5.0, 5.0), mem[2])
        window = on & (h <= k["error_window_m"])
        mem[3] = np.where(window & ~flaring, np.maximum(mem[3], np.abs(err_h)), mem[3])
        mem[4] = np.where(window, np.maximum(mem[4], np.abs(e_speed)), mem[4])
        out = np.empty((3, self.n))
        out[ELEVATOR] = np.where(on, elevator, np.where(self.active, k["rollout_elevator_rad"],
                                                        0.0))
        out[AILERON] = np.where(on, aileron, 0.0)
        out[THRUST] = np.where(on, thrust, np.where(self.active, 0.0, self.thrust0))
        return out


def for_model(model: PhysicsModel, plane_alt_m: Any) -> Autopilot:
    """An autopilot for the copies of ``model`` (its contact point, mass and gravity)."""
    return Autopilot(model.num_copies, plane_alt_m, model.contact_rel, model.m_b, model.g,
                     model.thrust0)
