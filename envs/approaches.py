"""Landing-v1 scenarios: the UAV flies its own stabilised approach under its autopilot.

Scenarios are data under ``configs/scenarios/v1/`` (one YAML per named scenario,
``distribution.yaml`` for the training distribution, ``suites.yaml``). A scenario gives

``approach``
    where the glide path starts and ends: the horizontal distance of the UAV's contact
    point P before the aim point, the glide angle over the ground, the airspeed, the aim
    point along the track (from the cart's start: the track's origin) and a lateral start
    offset. The UAV starts *trimmed* on that path (``envs.physics.trim``: steady flight,
    wings level, crabbed into a crosswind; P exactly on the glide path), so calm air gives
    no transient; only a lateral offset makes the autopilot bank;
``autopilot``
    overrides of the autopilot's settings (``envs.autopilot.AutopilotConfig``: flare
    height, touchdown sink, gains, limits);
``wind``
    steady wind (along, across, down) and Dryden turbulence: a named intensity (W20 of
    MIL-F-8785C: light 15 kt, moderate 30 kt, severe 45 kt) or ``mean_wind``: W20 equal to
    ``gustiness`` times the mean wind speed (the low-altitude model takes the wind at
    20 ft; the steady wind is taken as that wind; gustiness > 1 stands for rough terrain);
``telemetry``
    the radio link of the UAV's state to the cart (``envs.telemetry``: rate, latency,
    GNSS-grade position and velocity noise, dropouts);
``sensors``
    Landing-v0's Gaussian observation noise and whole-step delay, on top.

``plant``
    how the plant departs from the nominal values the baselines assume (``mismatch``):
    factor ranges on the UAV's and the cart's mass, the motor's force limit, the speed
    loop's lag, the suspension's stiffness and the cart's drag, drawn per episode;
``gust``
    a discrete 1-cosine gust on short final (``gust-front``, MIL-F-8785C), drawn per
    episode.

A scenario may instead give ``uav`` (Landing-v0's start of a passive UAV with the papers'
fixed controls, ``envs.scenarios.UAVStart``): ``paper-landing`` stays the papers' case.

Specs resolve along :func:`envs.scenarios.resolve`'s path with :class:`ApproachWorld`: a
name, a suite, ``random:SEED:N`` or ``default`` (the pool of the task config), and the
further training distribution ``degraded-train`` (its pool) or ``degraded-train:SEED:N``.
Draws whose approach the UAV cannot fly (no trim within the
actuator limits with a margin: a steep glide in a tailwind needs negative thrust), whose
calm-air touchdown (steady wind, no gusts, the autopilot flying: a UAV-only flight at
:data:`SCREEN_DT_S`) misses the usable track, or which the cart could not reach from rest (the
touchdown closer than ``v^2 / (2 a)`` with ``a = REACH_ACCEL_MPS2``) are redrawn; a named
scenario that fails these checks is an error.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from envs.autopilot import (
    GAINS,
    Approach,
    AutopilotConfig,
    check_settings,
    default_settings,
    for_model,
)
from envs.config import CONFIGS, ConfigError, build, field_range
from envs.passive import SCREEN_DT_S as PASSIVE_SCREEN_DT_S
from envs.passive import UAV_FIELDS
from envs.physics import LauncherParams, PhysicsModel, uav_flight_state
from envs.physics.prediction import platform_altitude_m, predict_touchdown
from envs.physics.trim import trim_glide
from envs.scenarios import (
    DISTRIBUTION,
    W20_MPS,
    Request,
    SensorSpec,
    Track,
    UAVStart,
    check_range,
    digest,
    distribution_data,
    resolve,
    scenario_data,
)

V1_DIR = CONFIGS / "scenarios" / "v1"
CACHE_VERSION = 2  # 2: the plant and gust ranges
#: step of the calm-air screening flights: the autopilot's loops at 250 Hz; touchdown points
#: within 1 mm of the 2 ms flight (measured on 512 draws), at half the cost
SCREEN_DT_S = 0.004
REACH_ACCEL_MPS2 = 30.0  # the cart must be able to reach the UAV's speed before touchdown
THRUST_MARGIN_N = 0.2  # trim thrust at least this far from 0 and from the maximum
ELEVATOR_MARGIN_RAD = 0.05
TELEMETRY = ("rate_hz", "latency_s", "position_noise_m", "height_noise_m",
             "velocity_noise_mps", "dropout")
Turbulence = Literal["none", "light", "moderate", "severe", "mean_wind"]


@dataclass(frozen=True)
class ApproachSpec:
    """The glide path the UAV's autopilot flies (its start and its aim point)."""

    distance_m: float = field_range(20.0, 1000.0, doc="horizontal distance of P before the "
                                    "aim point at the start [m]")
    glide_deg: float = field_range(1.0, 10.0, doc="glide angle over the ground [deg]")
    airspeed_mps: float = field_range(10.0, 30.0, doc="airspeed to hold [m/s]")
    aim_m: float = field_range(-20.0, 250.0, doc="aim point (glide path on the platform "
                               "plane) along the track from the cart's start [m]")
    lateral_m: float = field_range(-2.0, 2.0, default=0.0, doc="start offset from the "
                                   "track's axis [m]")


@dataclass(frozen=True)
class WindV1:
    """Steady wind and turbulence (Dryden, MIL-F-8785C low altitude)."""

    steady_mps: tuple[float, float, float] = field_range(
        -15.0, 15.0, default=(0.0, 0.0, 0.0), doc="wind along, across, down [m/s]")
    turbulence: Turbulence = "mean_wind"
    gustiness: float = field_range(0.0, 5.0, default=1.0, doc="with mean_wind: W20 = "
                                   "gustiness x the mean wind speed")


@dataclass(frozen=True)
class TelemetrySpec:
    """The UAV-to-cart link (``envs.telemetry``); the defaults are an ideal link."""

    rate_hz: float = field_range(1.0, 50.0, default=50.0, doc="update rate [Hz]")
    latency_s: float = field_range(0.0, 0.5, default=0.0, doc="latency [s]")
    position_noise_m: float = field_range(0.0, 10.0, default=0.0,
                                          doc="horizontal position noise (1 sigma) [m]")
    height_noise_m: float = field_range(0.0, 10.0, default=0.0,
                                        doc="vertical position noise (1 sigma) [m]")
    velocity_noise_mps: float = field_range(0.0, 10.0, default=0.0,
                                            doc="velocity noise per axis (1 sigma) [m/s]")
    dropout: float = field_range(0.0, 0.99, default=0.0, doc="probability of a lost sample")


#: the plant's factors (:class:`PlantSpec`), in the order they are drawn at a reset
PLANT = ("uav_mass", "cart_mass", "motor_force", "speed_loop_lag", "levitation_stiffness",
         "cart_drag")
#: the discrete gust's quantities (:class:`GustSpec`), in the order they are drawn
GUST = ("along_mps", "down_mps", "length_m", "lead_s")


def _factor(lo: float, hi: float, doc: str) -> Any:
    return field_range(lo, hi, default=(1.0, 1.0), doc=doc)


@dataclass(frozen=True)
class PlantSpec:
    """How the plant departs from the nominal values the baselines assume.

    Each a range ``[lo, hi]`` of a factor on the nominal value, drawn uniformly per copy at
    every reset (its own random stream: ``envs.landing``); ``[1, 1]`` is the nominal
    plant. What each factor scales: docs/envs.md, "The degraded world".
    """

    uav_mass: tuple[float, float] = _factor(0.05, 10.0, "the UAV's mass")
    cart_mass: tuple[float, float] = _factor(0.05, 10.0, "the cart's mass")
    motor_force: tuple[float, float] = _factor(0.05, 1.0, "the motor's force limit")
    speed_loop_lag: tuple[float, float] = _factor(0.1, 10.0, "the speed loop's time "
                                                  "constant (its gains divided by it)")
    levitation_stiffness: tuple[float, float] = _factor(0.05, 10.0, "every stiffness of the "
                                                        "suspension")
    cart_drag: tuple[float, float] = _factor(0.0, 100.0, "the cart's drag area")

    def __post_init__(self) -> None:
        for f in PLANT:
            check_range(f"plant.{f}", *getattr(self, f))

    @property
    def nominal(self) -> bool:
        """Every factor exactly 1."""
        return all(getattr(self, f) == (1.0, 1.0) for f in PLANT)


@dataclass(frozen=True)
class GustSpec:
    """A discrete gust on short final (MIL-F-8785C's 1-cosine shape), drawn per copy.

    With ``x`` the distance the UAV has flown into it, each component is
    ``V/2 (1 - cos(pi x / d))`` for ``0 <= x <= d`` and ``V`` beyond (``d``: the gust
    length); the UAV enters it ``lead_s`` before its calm-air touchdown. The magnitudes of
    ``V`` are drawn within the ranges, each with its sign drawn too (a head- or tailwind
    gust, an up- or downdraft).
    """

    along_mps: tuple[float, float] = field_range(0.0, 15.0, doc="|V| along the track [m/s]")
    down_mps: tuple[float, float] = field_range(0.0, 10.0, doc="|V| vertical [m/s]")
    length_m: tuple[float, float] = field_range(1.0, 500.0, doc="gust length d [m]")
    lead_s: tuple[float, float] = field_range(0.0, 20.0, doc="entered this long before the "
                                              "calm-air touchdown [s]")

    def __post_init__(self) -> None:
        for f in GUST:
            check_range(f"gust.{f}", *getattr(self, f))


@dataclass(frozen=True)
class ApproachScenario:
    """One Landing-v1 scenario: an autopilot approach (or a passive UAV: ``uav``)."""

    name: str
    approach: ApproachSpec | None = None
    uav: UAVStart | None = None
    autopilot: dict[str, float] = field(default_factory=dict)
    wind: WindV1 = field(default_factory=WindV1)
    telemetry: TelemetrySpec = field(default_factory=TelemetrySpec)
    sensors: SensorSpec = field(default_factory=SensorSpec)
    plant: PlantSpec = field(default_factory=PlantSpec)
    gust: GustSpec | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if (self.approach is None) == (self.uav is None):
            raise ConfigError(f"scenario {self.name}: give exactly one of 'approach' (the "
                              "autopilot flies) or 'uav' (a passive UAV)")
        check_settings({f"{k}": v for k, v in self.autopilot.items()})


@dataclass(frozen=True)
class ApproachDistribution:
    """The Landing-v1 training distribution: uniform ranges ``[lo, hi]``."""

    distance_m: tuple[float, float] = field_range(20.0, 1000.0)
    glide_deg: tuple[float, float] = field_range(1.0, 10.0)
    airspeed_mps: tuple[float, float] = field_range(10.0, 30.0)
    aim_m: tuple[float, float] = field_range(-20.0, 250.0)
    lateral_m: tuple[float, float] = field_range(-2.0, 2.0)
    flare_height_m: tuple[float, float] = field_range(0.2, 10.0)
    touchdown_sink_mps: tuple[float, float] = field_range(0.05, 2.0)
    wind_along_mps: tuple[float, float] = field_range(-15.0, 15.0)
    wind_across_mps: tuple[float, float] = field_range(-15.0, 15.0)
    gustiness: tuple[float, float] = field_range(0.0, 5.0)
    #: ``mean_wind``: W20 = gustiness x the mean wind speed; a named level: that W20
    turbulence: Turbulence = "mean_wind"
    rate_hz: tuple[float, float] = field_range(1.0, 50.0, default=(50.0, 50.0))
    latency_s: tuple[float, float] = field_range(0.0, 0.5, default=(0.0, 0.0))
    position_noise_m: tuple[float, float] = field_range(0.0, 10.0, default=(0.0, 0.0))
    height_noise_m: tuple[float, float] = field_range(0.0, 10.0, default=(0.0, 0.0))
    velocity_noise_mps: tuple[float, float] = field_range(0.0, 10.0, default=(0.0, 0.0))
    dropout: tuple[float, float] = field_range(0.0, 0.99, default=(0.0, 0.0))
    sensor_noise: bool = False
    delay_steps: int = field_range(0, 10, default=0)
    #: the degradations mixed in, each on for a draw with its odds (off: the ideal link,
    #: no sensor noise or delay, the nominal plant, no gust)
    link_odds: float = field_range(0.0, 1.0, default=1.0)
    sensor_odds: float = field_range(0.0, 1.0, default=1.0)
    plant: PlantSpec = field(default_factory=PlantSpec)
    plant_odds: float = field_range(0.0, 1.0, default=1.0)
    gust: GustSpec | None = None
    gust_odds: float = field_range(0.0, 1.0, default=1.0)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, tuple):
                check_range(f"distribution.{f.name}", *v)

    @property
    def mixes(self) -> bool:
        """Whether draws mix degradations in (a draw then takes more random numbers)."""
        return (self.link_odds, self.sensor_odds, self.plant_odds, self.gust_odds) != (
            1.0, 1.0, 1.0, 1.0) or not self.plant.nominal or self.gust is not None


@dataclass(frozen=True)
class ApproachSet:
    """Landing-v1 scenarios as per-scenario arrays (the last axis is the scenario ``k``).

    Carries the fields of ``envs.scenarios.ScenarioSet`` (``uav`` is the passive start,
    NaN where the autopilot flies) and what the autopilot, the trimmed start and the
    telemetry need.
    """

    spec: str
    names: tuple[str, ...]
    uav: dict[str, np.ndarray]
    drag_coefficient_0: np.ndarray
    induced_drag_factor: np.ndarray  #: NaN = the parameter set's
    wind_mps: np.ndarray
    w20_mps: np.ndarray
    noise: np.ndarray
    delay_steps: np.ndarray
    touchdown_x_m: np.ndarray
    touchdown_y_m: np.ndarray
    touchdown_time_s: np.ndarray
    autopilot: np.ndarray  #: (K,) bool: the autopilot flies
    uav_rows: np.ndarray  #: (13, K) the trimmed start (NaN for passive UAVs)
    controls0: np.ndarray  #: (3, K) its actuator positions
    aim_x_m: np.ndarray
    glide_rad: np.ndarray
    airspeed_mps: np.ndarray
    ground_speed_mps: np.ndarray
    trim_pitch_rad: np.ndarray
    settings: dict[str, np.ndarray]  #: autopilot settings per scenario (every gain)
    telemetry: dict[str, np.ndarray]  #: TELEMETRY -> (K,)
    plant: dict[str, np.ndarray]  #: PLANT -> (2, K): each factor's range, drawn at reset
    gust: dict[str, np.ndarray]  #: GUST -> (2, K): the gust's ranges (where gust_on)
    gust_on: np.ndarray  #: (K,) bool: a discrete gust on short final

    @property
    def mismatched(self) -> bool:
        """Whether any scenario's plant departs from the nominal values."""
        return bool(np.any(np.stack(list(self.plant.values())) != 1.0))

    def __len__(self) -> int:
        return len(self.names)

    def approach(self, k: np.ndarray) -> Approach:
        """The autopilot's plan for scenarios ``k``."""
        return Approach(self.aim_x_m[k], self.glide_rad[k], self.airspeed_mps[k],
                        self.ground_speed_mps[k], self.trim_pitch_rad[k],
                        self.controls0[0, k], self.controls0[2, k])


# ---- loading ------------------------------------------------------------------------------
def load_approach_scenario(name: str, directory: Path | None = None) -> ApproachScenario:
    """A named Landing-v1 scenario from ``configs/scenarios/v1/<name>.yaml``."""
    return build(ApproachScenario, scenario_data(name, directory or V1_DIR),
                 f"scenario {name}: ")


def load_approach_distribution(name: str = DISTRIBUTION, directory: Path | None = None
                               ) -> ApproachDistribution:
    """A Landing-v1 training distribution (``configs/scenarios/v1/<name>.yaml``).

    ``distribution`` (the default) is the training distribution, ``degraded-train`` its
    draws with the degraded world mixed in.
    """
    return build(ApproachDistribution, distribution_data(name, directory or V1_DIR),
                 f"{name}.")


def _w20(turbulence: str, gustiness: Any, wind: np.ndarray) -> np.ndarray:
    if turbulence == "mean_wind":
        return np.asarray(gustiness) * np.sqrt(wind[0] ** 2 + wind[1] ** 2)
    return np.full(np.shape(wind)[1:], W20_MPS[turbulence])


def _from_scenarios(items: list[ApproachScenario], defaults: AutopilotConfig
                    ) -> dict[str, Any]:
    k = len(items)
    nan = np.full(k, np.nan)
    ap = np.array([s.approach is not None for s in items])

    def passive(f: str) -> np.ndarray:
        return np.array([np.nan if s.uav is None else (np.nan if getattr(s.uav, f) == "beneath"
                                                        else getattr(s.uav, f)) for s in items])

    def appr(f: str) -> np.ndarray:
        return np.array([np.nan if s.approach is None else getattr(s.approach, f)
                         for s in items])

    wind = np.array([s.wind.steady_mps for s in items], dtype=float).T.reshape(3, -1)
    return {
        "names": tuple(s.name for s in items),
        "beneath": np.array([s.uav is not None and s.uav.ahead_m == "beneath" for s in items]),
        "uav": {f: passive(f) for f in UAV_FIELDS},
        "drag_coefficient_0": np.array([np.nan if s.uav is None or s.uav.drag_coefficient_0
                                        is None else s.uav.drag_coefficient_0 for s in items]),
        "induced_drag_factor": np.array([0.0 if s.uav is not None else np.nan for s in items]),
        "wind_mps": wind,
        "w20_mps": np.array([float(_w20(s.wind.turbulence, s.wind.gustiness, wind[:, [i]])[0])
                             for i, s in enumerate(items)]),
        "noise": np.array([s.sensors.noise for s in items], dtype=bool),
        "delay_steps": np.array([s.sensors.delay_steps for s in items], dtype=int),
        "autopilot": ap,
        "distance_m": appr("distance_m"), "glide_rad": np.radians(appr("glide_deg")),
        "airspeed_mps": appr("airspeed_mps"), "aim_x_m": appr("aim_m"),
        "lateral_m": appr("lateral_m"),
        "settings": {g: np.array([float(s.autopilot.get(g, getattr(defaults, g)))
                                  for s in items]) for g in GAINS},
        "telemetry": {t: np.array([float(getattr(s.telemetry, t)) for s in items])
                      for t in TELEMETRY},
        "plant": {f: np.array([getattr(s.plant, f) for s in items], dtype=float).T
                  for f in PLANT},
        "gust": {f: np.array([(0.0, 0.0) if s.gust is None else getattr(s.gust, f)
                              for s in items], dtype=float).T for f in GUST},
        "gust_on": np.array([s.gust is not None for s in items]),
        "_nan": nan,
    }


def _draw(dist: ApproachDistribution, rng: np.random.Generator, n: int, start: int,
          defaults: AutopilotConfig) -> dict[str, Any]:
    def u(name: str) -> np.ndarray:
        return rng.uniform(*getattr(dist, name), n)

    d = {f: u(f) for f in ("distance_m", "glide_deg", "airspeed_mps", "aim_m", "lateral_m",
                           "flare_height_m", "touchdown_sink_mps", "wind_along_mps",
                           "wind_across_mps", "gustiness")}
    tel = {t: u(t) for t in TELEMETRY}
    noise, delay = np.full(n, dist.sensor_noise), np.full(n, dist.delay_steps)
    plant = {f: np.repeat(np.array(getattr(dist.plant, f), dtype=float)[:, None], n, axis=1)
             for f in PLANT}
    gust_on = np.full(n, dist.gust is not None)
    gust = {f: np.zeros((2, n)) if dist.gust is None else np.repeat(
        np.array(getattr(dist.gust, f), dtype=float)[:, None], n, axis=1) for f in GUST}
    if dist.mixes:  # which degradations each draw has (no numbers drawn for the plain one)
        on = rng.uniform(0.0, 1.0, (4, n)) < np.array(
            [dist.link_odds, dist.sensor_odds, dist.plant_odds, dist.gust_odds])[:, None]
        ideal = TelemetrySpec()
        for t in TELEMETRY:
            tel[t] = np.where(on[0], tel[t], float(getattr(ideal, t)))
        noise, delay = noise & on[1], np.where(on[1], delay, 0)
        for f in PLANT:
            plant[f] = np.where(on[2], plant[f], 1.0)
        gust_on &= on[3]
    wind = np.stack([d["wind_along_mps"], d["wind_across_mps"], np.zeros(n)])
    settings = {g: np.full(n, float(getattr(defaults, g))) for g in GAINS}
    settings["flare_height_m"] = d["flare_height_m"]
    settings["touchdown_sink_mps"] = d["touchdown_sink_mps"]
    nan = np.full(n, np.nan)
    return {
        "names": tuple(f"draw{start + i}" for i in range(n)),
        "beneath": np.zeros(n, dtype=bool),
        "uav": {f: nan.copy() for f in UAV_FIELDS},
        "drag_coefficient_0": nan.copy(), "induced_drag_factor": nan.copy(),
        "wind_mps": wind, "w20_mps": _w20(dist.turbulence, d["gustiness"], wind),
        "noise": noise, "delay_steps": delay,
        "autopilot": np.ones(n, dtype=bool), "distance_m": d["distance_m"],
        "glide_rad": np.radians(d["glide_deg"]), "airspeed_mps": d["airspeed_mps"],
        "aim_x_m": d["aim_m"], "lateral_m": d["lateral_m"], "settings": settings,
        "telemetry": tel, "plant": plant, "gust": gust, "gust_on": gust_on, "_nan": nan,
    }


# ---- trimmed starts and the calm-air touchdown --------------------------------------------
def _start(model: PhysicsModel, d: dict[str, Any], idx: np.ndarray) -> tuple[Any, ...]:
    """Trimmed start of the autopilot scenarios ``idx``: P on its glide path."""
    sub = model.take(idx)
    plane = np.broadcast_to(platform_altitude_m(sub), (idx.size,))
    dist, glide = d["distance_m"][idx], d["glide_rad"][idx]
    h_p = dist * np.tan(glide)
    x_p = d["aim_x_m"][idx] - dist
    lat = d["lateral_m"][idx]
    wind = d["wind_mps"][:, idx]
    c = sub.contact_rel
    alt = plane + h_p + c[2]
    trim = None
    for _ in range(2):  # place P exactly on the path at the trim attitude, trim again there
        trim = trim_glide(sub, d["airspeed_mps"][idx], -glide, wind, alt, x_p - c[0], lat,
                          strict=False, thrust_margin_N=THRUST_MARGIN_N,
                          elevator_margin_rad=ELEVATOR_MARGIN_RAD)
        th = trim.pitch_rad
        off_z = -np.sin(th) * c[0] + np.cos(th) * c[2]  # P below the CoM (wings level)
        off_x = np.cos(th) * c[0] + np.sin(th) * c[2]
        alt = plane + h_p + off_z
        x_cm = x_p - off_x
        trim = trim_glide(sub, d["airspeed_mps"][idx], -glide, wind, alt, x_cm, lat,
                          strict=False, thrust_margin_N=THRUST_MARGIN_N,
                          elevator_margin_rad=ELEVATOR_MARGIN_RAD)
    return sub, plane, trim, h_p


def _finish(params: LauncherParams, track: Track, d: dict[str, Any], dt_s: float,
            named: bool, skids: bool) -> tuple[dict[str, Any], np.ndarray]:
    """Trimmed starts and calm-air touchdowns; returns the arrays and which are usable.

    ``skids``: touchdown when the lowest skid pad reaches the platform plane (the platform
    contact), else when P does.
    """
    k = len(d["names"])
    kind = np.where(np.isnan(d["induced_drag_factor"]), params.aero.induced_drag_factor,
                    d["induced_drag_factor"])
    cd0 = np.where(np.isnan(d["drag_coefficient_0"]), params.aero.drag_coefficient_0,
                   d["drag_coefficient_0"])
    thrust = np.where(np.isnan(d["uav"]["thrust_N"]), 0.0, d["uav"]["thrust_N"])
    model = PhysicsModel(params.batch(k, {"aero.induced_drag_factor": kind,
                                          "aero.drag_coefficient_0": cd0,
                                          "uav.thrust_N": thrust}))
    nan = d.pop("_nan")
    out = dict(d)
    rows = np.full((13, k), np.nan)
    controls = np.full((3, k), np.nan)
    gspeed, pitch = nan.copy(), nan.copy()
    td_x, td_y, td_t = np.full(k, np.inf), np.full(k, np.inf), nan.copy()
    ok = np.ones(k, dtype=bool)
    ap_idx = np.flatnonzero(d["autopilot"])
    if ap_idx.size:
        sub, plane, trim, h_p = _start(model, d, ap_idx)
        s = {g: v[ap_idx] for g, v in d["settings"].items()}
        high = s["flare_height_m"] >= h_p
        if named and np.any(high):
            j = int(np.flatnonzero(high)[0])
            raise ConfigError(f"scenario {d['names'][ap_idx[j]]}: autopilot.flare_height_m = "
                              f"{s['flare_height_m'][j]} is not allowed: must be below the "
                              f"start height of P above the platform ({h_p[j]:.3g} m)")
        feasible = trim.feasible & ~high
        sink_path = trim.ground_speed_mps * np.tan(d["glide_rad"][ap_idx])
        low_sink = s["touchdown_sink_mps"] >= sink_path
        if named and np.any(low_sink):
            j = int(np.flatnonzero(low_sink)[0])
            raise ConfigError(f"scenario {d['names'][ap_idx[j]]}: autopilot."
                              f"touchdown_sink_mps = {s['touchdown_sink_mps'][j]} is not "
                              f"allowed: must be below the glide path's sink "
                              f"{sink_path[j]:.3g} m/s")
        if named and not np.all(trim.feasible):
            j = int(np.flatnonzero(~trim.feasible)[0])
            raise ConfigError(f"scenario {d['names'][ap_idx[j]]}: the UAV cannot fly this "
                              f"approach (trim elevator {trim.controls[0, j]:.3g} rad, thrust "
                              f"{trim.controls[2, j]:.3g} N outside the actuator limits less "
                              "their margins)")
        feasible &= ~low_sink
        rows[:, ap_idx], controls[:, ap_idx] = trim.uav, trim.controls
        gspeed[ap_idx], pitch[ap_idx] = trim.ground_speed_mps, trim.pitch_rad
        fly = np.flatnonzero(feasible)
        if fly.size:
            idx = ap_idx[fly]
            fm = model.take(idx)
            pilot = for_model(fm, np.broadcast_to(platform_altitude_m(fm), (idx.size,)))
            ap_set = {g: v[idx] for g, v in d["settings"].items()}
            pilot.reset(np.arange(idx.size), _approach(d, idx, trim, fly), ap_set)
            pred = predict_touchdown(fm, rows[:, idx], d["wind_mps"][:, idx], t_max_s=60.0,
                                     dt_s=dt_s, controller=pilot,
                                     controls0=controls[:, idx], skids=skids)
            reach = pred.x_m >= pred.velocity_f[0] ** 2 / (2.0 * REACH_ACCEL_MPS2)
            td_x[idx] = np.where(pred.reached & reach, pred.x_m, np.inf)
            td_y[idx] = np.where(pred.reached, pred.y_m, np.inf)
            td_t[idx] = pred.time_s
        ok[ap_idx] = feasible
    pas = np.flatnonzero(~d["autopilot"])
    if pas.size:
        # Landing-v0's screening step: a passive scenario (paper-landing) starts where it did
        x_rel, y_rel, t_rel = _passive_touchdown(model.take(pas), d, pas, PASSIVE_SCREEN_DT_S)
        ahead = d["uav"]["ahead_m"].copy()
        beneath = d["beneath"][pas]
        ahead[pas[beneath]] = -x_rel[beneath]
        out["uav"] = {**d["uav"], "ahead_m": ahead}
        td_x[pas] = ahead[pas] + x_rel
        td_y[pas] = np.where(np.isfinite(x_rel), y_rel, np.inf)
        td_t[pas] = t_rel
    ok &= track.usable(td_x, td_y)
    out.update(uav_rows=rows, controls0=controls, ground_speed_mps=gspeed, trim_pitch_rad=pitch,
               touchdown_x_m=td_x, touchdown_y_m=td_y, touchdown_time_s=td_t)
    for key in ("distance_m", "lateral_m", "beneath"):
        out.pop(key)
    return out, ok


def _approach(d: dict[str, Any], idx: np.ndarray, trim: Any, sel: np.ndarray) -> Approach:
    return Approach(d["aim_x_m"][idx], d["glide_rad"][idx], d["airspeed_mps"][idx],
                    trim.ground_speed_mps[sel], trim.pitch_rad[sel], trim.controls[0, sel],
                    trim.controls[2, sel])


def _passive_touchdown(model: PhysicsModel, d: dict[str, Any], idx: np.ndarray, dt_s: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    u = {f: v[idx] for f, v in d["uav"].items()}
    wind = d["wind_mps"][:, idx]
    rows = uav_flight_state(u["altitude_m"], u["airspeed_mps"], u["flight_path_rad"],
                            u["pitch_rad"], 0.0, u["lateral_m"], u["heading_rad"], wind)
    pred = predict_touchdown(model, rows, wind, t_max_s=40.0, dt_s=dt_s)
    return np.where(pred.reached, pred.x_m, np.inf), pred.y_m, pred.time_s


# ---- the world ------------------------------------------------------------------------------
@dataclass(frozen=True)
class ApproachWorld:
    """Landing-v1's world for :func:`envs.scenarios.resolve` (its ``World`` protocol).

    ``dt_s``: the step of the calm-air screening flights; ``defaults``: the autopilot
    settings that scenarios do not override (the task config's); ``skids``: the calm-air
    touchdown is when the lowest skid pad reaches the platform plane (the platform
    contact), else when P does; ``override``: the distribution random draws come from in
    place of ``distribution.yaml`` (``evaluation.approach``'s airs).
    """

    params: LauncherParams
    track: Track
    dt_s: float
    defaults: AutopilotConfig
    skids: bool
    override: ApproachDistribution | None = None
    directory: Path = V1_DIR
    cache_prefix: str = "approaches"
    set_type: type = field(default=None)  # type: ignore[assignment]
    screening: tuple[float, float, int, int] = (0.5, 0.05, 32, 20_000)

    def __post_init__(self) -> None:
        object.__setattr__(self, "set_type", ApproachSet)

    def load(self, name: str) -> ApproachScenario:
        return load_approach_scenario(name, self.directory)

    def build(self, items: list[ApproachScenario]) -> tuple[dict[str, Any], np.ndarray]:
        return _finish(self.params, self.track, _from_scenarios(items, self.defaults),
                       self.dt_s, True, self.skids)

    def distribution(self, name: str) -> ApproachDistribution:
        if name == DISTRIBUTION and self.override is not None:
            return self.override
        return load_approach_distribution(name, self.directory)

    def draw(self, dist: ApproachDistribution, rng: np.random.Generator, k: int, start: int
             ) -> tuple[dict[str, Any], np.ndarray]:
        return _finish(self.params, self.track, _draw(dist, rng, k, start, self.defaults),
                       self.dt_s, False, self.skids)

    def cache_key(self, spec: str, request: Request) -> str:
        return digest(v=CACHE_VERSION, world="v1", spec=spec, seed=request.seed,
                      size=request.n, dt=self.dt_s, skids=self.skids,
                      params=self.params.as_dict(), track=dataclasses.asdict(self.track),
                      autopilot=dataclasses.asdict(self.defaults),
                      distribution=dataclasses.asdict(self.distribution(
                          request.distribution or "")),
                      code=[REACH_ACCEL_MPS2, THRUST_MARGIN_N, ELEVATOR_MARGIN_RAD])

    def unusable(self, names: list[str]) -> str:
        return f"{self.track.unusable(names)} (or the cart cannot reach them)"


def resolve_approaches(spec: str, params: LauncherParams, track: Track, pool_seed: int = 0,
                       pool_size: int = 2048, dt_s: float | None = None,
                       defaults: AutopilotConfig | None = None,
                       distribution: ApproachDistribution | None = None,
                       contact: str = "platform") -> ApproachSet:
    """The Landing-v1 scenario set for ``spec`` (:func:`envs.scenarios.resolve`).

    ``dt_s``: the step of the calm-air flights (default :data:`SCREEN_DT_S`);
    ``defaults``: the autopilot settings that scenarios do not override (the task
    config's); ``distribution``: what ``random``/``default`` draws come from (default
    ``configs/scenarios/v1/distribution.yaml``); ``contact``: the task's contact model
    (``"platform"``: the calm-air touchdown is when the lowest skid pad reaches the
    platform plane, ``"point"``: when P does).
    """
    world = ApproachWorld(params, track, float(SCREEN_DT_S if dt_s is None else dt_s),
                          defaults or default_settings(), contact == "platform", distribution,
                          V1_DIR)
    return resolve(spec, world, pool_seed, pool_size)


__all__ = ["V1_DIR", "ApproachScenario", "ApproachSet", "ApproachWorld", "resolve_approaches"]
