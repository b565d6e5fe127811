"""Fixed-step RK4 over the batch, with preallocated stage buffers.

One :class:`RK4` owns the four stage arrays and the stage state for N copies, so a step
allocates nothing of the state's size. The step size may be a float (all copies) or an
``(n,)`` array (one per copy: used to land a copy exactly on an event time).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .dynamics import Aux
from .state import NX

RHS = Callable[[Any, np.ndarray, np.ndarray, Aux | None], np.ndarray]


class RK4:
    """Classical fourth-order Runge-Kutta for ``(rows, N)`` states (default the full 26)."""

    def __init__(self, num_copies: int, rows: int = NX):
        self.num_copies = num_copies
        shape = (rows, num_copies)
        self.k1 = np.empty(shape)
        self.k2 = np.empty(shape)
        self.k3 = np.empty(shape)
        self.k4 = np.empty(shape)
        self.tmp = np.empty(shape)

    def step(self, rhs: RHS, t: Any, y: np.ndarray, dt: Any, out: np.ndarray,
             aux_start: Aux | None = None, aux_end: Aux | None = None) -> np.ndarray:
        """Advance ``y`` (times ``t``) by ``dt`` into ``out``; ``out`` may not alias ``y``.

        ``aux_start`` receives the by-products of the evaluation at the start of the step
        (exact state), ``aux_end`` those of the last stage (at ``t + dt``).
        """
        k1, k2, k3, k4, tmp = self.k1, self.k2, self.k3, self.k4, self.tmp
        half = 0.5 * dt
        rhs(t, y, k1, aux_start)
        np.multiply(k1, half, out=tmp)
        tmp += y
        t_half = t + half
        rhs(t_half, tmp, k2, None)
        np.multiply(k2, half, out=tmp)
        tmp += y
        rhs(t_half, tmp, k3, None)
        np.multiply(k3, dt, out=tmp)
        tmp += y
        rhs(t + dt, tmp, k4, aux_end)
        # out = y + dt/6 (k1 + 2 k2 + 2 k3 + k4)
        np.add(k2, k3, out=tmp)
        tmp *= 2.0
        tmp += k1
        tmp += k4
        tmp *= dt / 6.0
        np.add(y, tmp, out=out)
        return out
