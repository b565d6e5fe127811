"""Per-copy random streams, drawn for all copies at once.

Each copy owns a 64-bit key; its stream is SplitMix64 (Steele, Lea & Flood 2014) started
at that key, and its ``j``-th output is ``mix(key + (j + 1) * GOLDEN)``. Because an output
depends only on the copy's key and its own draw counter, a batch draws for every copy in
one compiled loop, and copy ``i`` of a batch gets exactly the numbers it would get alone:
no global generator. ``numpy.random.SeedSequence``
turns a user seed into the key, so nearby seeds give unrelated streams.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from envs.physics.kernel import AVAILABLE as COMPILED
from envs.physics.kernel import jit
from envs.physics.stateful import Stateful

GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_TWO_M53 = 2.0**-53


def mix(z: np.ndarray) -> np.ndarray:
    """SplitMix64's output function (a bijection on uint64)."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


def key_from_seed(seed: int) -> np.uint64:
    """A copy's stream key from a non-negative integer seed."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed = {seed!r} is not allowed: must be a non-negative integer")
    state = np.random.SeedSequence(int(seed)).generate_state(1, dtype=np.uint64)
    return np.uint64(state[0])


def derive(keys: np.ndarray, salt: int) -> np.ndarray:
    """Independent child keys (per copy) for another purpose, e.g. the next episode."""
    with np.errstate(over="ignore"):
        return mix(np.asarray(keys, dtype=np.uint64) + np.uint64(salt) * GOLDEN + GOLDEN)


def uniform(keys: np.ndarray, counters: np.ndarray, k: int) -> np.ndarray:
    """``k`` uniforms in (0, 1) per copy, shape ``(k, N)``: outputs ``counters .. +k-1``."""
    return _drawn(keys, counters, k, False)


def normal(keys: np.ndarray, counters: np.ndarray, k: int) -> np.ndarray:
    """``k`` standard normals per copy, shape ``(k, N)``.

    Box-Muller; uses ``2 ceil(k/2)`` outputs of each stream.
    """
    return _drawn(keys, counters, k, True)


def _drawn(keys: np.ndarray, counters: np.ndarray, k: int, gaussian: bool) -> np.ndarray:
    return run(_draw, np.asarray(keys, dtype=np.uint64), np.asarray(counters, dtype=np.uint64),
               k, gaussian)


def run(loop: Any, *args: Any) -> Any:
    """``loop(*args)``, a compiled loop that draws from the streams.

    Their uint64 arithmetic wraps by design; where numba is absent the loop runs as plain
    Python, told not to warn about it.
    """
    if COMPILED:
        return loop(*args)
    with np.errstate(over="ignore"):
        return loop(*args)


@jit
def _draw(keys, counters, k, gaussian):
    """:func:`uniform` (or, ``gaussian``, :func:`normal`) in one compiled loop."""
    n = keys.size
    m = (k + 1) // 2
    width = 2 * m if gaussian else k
    u = np.empty((width, n))
    for i in range(n):
        for j in range(width):
            z = keys[i] + (counters[i] + np.uint64(j + 1)) * GOLDEN
            z = (z ^ (z >> _S30)) * _M1
            z = (z ^ (z >> _S27)) * _M2
            z = z ^ (z >> _S31)
            u[j, i] = (np.float64(z >> _S11) + 0.5) * _TWO_M53
    if not gaussian:
        return u
    out = np.empty((k, n))
    for i in range(n):
        for j in range(m):
            r = np.sqrt(-2.0 * np.log(u[j, i]))
            ang = 2.0 * np.pi * u[m + j, i]
            out[j, i] = r * np.cos(ang)
            if m + j < k:
                out[m + j, i] = r * np.sin(ang)
    return out


def draws_used(k: int) -> int:
    """How far a copy's counter advances for ``k`` normals (Box-Muller uses them in pairs)."""
    return 2 * ((k + 1) // 2)


class Streams(Stateful):
    """Keys and counters of N copies; ``normal(k)``/``uniform(k)`` advance the counters."""

    STATE = ("keys", "counters")

    def __init__(self, n: int):
        self.keys = np.zeros(n, dtype=np.uint64)
        self.counters = np.zeros(n, dtype=np.uint64)

    def seed(self, idx: Any, keys: np.ndarray) -> None:
        """Restart copies ``idx`` on ``keys``."""
        self.keys[idx] = keys
        self.counters[idx] = 0

    def normal(self, k: int, idx: Any = slice(None)) -> np.ndarray:
        """``(k, len(idx))`` standard normals for copies ``idx``."""
        out = normal(self.keys[idx], self.counters[idx], k)
        self.counters[idx] += np.uint64(draws_used(k))
        return out

    def uniform(self, k: int, idx: Any = slice(None)) -> np.ndarray:
        """``(k, len(idx))`` uniforms in (0, 1) for copies ``idx``."""
        out = uniform(self.keys[idx], self.counters[idx], k)
        self.counters[idx] += np.uint64(k)
        return out


def reseed(keys: np.ndarray, keys_set: np.ndarray, idx: np.ndarray,
           seeds: list[int | None] | None) -> np.ndarray:
    """Episode keys of copies ``idx`` at a reset (in place); returns ``keys[idx]``.

    A given seed sets the copy's key (and marks it set); ``None`` for a copy whose key was
    set advances it to the next episode's; no seeds at all advance every copy of ``idx``.
    """
    if seeds is not None:
        for j, s in zip(idx, seeds, strict=True):
            if s is not None:
                keys[j] = key_from_seed(s)
                keys_set[j] = True
            elif keys_set[j]:
                keys[j] = derive(keys[j:j + 1], 1)[0]
    else:
        keys[idx] = derive(keys[idx], 1)
    return keys[idx]
