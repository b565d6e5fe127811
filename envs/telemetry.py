"""The radio link through which the cart learns the UAV's state, batched over N copies.

What the cart knows about the UAV is not the UAV's true state but the latest sample that
came through the link. N copies advance together at a fixed control period ``dt``; copy
``i`` counts its own control steps ``j = 0, 1, ...`` since its last :meth:`Telemetry.reset`
(copies are reset at different times by autoreset) and its time is ``t_j = j dt``. Each
copy has its own link settings, set at reset:

- ``rate_hz`` (``min_rate_hz <= rate_hz <= 1/dt``, 1e-9 Hz of slack above): the UAV
  sends a sample every ``1/rate_hz`` seconds. Sample ``k`` is scheduled at
  ``s_k = k / rate_hz`` (``s_0 = 0``, the reset instant), always from ``k`` and never by
  adding up intervals, so the schedule does not drift. Samples can only be taken at
  control steps: sample ``k`` is taken at the first step with ``t_j >= s_k - 1e-9``. The
  number of samples due by step ``j`` is therefore ``floor((j dt + 1e-9) rate_hz) + 1``
  and a sample is taken at step ``j`` when that count grew since step ``j - 1``. At
  12.5 Hz and ``dt = 0.02`` this is every 4th step; at 15 Hz the intervals are 4, 3, 3
  steps (0.08, 0.06, 0.06 s; mean 1/15 s). At most one sample is taken per step (two
  scheduled samples can share a step only with ``rate_hz`` a hair above ``1/dt``; they
  would be the same measurement).
- ``latency_s`` (``0 <= latency_s <= max_latency_s``): a sample taken at ``t_j``
  arrives at the first step ``t >= t_j + latency_s - 1e-9``, i.e. a whole number
  ``d = max(0, ceil((latency_s - 1e-9) / dt))`` of steps later (latency 0: in the same
  step it was taken).
- ``dropout`` (probability in ``[0, 1)``): every sample after the first is lost with this
  probability, independently, decided from the copy's own dropout stream when it is
  taken (one uniform per sample). The first sample, taken at the reset instant, is never
  lost.
- ``noise_std`` (``>= 0``, per copy and per quantity, shape ``(k, m)`` or broadcastable,
  e.g. ``(m,)``): Gaussian noise added once, when a sample is taken, drawn from the
  copy's own noise stream (``m`` normals per sample taken, lost or not, so a copy's noise
  does not depend on its dropout setting).

Between arrivals the cart holds the latest arrived sample. If several samples arrive in
the same step the newest (latest taking time) wins, and an arrival never replaces a newer
held sample. :attr:`Telemetry.age_s` is, per copy, now minus the time at which the held
sample was taken.

The first sample is handed to the cart at the reset itself (what :meth:`Telemetry.reset`
returns, with its noise, age 0), whatever the latency, so that the cart always holds a
value; it also travels through the link like every other sample, where its arrival
``d`` steps later changes nothing. With latency ``L`` the age therefore grows from 0
during the first ``d`` steps, and from then on it lies between ``d dt`` (just after an
arrival) and ``d dt`` plus the longest gap between received samples, less one step.

In-flight samples wait in a per-copy ring buffer. With at most one sample per step and a
delay of at most ``d_max = ceil((max_latency_s - 1e-9) / dt)`` steps, at most
``d_max + 1`` samples taken at steps ``t - d_max .. t`` are undelivered after a sample is
taken at step ``t``, so ``depth = d_max + 1`` slots are enough: the slot a new sample
overwrites holds a sample taken at least ``depth`` steps earlier, which has arrived.

Random numbers come from :mod:`envs.rng`: each copy's noise and dropout streams are
keyed by ``derive(keys, 1)`` and ``derive(keys, 2)`` of the copy's key and advance only
when the copy takes a sample, so copy ``i`` of a batch draws exactly what it draws alone
and a batch gives bit for bit the outputs of its copies run one by one. All the state
(stream keys and counters included) is declared in ``STATE`` (``envs.physics.stateful``),
so a checkpoint continues exactly. A step runs as one compiled loop over copies.

``history`` (``>= 0``, default 0): the link also keeps the ``history`` samples held before
the current one, newest first (:attr:`Telemetry.prev`, their taking steps
:attr:`Telemetry.prev_step`): when an arrival replaces the held sample, the one it replaces
moves to the front. Right after a reset every slot holds the first sample (taken at 0).
A learner that needs the link's recent past reads it there (``observation.
telemetry_history`` of Landing-v1) rather than from a stack of control steps, in which a
12.5 Hz link repeats each sample four times.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from envs import rng as R
from envs.physics.stateful import Stateful

TOL_S = 1e-9  # slack on every time comparison [s]
_NOISE_SALT, _DROP_SALT = 1, 2
_NEVER = np.iinfo(np.int64).max  # arrival step of an empty ring slot


def _setting(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a float array broadcast (and copied) to ``shape``, finite."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} = {value!r} is not allowed: must be a number or an array "
                         "of numbers") from exc
    try:
        arr = np.array(np.broadcast_to(arr, shape))
    except ValueError as exc:
        raise ValueError(f"{name} has shape {arr.shape}, which does not broadcast to "
                         f"{shape}") from exc
    bad = ~np.isfinite(arr)
    if bad.any():
        raise ValueError(f"{name} = {float(arr[bad][0])!r} ({_where(bad)}) is not allowed: "
                         "must be finite")
    return arr


def _where(bad: np.ndarray) -> str:
    """Which reset copy (position in ``idx``) the first offending entry belongs to."""
    pos = np.argwhere(bad)[0]
    return f"copy {int(pos[0])} of idx" if pos.size else "scalar"


def _check_range(name: str, arr: np.ndarray, bad: np.ndarray, allowed: str) -> None:
    if bad.any():
        raise ValueError(f"{name} = {float(arr[bad][0])!r} ({_where(bad)}) is not allowed: "
                         f"must be {allowed}")


class Telemetry(Stateful):
    """The link of N copies, each sending ``m`` quantities; see the module docstring.

    ``dt``: control period [s]; ``max_latency_s``: the largest latency allowed at reset
    (it sizes the ring buffer, ``depth = ceil((max_latency_s - 1e-9) / dt) + 1``);
    ``min_rate_hz``: the smallest rate allowed at reset (the largest is ``1/dt``).
    Every copy must be reset before the first :meth:`step`.
    """

    STATE = ("rate_hz", "latency_s", "delay_steps", "dropout", "noise_std", "started", "steps",
             "held", "held_step", "buf_value", "buf_taken", "buf_arrive", "n_kept", "n_taken",
             "n_lost", "noise_keys", "noise_counters", "drop_keys", "drop_counters", "prev",
             "prev_step")

    def __init__(self, n: int, m: int, dt: float, max_latency_s: float = 0.5,
                 min_rate_hz: float = 1.0, history: int = 0):
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 0:
            raise ValueError(f"n = {n!r} is not allowed: must be a non-negative integer")
        if isinstance(m, bool) or not isinstance(m, int | np.integer) or m < 1:
            raise ValueError(f"m = {m!r} is not allowed: must be a positive integer")
        if not (isinstance(dt, int | float | np.number) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt!r} is not allowed: must be a finite number > 0")
        if not (isinstance(max_latency_s, int | float | np.number)
                and math.isfinite(max_latency_s) and max_latency_s >= 0):
            raise ValueError(f"max_latency_s = {max_latency_s!r} is not allowed: must be a "
                             "finite number >= 0")
        if not (isinstance(min_rate_hz, int | float | np.number) and math.isfinite(min_rate_hz)
                and 0 < min_rate_hz <= 1.0 / dt + TOL_S):
            raise ValueError(f"min_rate_hz = {min_rate_hz!r} is not allowed: must be in "
                             f"(0, 1/dt = {1.0 / dt:g}] Hz")
        if isinstance(history, bool) or not isinstance(history, int | np.integer) or history < 0:
            raise ValueError(f"history = {history!r} is not allowed: must be a non-negative "
                             "integer")
        self.n, self.m, self.dt = int(n), int(m), float(dt)
        self.max_latency_s, self.min_rate_hz = float(max_latency_s), float(min_rate_hz)
        self.max_rate_hz = 1.0 / self.dt
        self.depth = self.delay_steps_for(self.max_latency_s) + 1
        # settings, per copy
        self.rate_hz = np.full(n, self.max_rate_hz)
        self.latency_s = np.zeros(n)
        self.delay_steps = np.zeros(n, dtype=np.int64)
        self.dropout = np.zeros(n)
        self.noise_std = np.zeros((n, m))
        # time and the held sample
        self.started = np.zeros(n, dtype=bool)
        self.steps = np.zeros(n, dtype=np.int64)  # control steps since the copy's reset
        self.held = np.zeros((n, m))
        self.held_step = np.zeros(n, dtype=np.int64)  # step at which the held sample was taken
        # ring buffer of samples taken and not lost (slot = n_kept % depth)
        self.buf_value = np.zeros((n, self.depth, m))
        self.buf_taken = np.full((n, self.depth), -1, dtype=np.int64)
        self.buf_arrive = np.full((n, self.depth), _NEVER, dtype=np.int64)
        self.n_kept = np.zeros(n, dtype=np.int64)
        # counts since reset (the reset sample included) and the random streams
        self.n_taken = np.zeros(n, dtype=np.int64)
        self.n_lost = np.zeros(n, dtype=np.int64)
        self.noise_keys = np.zeros(n, dtype=np.uint64)
        self.noise_counters = np.zeros(n, dtype=np.uint64)
        self.drop_keys = np.zeros(n, dtype=np.uint64)
        self.drop_counters = np.zeros(n, dtype=np.uint64)
        # the samples held before the current one, newest first, and their taking steps
        self.history = int(history)
        self.prev = np.zeros((n, self.history, m))
        self.prev_step = np.zeros((n, self.history), dtype=np.int64)

    def delay_steps_for(self, latency_s: Any) -> Any:
        """Whole control steps from taking a sample to its arrival: ``ceil((L - 1e-9)/dt)``."""
        d = np.maximum(np.ceil((np.asarray(latency_s, dtype=float) - TOL_S) / self.dt), 0.0)
        return d.astype(np.int64) if d.ndim else int(d)

    # --- input checks --------------------------------------------------------------------

    def _index(self, idx: Any) -> np.ndarray:
        arr = np.atleast_1d(np.asarray(idx))
        if arr.dtype == bool:
            if arr.shape != (self.n,):
                raise ValueError(f"idx: a boolean mask must have shape ({self.n},), not "
                                 f"{arr.shape}")
            return np.flatnonzero(arr)
        if arr.ndim != 1 or (arr.size and arr.dtype.kind not in "iu"):
            raise ValueError(f"idx = {idx!r} is not allowed: must be a 1-d integer index "
                             "array (or a boolean mask)")
        arr = arr.astype(np.int64)
        bad = (arr < 0) | (arr >= self.n)
        if bad.any():
            raise ValueError(f"idx = {int(arr[bad][0])} is not allowed: must be in "
                             f"[0, {self.n - 1}]")
        if np.unique(arr).size != arr.size:
            raise ValueError(f"idx = {arr.tolist()} is not allowed: repeats a copy")
        return arr

    def _sample(self, sample: Any, rows: int) -> np.ndarray:
        arr = np.asarray(sample, dtype=float)
        if arr.shape != (rows, self.m):
            raise ValueError(f"sample has shape {arr.shape}, expected ({rows}, {self.m})")
        if not np.isfinite(arr).all():
            bad = ~np.isfinite(arr)
            row = int(np.argwhere(bad)[0][0])
            raise ValueError(f"sample = {float(arr[bad][0])!r} (row {row}) is not allowed: "
                             "must be finite")
        return arr

    # --- the link ------------------------------------------------------------------------

    def reset(self, idx: Any, keys: np.ndarray, sample: np.ndarray, rate_hz: Any,
              latency_s: Any, dropout: Any, noise_std: Any) -> np.ndarray:
        """Start copies ``idx`` (int index array) at time 0 with new link settings.

        ``keys``: uint64 stream keys ``(len(idx),)`` for the copies' noise and dropouts;
        ``sample``: ``(len(idx), m)`` true values now; the settings broadcast from scalars
        to ``(len(idx),)`` (``noise_std`` to ``(len(idx), m)``). Returns what the cart
        holds right after the reset: ``(len(idx), m)``, the first sample with its noise.
        Raises ``ValueError`` (naming the field and the value) on bad input; nothing is
        changed then.
        """
        idx = self._index(idx)
        k = idx.size
        keys_arr = np.asarray(keys)
        if keys_arr.shape != (k,):
            raise ValueError(f"keys has shape {keys_arr.shape}, expected ({k},)")
        if k and keys_arr.dtype.kind not in "iu":
            raise ValueError(f"keys has dtype {keys_arr.dtype}, expected uint64")
        if keys_arr.dtype.kind == "i" and (keys_arr < 0).any():
            raise ValueError(f"keys = {int(keys_arr[keys_arr < 0][0])} is not allowed: must "
                             "be non-negative (uint64)")
        keys_arr = keys_arr.astype(np.uint64)
        true = self._sample(sample, k)
        rate = _setting("rate_hz", rate_hz, (k,))
        _check_range("rate_hz", rate, (rate < self.min_rate_hz)
                     | (rate > self.max_rate_hz + TOL_S),
                     f"in [min_rate_hz = {self.min_rate_hz:g}, 1/dt = {self.max_rate_hz:g}] Hz")
        lat = _setting("latency_s", latency_s, (k,))
        _check_range("latency_s", lat, (lat < 0) | (lat > self.max_latency_s),
                     f"in [0, max_latency_s = {self.max_latency_s:g}] s")
        drop = _setting("dropout", dropout, (k,))
        _check_range("dropout", drop, (drop < 0) | (drop >= 1), "a probability in [0, 1)")
        std = _setting("noise_std", noise_std, (k, self.m))
        _check_range("noise_std", std, std < 0, ">= 0")

        self.rate_hz[idx] = rate
        self.latency_s[idx] = lat
        self.delay_steps[idx] = self.delay_steps_for(lat)
        self.dropout[idx] = drop
        self.noise_std[idx] = std
        self.noise_keys[idx] = R.derive(keys_arr, _NOISE_SALT)
        self.drop_keys[idx] = R.derive(keys_arr, _DROP_SALT)
        self.noise_counters[idx] = 0
        self.drop_counters[idx] = 0
        self.started[idx] = True
        self.steps[idx] = 0
        self.buf_taken[idx] = -1
        self.buf_arrive[idx] = _NEVER
        self.n_kept[idx] = 0
        self.n_taken[idx] = 0
        self.n_lost[idx] = 0
        value = self._take(idx, true)  # the first sample: never lost
        self._store(idx, value)
        self.held[idx] = value
        self.held_step[idx] = 0
        self.prev[idx] = value[:, None, :]
        self.prev_step[idx] = 0
        return value.copy()

    def step(self, sample: np.ndarray) -> np.ndarray:
        """All copies advance one control period and return what the cart sees now.

        ``sample``: ``(n, m)`` true values at the new time. Returns ``(n, m)``: the held
        values (a new array, so that keeping it is safe).
        """
        if not self.started.all():
            missing = np.flatnonzero(~self.started)
            raise RuntimeError(f"Telemetry.step: copies {missing[:10].tolist()} were never "
                               "reset")
        true = self._sample(sample, self.n)
        R.run(_step, true, self.dt, self.rate_hz, self.steps, self.noise_keys,
              self.noise_counters, self.noise_std, self.n_taken, self.drop_keys,
              self.drop_counters, self.dropout, self.n_lost, self.n_kept, self.buf_value,
              self.buf_taken, self.buf_arrive, self.delay_steps, self.held, self.held_step,
              self.prev, self.prev_step)
        return self.held.copy()

    def _take(self, idx: np.ndarray, true: np.ndarray) -> np.ndarray:
        """Samples taken now by copies ``idx``: true values plus their noise."""
        z = R.normal(self.noise_keys[idx], self.noise_counters[idx], self.m)
        self.noise_counters[idx] += np.uint64(R.draws_used(self.m))
        self.n_taken[idx] += 1
        return true + self.noise_std[idx] * z.T

    def _store(self, idx: np.ndarray, value: np.ndarray) -> None:
        """Put the kept samples of copies ``idx`` (taken now) into their rings."""
        slot = self.n_kept[idx] % self.depth
        self.buf_value[idx, slot] = value
        self.buf_taken[idx, slot] = self.steps[idx]
        self.buf_arrive[idx, slot] = self.steps[idx] + self.delay_steps[idx]
        self.n_kept[idx] += 1

    # --- what the cart knows ---------------------------------------------------------------

    @property
    def age_s(self) -> np.ndarray:
        """``(n,)`` age of each copy's held sample: now minus its taking time [s]."""
        return (self.steps - self.held_step) * self.dt

    @property
    def prev_age_s(self) -> np.ndarray:
        """``(n, history)`` ages of the samples held before the current one [s]."""
        return (self.steps[:, None] - self.prev_step) * self.dt

    @property
    def time_s(self) -> np.ndarray:
        """``(n,)`` each copy's time since its reset [s]."""
        return self.steps * self.dt


@R.jit
def _step(true, dt, rate, steps, noise_keys, noise_counters, noise_std, n_taken, drop_keys,
          drop_counters, dropout, n_lost, n_kept, buf_value, buf_taken, buf_arrive,
          delay_steps, held, held_step, prev, prev_step):
    """:meth:`Telemetry.step` of every copy (the module docstring's rules, its draws)."""
    n, m = true.shape
    depth = buf_taken.shape[1]
    used = np.uint64(2 * ((m + 1) // 2))
    for i in range(n):
        steps[i] += 1
        # samples due by step j: floor((j dt + 1e-9) rate) + 1; one is taken when that grew
        due = (np.floor((steps[i] * dt + TOL_S) * rate[i])
               > np.floor(((steps[i] - 1) * dt + TOL_S) * rate[i]))
        if due:
            z = R._draw(noise_keys[i:i + 1], noise_counters[i:i + 1], m, True)
            noise_counters[i] += used
            n_taken[i] += 1
            u = R._draw(drop_keys[i:i + 1], drop_counters[i:i + 1], 1, False)[0, 0]
            drop_counters[i] += np.uint64(1)
            if u < dropout[i]:
                n_lost[i] += 1
            else:
                slot = n_kept[i] % depth
                for j in range(m):
                    buf_value[i, slot, j] = true[i, j] + noise_std[i, j] * z[j, 0]
                buf_taken[i, slot] = steps[i]
                buf_arrive[i, slot] = steps[i] + delay_steps[i]
                n_kept[i] += 1
        # the newest arrived sample in the ring replaces the held one when it is newer
        best, slot = -2, 0
        for j in range(depth):
            c = buf_taken[i, j] if buf_arrive[i, j] <= steps[i] else -1
            if c > best:
                best, slot = c, j
        if best > held_step[i]:
            for h in range(prev.shape[1] - 1, -1, -1):  # the held sample moves to the front
                for j in range(m):
                    prev[i, h, j] = prev[i, h - 1, j] if h > 0 else held[i, j]
                prev_step[i, h] = prev_step[i, h - 1] if h > 0 else held_step[i]
            for j in range(m):
                held[i, j] = buf_value[i, slot, j]
            held_step[i] = best
