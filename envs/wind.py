"""Steady wind plus Dryden turbulence (MIL-F-8785C, low-altitude form), batched.

Low-altitude model (h in feet, 10 ft < h < 1000 ft; h is clamped to that range):

- scale lengths ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2``;
- intensities ``sigma_w = 0.1 W20``, ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4``
  with ``W20`` the wind speed at 20 ft: light 15 kt, moderate 30 kt, severe 45 kt;
- spectra (spatial frequency Omega): ``Phi_u = sigma_u^2 (2 L_u / pi) / (1 + (L_u Omega)^2)``
  and ``Phi_v,w = sigma^2 (L / pi) (1 + 3 (L Omega)^2) / (1 + (L Omega)^2)^2``.

In time, with ``T = L / V`` (V the UAV's airspeed), u is a first-order (Ornstein-Uhlenbeck)
process and v, w are white noise through ``K (1 + sqrt(3) T s) / (1 + T s)^2`` with
``K = sigma sqrt(T)`` (which gives variance sigma^2). Both are discretised *exactly* over
the update interval (state transition and the noise covariance in closed form), so the
statistics do not depend on the step. The gust components are applied along the track
(u), across it (v) and vertically (w, positive down), the usual simplification for a
near-level flight path along the track.

Every copy draws its noise from its own stream (:mod:`envs.rng`), three normals per
update for u, v, w (plus three more for the second filter states).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from envs import rng as R
from envs.physics.kernel import jit, per_copy
from envs.physics.stateful import Stateful
from envs.rng import Streams

FT = 0.3048


def dryden_parameters(height_m: Any, w20_mps: Any) -> tuple[Any, Any, Any, Any]:
    """``(L_u, L_w, sigma_u, sigma_w)`` in metres and m/s (``L_v = L_u``, ``sigma_v = sigma_u``)."""
    h = np.clip(np.asarray(height_m, dtype=float) / FT, 10.0, 1000.0)
    base = 0.177 + 0.000823 * h
    l_w = h * FT
    l_u = h / base**1.2 * FT
    s_w = 0.1 * np.asarray(w20_mps, dtype=float)
    s_u = s_w / base**0.4
    return l_u, l_w, s_u, s_w


class DrydenBatch(Stateful):
    """Turbulence states of N copies, advanced together by ``step``.

    ``w20_mps``: per-copy wind speed at 20 ft (0 switches a copy's turbulence off).
    """

    STATE = ("w20", "u", "x")
    PARTS = ("streams",)

    def __init__(self, n: int):
        self.n = n
        self.w20 = np.zeros(n)
        self.u = np.zeros(n)  # along-track gust
        self.x = np.zeros((2, 2, n))  # second-order filter states for v and w
        self.streams = Streams(n)

    def reset(self, idx: Any, keys: np.ndarray, w20_mps: Any, height_m: Any,
              airspeed_mps: Any) -> None:
        """Restart copies ``idx``: gusts drawn from their stationary distribution."""
        idx = np.atleast_1d(np.asarray(idx))
        self.streams.seed(idx, keys)
        self.w20[idx] = w20_mps
        l_u, l_w, s_u, s_w = dryden_parameters(height_m, self.w20[idx])
        z = self.streams.normal(5, idx)
        self.u[idx] = s_u * z[0]
        v = np.maximum(np.asarray(airspeed_mps, dtype=float), 1.0)
        for c, (length, sig) in enumerate(((l_u, s_u), (l_w, s_w))):
            a = v / length
            # stationary covariance of x1' = -a x1 + xi, x2' = -a x2 + x1 (unit white xi)
            p11 = 1.0 / (2.0 * a)
            p12 = 1.0 / (4.0 * a * a)
            p22 = 1.0 / (4.0 * a**3)
            l11 = np.sqrt(p11)
            l21 = p12 / l11
            l22 = np.sqrt(np.maximum(p22 - l21 * l21, 0.0))
            self.x[c, 0, idx] = l11 * z[1 + 2 * c] * (sig > 0)
            self.x[c, 1, idx] = (l21 * z[1 + 2 * c] + l22 * z[2 + 2 * c]) * (sig > 0)

    def gust(self, height_m: Any, airspeed_mps: Any) -> np.ndarray:
        """Current gust velocity ``(3, N)`` in the track frame (z down)."""
        out = np.empty((3, self.n))
        row = (self.n,)
        _gust(per_copy(height_m, row), per_copy(airspeed_mps, row), self.w20, self.u, self.x,
              out)
        return out

    def step(self, dt: float, height_m: Any, airspeed_mps: Any) -> None:
        """Advance every copy by ``dt`` (exact discretisation, fresh noise per copy)."""
        st = self.streams
        row = (self.n,)
        R.run(_step, float(dt), per_copy(height_m, row), per_copy(airspeed_mps, row), self.w20,
              self.u, self.x, st.keys, st.counters)


@jit
def _params(height, w20):
    """:func:`dryden_parameters` of one copy."""
    h = min(max(height / FT, 10.0), 1000.0)
    base = 0.177 + 0.000823 * h
    s_w = 0.1 * w20
    return h / base ** 1.2 * FT, h * FT, s_w / base ** 0.4, s_w


@jit
def _gust(height, airspeed, w20, u, x, out):
    """:meth:`DrydenBatch.gust` in one loop."""
    r3 = np.sqrt(3.0)
    for i in range(u.size):
        l_u, l_w, s_u, s_w = _params(height[i], w20[i])
        v = max(airspeed[i], 1.0)
        out[0, i] = u[i]
        for c in range(2):
            length, sig = (l_u, s_u) if c == 0 else (l_w, s_w)
            t = length / v
            k = sig * np.sqrt(t) / (t * t)
            out[1 + c, i] = k * ((1.0 - r3) * x[c, 1, i] + r3 * t * x[c, 0, i])


@jit
def _step(dt, height, airspeed, w20, u, x, keys, counters):
    """:meth:`DrydenBatch.step` in one loop, its five normals from each copy's stream."""
    n = u.size
    z = R._draw(keys, counters, 5, True)
    for i in range(n):
        counters[i] += np.uint64(6)
        l_u, l_w, s_u, s_w = _params(height[i], w20[i])
        v = max(airspeed[i], 1.0)
        e = np.exp(-dt * v / l_u)
        u[i] = e * u[i] + s_u * np.sqrt(1.0 - e * e) * z[0, i]
        for c in range(2):
            a = v / (l_u if c == 0 else l_w)
            ea = np.exp(-a * dt)
            e2 = ea * ea
            x1, x2 = x[c, 0, i], x[c, 1, i]
            new1 = ea * x1
            new2 = ea * (dt * x1 + x2)
            # the noise covariance over the step, and its Cholesky factor
            q11 = (1.0 - e2) / (2.0 * a)
            q12 = (1.0 - e2 * (1.0 + 2.0 * a * dt)) / (4.0 * a * a)
            q22 = (2.0 - e2 * (2.0 + 4.0 * a * dt + 4.0 * a * a * dt * dt)) / (8.0 * a ** 3.0)
            l11 = np.sqrt(q11)
            l21 = q12 / l11
            l22 = np.sqrt(max(q22 - l21 * l21, 0.0))
            x[c, 0, i] = new1 + l11 * z[1 + 2 * c, i]
            x[c, 1, i] = new2 + l21 * z[1 + 2 * c, i] + l22 * z[2 + 2 * c, i]
