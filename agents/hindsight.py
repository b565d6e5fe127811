"""``hindsight``: the lowest peak platform force any cart speed command reaches, per episode.

Not deployable (like ``oracle``): for one evaluated episode it searches, on that very
episode (the same UAV, gusts, sensor noise and link draws: the same seed), the cart speed
commands that land the UAV with the lowest peak platform force. It is the floor of
cart-only control that the learned policies are measured against (docs/agents.md, "The
gap table").

The search (:func:`run_hindsight`):

1. **The bases.** ``oracle`` and ``kalman`` each fly the episode; their speed commands
   (the actions, step by step) and scores are kept. A candidate's *score* is its peak
   platform force if it succeeds (caught, latched, no box strike, upright, at rest); a
   failure scores above any success, the lightest failure (:func:`score`) a hard landing
   whose only fault is a box on the rails, so that where no command can succeed (a sink
   the suspension cannot take) the floor is still a landing, not a UAV dropped off the
   platform's edge.
2. **The correction.** Around the better base, a candidate adds a speed offset ``delta(t)``
   to the base's recorded commands (open loop: the base's feedback does not undo it) from
   ``window_s`` before the touchdown (the UAV-only replay's time, which the cart cannot
   change) until the catch; ``delta`` is piecewise linear through knots at
   :data:`KNOTS_S` before the touchdown (zero at the first, held after the last). Once the
   UAV is caught the base brakes as it does (closed loop). An offset of zero is the base,
   bit for bit; the integral of ``delta`` moves the touchdown point along the track (the
   aim), its last knot sets the touchdown speed.
3. **The optimiser.** CMA-ES (``cma``, Hansen's pycma) per episode over the knot values,
   each instance with its own generator (no global seeding). Every candidate of every
   episode of a batch runs in one batch of copies: the copies of an episode are reset so
   that the start of their window falls on one step for all episodes, and the task's own
   declared state there (``state_dict``, with the base controller's) is restored for every
   generation, so that a generation simulates only the final approach and the catch.
4. **The answer.** The best score over the bases and every candidate; the episode is flown
   once more with it (its metrics and, with ``record``, its trajectory) and that flight
   must score exactly what the search measured. The bases' own commands are candidates, so
   hindsight is never above the better of ``oracle`` and ``kalman``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

#: knot times before the touchdown [s]: the offset is zero at the first
KNOTS_S = (2.5, 1.5, 0.8, 0.4, 0.15, 0.0)
FAILED = 1e4  #: the score of a failed candidate, above any force a success reaches
BASES = ("oracle", "kalman")


@dataclass(frozen=True)
class HindsightSettings:
    """The search's settings (module docstring)."""

    popsize: int = 10  #: candidates per episode and generation
    generations: int = 30  #: CMA-ES generations at most ...
    min_generations: int = 8  #: ... and at least; between, until a round improves no
    #: episode's best score by ``tol`` or more
    sigma_mps: float = 0.3  #: the initial step of the knot values [m/s]
    bound_mps: float = 2.0  #: each knot value within +-this [m/s]
    tol: float = 0.01  #: converged when a round improves an episode's best by less
    batch: int = 256  #: episodes searched in one batch of copies
    seed: int = 0  #: the optimiser's seed (with each episode's own)

    def __post_init__(self) -> None:
        if self.popsize < 2 or not 1 <= self.min_generations <= self.generations or \
                self.batch < 1:
            raise ValueError(f"hindsight settings {self} are not allowed: popsize >= 2, "
                             "1 <= min_generations <= generations, batch >= 1")
        if not (self.sigma_mps > 0 and self.bound_mps > 0 and 0 <= self.tol < 1):
            raise ValueError(f"hindsight settings {self} are not allowed: sigma_mps and "
                             "bound_mps > 0, tol in [0, 1)")


#: metrics :func:`score` reads
SCORED = ("captured", "success", "peak_reaction_force_N", "failure_reason", "latched",
          "crashed", "max_tilt_after_touchdown_rad")


def score(m: dict[str, np.ndarray], upright_rad: float = 0.5) -> np.ndarray:
    """Candidates' scores from their episode metrics (module docstring; lower is better).

    A success scores its peak force; a hard landing (caught, latched, upright, not crashed,
    its only failure a box on the rails: a sink no cart motion absorbs) ``FAILED`` plus its
    force; any other caught UAV (tipped, slid off, crashed, not latched, the cart off the
    track) ``2 FAILED`` plus its force; one not caught ``3 FAILED``.
    """
    caught = np.asarray(m["captured"], dtype=bool)
    force = np.nan_to_num(np.asarray(m["peak_reaction_force_N"], dtype=float), nan=FAILED)
    ok = np.asarray(m["success"], dtype=bool)
    hard = caught & np.asarray([r == "box_contact" for r in m["failure_reason"]]) & \
        np.asarray(m["latched"], dtype=bool) & ~np.asarray(m["crashed"], dtype=bool) & \
        (np.nan_to_num(np.asarray(m["max_tilt_after_touchdown_rad"], dtype=float),
                       nan=np.inf) < upright_rad)
    return np.where(ok, force, np.where(hard, FAILED + force,
                                        np.where(caught, 2 * FAILED + force, 3 * FAILED)))


class Plan:
    """Per-copy commands: a base, closed loop, with an open-loop corrected window.

    Copy ``c`` is driven by ``bases[which[c]]``; from its episode step ``k_open[c]`` until
    the observation shows the UAV caught, its action is ``recorded[k, c]`` plus
    ``delta[c, k - k_open[c]]`` (action units; beyond the table its last column),
    otherwise its base's own. Every base sees every observation, so its memory is that of
    the episode.
    """

    name = "hindsight"
    needs: tuple[str, ...] = ()

    def __init__(self, task: Any, bases: list[Any], which: np.ndarray, k_open: np.ndarray,
                 recorded: np.ndarray, delta: np.ndarray):
        self.task, self.bases, self.which = task, bases, which
        self.k_open, self.recorded, self.delta = k_open, recorded, delta
        self.closed = np.zeros(task.num_envs, dtype=bool)  # caught: the base's own from then

    def reset(self, idx: Any, info: dict[str, np.ndarray] | None = None) -> None:
        for b in self.bases:
            b.reset(idx, info)
        self.closed[idx] = False

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        from envs.landing import OBS_NAMES

        own = [b.predict(obs)[0] for b in self.bases]
        a = np.array(own[0] if len(own) == 1 else np.choose(self.which[:, None], own),
                     dtype=np.float32)
        self.closed |= obs[:, OBS_NAMES.index("contact")] > 0.5
        k = self.task.steps
        j = k - self.k_open
        use = (j >= 0) & ~self.closed & (k < self.recorded.shape[0])
        if use.any():
            c = np.flatnonzero(use)
            col = np.minimum(j[c], self.delta.shape[1] - 1)
            a[c, 0] = np.clip(self.recorded[k[c], c] + self.delta[c, col], -1.0, 1.0)
        return a, None


class _Taped:
    """A policy whose actions are kept, per episode step and copy (the bases' commands)."""

    def __init__(self, task: Any, policy: Any, steps: int):
        self.task, self.policy = task, policy
        self.name = getattr(policy, "name", "policy")
        self.needs = getattr(policy, "needs", ())
        self.tape = np.zeros((steps, task.num_envs), dtype=np.float32)

    def reset(self, idx: Any, info: dict[str, np.ndarray] | None = None) -> None:
        self.policy.reset(idx, info)

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        a, _ = self.policy.predict(obs)
        k = self.task.steps
        live = k < self.tape.shape[0]
        self.tape[k[live], np.flatnonzero(live)] = np.asarray(a)[live, 0]
        return a, None


def _delta_table(theta: np.ndarray, k_td: np.ndarray, k_open: np.ndarray, steps: int,
                 dt: float, scale: float) -> np.ndarray:
    """The offsets ``(n, steps)`` in action units of knot values ``theta`` ``(n, K-1)``.

    Column ``j`` is episode step ``k_open + j``; ``scale``: m/s per action unit.
    """
    knots = np.asarray(KNOTS_S)
    t_before = (k_td[:, None] - (k_open[:, None] + np.arange(steps)[None, :])) * dt
    values = np.concatenate([np.zeros((theta.shape[0], 1)), theta], axis=1)
    x = -knots  # ascending: -2.5 ... 0 (the time to touchdown, negated)
    tt = np.clip(-t_before, x[0], x[-1])
    seg = np.clip(np.searchsorted(x, tt, side="right") - 1, 0, len(x) - 2)
    x0, x1 = x[seg], x[seg + 1]
    rows = np.arange(theta.shape[0])[:, None]
    v0, v1 = values[rows, seg], values[rows, seg + 1]
    out = v0 + (v1 - v0) * (tt - x0) / (x1 - x0)
    return out / scale


def run_hindsight(suite: str, episodes: int, seed: int, config: dict[str, Any] | None = None,
                  version: str = "v1", settings: HindsightSettings | None = None,
                  record: Path | None = None, history: bool = False
                  ) -> tuple[list[dict[str, Any]], Any, dict[str, Any]]:
    """``hindsight`` on every episode of ``suite`` (as ``agents.rollout.run_landing``).

    Returns the rows (policy ``hindsight``), the history (``history``) and a report: per
    episode the base searched around, the bases' and the best scores, each generation's
    best, and the cost.
    """
    from agents.policies import make_policy
    from agents.rollout import run_landing
    from envs.landing import LandingTask

    s = settings or HindsightSettings()
    t0 = time.perf_counter()
    probe = LandingTask(1, suite, config, version=version)
    dt = probe.dt
    steps = int(round(probe.cfg.time_limit_s / dt)) + 1
    lo, hi = probe.cfg.control.speed_range_mps
    scale = 0.5 * (hi - lo)  # m/s per action unit
    tapes, scores, t_td, rows_of = {}, {}, None, {}
    for name in BASES:
        holder: dict[str, Any] = {}

        def build(task: Any, name: str = name, holder: dict[str, Any] = holder) -> Any:
            holder["p"] = _Taped(task, make_policy(name, task, task.env_id), steps)
            return holder["p"]

        rows, _ = run_landing(build, suite, episodes, seed, config, version=version)
        tapes[name] = holder["p"].tape
        scores[name] = score(_columns(rows), probe.cfg.upright_limit_rad)
        rows_of[name] = rows
        if name == "oracle":
            t_td = holder["p"].policy.t_td.copy()
    n = len(rows_of[BASES[0]])
    best_base = np.where(scores["kalman"] < scores["oracle"], 1, 0)
    k_td = np.where(np.isfinite(t_td), np.round(np.nan_to_num(t_td) / dt), -1).astype(int)
    window = int(round(KNOTS_S[0] / dt))
    k_open = np.maximum(k_td - window, 0)
    table_steps = window + int(round(1.0 / dt))  # the window and a second past touchdown
    best = np.minimum(scores["oracle"], scores["kalman"])
    theta_best = np.zeros((n, len(KNOTS_S) - 1))
    history_best: list[np.ndarray] = [best.copy()]
    searched = (k_td > 0) & (best < 2 * FAILED)
    for b, name in enumerate(BASES):
        group = np.flatnonzero(searched & (best_base == b))
        for chunk in np.array_split(group, max(1, int(np.ceil(group.size / s.batch)))):
            if chunk.size:
                gens = _search(suite, episodes, seed, config, version, name, chunk,
                               tapes[name], k_td, k_open, table_steps, dt, scale, s,
                               best[chunk])
                for g, (sc, th) in enumerate(gens):
                    while len(history_best) <= g + 1:
                        history_best.append(history_best[-1].copy())
                    better = sc < best[chunk]
                    best[chunk] = np.where(better, sc, best[chunk])
                    theta_best[chunk] = np.where(better[:, None], th, theta_best[chunk])
                    history_best[g + 1][chunk] = best[chunk]
    for h in range(1, len(history_best)):  # carry episodes not searched in later rounds
        history_best[h] = np.minimum(history_best[h], history_best[h - 1])
    # the answer, flown once more: per episode its base, with its best correction
    delta = _delta_table(theta_best, k_td, k_open, table_steps, dt, scale).astype(np.float32)
    recorded = np.where(best_base[None, :] == 1, tapes["kalman"], tapes["oracle"])

    def plan(task: Any) -> Any:
        bases = [make_policy(name, task, task.env_id) for name in BASES]
        return Plan(task, bases, best_base, k_open, recorded, delta)

    rows, hist_out = run_landing(plan, suite, episodes, seed, config, history=history,
                                 record=record, version=version)
    rows_final = [dict(r, policy="hindsight") for r in rows]
    final = score(_columns(rows_final), probe.cfg.upright_limit_rad)
    if not np.array_equal(final, best):
        bad = int(np.flatnonzero(final != best)[0])
        raise RuntimeError(f"hindsight: episode {bad} flown again scores {final[bad]}, the "
                           f"search measured {best[bad]} (a restored state that differs)")
    hb = np.stack(history_best)
    last_gain = (hb[-2] - hb[-1]) / np.maximum(hb[-2], 1e-9) if len(hb) > 1 else np.zeros(n)
    report = {
        "episodes": n, "searched": int(searched.sum()), "touchdown_time_s": t_td.tolist(),
        "base": [BASES[b] for b in best_base], "score_oracle": scores["oracle"].tolist(),
        "score_kalman": scores["kalman"].tolist(), "score": best.tolist(),
        "best_by_generation": hb.tolist(), "last_round_gain": last_gain.tolist(),
        "converged": float(np.mean(last_gain[searched] < s.tol)) if searched.any() else 1.0,
        "seconds": time.perf_counter() - t0,
        "generations": len(hb) - 1, "candidates_per_episode": (len(hb) - 1) * s.popsize,
        "settings": {k: getattr(s, k) for k in s.__dataclass_fields__},
    }
    return rows_final, hist_out, report


def _columns(rows: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """The :data:`SCORED` metrics of evaluation rows as arrays (``None``: NaN)."""
    return {k: np.array([np.nan if r[k] is None and k != "failure_reason" else r[k]
                         for r in rows], dtype=object if k == "failure_reason" else float)
            for k in SCORED}


def _search(suite: str, episodes: int, seed: int, config: Any, version: str, base_name: str,
            chunk: np.ndarray, tape: np.ndarray, k_td: np.ndarray, k_open: np.ndarray,
            table_steps: int, dt: float, scale: float, s: HindsightSettings,
            start_best: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """CMA-ES over the episodes ``chunk`` around ``base_name``, generation by generation.

    Returns each generation's scores and knot values of each episode's best candidate of
    that generation. ``start_best``: the episodes' scores before the search (the bases');
    the search stops after ``min_generations`` once a round improves no episode's best by
    ``tol``.
    """
    import cma

    from agents.policies import make_policy
    from envs.landing import LandingTask, speed_action

    m = s.popsize
    e = chunk.size
    n = e * m
    ep = np.repeat(chunk, m)  # copy -> episode
    task = LandingTask(n, suite, config, version=version)
    pick = ep // episodes  # as agents.rollout.run_landing: episode j plays scenario j // K
    seeds = [seed + int(j) for j in ep]
    base = make_policy(base_name, task, task.env_id)
    # 1. every copy reaches the start of its window on the same step: copies are reset at
    # step S - k_sw (the others held, frozen, until then) and run k_sw steps to step S
    k_sw = k_open[ep]
    last = int(k_sw.max())
    start = last - k_sw
    hold = np.full((n, 1), speed_action(np.zeros(1), task.cfg.control)[0], dtype=np.float32)
    obs = task.reset(np.arange(n), seeds, {"scenario_index": pick})
    base.reset(np.arange(n), task.reset_info(np.arange(n)))
    waiting = start > 0
    task.sim.freeze(np.flatnonzero(waiting))
    for g in range(1, last + 1):
        a, _ = base.predict(obs)
        obs, _, _, _, _ = task.step(np.where(waiting[:, None], hold, a))
        now = np.flatnonzero(start == g)
        if now.size:
            obs[now] = task.reset(now, [seeds[i] for i in now], {"scenario_index": pick[now]})
            base.reset(now, task.reset_info(now))
            waiting[now] = False
    if not np.array_equal(task.steps, k_sw):
        raise RuntimeError("hindsight: the copies did not reach their windows together")
    snap_task, snap_base, snap_obs = task.state_dict(), base.state_dict(), obs.copy()
    # 2. generations from the restored state
    gens = []
    opts = {"seed": np.nan, "popsize": m, "bounds": [-s.bound_mps, s.bound_mps],
            "verbose": -9, "CMA_mirrors": 0, "tolfun": 0.0, "tolx": 0.0}
    es = []
    for j in chunk:
        rng = np.random.default_rng([s.seed, seed + int(j)])
        es.append(cma.CMAEvolutionStrategy(np.zeros(len(KNOTS_S) - 1), s.sigma_mps, dict(
            opts, randn=lambda lam, dim, rng=rng: rng.standard_normal((lam, dim)))))
    limit = int(round(task.cfg.time_limit_s / dt))
    so_far = np.array(start_best, dtype=float)
    for g in range(s.generations):
        xs = [np.array(o.ask()) for o in es]
        theta = np.concatenate(xs)  # (n, K-1), copy-major within an episode
        task.load_state_dict(snap_task)
        base.load_state_dict(snap_base)
        plan = Plan(task, [base], np.zeros(n, dtype=int), k_sw, tape[:, ep],
                    _delta_table(theta, k_td[ep], k_sw, table_steps, dt, scale).astype(
                        np.float32))
        plan.closed[:] = False
        obs = snap_obs.copy()
        done = np.zeros(n, dtype=bool)
        sc = np.full(n, 2 * FAILED)
        bound = np.repeat(so_far, m)  # a candidate whose force passes it cannot be best
        for _ in range(limit - int(k_sw.min()) + 1):
            a, _ = plan.predict(obs)
            obs, _, term, trunc, _ = task.step(np.where(done[:, None], hold, a))
            ended = (term | trunc) & ~done
            if ended.any():
                idx = np.flatnonzero(ended)
                sc[idx] = score(task.episode_metrics(idx), task.cfg.upright_limit_rad)
                done |= ended
                task.sim.freeze(idx)
            # pruned: already at or above its episode's best success; its score for the
            # ranking is that force, a lower bound (it never becomes the answer)
            peak = task.sim.events.peak_reaction_force_N
            cut = ~done & (bound < FAILED) & (peak >= bound)
            if cut.any():
                idx = np.flatnonzero(cut)
                sc[idx] = peak[idx]
                done |= cut
                task.sim.freeze(idx)
            if done.all():
                break
        per = sc.reshape(e, m)
        for o, x, f in zip(es, xs, per, strict=True):
            o.tell(list(x), list(f))
        j = per.argmin(axis=1)
        gens.append((per[np.arange(e), j], theta.reshape(e, m, -1)[np.arange(e), j]))
        now = np.minimum(so_far, per[np.arange(e), j])
        gain = (so_far - now) / np.maximum(so_far, 1e-9)
        so_far = now
        if g + 1 >= s.min_generations and np.all(gain < s.tol):
            break
    return gens
