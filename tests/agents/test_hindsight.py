"""hindsight (agents.hindsight): the force floor of cart-only control, never above the bases."""

from __future__ import annotations

import numpy as np
import pytest

from agents.hindsight import FAILED, SCORED, HindsightSettings, run_hindsight, score
from agents.policies import PolicyError, make_policy
from envs.landing import LandingTask

QUICK = HindsightSettings(popsize=3, generations=2, min_generations=2, batch=2)


def test_a_failure_scores_worse_than_any_success_and_a_hard_landing_than_a_drop():
    m = {"captured": np.array([True, True, True, True, False]),
         "success": np.array([True, False, False, False, False]),
         "peak_reaction_force_N": np.array([900.0, 120.0, 20.0, 30.0, np.nan]),
         "failure_reason": np.array([None, "box_contact", "box_contact", "crashed",
                                     "missed_platform"], dtype=object),
         "latched": np.array([True, True, True, False, False]),
         "crashed": np.array([False, False, False, True, False]),
         "max_tilt_after_touchdown_rad": np.array([0.1, 0.2, 0.9, 0.1, np.nan])}
    s = score(m, upright_rad=0.5)
    assert s[0] == 900.0 and s[1] == FAILED + 120.0  # a hard landing: boxes on the rails
    assert s[2] == 2 * FAILED + 20.0 and s[3] == 2 * FAILED + 30.0  # tipped; dropped
    assert s[4] == 3 * FAILED
    with pytest.raises(ValueError, match="popsize >= 2"):
        HindsightSettings(popsize=1)
    with pytest.raises(ValueError, match="min_generations <= generations"):
        HindsightSettings(generations=3)
    with pytest.raises(PolicyError, match="'hindsight' is not allowed"):
        make_policy("hindsight", LandingTask(1, "nominal", version="v1"),
                    "MagLaunch/Landing-v1")


def test_hindsight_is_never_above_the_better_base_and_flies_what_it_found():
    """Draws with different touchdown times (the copies' windows aligned, the state
    restored every generation); the answer flown again scores exactly what the search
    measured (run_hindsight checks it), and it is at or below oracle and kalman on each."""
    rows, _, rep = run_hindsight("random:3:2", 1, 11, settings=QUICK)
    best = np.array(rep["score"])
    bases = np.minimum(rep["score_oracle"], rep["score_kalman"])
    assert np.all(best <= bases)
    assert rep["searched"] == 2 and rep["candidates_per_episode"] == 6
    assert np.ptp(rep["touchdown_time_s"]) > 1.0  # windows at different times, aligned
    hist = np.array(rep["best_by_generation"])
    assert hist.shape == (3, 2) and np.all(np.diff(hist, axis=0) <= 0)
    assert np.array_equal(hist[0], bases) and np.array_equal(hist[-1], best)
    assert [r["policy"] for r in rows] == ["hindsight"] * 2
    assert np.array_equal(score({k: np.array([np.nan if r[k] is None and k != "failure_reason"
                                               else r[k] for r in rows],
                                              dtype=object if k == "failure_reason" else float)
                                 for k in SCORED}), best)


@pytest.mark.slow
def test_hindsight_converges_below_kalman_and_repeats_itself():
    """On gust-front (a gust on short final) the search's last round improves no episode's
    best by 1 % or more, lands below kalman, and a second run gives the same rows."""
    s = HindsightSettings(popsize=8)
    rows, _, rep = run_hindsight("gust-front", 6, 900, settings=s)
    assert rep["converged"] == 1.0
    assert np.mean(np.array(rep["score"]) / np.array(rep["score_kalman"])) < 0.9
    again, _, _ = run_hindsight("gust-front", 6, 900, settings=s)
    assert again == rows
