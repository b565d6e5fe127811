"""Landing-v0's world: an uncontrolled UAV with fixed controls, drawn off trim.

A scenario (``configs/scenarios/<name>.yaml``) fixes the UAV's start (how far ahead of
the cart, altitude, airspeed, flight-path angle, pitch, thrust, lateral offset, heading),
the wind (steady, plus Dryden turbulence of a named intensity) and the sensors (Gaussian
noise on or off, delay in whole control steps); ``distribution.yaml`` is the training
distribution (uniform ranges, turbulence odds). Specs resolve along
:func:`envs.scenarios.resolve`'s path with :class:`PassiveWorld`.

Screening: draws whose undisturbed UAV (steady wind, no gusts) would not come down on the
usable track are redrawn, along the track between its margins and across it within
``lateral_limit_m`` of the axis (the cart cannot move sideways; heading and crosswind
carry 90 % of the raw draws off the platform's width). The screening flies the UAV alone
with the physics model (:mod:`envs.physics.prediction`, 20 ms step).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from envs.config import ConfigError, build, field_range, read_yaml
from envs.physics import LauncherParams, uav_flight_state
from envs.physics.prediction import predict_touchdown
from envs.scenarios import (
    SCENARIO_DIR,
    W20_MPS,
    Request,
    SensorSpec,
    Track,
    UAVStart,
    check_range,
    digest,
    resolve,
    scenario_data,
)

Turbulence = Literal["none", "light", "moderate", "severe"]
UAV_FIELDS = ("ahead_m", "altitude_m", "airspeed_mps", "flight_path_rad", "pitch_rad",
              "thrust_N", "lateral_m", "heading_rad")
SCREEN_DT_S = 0.02  # touchdown within 2 cm and 1 ms of the 2 ms flight (measured)
CACHE_VERSION = 1


@dataclass(frozen=True)
class WindSpec:
    """Steady wind and turbulence."""

    steady_mps: tuple[float, float, float] = field_range(
        -15.0, 15.0, default=(0.0, 0.0, 0.0), doc="wind velocity along, across, down [m/s]")
    turbulence: Turbulence = "none"


@dataclass(frozen=True)
class Scenario:
    """One scripted approach."""

    name: str
    uav: UAVStart
    wind: WindSpec = field(default_factory=WindSpec)
    sensors: SensorSpec = field(default_factory=SensorSpec)
    description: str = ""


@dataclass(frozen=True)
class Distribution:
    """The training distribution: uniform ranges ``[lo, hi]`` and turbulence odds."""

    ahead_m: tuple[float, float] = field_range(-100.0, 200.0)
    altitude_m: tuple[float, float] = field_range(0.5, 200.0)
    airspeed_mps: tuple[float, float] = field_range(5.0, 60.0)
    flight_path_rad: tuple[float, float] = field_range(-0.5, 0.5)
    pitch_rad: tuple[float, float] = field_range(-0.5, 0.5)
    thrust_N: tuple[float, float] = field_range(0.0, 20.0)
    lateral_m: tuple[float, float] = field_range(-1.0, 1.0)
    heading_rad: tuple[float, float] = field_range(-0.5, 0.5)
    wind_along_mps: tuple[float, float] = field_range(-15.0, 15.0)
    wind_across_mps: tuple[float, float] = field_range(-15.0, 15.0)
    turbulence: dict[str, float] = field(default_factory=lambda: {"none": 1.0})
    sensor_noise: bool = False
    delay_steps: int = field_range(0, 10, default=0)

    def __post_init__(self) -> None:
        for f in ("ahead_m", "altitude_m", "airspeed_mps", "flight_path_rad", "pitch_rad",
                  "thrust_N", "lateral_m", "heading_rad", "wind_along_mps", "wind_across_mps"):
            check_range(f"distribution.{f}", *getattr(self, f))
        bad = [k for k in self.turbulence if k not in Turbulence.__args__]  # type: ignore[attr-defined]
        if bad or not self.turbulence or any(v < 0 for v in self.turbulence.values()) or sum(
                self.turbulence.values()) <= 0:
            raise ConfigError(f"distribution.turbulence = {self.turbulence!r} is not allowed: "
                              f"non-negative odds over {list(Turbulence.__args__)}")  # type: ignore[attr-defined]


@dataclass(frozen=True)
class ScenarioSet:
    """Scenarios as per-scenario arrays (index ``k`` = scenario ``names[k]``)."""

    spec: str
    names: tuple[str, ...]
    uav: dict[str, np.ndarray]  #: UAV_FIELDS -> (K,) ("ahead_m" numeric, 'beneath' resolved)
    drag_coefficient_0: np.ndarray  #: (K,) NaN = the parameter set's
    wind_mps: np.ndarray  #: (3, K)
    w20_mps: np.ndarray  #: (K,) Dryden wind speed at 20 ft (0 = off)
    noise: np.ndarray  #: (K,) bool
    delay_steps: np.ndarray  #: (K,) int
    touchdown_x_m: np.ndarray  #: (K,) predicted calm-air touchdown point in f
    touchdown_y_m: np.ndarray  #: (K,) its lateral position
    touchdown_time_s: np.ndarray  #: (K,)

    def __len__(self) -> int:
        return len(self.names)


def load_scenario(name: str, directory: Path = SCENARIO_DIR) -> Scenario:
    """A named scenario from ``configs/scenarios/<name>.yaml``."""
    return build(Scenario, scenario_data(name, directory), f"scenario {name}: ")


def load_distribution(directory: Path = SCENARIO_DIR) -> Distribution:
    """The training distribution of ``configs/scenarios/distribution.yaml``."""
    return build(Distribution, read_yaml(directory / "distribution.yaml"), "distribution.")


def _from_scenarios(items: list[Scenario]) -> dict[str, Any]:
    uav = {f: np.array([float("nan") if getattr(s.uav, f) == "beneath" else getattr(s.uav, f)
                        for s in items]) for f in UAV_FIELDS}
    return {
        "names": tuple(s.name for s in items), "uav": uav,
        "beneath": np.array([s.uav.ahead_m == "beneath" for s in items]),
        "drag_coefficient_0": np.array([np.nan if s.uav.drag_coefficient_0 is None
                                        else s.uav.drag_coefficient_0 for s in items]),
        "wind_mps": np.array([s.wind.steady_mps for s in items], dtype=float).T.reshape(3, -1),
        "w20_mps": np.array([W20_MPS[s.wind.turbulence] for s in items]),
        "noise": np.array([s.sensors.noise for s in items], dtype=bool),
        "delay_steps": np.array([s.sensors.delay_steps for s in items], dtype=int),
    }


def _draw(dist: Distribution, rng: np.random.Generator, n: int, start: int) -> dict[str, Any]:
    uav = {f: rng.uniform(*getattr(dist, f), n) for f in UAV_FIELDS}
    kinds = list(dist.turbulence)
    odds = np.array([dist.turbulence[k] for k in kinds], dtype=float)
    turb = rng.choice(len(kinds), size=n, p=odds / odds.sum())
    wind = np.stack([rng.uniform(*dist.wind_along_mps, n), rng.uniform(*dist.wind_across_mps, n),
                     np.zeros(n)])
    return {
        "names": tuple(f"draw{start + i}" for i in range(n)), "uav": uav,
        "beneath": np.zeros(n, dtype=bool), "drag_coefficient_0": np.full(n, np.nan),
        "wind_mps": wind, "w20_mps": np.array([W20_MPS[kinds[k]] for k in turb]),
        "noise": np.full(n, dist.sensor_noise), "delay_steps": np.full(n, dist.delay_steps),
    }


def _predict(params: LauncherParams, d: dict[str, Any], dt_s: float, x_max: Any = np.inf
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Calm-air (steady wind, no gusts) touchdown of each scenario's UAV, from x = 0."""
    u = d["uav"]
    k = len(u["altitude_m"])
    cd0 = np.where(np.isnan(d["drag_coefficient_0"]), params.aero.drag_coefficient_0,
                   d["drag_coefficient_0"])
    bp = params.batch(k, {"uav.thrust_N": u["thrust_N"], "aero.drag_coefficient_0": cd0})
    rows = uav_flight_state(u["altitude_m"], u["airspeed_mps"], u["flight_path_rad"],
                            u["pitch_rad"], 0.0, u["lateral_m"], u["heading_rad"], d["wind_mps"])
    pred = predict_touchdown(bp, rows, d["wind_mps"], t_max_s=40.0, dt_s=dt_s, x_max_m=x_max)
    return np.where(pred.reached, pred.x_m, np.inf), pred.y_m, pred.time_s


def _finish(params: LauncherParams, track: Track, d: dict[str, Any]
            ) -> tuple[dict[str, Any], np.ndarray]:
    """Resolve 'beneath', attach the calm-air touchdown point in f; which are usable."""
    ahead = d["uav"]["ahead_m"].copy()
    # a UAV past the usable end cannot come back: stop flying it there
    x_max = np.where(d["beneath"], np.inf, track.end_x - track.end_margin_m - ahead + 1.0)
    x_rel, y_td, t_td = _predict(params, d, SCREEN_DT_S, x_max)
    ahead[d["beneath"]] = -x_rel[d["beneath"]]
    d = dict(d)
    d["uav"] = {**d["uav"], "ahead_m": ahead}
    d["touchdown_x_m"] = ahead + x_rel
    d["touchdown_y_m"] = np.where(np.isfinite(x_rel), y_td, np.inf)
    d["touchdown_time_s"] = t_td
    return d, track.usable(d["touchdown_x_m"], d["touchdown_y_m"])


@dataclass(frozen=True)
class PassiveWorld:
    """Landing-v0's world for :func:`envs.scenarios.resolve` (its ``World`` protocol)."""

    params: LauncherParams
    track: Track
    directory: Path = SCENARIO_DIR
    cache_prefix: str = "draws"
    set_type: type = ScenarioSet
    screening: tuple[float, float, int, int] = (0.1, 0.02, 64, 50_000)

    def load(self, name: str) -> Scenario:
        return load_scenario(name, self.directory)

    def build(self, items: list[Scenario]) -> tuple[dict[str, Any], np.ndarray]:
        return _finish(self.params, self.track, _from_scenarios(items))

    def distribution(self, name: str) -> Distribution:
        return load_distribution(self.directory)

    def draw(self, dist: Distribution, rng: np.random.Generator, k: int, start: int
             ) -> tuple[dict[str, Any], np.ndarray]:
        return _finish(self.params, self.track, _draw(dist, rng, k, start))

    def cache_key(self, spec: str, request: Request) -> str:
        return digest(v=CACHE_VERSION, spec=spec, seed=request.seed, size=request.n,
                      dt=SCREEN_DT_S, params=self.params.as_dict(),
                      track=dataclasses.asdict(self.track),
                      distribution=(self.directory / "distribution.yaml").read_text(
                          encoding="utf-8"))

    def unusable(self, names: list[str]) -> str:
        return self.track.unusable(names)


def resolve_passive(spec: str, params: LauncherParams, track: Track, pool_seed: int = 0,
                    pool_size: int = 4096) -> ScenarioSet:
    """The Landing-v0 scenario set for ``spec`` (a name, suite, ``random:SEED:N``, default)."""
    return resolve(spec, PassiveWorld(params, track), pool_seed, pool_size)
