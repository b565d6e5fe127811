"""YAML into typed, frozen dataclasses: unknown keys fail, values are type-checked.

Used for task settings (``configs/tasks/``) and scenarios (``configs/scenarios/``). A
config is read with ``yaml.safe_load``; nested dataclasses are built recursively; a key
the dataclass does not declare raises :class:`ConfigError` naming it (with a "did you
mean"); a value of the wrong type or outside a field's declared range raises naming the
field, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import yaml

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration that is not allowed."""


def field_range(lo: float | None = None, hi: float | None = None, *,
                default: Any = dataclasses.MISSING, default_factory: Any = dataclasses.MISSING,
                doc: str = "") -> Any:
    """A dataclass field with an allowed closed range ``[lo, hi]`` and a description."""
    kw: dict[str, Any] = {"metadata": {"lo": lo, "hi": hi, "doc": doc}}
    if default is not dataclasses.MISSING:
        kw["default"] = default
    if default_factory is not dataclasses.MISSING:
        kw["default_factory"] = default_factory
    return dataclasses.field(**kw)


def load_yaml_text(text: str, where: str) -> Any:
    """``yaml.safe_load(text)``, or :class:`ConfigError` on a syntax error.

    The error names ``where``, its line and column (1-based) and what the parser found,
    not a scanner traceback.
    """
    from envs.physics.params import yaml_error_text

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ConfigError(yaml_error_text(e, where)) from None


def read_yaml(path: str | Path) -> dict[str, Any]:
    """A YAML mapping from ``path`` (safe loader)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config file {str(path)!r} does not exist")
    data = load_yaml_text(path.read_text(encoding="utf-8"), str(path))
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: must hold a mapping, found {type(data).__name__}")
    return data


def merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """Deep merge of two nested mappings (``over`` wins)."""
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = merge(out[k], v)
        else:
            out[k] = v
    return out


def build(cls: type[T], data: Mapping[str, Any] | None, where: str = "") -> T:
    """Instantiate dataclass ``cls`` from ``data``, recursively, rejecting unknown keys."""
    data = {} if data is None else data
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where or cls.__name__}: must be a mapping, found {data!r}")
    hints = typing.get_type_hints(cls)
    names = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    for key in data:
        if key not in names:
            hint = difflib.get_close_matches(str(key), list(names), n=1)
            extra = f" Did you mean {hint[0]!r}?" if hint else ""
            raise ConfigError(f"unknown config key {where}{key!r}: allowed keys are "
                              f"{sorted(names)}.{extra}")
    kwargs = {}
    for name, f in names.items():
        path = f"{where}{name}"
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"config key {path!r} is required")
            continue
        kwargs[name] = _convert(hints[name], data[name], path, f.metadata)
    return cls(**kwargs)


def _convert(tp: Any, value: Any, path: str, meta: Mapping[str, Any]) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if dataclasses.is_dataclass(tp):
        return build(tp, value, f"{path}.")
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _convert(a, value, path, meta)
            except ConfigError as e:
                errors.append(str(e))
        raise ConfigError(errors[0] if errors else f"{path} = {value!r} is not allowed")
    if origin is typing.Literal:
        if value not in args:
            raise ConfigError(f"{path} = {value!r} is not allowed: must be one of {list(args)}")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{path} = {value!r} is not allowed: must be a list")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f"{path}[{i}]", meta) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{path} = {value!r} is not allowed: must have {len(args)} items")
        return tuple(_convert(a, v, f"{path}[{i}]", meta) for i, (a, v) in
                     enumerate(zip(args, value, strict=True)))
    if origin is dict or tp is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{path} = {value!r} is not allowed: must be a mapping")
        vt = args[1] if args else Any
        return {str(k): _convert(vt, v, f"{path}.{k}", meta) for k, v in value.items()}
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path} = {value!r} is not allowed: must be true or false")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path} = {value!r} is not allowed: must be an integer")
        return _in_range(value, path, meta)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
                float(value)):
            raise ConfigError(f"{path} = {value!r} is not allowed: must be a finite number")
        return _in_range(float(value), path, meta)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path} = {value!r} is not allowed: must be a string")
        return value
    if tp is Any:
        return value
    raise ConfigError(f"{path}: unsupported field type {tp!r}")  # pragma: no cover


def _in_range(value: Any, path: str, meta: Mapping[str, Any]) -> Any:
    lo, hi = meta.get("lo"), meta.get("hi")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        lo_s = "-inf" if lo is None else lo
        hi_s = "inf" if hi is None else hi
        raise ConfigError(f"{path} = {value!r} is not allowed: must lie in [{lo_s}, {hi_s}]")
    return value


def as_dict(obj: Any) -> Any:
    """Plain nested mapping of a config dataclass (for saving the resolved config)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: as_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple | list):
        return [as_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {k: as_dict(v) for k, v in obj.items()}
    return obj


def _task_file(name: str) -> dict[str, Any]:
    """``configs/tasks/<name>.yaml``, over the file it names as its ``base``."""
    data = read_yaml(CONFIGS / "tasks" / f"{name}.yaml")
    if "base" in data:  # a task file may name another as its base and override some keys
        base = data.pop("base")
        if base == name or not isinstance(base, str):
            raise ConfigError(f"configs/tasks/{name}.yaml: base = {base!r} is not allowed")
        data = merge(read_yaml(CONFIGS / "tasks" / f"{base}.yaml"), data)
    return data


def task_defaults(cls: type[T], name: str, key: str) -> T:
    """Section ``key`` of the task file ``name`` as ``cls``.

    The one source of those defaults for code that runs without a task (the autopilot's
    settings, the track).
    """
    return build(cls, _task_file(name).get(key), f"{key}.")


def load_config(cls: type, name: str, config: str | Path | dict[str, Any] | None) -> Any:
    """The task config: ``configs/tasks/<name>.yaml`` with ``config`` merged over it.

    The task files hold every setting: the config dataclasses declare types and ranges,
    not values (a key missing from the merged mapping is refused as required).

    ``config``: ``None``, a path to another YAML file (merged over the default), or a
    mapping of overrides. Unknown keys fail.
    """
    data = _task_file(name)
    if config is not None:
        over = read_yaml(config) if isinstance(config, str | Path) else config
        if not isinstance(over, dict):
            raise ConfigError(f"config = {config!r} is not allowed: a mapping or a YAML path")
        data = merge(data, over)
    return build(cls, data, "")


def check_reset_options(options: dict[str, Any] | None, allowed: tuple[str, ...]) -> None:
    """A clear error for a ``reset(options=...)`` key that is not in ``allowed``."""
    unknown = [o for o in (options or {}) if o not in allowed]
    if unknown:
        raise ValueError(f"reset option {unknown[0]!r} is not allowed: allowed options are "
                         f"{list(allowed)}")


def reset_option(options: dict[str, Any] | None, key: str, k: int, kind: str = "i"
                 ) -> np.ndarray | None:
    """Reset option ``key`` as ``k`` values (integers for ``kind='i'``, floats for 'f')."""
    if not options or key not in options:
        return None
    v = np.atleast_1d(np.asarray(options[key]))
    if kind == "i" and v.dtype.kind not in "iu":
        raise ValueError(f"options[{key!r}] = {options[key]!r} is not allowed: must be integers")
    if kind == "f" and (v.dtype.kind not in "iuf" or not np.all(np.isfinite(v))):
        raise ValueError(f"options[{key!r}] = {options[key]!r} is not allowed: finite numbers")
    if v.size == 1:
        v = np.full(k, v[0])
    if v.size != k:
        raise ValueError(f"options[{key!r}] has {v.size} entries, need {k}")
    return v.astype(int if kind == "i" else float)
