"""The kalman baseline's filter (agents.estimation): consistent on a synthetic track, exact
algebra, declared state."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from agents.estimation import CAFilter, process_noise, propagate, transition
from envs import rng as R
from envs.telemetry import Telemetry


def test_the_model_matrices_are_the_white_jerk_ones():
    tau = np.array([0.0, 0.02, 0.5])
    f = transition(tau)
    assert np.array_equal(f[:, :, 0], np.eye(3))
    assert f[0, 2, 2] == pytest.approx(0.125) and f[1, 2, 2] == 0.5 and f[0, 1, 1] == 0.02
    q = process_noise(tau, 3.0)
    # Q(tau) = q integral_0^tau F(s) [0 0 1]' [0 0 1] F(s)' ds, by quadrature
    s = np.linspace(0.0, 0.5, 20001)
    g = np.stack([s * s / 2, s, np.ones_like(s)])
    want = 3.0 * np.trapezoid(g[:, None, :] * g[None, :, :], s, axis=-1)
    assert np.allclose(q[:, :, 2], want, rtol=1e-6, atol=1e-12)
    assert np.array_equal(q[:, :, 0], np.zeros((3, 3)))


def test_bad_jerk_density_and_out_of_order_samples_are_refused():
    with pytest.raises(ValueError, match="q = -1.0 is not allowed"):
        CAFilter(2, -1.0)
    f = CAFilter(1, 1.0)
    f.start(np.array([0]), np.array([1.0]), np.zeros((2, 1)), np.ones((2, 1)), 1.0)
    with pytest.raises(ValueError, match="older than the copy's last one"):
        f.update(np.array([0]), np.array([0.5]), np.zeros((2, 1)), np.ones((2, 1)))


def _synthetic(n: int, steps: int, dt: float, q: float, sig: tuple[float, float],
               rate_hz: float, latency_s: float, dropout: float, seed: int):
    """n copies of a white-jerk track sampled through the telemetry link; the filter's
    predicted state at every control step against the truth there."""
    gen = np.random.default_rng(seed)
    a_sd = 1.0
    x = np.stack([gen.normal(0, 1, n), gen.normal(10, 1, n), gen.normal(0, a_sd, n)])
    tel = Telemetry(n, 2, dt)
    keys = np.array([R.key_from_seed(seed * 1000 + i) for i in range(n)], dtype=np.uint64)
    noise = np.broadcast_to(np.array(sig), (n, 2))
    held = tel.reset(np.arange(n), keys, x[:2].T, rate_hz, latency_s, dropout, noise)
    r = np.broadcast_to((np.array(sig) ** 2)[:, None], (2, n)).copy()
    filt = CAFilter(n, q)
    filt.start(np.arange(n), np.zeros(n), held.T, r, a_sd**2)
    last = tel.held_step.copy()
    lq = np.linalg.cholesky(process_noise(np.array([dt]), q)[:, :, 0] + 1e-18 * np.eye(3))
    nees = []
    for _ in range(steps):
        x = transition(np.array([dt]))[:, :, 0] @ x + lq @ gen.standard_normal((3, n))
        held = tel.step(x[:2].T)
        new = np.flatnonzero(tel.held_step != last)
        if new.size:
            filt.update(new, tel.held_step[new] * dt, held[new].T, r[:, new])
        last = tel.held_step.copy()
        s, cov = filt.predicted(tel.steps * dt)
        err = (s - x)[:2]
        inv = np.linalg.inv(np.moveaxis(cov[:2, :2], -1, 0))
        nees.append(np.einsum("ki,kij,kj->k", err.T, inv, err.T))
    return np.array(nees)


@pytest.mark.parametrize("link", [(50.0, 0.0, 0.0), (15.0, 0.1, 0.05), (5.0, 0.25, 0.15)])
def test_the_filter_is_consistent_on_a_synthetic_track(link):
    """Known noise, rate, latency and dropouts: the mean normalised estimation error squared
    of position and velocity, predicted to now (latency and dropouts predicted through),
    over 400 independent copies lies within its 95 % chi-square band (Bar-Shalom, Li &
    Kirubarajan 2001, 5.4.2) at nine in ten control steps or more (one in twenty outside
    by chance), and over all of them averages the state's 2 degrees of freedom within 5 %."""
    rate, latency, dropout = link
    n, dt = 400, 0.02
    nees = _synthetic(n, 300, dt, q=2.0, sig=(0.05, 0.1), rate_hz=rate, latency_s=latency,
                      dropout=dropout, seed=int(rate))[50:]  # from 1 s on
    lo, hi = stats.chi2.ppf([0.025, 0.975], 2 * n) / n
    per_step = nees.mean(axis=1)
    assert np.mean((per_step > lo) & (per_step < hi)) >= 0.9, per_step
    assert nees.mean() == pytest.approx(2.0, rel=0.05)


def test_state_round_trip_continues_exactly():
    f = CAFilter(3, 0.5)
    f.start(np.arange(3), np.zeros(3), np.ones((2, 3)), np.full((2, 3), 0.01), 1.0)
    f.update(np.array([0, 2]), np.array([0.1, 0.2]), np.full((2, 2), 2.0), np.full((2, 2), 0.01))
    saved = f.state_dict()
    f.update(np.array([1]), np.array([0.3]), np.full((2, 1), 3.0), np.full((2, 1), 0.01))
    after = f.predicted(np.full(3, 1.0))
    g = CAFilter(3, 0.5)
    g.load_state_dict(saved)
    g.update(np.array([1]), np.array([0.3]), np.full((2, 1), 3.0), np.full((2, 1), 0.01))
    assert all(np.array_equal(a, b) for a, b in zip(after, g.predicted(np.full(3, 1.0)),
                                                     strict=True))
    s, cov = propagate(g.s, g.cov, np.zeros(3), g.q)
    assert np.array_equal(s, g.s) and np.array_equal(cov, g.cov)
