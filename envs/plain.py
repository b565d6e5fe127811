"""NumPy values as plain Python ones, for ``info`` dicts, CSV rows and JSON."""

from __future__ import annotations

from typing import Any

import numpy as np


def python_scalar(v: Any) -> Any:
    """A NumPy scalar or 0-d array as the Python scalar of the same value; others as given."""
    return v.item() if isinstance(v, np.generic) or (
        isinstance(v, np.ndarray) and v.ndim == 0) else v


def info_scalar(v: Any) -> Any:
    """:func:`python_scalar`, with a missing value (NaN, e.g. no touchdown) as ``None``."""
    v = python_scalar(v)
    return None if isinstance(v, float) and v != v else v
