"""Typed, frozen parameter sets of the launcher model, loaded from YAML.

Every value lives in a YAML file under ``configs/physics/`` as a mapping
``{value: ..., unit: ..., source: ...}``; the loader checks that the unit is the one this
module declares for the field, that the source is given, that no key is unknown and none is
missing, and that the value is allowed (a mass is positive, an inertia matrix symmetric
positive definite, ...). A set may name another as its ``base`` and override some values.

Two sets ship with the project (``configs/physics/``; docs/model.md, "Calibration"):

``gabriel`` (default)
    the hardware as the papers state it;
``energies2023``
    the same with the accelerated mass that P2's take-off tables imply (cart 0.9628 kg).

Field names carry their unit (``mass_kg``, ``stiffness_Npm``). Derived quantities are
properties, never stored.

Per-copy values for domain randomisation go through :meth:`LauncherParams.batch`, which
returns a :class:`BatchParams`: every scalar field either a float shared by all copies or an
``(N,)`` array, validated with the same rules.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import yaml

CONFIG_DIR = Path(__file__).resolve().parents[2] / "configs" / "physics"

Vector3 = tuple[float, float, float]
Matrix3 = tuple[Vector3, Vector3, Vector3]


class ParameterError(ValueError):
    """A parameter set, YAML file or override that is not allowed."""


def _p(unit: str, rule: str = "finite", lo: float | None = None, hi: float | None = None) -> Any:
    """Declare a parameter field with its unit and the rule its value must satisfy."""
    return field(metadata={"unit": unit, "rule": rule, "lo": lo, "hi": hi})


# --------------------------------------------------------------------------------------
# Parameter groups
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class EnvironmentParams:
    """Gravity, air and the track's orientation."""

    gravity_mps2: float = _p("m/s^2", "nonnegative")
    sea_level_density_kgpm3: float = _p("kg/m^3", "positive")
    density_height_scale_m: float = _p("m", "positive")
    density_exponent: float = _p("1", "positive")
    launcher_altitude_m: float = _p("m", "range", -500.0, 3000.0)
    track_inclination_rad: float = _p("rad", "range", -0.5, 0.5)
    track_tilt_rad: float = _p("rad", "range", -0.5, 0.5)
    ground_depth_m: float = _p("m", "range", 0.01, 100.0)


@dataclass(frozen=True)
class CartParams:
    """The levitating cart: rigid body, geometry and drag."""

    mass_kg: float = _p("kg", "positive")
    inertia_kgm2: Matrix3 = _p("kg*m^2", "inertia")
    length_m: float = _p("m", "positive")
    width_m: float = _p("m", "positive")
    height_m: float = _p("m", "positive")
    com_offset_m: Vector3 = _p("m", "vec3")
    box_positions_m: tuple[Vector3, Vector3, Vector3, Vector3] = _p("m", "boxes")
    drag_area_m2: float = _p("m^2", "nonnegative")


@dataclass(frozen=True)
class LevitationParams:
    """Superconducting suspension: Meissner law, flux trapping, damping, box contact."""

    meissner_force_N: float = _p("N", "positive")
    decay_length_m: float = _p("m", "positive")
    damping_Nspm: float = _p("N*s/m", "nonnegative")
    lateral_stiffness_per_box_Npm: float = _p("N/m", "nonnegative")
    vertical_stiffness_per_box_Npm: float = _p("N/m", "nonnegative")
    roll_stiffness_Nmprad: float = _p("N*m/rad", "nonnegative")
    pitch_stiffness_Nmprad: float = _p("N*m/rad", "nonnegative")
    contact_stiffness_per_box_Npm: float = _p("N/m", "nonnegative")


@dataclass(frozen=True)
class MotorParams:
    """Linear motor: thrust along the track and its vertical spring about ``h0``."""

    force_limit_N: float = _p("N", "positive")
    peak_force_N: float = _p("N", "positive")
    vertical_stiffness_Npm: float = _p("N/m", "nonnegative")
    equilibrium_gap_m: float = _p("m", "positive")
    speed_limit_mps: float = _p("m/s", "positive_or_inf")


@dataclass(frozen=True)
class UAVParams:
    """The fixed-wing UAV: rigid body, geometry, mounting, contact point and thrust."""

    mass_kg: float = _p("kg", "positive")
    inertia_kgm2: Matrix3 = _p("kg*m^2", "inertia")
    wing_area_m2: float = _p("m^2", "positive")
    span_m: float = _p("m", "positive")
    chord_m: float = _p("m", "positive")
    com_offset_m: Vector3 = _p("m", "vec3")
    mount_position_m: Vector3 = _p("m", "vec3")
    mount_pitch_rad: float = _p("rad", "range", -0.5, 0.5)
    contact_point_m: Vector3 = _p("m", "vec3")
    skid_points_m: tuple[Vector3, ...] = _p("m", "points")
    wing_tip_points_m: tuple[Vector3, ...] = _p("m", "points")
    thrust_N: float = _p("N", "range", -100.0, 100.0)
    thrust_rate_Nps: float = _p("N/s", "finite")


@dataclass(frozen=True)
class AeroParams:
    """Aerodynamic coefficients of the UAV (body axes, chord and span references)."""

    lift_coefficient_0: float = _p("1")
    lift_slope_prad: float = _p("1/rad")
    drag_coefficient_0: float = _p("1", "nonnegative")
    induced_drag_factor: float = _p("1", "nonnegative")
    pitch_moment_slope_prad: float = _p("1/rad")
    zero_moment_alpha_rad: float = _p("rad", "range", -0.5, 0.5)
    pitch_damping: float = _p("1")
    side_force_slope_prad: float = _p("1/rad")
    roll_moment_slope_prad: float = _p("1/rad")
    roll_damping: float = _p("1")
    yaw_moment_slope_prad: float = _p("1/rad")
    yaw_damping: float = _p("1")
    stall_alpha_rad: float = _p("rad", "range", 0.05, 1.5)
    min_airspeed_mps: float = _p("m/s", "positive")
    lift_elevator_prad: float = _p("1/rad")
    pitch_moment_elevator_prad: float = _p("1/rad")
    roll_moment_aileron_prad: float = _p("1/rad")
    yaw_moment_aileron_prad: float = _p("1/rad")


@dataclass(frozen=True)
class ActuatorParams:
    """The UAV's control inputs: surface limits, servo and propulsion lags, thrust range.

    Signs: elevator positive trailing edge down (nose-down moment), aileron positive rolls
    right wing down, throttle as a thrust demand in newtons.
    """

    elevator_limit_rad: float = _p("rad", "range", 0.01, 0.8)
    aileron_limit_rad: float = _p("rad", "range", 0.01, 0.8)
    servo_time_constant_s: float = _p("s", "range", 1e-4, 1.0)
    thrust_max_N: float = _p("N", "range", 0.1, 100.0)
    thrust_time_constant_s: float = _p("s", "range", 1e-4, 2.0)


@dataclass(frozen=True)
class ReactionParams:
    """The landing platform and the capture spring-damper between UAV and cart."""

    platform_height_m: float = _p("m", "positive")
    stiffness_Npm: float = _p("N/m", "positive")
    damping_normal_Nspm: float = _p("N*s/m", "nonnegative")
    damping_tangential_Nspm: float = _p("N*s/m", "nonnegative")
    rotational_damping_Nmsprad: float = _p("N*m*s/rad", "nonnegative")
    structural_limit_N: float = _p("N", "positive")
    platform_stiffness_Npm: float = _p("N/m", "positive")
    platform_damping_spm: float = _p("s/m", "nonnegative")
    friction_coefficient: float = _p("1", "range", 0.0, 2.0)
    friction_speed_mps: float = _p("m/s", "positive")
    platform_edge_m: float = _p("m", "positive")
    platform_depth_m: float = _p("m", "positive")
    latch_speed_mps: float = _p("m/s", "nonnegative")
    latch_tilt_rad: float = _p("rad", "range", 0.0, 1.5)
    latch_dwell_s: float = _p("s", "nonnegative")
    latch_stiffness_Npm: float = _p("N/m", "positive")
    latch_damping_Nspm: float = _p("N*s/m", "nonnegative")
    latch_rot_stiffness_Nmprad: float = _p("N*m/rad", "positive")
    latch_rot_damping_Nmsprad: float = _p("N*m*s/rad", "nonnegative")
    latch_strength_N: float = _p("N", "positive")


@dataclass(frozen=True)
class NumericsParams:
    """Integrator settings: physics step and control period."""

    dt_s: float = _p("s", "positive")
    control_period_s: float = _p("s", "positive")


GROUPS: dict[str, type] = {
    "environment": EnvironmentParams,
    "cart": CartParams,
    "levitation": LevitationParams,
    "motor": MotorParams,
    "uav": UAVParams,
    "aero": AeroParams,
    "actuators": ActuatorParams,
    "reaction": ReactionParams,
    "numerics": NumericsParams,
}

#: the fields that :meth:`LauncherParams.batch` accepts per copy (every scalar field).
BATCHABLE: tuple[str, ...] = tuple(
    f"{group}.{f.name}"
    for group, cls in GROUPS.items()
    if group != "numerics"
    for f in fields(cls)
    if f.metadata["rule"] not in ("vec3", "inertia", "boxes", "points")
)


def check_value(path: str, value: Any, meta: Mapping[str, Any]) -> Any:
    """Validate one value against its field's rule and return it in canonical form."""
    rule, unit = meta["rule"], meta["unit"]
    if rule == "points":
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            arr = None
        if arr is None or arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] != 3 or \
                not np.all(np.isfinite(arr)):
            raise ParameterError(f"{path} = {value!r} is not allowed: must be a finite list "
                                 f"of points [x, y, z] (at least one; {unit})")
        return tuple(tuple(float(x) for x in row) for row in arr)
    if rule in ("vec3", "inertia", "boxes"):
        shape = {"vec3": (3,), "inertia": (3, 3), "boxes": (4, 3)}[rule]
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(
                f"{path} = {value!r} is not allowed: must be a numeric array of shape {shape}"
            ) from None
        if arr.shape != shape or not np.all(np.isfinite(arr)):
            raise ParameterError(
                f"{path} = {value!r} is not allowed: must be a finite array of shape {shape} "
                f"({unit})"
            )
        if rule == "inertia":
            if not np.allclose(arr, arr.T, rtol=0, atol=1e-12):
                raise ParameterError(f"{path} = {arr.tolist()} is not allowed: must be symmetric")
            eig = np.linalg.eigvalsh(arr)
            if eig.min() <= 0:
                raise ParameterError(
                    f"{path} = {arr.tolist()} is not allowed: must be positive definite "
                    f"(eigenvalues {eig.tolist()})"
                )
        return tuple(tuple(float(x) for x in row) for row in arr) if arr.ndim == 2 else tuple(
            float(x) for x in arr
        )
    try:
        arr = None if isinstance(value, bool | str) else np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.dtype.kind != "f":
        raise ParameterError(f"{path} = {value!r} is not allowed: must be a number ({unit})")
    bad = None
    if rule == "positive_or_inf":
        if np.any(np.isnan(arr)) or np.any(arr <= 0):
            bad = "must be > 0 (or .inf for no limit)"
    elif not np.all(np.isfinite(arr)):
        bad = "must be finite"
    elif rule == "positive" and np.any(arr <= 0):
        bad = "must be > 0"
    elif rule == "nonnegative" and np.any(arr < 0):
        bad = "must be >= 0"
    elif rule == "range" and (np.any(arr < meta["lo"]) or np.any(arr > meta["hi"])):
        bad = f"must lie in [{meta['lo']}, {meta['hi']}]"
    if bad:
        shown = value if arr.ndim == 0 else f"array with {_first_bad(arr, rule, meta)}"
        raise ParameterError(f"{path} = {shown} is not allowed: {bad} ({unit})")
    return float(arr) if arr.ndim == 0 else arr


def _first_bad(arr: np.ndarray, rule: str, meta: Mapping[str, Any]) -> str:
    """Describe the first offending element of a per-copy array."""
    ok = np.isfinite(arr)
    if rule == "positive":
        ok &= arr > 0
    elif rule == "positive_or_inf":
        ok = ~np.isnan(arr) & (arr > 0)
    elif rule == "nonnegative":
        ok &= arr >= 0
    elif rule == "range":
        ok &= (arr >= meta["lo"]) & (arr <= meta["hi"])
    idx = np.flatnonzero(~ok)
    return f"copy {int(idx[0])} = {float(arr[idx[0]])!r} ({idx.size} bad copies)"


def _unknown(path: str, key: str, allowed: list[str]) -> ParameterError:
    hint = difflib.get_close_matches(key, allowed, n=1)
    extra = f" Did you mean {hint[0]!r}?" if hint else ""
    return ParameterError(
        f"unknown parameter {path}{key!r}: allowed keys are {sorted(allowed)}.{extra}"
    )


@dataclass(frozen=True)
class LauncherParams:
    """A complete, validated parameter set of the launcher model."""

    name: str
    environment: EnvironmentParams
    cart: CartParams
    levitation: LevitationParams
    motor: MotorParams
    uav: UAVParams
    aero: AeroParams
    actuators: ActuatorParams
    reaction: ReactionParams
    numerics: NumericsParams
    sources: Mapping[str, str] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.motor.force_limit_N > self.motor.peak_force_N:
            raise ParameterError(
                f"motor.force_limit_N = {self.motor.force_limit_N} is not allowed: must be <= "
                f"motor.peak_force_N = {self.motor.peak_force_N} (N)"
            )
        substeps_per_control(self.numerics.dt_s, self.numerics.control_period_s)
        z = [b[2] for b in self.cart.box_positions_m]
        if max(z) != min(z):
            raise ParameterError(
                f"cart.box_positions_m = {self.cart.box_positions_m} is not allowed: the four "
                "bottom faces must share one z (m)"
            )

    # ---- derived quantities ----------------------------------------------------------
    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return substeps_per_control(self.numerics.dt_s, self.numerics.control_period_s)

    @property
    def mount_height_m(self) -> float:
        """Height of the attached UAV's reference point above the rails at gap 0."""
        return float(self.cart.box_positions_m[0][2] - self.uav.mount_position_m[2])

    # ---- overrides --------------------------------------------------------------------
    def replace(self, overrides: Mapping[str, Any] | None = None, **kw: Any) -> LauncherParams:
        """A copy with some values replaced: ``{"cart.mass_kg": 1.2}`` or ``cart__mass_kg=1.2``.

        Every value is validated like a YAML value; an unknown name raises.
        """
        items = dict(overrides or {})
        items.update({k.replace("__", "."): v for k, v in kw.items()})
        groups = {g: {} for g in GROUPS}
        for path, value in items.items():
            group, _, name = path.partition(".")
            if group not in GROUPS:
                raise _unknown("", group, list(GROUPS))
            names = {f.name: f for f in fields(GROUPS[group])}
            if name not in names:
                raise _unknown(f"{group}.", name, list(names))
            checked = check_value(path, value, names[name].metadata)
            if isinstance(checked, np.ndarray):
                raise ParameterError(
                    f"{path} = array is not allowed here: per-copy values go through "
                    "LauncherParams.batch()"
                )
            groups[group][name] = checked
        new = {g: dataclasses.replace(getattr(self, g), **v) for g, v in groups.items() if v}
        return dataclasses.replace(self, **new)

    def batch(self, num_copies: int, overrides: Mapping[str, Any] | None = None) -> BatchParams:
        """Per-copy parameters: each override a scalar or an ``(num_copies,)`` array."""
        return BatchParams.build(self, num_copies, overrides or {})

    def as_dict(self) -> dict[str, dict[str, Any]]:
        """Plain nested mapping ``{group: {field: value}}`` (values only)."""
        return {g: dataclasses.asdict(getattr(self, g)) for g in GROUPS}


def substeps_per_control(dt_s: float, control_period_s: float) -> int:
    """Number of physics steps per control period; raises unless it is a whole number."""
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise ParameterError(f"numerics.dt_s = {dt_s!r} is not allowed: must be > 0 (s)")
    if not (math.isfinite(control_period_s) and control_period_s > 0):
        raise ParameterError(
            f"numerics.control_period_s = {control_period_s!r} is not allowed: must be > 0 (s)"
        )
    ratio = control_period_s / dt_s
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        lo = control_period_s / max(1, math.floor(ratio))
        hi = control_period_s / max(1, math.ceil(ratio))
        raise ParameterError(
            f"numerics.control_period_s = {control_period_s} is not allowed with numerics.dt_s "
            f"= {dt_s}: the control period must be a whole number of physics steps "
            f"(ratio {ratio:.6g}); try dt_s = {hi:.6g} or {lo:.6g}"
        )
    return int(n)


# --------------------------------------------------------------------------------------
# YAML loading
# --------------------------------------------------------------------------------------


def available_sets() -> list[str]:
    """Names of the parameter sets shipped under ``configs/physics``."""
    return sorted(p.stem for p in CONFIG_DIR.glob("*.yaml"))


def yaml_error_text(e: yaml.YAMLError, where: str) -> str:
    """What a YAML syntax error says, for one line: ``where``, line and column (1-based)."""
    mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
    at = f", line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    problem = getattr(e, "problem", None) or str(e).splitlines()[0]
    context = getattr(e, "context", None)
    why = f"{context}: {problem}" if context else problem
    return f"{where}{at}: not valid YAML ({why})"


def _read_yaml(path: Path) -> dict[str, Any]:
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as e:
        raise ParameterError(yaml_error_text(e, str(path))) from None
    if not isinstance(data, dict):
        raise ParameterError(f"{path}: must hold a mapping, found {type(data).__name__}")
    return data


def _raw_set(name_or_path: str | Path, seen: tuple[str, ...] = ()) -> dict[str, Any]:
    """Read a set (following ``base``) into ``{group: {field: {value, unit, source}}}``."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        names = available_sets()
        if str(name_or_path) not in names:
            hint = difflib.get_close_matches(str(name_or_path), names, n=1)
            extra = f" Did you mean {hint[0]!r}?" if hint else ""
            raise ParameterError(
                f"parameter set = {str(name_or_path)!r} is not allowed: available sets are "
                f"{names} (or a path to a .yaml file).{extra}"
            )
        path = CONFIG_DIR / f"{name_or_path}.yaml"
    if not path.is_file():
        raise ParameterError(f"parameter set file {str(path)!r} does not exist")
    if str(path.resolve()) in seen:
        raise ParameterError(f"parameter set {path}: circular 'base' chain {seen}")
    data = _read_yaml(path)
    allowed = ["name", "description", "base", *GROUPS]
    for key in data:
        if key not in allowed:
            raise _unknown(f"{path.name}: ", key, allowed)
    merged: dict[str, Any] = {g: {} for g in GROUPS}
    if "base" in data:
        base = data["base"]
        base_path = base if str(base).endswith((".yaml", ".yml")) else base
        parent = _raw_set(base_path, (*seen, str(path.resolve())))
        for g in GROUPS:
            merged[g].update(parent[g])
    for g in GROUPS:
        group = data.get(g) or {}
        if not isinstance(group, dict):
            raise ParameterError(f"{path.name}: {g} must be a mapping of parameters")
        names = [f.name for f in fields(GROUPS[g])]
        for key, entry in group.items():
            if key not in names:
                raise _unknown(f"{path.name}: {g}.", key, names)
            if not isinstance(entry, dict) or set(entry) != {"value", "unit", "source"}:
                raise ParameterError(
                    f"{path.name}: {g}.{key} must be a mapping with exactly the keys "
                    f"value, unit, source; found {entry!r}"
                )
            merged[g][key] = entry
    merged["name"] = data.get("name", path.stem)
    return merged


def load_params(name_or_path: str | Path = "gabriel", overrides: Mapping[str, Any] | None = None,
                *, warn: bool = True) -> LauncherParams:
    """Load a named parameter set (or a YAML file) and apply scalar overrides."""
    raw = _raw_set(name_or_path)
    groups: dict[str, Any] = {}
    sources: dict[str, str] = {}
    for g, cls in GROUPS.items():
        values = {}
        missing = []
        for f in fields(cls):
            entry = raw[g].get(f.name)
            if entry is None:
                missing.append(f"{g}.{f.name}")
                continue
            path = f"{g}.{f.name}"
            if str(entry["unit"]) != f.metadata["unit"]:
                raise ParameterError(
                    f"{path}: unit {entry['unit']!r} is not allowed: this field is in "
                    f"{f.metadata['unit']!r}"
                )
            if not str(entry["source"]).strip():
                raise ParameterError(f"{path}: source must be given (P1, P2, or 'assumed: why')")
            values[f.name] = check_value(path, entry["value"], f.metadata)
            sources[path] = str(entry["source"])
        if missing:
            raise ParameterError(f"parameter set {raw['name']!r} lacks {missing}")
        groups[g] = cls(**values)
    params = LauncherParams(name=str(raw["name"]), sources=sources, **groups)
    if overrides:
        params = params.replace(overrides)
    if warn:
        _warn_unphysical(params)
    return params


def _warn_unphysical(params: LauncherParams) -> None:
    for body in ("cart", "uav"):
        inertia = np.asarray(getattr(params, body).inertia_kgm2)
        d = np.diag(inertia)
        if d[0] + d[1] < d[2] or d[1] + d[2] < d[0] or d[0] + d[2] < d[1]:
            warnings.warn(
                f"{params.name}: {body}.inertia_kgm2 diagonal {d.tolist()} violates the "
                "triangle inequality (I_x + I_y >= I_z); kept as published",
                UserWarning,
                stacklevel=3,
            )


# --------------------------------------------------------------------------------------
# Per-copy parameters
# --------------------------------------------------------------------------------------


class BatchParams:
    """Parameters for N copies: attribute ``group.field`` is a float or an ``(N,)`` array.

    Built by :meth:`LauncherParams.batch`; vector and matrix fields (inertias, geometry) are
    shared by all copies. ``take(idx)`` selects copies.
    """

    __slots__ = ("base", "num_copies", "values", "per_copy")

    def __init__(self, base: LauncherParams, num_copies: int, values: dict[str, Any]):
        self.base = base
        self.num_copies = num_copies
        self.values = values
        self.per_copy = tuple(k for k, v in values.items() if isinstance(v, np.ndarray))

    @classmethod
    def build(cls, base: LauncherParams, num_copies: int,
              overrides: Mapping[str, Any]) -> BatchParams:
        """Validate per-copy overrides of ``base`` for ``num_copies`` copies."""
        if not (isinstance(num_copies, int | np.integer) and num_copies >= 1):
            raise ParameterError(f"num_copies = {num_copies!r} is not allowed: must be an int >= 1")
        values: dict[str, Any] = {}
        for g in GROUPS:
            for f in fields(GROUPS[g]):
                values[f"{g}.{f.name}"] = getattr(getattr(base, g), f.name)
        scalar_overrides = {}
        for path, value in overrides.items():
            if path not in values:
                group, _, name = path.partition(".")
                if group not in GROUPS:
                    raise _unknown("", group, list(GROUPS))
                raise _unknown(f"{group}.", name, [f.name for f in fields(GROUPS[group])])
            arr = np.asarray(value, dtype=float) if not isinstance(value, tuple) else None
            if arr is not None and arr.ndim == 1 and path in BATCHABLE:
                if arr.shape != (num_copies,):
                    raise ParameterError(
                        f"{path}: per-copy array of shape {arr.shape} is not allowed: must be "
                        f"({num_copies},)"
                    )
                group, _, name = path.partition(".")
                meta = {f.name: f for f in fields(GROUPS[group])}[name].metadata
                values[path] = np.array(check_value(path, arr, meta), dtype=float)
            else:
                scalar_overrides[path] = value
        if scalar_overrides:
            new_base = base.replace(scalar_overrides)
            for path in scalar_overrides:
                g, _, n = path.partition(".")
                values[path] = getattr(getattr(new_base, g), n)
            base = new_base
        return cls(base, int(num_copies), values)

    def __getitem__(self, path: str) -> Any:
        return self.values[path]

    def is_per_copy(self, path: str) -> bool:
        """Whether ``path`` holds an array (one value per copy)."""
        return isinstance(self.values[path], np.ndarray)

    def take(self, idx: np.ndarray) -> BatchParams:
        """Parameters of the copies ``idx`` (an integer index array)."""
        idx = np.asarray(idx)
        if not self.per_copy:
            return BatchParams(self.base, int(idx.size), self.values)
        vals = dict(self.values)
        for k in self.per_copy:
            vals[k] = vals[k][idx]
        return BatchParams(self.base, int(idx.size), vals)

    def copy_params(self, i: int) -> LauncherParams:
        """The scalar parameter set of copy ``i``."""
        per_copy = {k: float(v[i]) for k, v in self.values.items() if isinstance(v, np.ndarray)}
        return self.base.replace(per_copy) if per_copy else self.base
