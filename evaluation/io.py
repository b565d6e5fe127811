"""Atomic file writing: a reader never sees a half-written result."""

from __future__ import annotations

import csv
import json
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from envs.files import atomic_write
from envs.plain import info_scalar, python_scalar

__all__ = ["atomic_write", "write_columns_csv", "write_csv", "write_json"]


def write_json(path: str | Path, data: Any) -> Path:
    """Atomically write ``data`` as indented JSON (NaN is written as null)."""
    text = json.dumps(_clean(data), indent=2, sort_keys=False, allow_nan=False) + "\n"
    return atomic_write(path, lambda fh: fh.write(text))


def write_csv(path: str | Path, columns: Sequence[str], rows: Iterable[Sequence[Any]]) -> Path:
    """Atomically write a CSV with a header row."""

    def write(fh: IO[str]) -> None:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow([_fmt(v) for v in r])

    return atomic_write(path, write)


def write_columns_csv(path: str | Path, data: Mapping[str, Sequence[Any]]) -> Path:
    """Atomically write a CSV from equal-length columns."""
    cols = list(data)
    return write_csv(path, cols, zip(*(data[c] for c in cols), strict=True))


def _fmt(v: Any) -> Any:
    """A CSV cell: floats round-trip exactly (shortest repr), NumPy scalars as Python ones."""
    v = python_scalar(v)
    return repr(v) if isinstance(v, float) else v


def _clean(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    x = info_scalar(x)
    return None if isinstance(x, float) and x in (float("inf"), float("-inf")) else x
