"""Every landing scenario, suite and training distribution, resolved along one path.

A *world* is one landing world's scenario folder and the code that turns its files into
arrays: Landing-v0's passive UAV (:mod:`envs.passive`, ``configs/scenarios/``) and
Landing-v1's autopilot approaches (:mod:`envs.approaches`, ``configs/scenarios/v1/``).
Everything both share is here, and so is the one path by which a *spec* string becomes a
set of scenarios, :func:`resolve`:

1. **What the spec names** (:func:`parse_spec`), from the world's folder alone:

   - ``<name>.yaml``: a named scenario (``nominal``, ``gusty``, ...), each with its own
     description;
   - ``suites.yaml``: named lists of scenarios (``standard``, ``degraded``, ...);
   - ``distribution.yaml``: the training distribution; ``random:SEED:N`` is N draws from
     it, ``default`` the task's pool of it (``scenario_pool`` in the task config:
     ``random:<pool seed>:<pool size>``);
   - ``<name>-train.yaml``: a further training distribution (Landing-v1's
     ``degraded-train``): ``<name>-train`` is the task's pool of it and
     ``<name>-train:SEED:N`` N draws from it.

2. **Named scenarios and suites**: each file is read into the world's schema
   (``World.load``), and the world turns the list into per-scenario arrays and says which
   of them its screening accepts (``World.build``); a named scenario it rejects is an
   error naming it.

3. **Draws from a distribution**: the world draws batches from the distribution
   (``World.draw``), and :func:`screen` keeps the accepted ones until there are N, in
   batches sized by the acceptance rate; the set is cached per process and on disk
   (``MAGLAUNCH_CACHE``, default ``~/.cache/maglaunch``), keyed by everything it depends
   on (``World.cache_key``).

A world module imports what it needs from here; nothing here imports a world: the task
(``envs.landing.LandingTask``) hands :func:`resolve` the world it runs.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np

from envs.config import CONFIGS, ConfigError, field_range, merge, read_yaml
from envs.files import atomic_write

SCENARIO_DIR = CONFIGS / "scenarios"
DISTRIBUTION = "distribution"  #: the training distribution's file (``default``, ``random``)
TRAIN_SUFFIX = "-train"  #: further training distributions: ``<name>-train.yaml``
RESERVED = (DISTRIBUTION, "suites")
W20_MPS = {"none": 0.0, "light": 15 * 0.514444, "moderate": 30 * 0.514444,
           "severe": 45 * 0.514444}  #: Dryden W20 of MIL-F-8785C's intensities [m/s]


# ---- what both worlds' scenarios are made of ---------------------------------------------
@dataclass(frozen=True)
class UAVStart:
    """An uncontrolled UAV at the start of an episode (Landing-v0; ``paper-landing``)."""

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
class SensorSpec:
    """The cart's sensor imperfections: Gaussian noise on or off, a delay."""

    noise: bool = False
    delay_steps: int = field_range(0, 10, default=0, doc="observation delay [control steps]")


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

    def unusable(self, names: list[str]) -> str:
        """The error for named scenarios whose touchdown misses the usable track."""
        return (f"scenarios {names} do not come down on the usable track "
                f"[{self.begin_x + self.start_margin_m}, {self.end_x - self.end_margin_m}] m")


def check_range(where: str, lo: float, hi: float) -> None:
    """Raise unless a range ``[lo, hi]`` has ``lo <= hi`` (names the field)."""
    if lo > hi:
        raise ConfigError(f"{where} = [{lo}, {hi}] is not allowed: lo > hi")


# ---- 1. what a spec names ------------------------------------------------------------------
def named_scenarios(directory: Path = SCENARIO_DIR) -> list[str]:
    """Names of the scenarios shipped as YAML in ``directory`` (Landing-v0's by default)."""
    return sorted(p.stem for p in directory.glob("*.yaml")
                  if p.stem not in RESERVED and not p.stem.endswith(TRAIN_SUFFIX))


def distributions(directory: Path = SCENARIO_DIR) -> list[str]:
    """The training distributions of ``directory``: ``distribution`` and ``<name>-train``."""
    return sorted(p.stem for p in directory.glob("*.yaml")
                  if p.stem == DISTRIBUTION or p.stem.endswith(TRAIN_SUFFIX))


def distribution_data(name: str, directory: Path = SCENARIO_DIR) -> dict[str, Any]:
    """The YAML mapping of distribution ``name``, over the file its ``base`` names."""
    data = read_yaml(directory / f"{name}.yaml")
    if "base" in data:
        base = data.pop("base")
        if base == name or base not in distributions(directory):
            raise ConfigError(f"{name}.yaml: base = {base!r} is not allowed: name another "
                              f"distribution of {distributions(directory)}")
        data = merge(distribution_data(base, directory), data)
    return data


def scenario_data(name: str, directory: Path = SCENARIO_DIR) -> dict[str, Any]:
    """The YAML mapping of a named scenario of ``directory`` (checked name)."""
    if name not in named_scenarios(directory):
        raise _unknown(name, directory=directory)
    data = read_yaml(directory / f"{name}.yaml")
    if data.get("name", name) != name:
        raise ConfigError(f"scenario file {name}.yaml names itself {data.get('name')!r}")
    return {**data, "name": name}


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


def suites_names(directory: Path = SCENARIO_DIR) -> list[str]:
    """Suite names (without validating their contents)."""
    return sorted(read_yaml(directory / "suites.yaml"))


def _train_names(directory: Path) -> list[str]:
    return [d for d in distributions(directory) if d != DISTRIBUTION]


def _unknown(name: str, where: str = "scenario", directory: Path = SCENARIO_DIR
             ) -> ConfigError:
    names, suite_list = named_scenarios(directory), suites_names(directory)
    trains = _train_names(directory)
    allowed = names + suite_list + ["random:SEED:N", "default"] + trains + [
        f"{t}:SEED:N" for t in trains]
    hint = difflib.get_close_matches(name, allowed, n=1)
    extra = f" Did you mean {hint[0]!r}?" if hint else ""
    more = "".join(f", {t!r} or '{t}:SEED:N'" for t in trains)
    return ConfigError(f"{where} = {name!r} is not allowed: choose a scenario "
                       f"{names}, a suite {suite_list}, 'random:SEED:N' or 'default'"
                       f"{more}.{extra}")


@dataclass(frozen=True)
class Request:
    """What a spec asks for: named scenarios, or ``n`` draws of a distribution."""

    names: tuple[str, ...] = ()
    distribution: str | None = None
    seed: int = 0
    n: int = 0


def parse_spec(spec: Any, directory: Path, pool_seed: int, pool_size: int) -> Request:
    """The :class:`Request` of ``spec`` in the world of ``directory`` (a clear error)."""
    if not isinstance(spec, str) or not spec:
        raise ConfigError(f"scenario = {spec!r} is not allowed: must be a non-empty string")
    head, _, _ = spec.partition(":")
    trains = _train_names(directory)
    if spec == "default" or spec in trains:
        return Request(distribution=DISTRIBUTION if spec == "default" else spec,
                       seed=pool_seed, n=pool_size)
    if ":" in spec and (head == "random" or head in trains):
        seed, n = random_spec(spec, pool_seed, pool_size)
        return Request(distribution=DISTRIBUTION if head == "random" else head, seed=seed, n=n)
    if spec in named_scenarios(directory):
        return Request(names=(spec,))
    if spec in suites_names(directory):
        return Request(names=tuple(suites(directory)[spec]))
    raise _unknown(spec, directory=directory)


def is_draws(spec: str) -> bool:
    """Whether ``spec`` names draws of a distribution (``random:SEED:N``, ``NAME:SEED:N``)."""
    return ":" in spec


def check_spec(spec: Any, directory: Path = SCENARIO_DIR) -> None:
    """Raise :class:`ConfigError` unless ``spec`` names a scenario set of ``directory``."""
    parse_spec(spec, directory, 0, 1)


def random_spec(spec: str, pool_seed: int, pool_size: int) -> tuple[int, int]:
    """``(seed, n)`` of ``random:SEED:N`` (``NAME:SEED:N``; ``default``: the task's pool)."""
    if spec == "default":
        return pool_seed, pool_size
    parts = spec.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        seed, n = int(parts[1]), int(parts[2])
    except ValueError:
        raise ConfigError(f"scenario = {spec!r} is not allowed: random draws are "
                          f"'{parts[0]}:SEED:N' with integers SEED >= 0, N >= 1") from None
    if seed < 0 or n < 1:
        raise ConfigError(f"scenario = {spec!r} is not allowed: SEED >= 0 and N >= 1")
    return seed, n


# ---- the world's side -----------------------------------------------------------------------
class World(Protocol):
    """What :func:`resolve` asks of a world (hashable: sets are cached by it)."""

    directory: Path  #: the world's scenario folder
    cache_prefix: str  #: the cached sets' file names start with it
    set_type: type  #: the resolved set's dataclass
    #: :func:`screen`'s batch sizing: first acceptance rate, its floor, least and most drawn
    screening: tuple[float, float, int, int]

    def load(self, name: str) -> Any:
        """Named scenario ``name``, read into the world's schema."""

    def build(self, items: list[Any]) -> tuple[dict[str, Any], np.ndarray]:
        """Per-scenario arrays of named scenarios and which the screening accepts."""

    def distribution(self, name: str) -> Any:
        """Training distribution ``name`` (``distribution`` or ``<name>-train``)."""

    def draw(self, dist: Any, rng: np.random.Generator, k: int, start: int
             ) -> tuple[dict[str, Any], np.ndarray]:
        """``k`` draws (named ``draw<start + i>``) and which the screening accepts."""

    def cache_key(self, spec: str, request: Request) -> str:
        """A key of everything a set of draws depends on."""

    def unusable(self, names: list[str]) -> str:
        """The error for named scenarios the screening rejects."""


def resolve(spec: str, world: Any, pool_seed: int = 0, pool_size: int = 2048) -> Any:
    """The scenario set ``spec`` names in ``world`` (the module docstring's path)."""
    request = parse_spec(spec, world.directory, int(pool_seed), int(pool_size))
    return _resolve_cached(spec, world, request)


@functools.lru_cache(maxsize=32)
def _resolve_cached(spec: str, world: Any, request: Request) -> Any:
    if request.distribution is None:
        items = [world.load(nm) for nm in request.names]
        data, ok = world.build(items)
        bad = [nm for nm, good in zip(request.names, ok, strict=True) if not good]
        if bad:
            raise ConfigError(world.unusable(bad))
        return as_set(world.set_type, spec, data)
    name = f"{world.cache_prefix}-{world.cache_key(spec, request)}.npz"
    hit = cache_load(world.set_type, name)
    if hit is not None:
        return hit
    dist = world.distribution(request.distribution)

    def draw(rng: np.random.Generator, k: int, start: int) -> tuple[dict[str, Any], Any]:
        return world.draw(dist, rng, k, start)

    data = screen(spec, request.n, request.seed, draw, *world.screening)
    if data is None:
        raise ConfigError(f"scenario = {spec!r}: the distribution yields too few scenarios "
                          "that its screening accepts (the UAV must come down on the usable "
                          "track, the cart must be able to reach it)")
    sset = as_set(world.set_type, spec, data)
    cache_save(name, sset)
    return sset


def as_set(cls: type, spec: str, data: dict[str, Any]) -> Any:
    """The set dataclass ``cls`` of per-scenario ``data`` (keys it lacks are dropped)."""
    names = {f.name for f in dataclasses.fields(cls)}
    return cls(**{**{k: v for k, v in data.items() if k in names}, "spec": spec})


# ---- 3. draws: screening and the cache -----------------------------------------------------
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


def digest(**parts: Any) -> str:
    """A short key of everything a cached set depends on (its parts as sorted JSON)."""
    blob = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def cache_dir() -> Path:
    """Where screened draws are kept between runs (``MAGLAUNCH_CACHE`` overrides)."""
    return Path(os.environ.get("MAGLAUNCH_CACHE", Path.home() / ".cache" / "maglaunch"))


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
