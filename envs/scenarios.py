"""Landing scenarios: named YAML cases, seeded draws from the training distribution, suites.

A scenario fixes the UAV's start (how far ahead of the cart, altitude, airspeed, flight-path
angle, pitch, thrust, lateral offset, heading), the wind (steady, plus Dryden turbulence of
a named intensity) and the sensors (Gaussian noise on or off, delay in whole control
steps). Scenarios are data under ``configs/scenarios/``:

- ``<name>.yaml``: one named scenario each (``nominal``, ``gusty``, ...);
- ``distribution.yaml``: the training distribution (uniform ranges, turbulence odds);
- ``suites.yaml``: named lists (``standard`` = every named scenario, ``paper``).

A *spec* string picks a set: a scenario name, a suite name, ``random:SEED:N`` (N draws
from the training distribution with that seed), or ``default`` (the training distribution,
realised as ``random:<pool_seed>:<pool_size>`` of the task config). Draws whose undisturbed
UAV (steady wind, no gusts) would not come down on the usable track are redrawn: along the
track between its margins and across it within ``lateral_limit_m`` of the axis (the cart
cannot move sideways; heading and crosswind carry 90 % of the raw draws off the platform's
width). The screening flies the UAV alone with the physics model
(:mod:`envs.physics.prediction`, 20 ms step); the set is screened in batches and cached
per process and on disk (``MAGLAUNCH_CACHE``, default ``~/.cache/maglaunch``), keyed by
everything it depends on.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from envs.config import CONFIGS, ConfigError, build, field_range, read_yaml
from envs.files import atomic_write
from envs.physics import LauncherParams, uav_flight_state
from envs.physics.prediction import predict_touchdown

SCENARIO_DIR = CONFIGS / "scenarios"
RESERVED = ("distribution", "suites")
Turbulence = Literal["none", "light", "moderate", "severe"]


@dataclass(frozen=True)
class UAVStart:
    """The approaching UAV at the start of an episode."""

    ahead_m: float | Literal["beneath"] = field_range(
        -500.0, 500.0, doc="along-track distance of the UAV's reference point ahead of the "
        "cart centre [m]; 'beneath' starts it so that its calm-air touchdown point is the "
        "cart's start (P2's landing)")
    altitude_m: float = field_range(0.5, 200.0, doc="height of the reference point above the "
                                    "rails [m]; must be above the platform")
    airspeed_mps: float = field_range(5.0, 60.0, doc="airspeed [m/s]")
    flight_path_rad: float = field_range(-0.5, 0.5, doc="flight-path angle, negative descending")
    pitch_rad: float = field_range(-0.5, 0.5, doc="pitch, nose up positive [rad]")
    thrust_N: float = field_range(0.0, 20.0, doc="engine thrust (constant) [N]")
    lateral_m: float = field_range(-1.0, 1.0, default=0.0, doc="lateral offset [m]")
    heading_rad: float = field_range(-0.5, 0.5, default=0.0, doc="heading relative to the track")
    drag_coefficient_0: float | None = field_range(
        0.0, 0.2, default=None, doc="C_D0 for this case (default: the parameter set's)")


@dataclass(frozen=True)
class WindSpec:
    """Steady wind and turbulence."""

    steady_mps: tuple[float, float, float] = field_range(
        -15.0, 15.0, default=(0.0, 0.0, 0.0), doc="wind velocity along, across, down [m/s]")
    turbulence: Turbulence = "none"


@dataclass(frozen=True)
class SensorSpec:
    """Sensor imperfections."""

    noise: bool = False
    delay_steps: int = field_range(0, 10, default=0, doc="observation delay [control steps]")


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
            lo, hi = getattr(self, f)
            if lo > hi:
                raise ConfigError(f"distribution.{f} = [{lo}, {hi}] is not allowed: lo > hi")
        bad = [k for k in self.turbulence if k not in Turbulence.__args__]  # type: ignore[attr-defined]
        if bad or not self.turbulence or any(v < 0 for v in self.turbulence.values()) or sum(
                self.turbulence.values()) <= 0:
            raise ConfigError(f"distribution.turbulence = {self.turbulence!r} is not allowed: "
                              f"non-negative odds over {list(Turbulence.__args__)}")  # type: ignore[attr-defined]


@dataclass(frozen=True)
class Track:
    """Track geometry shared by the scenarios (from the task config)."""

    length_m: float
    cart_start_m: float
    start_margin_m: float
    end_margin_m: float
    lateral_limit_m: float

    @property
    def begin_x(self) -> float:
        """Track beginning in ``f`` (origin at the cart's start)."""
        return -self.cart_start_m

    @property
    def end_x(self) -> float:
        """Track end in ``f``."""
        return self.length_m - self.cart_start_m

    def usable(self, x: np.ndarray, y: np.ndarray | None = None) -> np.ndarray:
        """Whether touchdown points ``(x, y)`` (in ``f``) lie on the usable track.

        Along the track between the margins; across it within ``lateral_limit_m`` of the
        track's axis, where the platform (0.37 m wide) can be beneath them: the cart cannot
        move sideways.
        """
        ok = (x >= self.begin_x + self.start_margin_m) & (x <= self.end_x - self.end_margin_m)
        if y is not None:
            ok &= np.abs(y) <= self.lateral_limit_m
        return ok


def named_scenarios(directory: Path = SCENARIO_DIR) -> list[str]:
    """Names of the scenarios shipped as YAML (in ``directory``: Landing-v0's by default)."""
    return sorted(p.stem for p in directory.glob("*.yaml") if p.stem not in RESERVED)


def scenario_data(name: str, directory: Path = SCENARIO_DIR) -> dict[str, Any]:
    """The YAML mapping of a named scenario of ``directory`` (checked name)."""
    if name not in named_scenarios(directory):
        raise _unknown(name, directory=directory)
    data = read_yaml(directory / f"{name}.yaml")
    if data.get("name", name) != name:
        raise ConfigError(f"scenario file {name}.yaml names itself {data.get('name')!r}")
    return {**data, "name": name}


def load_scenario(name: str) -> Scenario:
    """A named scenario from ``configs/scenarios/<name>.yaml``."""
    return build(Scenario, scenario_data(name), f"scenario {name}: ")


def load_distribution() -> Distribution:
    """The training distribution of ``configs/scenarios/distribution.yaml``."""
    return build(Distribution, read_yaml(SCENARIO_DIR / "distribution.yaml"), "distribution.")


def suites(directory: Path = SCENARIO_DIR) -> dict[str, list[str]]:
    """The suites of ``<directory>/suites.yaml``."""
    data = read_yaml(directory / "suites.yaml")
    out = {}
    for k, v in data.items():
        if not isinstance(v, list) or not all(isinstance(s, str) for s in v):
            raise ConfigError(f"suites.{k} must be a list of scenario names")
        for s in v:
            if s not in named_scenarios(directory):
                raise _unknown(s, f"suites.{k}", directory)
        out[str(k)] = list(v)
    return out


def _unknown(name: str, where: str = "scenario", directory: Path = SCENARIO_DIR
             ) -> ConfigError:
    names, suite_list = named_scenarios(directory), suites_names(directory)
    allowed = names + suite_list + ["random:SEED:N", "default"]
    hint = difflib.get_close_matches(name, allowed, n=1)
    extra = f" Did you mean {hint[0]!r}?" if hint else ""
    return ConfigError(f"{where} = {name!r} is not allowed: choose a scenario "
                       f"{names}, a suite {suite_list}, 'random:SEED:N' or 'default'.{extra}")


def suites_names(directory: Path = SCENARIO_DIR) -> list[str]:
    """Suite names (without validating their contents)."""
    return sorted(read_yaml(directory / "suites.yaml"))


def check_spec(spec: Any, directory: Path = SCENARIO_DIR) -> None:
    """Raise :class:`ConfigError` unless ``spec`` names a scenario set of ``directory``."""
    if not isinstance(spec, str) or not spec:
        raise ConfigError(f"scenario = {spec!r} is not allowed: must be a non-empty string")
    if not (spec.startswith("random:") or spec == "default" or spec in named_scenarios(directory)
            or spec in suites_names(directory)):
        raise _unknown(spec, directory=directory)


def random_spec(spec: str, pool_seed: int, pool_size: int) -> tuple[int, int]:
    """``(seed, n)`` of ``random:SEED:N`` (or of ``default``: the task's pool)."""
    if spec == "default":
        return pool_seed, pool_size
    parts = spec.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        seed, n = int(parts[1]), int(parts[2])
    except ValueError:
        raise ConfigError(f"scenario = {spec!r} is not allowed: random draws are "
                          "'random:SEED:N' with integers SEED >= 0, N >= 1") from None
    if seed < 0 or n < 1:
        raise ConfigError(f"scenario = {spec!r} is not allowed: SEED >= 0 and N >= 1")
    return seed, n


# --------------------------------------------------------------------------------------
# Resolved sets of scenarios, as arrays
# --------------------------------------------------------------------------------------

UAV_FIELDS = ("ahead_m", "altitude_m", "airspeed_mps", "flight_path_rad", "pitch_rad",
              "thrust_N", "lateral_m", "heading_rad")
W20_MPS = {"none": 0.0, "light": 15 * 0.514444, "moderate": 30 * 0.514444,
           "severe": 45 * 0.514444}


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


def _from_scenarios(spec: str, items: list[Scenario]) -> dict[str, Any]:
    uav = {f: np.array([float("nan") if getattr(s.uav, f) == "beneath" else getattr(s.uav, f)
                        for s in items]) for f in UAV_FIELDS}
    return {
        "spec": spec, "names": tuple(s.name for s in items), "uav": uav,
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


def _finish(params: LauncherParams, track: Track, d: dict[str, Any], dt_s: float
            ) -> dict[str, Any]:
    """Resolve 'beneath' and attach the predicted touchdown point in f."""
    ahead = d["uav"]["ahead_m"].copy()
    # a UAV past the usable end cannot come back: stop flying it there
    x_max = np.where(d["beneath"], np.inf, track.end_x - track.end_margin_m - ahead + 1.0)
    x_rel, y_td, t_td = _predict(params, d, dt_s, x_max)
    ahead[d["beneath"]] = -x_rel[d["beneath"]]
    d = dict(d)
    d["uav"] = {**d["uav"], "ahead_m": ahead}
    d["touchdown_x_m"] = ahead + x_rel
    d["touchdown_y_m"] = np.where(np.isfinite(x_rel), y_td, np.inf)
    d["touchdown_time_s"] = t_td
    return d


SCREEN_DT_S = 0.02  # touchdown within 2 cm and 1 ms of the 2 ms flight (measured)
CACHE_VERSION = 1


def cache_dir() -> Path:
    """Where screened draws are kept between runs (``MAGLAUNCH_CACHE`` overrides)."""
    return Path(os.environ.get("MAGLAUNCH_CACHE", Path.home() / ".cache" / "maglaunch"))


def _cache_key(spec: str, params: LauncherParams, track: Track, seed: int, size: int) -> str:
    blob = json.dumps({
        "v": CACHE_VERSION, "spec": spec, "seed": seed, "size": size, "dt": SCREEN_DT_S,
        "params": params.as_dict(), "track": dataclasses.asdict(track),
        "distribution": (SCENARIO_DIR / "distribution.yaml").read_text(encoding="utf-8"),
    }, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def flat_set(sset: Any) -> dict[str, np.ndarray]:
    """A scenario set as plain arrays by name (``field.key`` for a dict's), to save.

    The set: a dataclass of arrays and dicts of arrays with ``spec`` and ``names``.
    """
    arrays: dict[str, np.ndarray] = {"spec": np.array(sset.spec), "names": np.array(sset.names)}
    for f in dataclasses.fields(sset):
        v = getattr(sset, f.name)
        if isinstance(v, dict):
            arrays.update({f"{f.name}.{k}": a for k, a in v.items()})
        elif f.name not in ("spec", "names"):
            arrays[f.name] = v
    return arrays


def unflat_set(cls: type, arrays: dict[str, np.ndarray]) -> Any:
    """:func:`flat_set` back into ``cls``."""
    kw: dict[str, Any] = {"spec": str(arrays["spec"]),
                          "names": tuple(str(x) for x in arrays["names"])}
    for f in dataclasses.fields(cls):
        pre = f"{f.name}."
        if f.name not in kw:
            kw[f.name] = arrays[f.name] if f.name in arrays else {
                k[len(pre):]: v for k, v in arrays.items() if k.startswith(pre)}
    return cls(**kw)


def cache_load(cls: type, name: str) -> Any | None:
    """The set of ``cls`` cached as ``name`` (:func:`cache_dir`), or ``None``."""
    path = cache_dir() / name
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            return unflat_set(cls, {k: z[k] for k in z.files})
    except (OSError, KeyError, ValueError, TypeError):
        return None


def cache_save(name: str, sset: Any) -> None:
    """Keep ``sset`` as ``name`` in :func:`cache_dir` (atomically; best effort)."""
    try:
        cache_dir().mkdir(parents=True, exist_ok=True)
        atomic_write(cache_dir() / name, lambda fh: np.savez(fh, **flat_set(sset)), "wb")
    except OSError:
        pass  # a cache that cannot be written only costs time


def screen(spec: str, n: int, seed: int, draw: Any, rate: float, floor: float, least: int,
           most: int) -> dict[str, Any] | None:
    """``n`` screened draws, named ``spec#i``; ``None`` when 50 batches are not enough.

    ``draw(rng, k, start) -> (batch, accepted)``, in batches sized by the acceptance rate
    so far (at least ``least``, at most ``most``, the rate taken as at least ``floor``).
    """
    rng = np.random.default_rng(seed)
    kept: list[dict[str, Any]] = []
    count, drawn = 0, 0
    for _ in range(50):
        want = max(int((n - count) / max(rate, floor) * 1.2), least)
        batch, ok = draw(rng, min(want, most), drawn)
        drawn += len(batch["names"])
        keep = np.flatnonzero(ok)[: n - count]
        kept.append(select_draws(batch, keep))
        count += keep.size
        rate = max(int(ok.sum()), 1) / len(batch["names"])
        if count >= n:
            data = concat_draws(kept)
            data["names"] = tuple(f"{spec}#{i}" for i in range(n))
            return data
    return None


@functools.lru_cache(maxsize=32)
def _resolve_cached(spec: str, params: LauncherParams, track: Track, pool_seed: int,
                    pool_size: int) -> ScenarioSet:
    if spec.startswith("random:") or spec == "default":
        name = f"draws-{_cache_key(spec, params, track, pool_seed, pool_size)}.npz"
        hit = cache_load(ScenarioSet, name)
        if hit is not None:
            return hit
        seed, n = random_spec(spec, pool_seed, pool_size)
        dist = load_distribution()

        def draw(rng: np.random.Generator, k: int, start: int) -> tuple[dict[str, Any], Any]:
            batch = _finish(params, track, _draw(dist, rng, k, start), SCREEN_DT_S)
            return batch, track.usable(batch["touchdown_x_m"], batch["touchdown_y_m"])

        data = screen(spec, n, seed, draw, 0.1, 0.02, 64, 50_000)
        if data is None:
            raise ConfigError(f"scenario = {spec!r}: the distribution yields too few UAVs that "
                              "come down on the usable track")
        sset = ScenarioSet(spec=spec, **{k: v for k, v in data.items() if k != "beneath"})
        cache_save(name, sset)
        return sset
    all_suites = suites()
    names = all_suites[spec] if spec in all_suites else [spec]
    items = [load_scenario(nm) for nm in names]
    data = _finish(params, track, _from_scenarios(spec, items), SCREEN_DT_S)
    bad = [nm for nm, ok in zip(names, track.usable(data["touchdown_x_m"], data["touchdown_y_m"]),
                                strict=True) if not ok]
    if bad:
        raise ConfigError(f"scenarios {bad} do not come down on the usable track "
                          f"[{track.begin_x + track.start_margin_m}, "
                          f"{track.end_x - track.end_margin_m}] m")
    data.pop("spec")
    return ScenarioSet(spec=spec, **{k: v for k, v in data.items() if k != "beneath"})


def select_draws(d: dict[str, Any], idx: np.ndarray) -> dict[str, Any]:
    """Draws ``idx`` of a mapping of per-draw arrays (the draw on their last axis)."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if k == "names":
            out[k] = tuple(v[i] for i in idx)
        elif isinstance(v, dict):
            out[k] = {f: a[..., idx] for f, a in v.items()}
        else:
            out[k] = np.asarray(v)[..., idx]
    return out


def concat_draws(parts: list[dict[str, Any]]) -> dict[str, Any]:
    """Mappings of per-draw arrays joined along their last axis."""
    out: dict[str, Any] = {}
    for k in parts[0]:
        if k == "names":
            out[k] = tuple(n for p in parts for n in p[k])
        elif isinstance(parts[0][k], dict):
            out[k] = {f: np.concatenate([p[k][f] for p in parts], axis=-1) for f in parts[0][k]}
        else:
            out[k] = np.concatenate([np.asarray(p[k]) for p in parts], axis=-1)
    return out


def resolve(spec: str, params: LauncherParams, track: Track, pool_seed: int = 0,
            pool_size: int = 4096) -> ScenarioSet:
    """The scenario set for ``spec`` (a name, suite, ``random:SEED:N`` or ``default``)."""
    check_spec(spec)
    return _resolve_cached(spec, params, track, int(pool_seed), int(pool_size))
