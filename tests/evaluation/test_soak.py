"""The soak check (evaluation.soak): random and out-of-range actions, every scenario family."""

from __future__ import annotations

import numpy as np
import pytest

from envs.landing import LandingTask
from evaluation.soak import SoakFailure, families, soak, soak_family


def test_families_cover_both_tasks_and_every_named_scenario():
    from envs.approaches import V1_DIR
    from envs.scenarios import named_scenarios

    fams = families()
    assert ("landing", "default") in fams and ("takeoff", "paper") in fams
    assert {s for t, s in fams if t == "landing"} == {"default", *named_scenarios()}
    assert {s for t, s in fams if t == "landing-v1"} == {"default", *named_scenarios(V1_DIR)}
    assert "severe" in named_scenarios(V1_DIR)


def test_a_short_soak_counts_substeps_and_episodes():
    r = soak_family("landing", "nominal", 3e4, 16, seed=1)
    steps_per_action = 10  # 2 ms physics in a 20 ms control period
    assert r["substeps"] == r["steps"] * 16 * steps_per_action >= 3e4
    assert r["episodes"] >= 1
    t = soak_family("takeoff", "paper", 1, 4, seed=1)  # one decision: one take-off each
    assert t["steps"] == 1 and t["episodes"] == 4 and t["substeps"] > 4 * 100


def test_the_soak_finds_a_non_finite_observation(monkeypatch):
    inner = LandingTask.step

    def broken(self, actions):
        obs, rew, term, trunc, info = inner(self, actions)
        if self.sim.t[0] > 0.2:
            obs[1, 3] = np.nan
        return obs, rew, term, trunc, info

    monkeypatch.setattr(LandingTask, "step", broken)
    with pytest.raises(SoakFailure, match=r"landing/nominal, step \d+: non-finite .* \[1\]"):
        soak_family("landing", "nominal", 1e5, 4, seed=0)


def test_the_soak_finds_an_episode_that_never_ends(monkeypatch):
    inner = LandingTask.step

    def endless(self, actions):
        obs, rew, term, trunc, info = inner(self, actions)
        return obs, rew, np.zeros_like(term), np.zeros_like(trunc), info

    monkeypatch.setattr(LandingTask, "step", endless)
    with pytest.raises(SoakFailure, match="older than the time limit"):
        soak_family("landing", "nominal", 1e9, 2, seed=0,
                    config={"time_limit_s": 0.5})


@pytest.mark.slow
def test_soak_2e7_copy_substeps_over_every_family():
    # 256 copies a family, about 6 s of simulated time each; the full 1e8 at 1024 copies is
    # `python -m evaluation.benchmark --soak 1e8` (about 6 minutes)
    r = soak(2e7, 256, progress=False)
    assert r["substeps"] >= 2e7 and r["episodes"] > 2_000
    assert len(r["families"]) == len(families())
