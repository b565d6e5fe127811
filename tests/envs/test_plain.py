"""envs.plain: NumPy values as plain Python ones."""

from __future__ import annotations

import math

import numpy as np

from envs.plain import info_scalar, python_scalar


def test_numpy_scalars_become_python_scalars_of_the_same_value():
    for v, want in ((np.float64(0.1), 0.1), (np.float32(0.5), 0.5), (np.int64(7), 7),
                    (np.bool_(True), True)):
        for f in (python_scalar, info_scalar):
            got = f(v)
            assert type(got) is type(want) and got == want
    assert python_scalar("x") == "x" and info_scalar(None) is None


def test_a_missing_value_is_none_in_info_and_nan_elsewhere():
    assert info_scalar(np.float64("nan")) is None and info_scalar(float("nan")) is None
    assert math.isnan(python_scalar(np.float64("nan")))
    assert info_scalar(np.float64("inf")) == float("inf")
