"""A batched constant-acceleration Kalman filter: one axis of N copies, irregular samples.

The ``kalman`` baseline (``agents.landing_baselines.Kalman``) runs one of these per axis
(along the track, height) on the UAV's contact point. Each copy's state is position,
velocity and acceleration ``s = (p, v, a)`` at the time of its last measurement; the model
is a white-noise jerk of power spectral density ``q`` [m^2/s^5] (Bar-Shalom, Li &
Kirubarajan 2001, "Estimation with Applications to Tracking and Navigation", section 6.2.3:
the continuous Wiener-process acceleration model). Over a time ``tau``:

    F = [[1, tau, tau^2/2], [0, 1, tau], [0, 0, 1]],
    Q = q [[tau^5/20, tau^4/8, tau^3/6], [tau^4/8, tau^3/3, tau^2/2], [tau^3/6, tau^2/2, tau]].

A measurement is the position and the velocity, ``z = H s + w`` with ``H = [I_2 0]`` and
``w`` Gaussian of variances ``R = (r_p, r_v)`` per copy. Samples come at their own times
(a telemetry link's rate, latency and dropouts): :meth:`CAFilter.update` first predicts each
copy from its last measurement time to the new sample's, then updates; between samples the
filter is only predicted (:meth:`CAFilter.predicted`, which changes nothing), so a lost
sample costs only a longer prediction. Everything is arrays over copies: no Python loop
over copies. The state is declared (``STATE``), so a checkpoint restores the filter exactly.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from envs.physics.stateful import Stateful


def transition(tau: np.ndarray) -> np.ndarray:
    """``F(tau)`` of the constant-acceleration model, ``(3, 3, k)``."""
    tau = np.asarray(tau, dtype=float)
    f = np.zeros((3, 3, tau.size))
    f[0, 0] = f[1, 1] = f[2, 2] = 1.0
    f[0, 1] = f[1, 2] = tau
    f[0, 2] = 0.5 * tau * tau
    return f


def process_noise(tau: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``Q(tau)`` of a white jerk of spectral density ``q``, ``(3, 3, k)``."""
    t = np.asarray(tau, dtype=float)
    t2 = t * t
    t3 = t2 * t
    out = np.empty((3, 3, t.size))
    out[0, 0] = t3 * t2 / 20.0
    out[0, 1] = out[1, 0] = t2 * t2 / 8.0
    out[0, 2] = out[2, 0] = t3 / 6.0
    out[1, 1] = t3 / 3.0
    out[1, 2] = out[2, 1] = t2 / 2.0
    out[2, 2] = t
    return out * np.asarray(q, dtype=float)


def propagate(s: np.ndarray, cov: np.ndarray, tau: np.ndarray, q: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """State ``(3, k)`` and covariance ``(3, 3, k)`` carried forward by ``tau`` ``(k,)``."""
    f = transition(tau)
    s_new = np.einsum("ijk,jk->ik", f, s)
    cov_new = np.einsum("ijk,jlk,mlk->imk", f, cov, f) + process_noise(tau, q)
    return s_new, cov_new


class CAFilter(Stateful):
    """N copies of one axis; see the module docstring.

    ``q``: the jerk's spectral density per copy (or one for all) [m^2/s^5]. A copy must be
    :meth:`start`-ed before it is updated; :attr:`ready` says which are.
    """

    STATE = ("s", "cov", "t", "ready")

    def __init__(self, n: int, q: Any):
        self.n = int(n)
        self.q = np.broadcast_to(np.asarray(q, dtype=float), (self.n,)).copy()
        if np.any(~np.isfinite(self.q) | (self.q < 0)):
            raise ValueError(f"q = {q!r} is not allowed: the jerk's spectral density must be "
                             "finite and >= 0 [m^2/s^5]")
        self.s = np.zeros((3, self.n))
        self.cov = np.zeros((3, 3, self.n))
        self.t = np.zeros(self.n)  #: time of each copy's last measurement [s]
        self.ready = np.zeros(self.n, dtype=bool)

    def start(self, idx: np.ndarray, t: np.ndarray, z: np.ndarray, r: np.ndarray,
              accel_var: Any) -> None:
        """Copies ``idx`` begin at time ``t`` from their first measurement.

        ``z``: ``(2, k)`` position and velocity; ``r``: ``(2, k)`` their variances;
        ``accel_var``: the prior variance of the acceleration (it is not measured).
        """
        k = np.size(idx)
        self.s[:2, idx] = z
        self.s[2, idx] = 0.0
        cov = np.zeros((3, 3, k))
        cov[0, 0], cov[1, 1] = r[0], r[1]
        cov[2, 2] = accel_var
        self.cov[:, :, idx] = cov
        self.t[idx] = t
        self.ready[idx] = True

    def update(self, idx: np.ndarray, t: np.ndarray, z: np.ndarray, r: np.ndarray) -> None:
        """Copies ``idx`` take measurements ``z`` ``(2, k)`` made at times ``t`` ``(k,)``.

        Each is first predicted from its last measurement time to ``t`` (a sample older
        than the last one is not allowed: the link delivers samples in order).
        """
        tau = t - self.t[idx]
        if np.any(tau < -1e-12):
            raise ValueError("CAFilter.update: a measurement older than the copy's last one")
        s, cov = propagate(self.s[:, idx], self.cov[:, :, idx], np.maximum(tau, 0.0),
                           self.q[idx])
        s_mat = cov[:2, :2] + np.stack([np.stack([r[0], np.zeros_like(r[0])]),
                                        np.stack([np.zeros_like(r[1]), r[1]])])
        det = s_mat[0, 0] * s_mat[1, 1] - s_mat[0, 1] * s_mat[1, 0]
        inv = np.stack([np.stack([s_mat[1, 1], -s_mat[0, 1]]),
                        np.stack([-s_mat[1, 0], s_mat[0, 0]])]) / det
        gain = np.einsum("ijk,jlk->ilk", cov[:, :2], inv)  # (3, 2, k)
        innov = z - s[:2]
        s = s + np.einsum("ijk,jk->ik", gain, innov)
        # Joseph form: (I - K H) P (I - K H)' + K R K', symmetric and positive by construction
        ikh = np.eye(3)[:, :, None] - np.concatenate([gain, np.zeros((3, 1, gain.shape[2]))],
                                                     axis=1)
        cov = np.einsum("ijk,jlk,mlk->imk", ikh, cov, ikh) + np.einsum(
            "ijk,jk,ljk->ilk", gain, r, gain)
        self.s[:, idx] = s
        self.cov[:, :, idx] = 0.5 * (cov + cov.transpose(1, 0, 2))
        self.t[idx] = t

    def predicted(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every copy's state ``(3, n)`` and covariance at times ``t`` ``(n,)`` (unchanged)."""
        return propagate(self.s, self.cov, np.maximum(t - self.t, 0.0), self.q)
