"""The telemetry link: sampling schedule, latency, dropout, noise, batching, checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from envs.telemetry import Telemetry

DT = 0.02


def keys_for(n, base=1):
    return np.arange(base, base + n, dtype=np.uint64) * np.uint64(0x9E3779B97F4A7C15)


def ramp(tel, idx=None):
    """The true value of each copy is its own time since reset (one quantity)."""
    return tel.time_s[:, None] if idx is None else tel.time_s[idx, None]


def run_ramp(rate, latency, steps, dropout=0.0, noise=0.0, n=None, max_latency_s=0.5):
    """Ramp input through a link; returns held (steps+1, n), age (steps+1, n), the link."""
    rate, latency, dropout = np.broadcast_arrays(np.asarray(rate, float),
                                                 np.asarray(latency, float),
                                                 np.asarray(dropout, float))
    n = rate.size if n is None else n
    tel = Telemetry(n, 1, DT, max_latency_s=max_latency_s)
    held = np.empty((steps + 1, n))
    age = np.empty((steps + 1, n))
    held[0] = tel.reset(np.arange(n), keys_for(n), np.zeros((n, 1)), rate, latency, dropout,
                        noise)[:, 0]
    age[0] = tel.age_s
    for i in range(1, steps + 1):
        held[i] = tel.step(np.full((n, 1), i * DT))[:, 0]
        age[i] = tel.age_s
    return held, age, tel


def reference_held_steps(rate, latency, steps):
    """Step at which the held sample was taken, per step: the rules read literally, in time."""
    taken, k = [], 0
    for j in range(steps + 1):
        if k / rate - 1e-9 <= j * DT:
            taken.append(j)
            while k / rate - 1e-9 <= j * DT:
                k += 1
    arrive = []
    for j in taken:
        i = j
        while i * DT < j * DT + latency - 1e-9:
            i += 1
        arrive.append(i)
    out = []
    for i in range(steps + 1):
        arrived = [j for j, a in zip(taken, arrive, strict=True) if a <= i]
        out.append(max(arrived, default=0))
    return np.array(out)


def test_ideal_link_passes_the_true_sample_every_step():
    rng = np.random.default_rng(0)
    n, m = 5, 3
    tel = Telemetry(n, m, DT)
    x = rng.normal(size=(51, n, m))
    assert np.array_equal(tel.reset(np.arange(n), keys_for(n), x[0], 1 / DT, 0.0, 0.0, 0.0),
                          x[0])
    for i in range(1, 51):
        assert np.array_equal(tel.step(x[i]), x[i])
        assert np.array_equal(tel.age_s, np.zeros(n))
    assert np.array_equal(tel.n_taken, np.full(n, 51)) and not tel.n_lost.any()


def test_rate_12_5_hz_updates_every_fourth_step():
    steps = 500  # 10 s
    held, age, _ = run_ramp(12.5, 0.0, steps)
    changes = np.flatnonzero(np.diff(held[:, 0])) + 1
    expected = [math.ceil((k / 12.5 - 1e-9) / DT) for k in range(1, 126)]
    assert changes.tolist() == expected == list(range(4, 501, 4))
    interval = np.diff(np.r_[0, changes]) * DT
    assert np.all(interval == 4 * DT)
    assert abs(interval.mean() - 1 / 12.5) < 1e-9
    assert np.array_equal(held[changes, 0], changes * DT)  # the sample taken then, no delay
    assert age.max() == pytest.approx(3 * DT, abs=1e-12)


def test_rate_15_hz_is_quantised_to_steps_without_drift():
    steps = 1500  # 30 s
    held, _, tel = run_ramp(15.0, 0.0, steps)
    changes = np.flatnonzero(np.diff(held[:, 0])) + 1
    expected = [math.ceil((k / 15.0 - 1e-9) / DT) for k in range(1, 451)]
    assert changes.tolist() == expected and changes[-1] == 1500
    intervals = np.diff(np.r_[0, changes])
    assert set(intervals.tolist()) == {3, 4}
    assert intervals[:6].tolist() == [4, 3, 3, 4, 3, 3]  # 1/15 s = 3.33 steps
    mean = intervals.mean() * DT
    assert abs(mean - 1 / 15) <= DT / intervals.size
    assert abs(mean - 1 / 15) < 1e-12  # k/15 schedule: 450 samples in exactly 1500 steps
    assert tel.n_taken[0] == 451


def test_latency_ages_cycle_exactly():
    # 20 Hz: samples at steps ceil(2.5 k) = 0, 3, 5, 8, 10, ...; 0.1 s = 5 steps of delay
    steps = 100
    held, age, tel = run_ramp(20.0, 0.1, steps)
    assert tel.delay_steps[0] == 5
    taken = [math.ceil(2.5 * k) for k in range(41)]
    exp_held = np.array([max([j for j in taken if j + 5 <= i], default=0) for i in range(101)])
    assert np.array_equal(held[:, 0], exp_held * DT)  # value = its own sampling time
    exp_age = np.arange(101) - exp_held
    assert np.array_equal(age[:, 0], exp_age * DT)  # age = now - sampling time
    assert exp_age[:5].tolist() == [0, 1, 2, 3, 4]  # the reset sample, handed over at once
    assert exp_age[5:15].tolist() == [5, 6, 7, 5, 6, 5, 6, 7, 5, 6]
    assert age[5:, 0].min() == 5 * DT and age[5:, 0].max() == 7 * DT  # 0.1 .. 0.14 s
    assert exp_age[5:].tolist() == ([5, 6, 7, 5, 6] * 20)[:96]


def test_per_copy_settings_match_the_literal_rules_and_the_deepest_ring():
    # 0.14 s / 0.02 s = 7.000000000000001 in floating point: 7 steps with the 1e-9 slack
    rate = [50.0, 12.5, 15.0, 20.0, 10.0, 1.0, 33.3, 50.0, 7.0, 12.5]
    lat = [0.0, 0.03, 0.1, 0.5, 0.07, 0.2, 0.01, 0.5, 0.333, 0.14]
    steps = 300
    held, age, tel = run_ramp(rate, lat, steps)
    assert tel.depth == 26  # ceil((0.5 - 1e-9) / 0.02) + 1
    for c in range(len(rate)):
        ref = reference_held_steps(rate[c], lat[c], steps)
        assert np.array_equal(held[:, c], ref * DT), c
        assert np.array_equal(age[:, c], (np.arange(steps + 1) - ref) * DT), c
    # 50 Hz, 0.5 s: 26 samples in flight at once, none overwritten before it arrives
    assert np.array_equal(held[25:, 7], np.arange(steps - 24) * DT)
    assert tel.delay_steps.tolist() == [0, 2, 5, 25, 4, 10, 1, 25, 17, 7]


def test_dropout_fraction_first_sample_and_growing_age():
    n, steps = 400, 50  # 20,000 samples after the reset
    held, age, tel = run_ramp(1 / DT, 0.0, steps, dropout=0.2, n=n)
    assert np.array_equal(held[0], np.zeros(n)) and not age[0].any()
    age_steps = np.rint(age / DT).astype(int)
    lost = age_steps[1:] > 0  # rate 1/dt, no delay: the held sample is fresh unless lost
    frac = lost.mean()
    se = math.sqrt(0.2 * 0.8 / lost.size)
    assert abs(frac - 0.2) < 3 * se
    assert lost.sum() == tel.n_lost.sum() and tel.n_taken.sum() == n * (steps + 1)
    # the age grows by one step per lost sample and falls to 0 at the next one received
    assert np.array_equal(age_steps[1:], np.where(lost, age_steps[:-1] + 1, 0))
    assert age_steps.max() >= 3
    assert np.array_equal(held, (np.arange(steps + 1)[:, None] - age_steps) * DT)
    # the first sample is never lost, whatever the dropout
    tel = Telemetry(1000, 2, DT)
    x = np.random.default_rng(1).normal(size=(1000, 2))
    assert np.array_equal(tel.reset(np.arange(1000), keys_for(1000), x, 10.0, 0.2, 0.999, 0.0),
                          x)
    assert not tel.n_lost.any() and not tel.age_s.any()


def test_noise_statistics_and_exact_zero_noise():
    rng = np.random.default_rng(2)
    n, steps = 4000, 4
    tel = Telemetry(n, 2, DT)
    x = rng.normal(size=(steps + 1, n, 2)) * 10.0
    err = [tel.reset(np.arange(n), keys_for(n), x[0], 1 / DT, 0.0, 0.0, [0.02, 0.0]) - x[0]]
    for i in range(1, steps + 1):
        err.append(tel.step(x[i]) - x[i])
    err = np.array(err)
    e = err[..., 0].ravel()
    assert e.size == 20000
    assert abs(e.mean()) < 3 * 0.02 / math.sqrt(e.size)
    assert abs(e.std() - 0.02) < 3 * 0.02 / math.sqrt(2 * e.size)
    assert not err[..., 1].any()  # noise_std 0: the true values exactly


def batch_scenario(copies):
    """Mixed settings, noise and dropout, with a mid-run reset of copies 2 and 5.

    Run for ``copies`` only (a batch of all of them, or one alone); returns held and age
    per step, rows in the order of ``copies``.
    """
    rng = np.random.default_rng(3)
    n_all, m, steps = 7, 3, 200
    rate = np.array([50.0, 12.5, 15.0, 20.0, 10.0, 1.0, 33.3])
    lat = np.array([0.0, 0.03, 0.1, 0.5, 0.07, 0.2, 0.01])
    drop = np.array([0.0, 0.3, 0.1, 0.5, 0.2, 0.0, 0.05])
    std = rng.uniform(0.0, 0.1, size=(n_all, m))
    keys = keys_for(n_all, 10)
    x = rng.normal(size=(steps + 1, n_all, m))
    later = np.array([2, 5])
    keys2 = keys_for(n_all, 50)
    rate2, lat2 = np.array([20.0, 45.0]), np.array([0.04, 0.0])
    copies = np.asarray(copies)
    tel = Telemetry(copies.size, m, DT)
    order = np.arange(copies.size)[::-1]  # reset in reverse order: order must not matter
    c = copies[order]
    held, age = np.empty((steps + 1, copies.size, m)), np.empty((steps + 1, copies.size))
    held[0, order] = tel.reset(order, keys[c], x[0, c], rate[c], lat[c], drop[c], std[c])
    age[0] = tel.age_s
    for i in range(1, steps + 1):
        held[i] = tel.step(x[i, copies])
        if i == 80:
            sel = np.flatnonzero(np.isin(copies, later))
            pos = np.searchsorted(later, copies[sel])
            held[i, sel] = tel.reset(sel, keys2[copies[sel]], x[i, copies[sel]], rate2[pos],
                                     lat2[pos], drop[copies[sel]], std[copies[sel]])
        age[i] = tel.age_s
    return held, age


def test_copy_of_a_batch_equals_the_copy_alone_bit_for_bit():
    held, age = batch_scenario(np.arange(7))
    for c in range(7):
        h1, a1 = batch_scenario([c])
        assert np.array_equal(held[:, c], h1[:, 0]), c
        assert np.array_equal(age[:, c], a1[:, 0]), c
    again = batch_scenario(np.arange(7))
    assert np.array_equal(held, again[0]) and np.array_equal(age, again[1])


def test_same_keys_same_outputs_different_keys_different_noise():
    rng = np.random.default_rng(4)
    x = rng.normal(size=(30, 6, 2))

    def run(keys):
        tel = Telemetry(6, 2, DT)
        out = [tel.reset(np.arange(6), keys, x[0], 25.0, 0.04, 0.3, 0.05)]
        out += [tel.step(x[i]) for i in range(1, 30)]
        return np.array(out), tel.n_lost.copy()

    a, lost_a = run(keys_for(6))
    b, lost_b = run(keys_for(6))
    c, lost_c = run(keys_for(6, 100))
    assert np.array_equal(a, b) and np.array_equal(lost_a, lost_b)
    assert np.all(a[0] != c[0])  # fresh noise on every quantity of every copy
    assert not np.array_equal(lost_a, lost_c)


def test_resetting_a_subset_restarts_only_those_copies():
    n = 3
    tel = Telemetry(n, 1, DT)
    tel.reset(np.arange(n), keys_for(n), np.zeros((n, 1)), 12.5, 0.1, 0.0, 0.0)
    for _ in range(30):
        tel.step(ramp(tel) + DT)
    assert np.array_equal(tel.time_s, np.full(n, 30 * DT))
    before = tel.held.copy()
    out = tel.reset([1], keys_for(1, 7), np.full((1, 1), -1.0), 50.0, 0.0, 0.0, 0.0)
    assert out.tolist() == [[-1.0]]
    assert np.array_equal(tel.held[[0, 2]], before[[0, 2]]) and tel.held[1, 0] == -1.0
    assert tel.time_s.tolist() == [30 * DT, 0.0, 30 * DT] and tel.age_s[1] == 0.0
    for i in range(1, 21):
        h = tel.step(np.r_[31 * DT + (i - 1) * DT, i * DT, 31 * DT + (i - 1) * DT][:, None])
        assert h[1, 0] == i * DT and tel.age_s[1] == 0.0  # now 50 Hz, no delay
    # copies 0 and 2: 12.5 Hz, 5 steps of delay, never restarted (taken at 4 k, held 5 later)
    assert tel.steps.tolist() == [50, 20, 50]
    assert tel.held_step[0] == tel.held_step[2] == 44 and tel.age_s[0] == 6 * DT


def test_checkpoint_of_the_array_attributes_continues_exactly():
    rng = np.random.default_rng(5)
    x = rng.normal(size=(80, 4, 2))
    tel = Telemetry(4, 2, DT)
    tel.reset(np.arange(4), keys_for(4), x[0], [10.0, 15.0, 50.0, 20.0], [0.1, 0.0, 0.3, 0.05],
              0.25, 0.03)
    for i in range(1, 40):
        tel.step(x[i])
    state = {k: v.copy() for k, v in vars(tel).items() if isinstance(v, np.ndarray)}
    assert {"noise_keys", "noise_counters", "drop_keys", "drop_counters", "buf_value",
            "held", "steps"} <= set(state)
    other = Telemetry(4, 2, DT)
    for k, v in state.items():
        setattr(other, k, np.array(v))
    for i in range(40, 80):
        assert np.array_equal(tel.step(x[i]), other.step(x[i]))
        assert np.array_equal(tel.age_s, other.age_s)


def test_history_holds_the_previously_held_samples_newest_first():
    # a ramp through a 20 Hz link with 0.1 s of latency and dropouts: the held sample's
    # value is its taking time, so each history slot must hold the sample held before
    n, k, steps = 3, 4, 120
    tel = Telemetry(n, 1, DT, history=k)
    tel.reset(np.arange(n), keys_for(n), np.zeros((n, 1)), [20.0, 12.5, 50.0], [0.1, 0.0, 0.3],
              [0.3, 0.0, 0.5], 0.0)
    assert np.array_equal(tel.prev, np.zeros((n, k, 1))) and not tel.prev_step.any()
    seen = [[0] for _ in range(n)]  # the distinct held samples, in order of arrival
    for i in range(1, steps + 1):
        tel.step(np.full((n, 1), i * DT))
        for c in range(n):
            if tel.held_step[c] != seen[c][-1]:
                seen[c].append(int(tel.held_step[c]))
            before = seen[c][-2::-1][:k]
            before = before + [0] * (k - len(before))  # the reset sample fills the rest
            assert tel.prev_step[c].tolist() == before
            assert np.allclose(tel.prev[c, :, 0], np.array(before) * DT, rtol=0, atol=1e-12)
    assert np.array_equal(tel.prev_age_s, (tel.steps[:, None] - tel.prev_step) * DT)
    assert all(len(s) > k + 1 for s in seen)  # every slot was filled by real arrivals
    # the history does not change what the link holds
    plain = Telemetry(n, 1, DT)
    plain.reset(np.arange(n), keys_for(n), np.zeros((n, 1)), [20.0, 12.5, 50.0], [0.1, 0.0, 0.3],
                [0.3, 0.0, 0.5], 0.0)
    for i in range(1, steps + 1):
        plain.step(np.full((n, 1), i * DT))
    assert np.array_equal(plain.held, tel.held) and np.array_equal(plain.age_s, tel.age_s)
    with pytest.raises(ValueError, match="history = -1"):
        Telemetry(2, 1, DT, history=-1)


GOOD = {"rate_hz": 10.0, "latency_s": 0.1, "dropout": 0.1, "noise_std": 0.01}


@pytest.mark.parametrize(("field", "value", "shown"), [
    ("rate_hz", 0.0, "0.0"), ("rate_hz", -5.0, "-5.0"), ("rate_hz", 60.0, "60.0"),
    ("rate_hz", 0.5, "0.5"), ("rate_hz", float("nan"), "nan"), ("rate_hz", [10.0, 10, 10], "(3,)"),
    ("latency_s", -0.01, "-0.01"), ("latency_s", 0.6, "0.6"), ("latency_s", float("inf"), "inf"),
    ("dropout", 1.0, "1.0"), ("dropout", -0.1, "-0.1"), ("dropout", float("nan"), "nan"),
    ("noise_std", -0.02, "-0.02"), ("noise_std", [0.1, 0.1, 0.1], "(3,)"),
    ("noise_std", [[0.1, -0.3]], "-0.3"), ("rate_hz", "fast", "fast"),
])
def test_bad_settings_raise_naming_the_field_and_value(field, value, shown):
    tel = Telemetry(2, 2, DT)
    args = dict(GOOD, **{field: value})
    with pytest.raises(ValueError, match=field) as err:
        tel.reset(np.arange(2), keys_for(2), np.zeros((2, 2)), **args)
    assert shown in str(err.value)
    assert not tel.started.any()  # nothing changed


def test_bad_shapes_indices_and_samples_raise():
    tel = Telemetry(2, 2, DT)
    ok = (np.arange(2), keys_for(2), np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"sample has shape \(2, 3\)"):
        tel.reset(ok[0], ok[1], np.zeros((2, 3)), **GOOD)
    with pytest.raises(ValueError, match=r"sample = nan"):
        tel.reset(ok[0], ok[1], np.array([[0.0, 0.0], [np.nan, 0.0]]), **GOOD)
    with pytest.raises(ValueError, match=r"keys has shape \(3,\)"):
        tel.reset(ok[0], keys_for(3), ok[2], **GOOD)
    with pytest.raises(ValueError, match=r"idx = 2"):
        tel.reset([0, 2], ok[1], ok[2], **GOOD)
    with pytest.raises(ValueError, match=r"idx .*repeats"):
        tel.reset([1, 1], ok[1], ok[2], **GOOD)
    with pytest.raises(RuntimeError, match="never reset"):
        tel.step(np.zeros((2, 2)))
    tel.reset(*ok, **GOOD)
    with pytest.raises(ValueError, match=r"sample has shape \(1, 2\)"):
        tel.step(np.zeros((1, 2)))
    with pytest.raises(ValueError, match="dt = 0"):
        Telemetry(2, 2, 0.0)
    with pytest.raises(ValueError, match="max_latency_s = -1"):
        Telemetry(2, 2, DT, max_latency_s=-1.0)
    # the edges are allowed: 1/dt (with 1e-9 slack), latency max_latency_s, dropout just < 1
    tel.reset(*ok, rate_hz=1 / DT + 1e-10, latency_s=0.5, dropout=np.nextafter(1.0, 0.0),
              noise_std=0.0)
    assert tel.delay_steps.tolist() == [25, 25]
