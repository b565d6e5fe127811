"""Baselines: the intercept is strong, the oracle is the floor; policies by name."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents.policies import PolicyError, make_policy
from agents.rollout import run_landing, slug
from envs.recording import load_trajectory

ROOT = Path(__file__).resolve().parents[2]
SMALL = {"scenario_pool": {"size": 48}}


def values(rows, key):
    return np.array([np.nan if r[key] is None else r[key] for r in rows], dtype=float)


@pytest.mark.slow
def test_intercept_is_strong_on_nominal():
    rows, _ = run_landing("intercept", "nominal", 50, 0, SMALL)
    assert all(r["captured"] for r in rows)
    assert np.percentile(values(rows, "touchdown_rel_speed_along_mps"), 95) <= 0.3
    assert np.percentile(values(rows, "touchdown_offset_m"), 95) <= 0.05


@pytest.mark.slow
def test_baselines_on_the_standard_suite():
    res = {p: run_landing(p, "standard", 1, 0, SMALL)[0]
           for p in ("uncontrolled", "intercept", "oracle")}
    by = {p: {r["scenario"]: r for r in rows} for p, rows in res.items()}
    # the papers' case: pre-placed at the calm-air touchdown point, the UAV arrives at full
    # speed relative to the cart: the harsh landing of P2
    unc = by["uncontrolled"]["paper-landing"]
    assert unc["captured"] and unc["touchdown_rel_speed_along_mps"] > 20.0
    assert unc["peak_reaction_force_N"] > 1000.0
    for name in ("paper-landing", "nominal", "fast-low", "slow-high", "headwind", "late"):
        for p in ("intercept", "oracle"):
            r = by[p][name]
            assert r["captured"], (p, name)
            assert r["touchdown_rel_speed_along_mps"] < 0.6, (p, name)
        assert by["oracle"][name]["peak_reaction_force_N"] < 0.65 * by["uncontrolled"][name][
            "peak_reaction_force_N"]
    # the oracle sees through the sensor noise and the delay
    assert by["oracle"]["noisy"]["touchdown_rel_speed_along_mps"] < \
        by["intercept"]["noisy"]["touchdown_rel_speed_along_mps"]


def test_policy_specs_and_errors(tmp_path):
    from envs.landing import LandingTask
    from envs.takeoff import TakeoffTask

    task = LandingTask(2, "nominal", SMALL)
    for name in ("uncontrolled", "follow", "intercept", "oracle"):
        pol = make_policy(name, task, "MagLaunch/Landing-v0")
        assert pol.name == name
    with pytest.raises(PolicyError, match=r"'intercpt'.*Did you mean 'intercept'"):
        make_policy("intercpt", task, "MagLaunch/Landing-v0")
    with pytest.raises(PolicyError, match="does not exist"):
        make_policy(str(tmp_path / "missing.zip"), task, "MagLaunch/Landing-v0")
    with pytest.raises(PolicyError, match="pretrained"):
        make_policy("pretrained:no-such-model", task, "MagLaunch/Landing-v0")
    # a model trained for the other task
    zip_path = tmp_path / "m.zip"
    zip_path.write_bytes(b"")
    (tmp_path / "m.json").write_text(json.dumps({"algo": "sac", "env_id":
                                                 "MagLaunch/Takeoff-v0"}))
    with pytest.raises(PolicyError, match="trained for 'MagLaunch/Takeoff-v0'"):
        make_policy(str(zip_path), task, "MagLaunch/Landing-v0")
    take = TakeoffTask(1)
    with pytest.raises(PolicyError, match="for MagLaunch/Takeoff-v0"):
        make_policy("intercept", take, "MagLaunch/Takeoff-v0")


@pytest.mark.slow
def test_takeoff_optimizer_beats_the_papers_settings():
    from agents.takeoff_optimizer import TakeoffOptimizer
    from envs.takeoff import TakeoffTask

    task = TakeoffTask(2, "paper")
    opt = TakeoffOptimizer(task.cfg, grid=3, rounds=1)
    ctx = np.array([[1.5, 0.0, 250.0, 60.0], [1.5, 2.0, 40.0, 120.0]])
    actions, best = opt.solve(ctx)
    assert actions.shape == (2, 3) and np.all(np.abs(actions) <= 1.0)
    # P2's sim2 settings (3 N, 0.03 rad, 60 N) in the first context
    paper = np.array([[2 * 3 / 5 - 1, 2 * 0.03 / 0.08 - 1, 2 * 40 / 160 - 1]])
    single = TakeoffTask(1, "paper")
    single.context[:] = ctx[:1]
    _, r_paper, *_ = single.step(paper)
    assert best[0] >= r_paper[0]
    assert opt.last_cost_s > 0


@pytest.mark.slow
def test_evaluate_cli(tmp_path):
    out = tmp_path / "eval"
    r = subprocess.run([sys.executable, "-m", "evaluation.evaluate", "--env", "landing",
                        "--policies", "intercept,follow", "--suite", "nominal,fast-low",
                        "--episodes-per-scenario", "2", "--out", str(out), "--record"],
                       capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    with open(out / "episodes.csv", newline="") as fh:
        episodes = list(csv.DictReader(fh))
    for row in episodes:  # --record: one trajectory per episode, ending where it ended
        traj = load_trajectory(out / "traj" / row["policy"] / f"{row['scenario']}_"
                                                             f"{row['seed']}.traj.npz")
        assert traj.meta["policy"] == row["policy"] and traj.meta["seed"] == int(row["seed"])
        assert traj["t"][-1] == pytest.approx(float(row["episode_length_s"]), abs=1e-9)
        assert traj.meta["events"]["peak_reaction_force_N"] == pytest.approx(
            float(row["peak_reaction_force_N"]), rel=1e-12)
    summary = json.loads((out / "summary.json").read_text())
    entry = summary["policies"]["intercept"]
    assert entry["episodes"] == 4 and 0 <= entry["success_rate"] <= 1
    for metric in ("peak_reaction_force_N", "touchdown_rel_speed_along_mps",
                   "touchdown_offset_m", "motor_energy_J", "return"):
        assert set(entry[metric]) == {"mean", "p50", "p95", "max", "cvar90"}
    assert set(summary["suites"]) == {"nominal", "fast-low"}
    assert set(summary["scenarios"]) == {"nominal", "fast-low"}
    nom = summary["suites"]["nominal"]["policies"]
    assert summary["comparison"]["nominal"]["follow"]["force_p95_vs_intercept"] == \
        pytest.approx(nom["follow"]["peak_reaction_force_N"]["p95"]
                      / nom["intercept"]["peak_reaction_force_N"]["p95"])
    lines = (out / "episodes.csv").read_text().splitlines()
    assert len(lines) == 1 + 2 * 4 and lines[0].startswith("policy,suite,scenario,seed")
    report = (out / "report.md").read_text()
    assert "## nominal" in report and "## fast-low" in report
    for png in ("force_nominal.png", "touchdown_nominal.png", "trajectories_fast-low.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"
    bad = subprocess.run([sys.executable, "-m", "evaluation.evaluate", "--env", "landing",
                          "--policies", "intercept", "--suite", "no-such-suite", "--out",
                          str(tmp_path / "x")], capture_output=True, text=True, cwd=ROOT)
    assert bad.returncode == 2 and "no-such-suite" in bad.stderr
    bad = subprocess.run([sys.executable, "-m", "evaluation.evaluate", "--env", "landing",
                          "--policies", "nosuch", "--suite", "nominal", "--out",
                          str(tmp_path / "y")], capture_output=True, text=True, cwd=ROOT)
    assert bad.returncode == 2 and "'nosuch' is not allowed" in bad.stderr


def test_comparison_against_the_baselines():
    from evaluation.evaluate import compare, stats

    def entry(forces, returns, cost=None):
        e = {"peak_reaction_force_N": stats(np.array(forces, float)),
             "return": stats(np.array(returns, float))}
        if cost is not None:
            e["decision_time_s"] = stats(np.array([cost]))
        return e

    summary = {"suites": {"s": {"policies": {
        "uncontrolled": entry([2000.0], [0.0]), "intercept": entry([1000.0], [0.0]),
        "oracle": entry([800.0], [0.0]), "learned": entry([900.0], [0.0])}}}}
    res = compare(summary, "landing")["s"]
    assert res["learned"]["force_p95_vs_uncontrolled"] == pytest.approx(0.45)
    assert res["learned"]["force_p95_vs_intercept"] == pytest.approx(0.9)
    assert res["learned"]["force_p95_vs_oracle"] == pytest.approx(1.125)
    assert res["learned"]["force_p95_gap_closed"] == pytest.approx(0.5)
    assert "force_p95_gap_closed" not in res["intercept"]
    take = {"suites": {"r": {"policies": {"optimizer": entry([0.0], [-2.0], cost=1.0),
                                          "sac": entry([0.0], [-2.06], cost=1e-4)}}}}
    res = compare(take, "takeoff")["r"]["sac"]
    assert res["objective_gap"] == pytest.approx(-0.03)
    assert res["cost_ratio"] == pytest.approx(1e4)


@pytest.mark.slow
def test_landing_off_the_centre_of_mass_softens_the_impact():
    """A finding the comparisons rest on: the oracle (aimed at the centre) is not a floor.

    Touching down about 0.1 m ahead of or behind the cart's centre of mass lets the cart
    pitch under the impact (a lower effective mass, 1/m + r^2/I), and the peak reaction
    force falls by about a tenth on `nominal`, with the same sink rate.
    """
    from agents.landing_baselines import Intercept

    class Aimed(Intercept):
        def __init__(self, cfg, n, aim):
            super().__init__(cfg, n)
            self.aim = aim

        def estimate(self, o):
            e, de, a, t = super().estimate(o)
            return e - self.aim, de, a, t

    res = {aim: run_landing(lambda task, aim=aim: Aimed(task.cfg, task.num_envs, aim),
                            "nominal", 1, 0, SMALL)[0][0] for aim in (0.0, -0.1, 0.1)}
    centre = res[0.0]
    assert centre["captured"] and centre["touchdown_offset_m"] < 0.02
    for aim in (-0.1, 0.1):
        r = res[aim]
        assert r["captured"] and 0.07 < r["touchdown_offset_m"] < 0.13
        assert r["touchdown_sink_rate_mps"] == pytest.approx(centre["touchdown_sink_rate_mps"],
                                                             rel=0.01)
        assert r["peak_reaction_force_N"] < 0.93 * centre["peak_reaction_force_N"]


def test_evaluation_holds_the_copies_whose_episode_ended():
    """A finished copy is not driven further (a runaway there once went non-finite): it is
    held where its episode ended while the others run on."""

    class FullSpeed:
        name = "full-speed"
        needs: tuple[str, ...] = ()

        def reset(self, idx, info=None):
            pass

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.ones((len(obs), 1), dtype=np.float32), None

    rows, hist = run_landing(FullSpeed(), "standard", 1, 0, SMALL, history=True)
    length = np.array([r["episode_length_s"] for r in rows])
    assert length.max() - length.min() > 2.0  # some copies wait for the others
    checked = 0
    for j, t_end in enumerate(length):
        after = hist["t"][:, j] > t_end + 1e-9
        if after.any():  # held exactly where it ended, not driven on at full speed
            for key in ("cart_x", "cart_speed", "uav_x", "uav_height"):
                np.testing.assert_array_equal(hist[key][after, j], hist[key][after, j][0],
                                              err_msg=f"{key} {rows[j]['scenario']}")
            checked += 1
    assert checked >= 3


@pytest.mark.slow
def test_evaluate_cli_gap_table_with_kalman_and_hindsight(tmp_path):
    out = tmp_path / "gap"
    r = subprocess.run([sys.executable, "-m", "evaluation.evaluate", "--env", "landing",
                        "--policies", "intercept,kalman,hindsight", "--suite",
                        "gust-front,degraded-train:5:2", "--episodes-per-scenario", "2",
                        "--out", str(out), "--record"],
                       capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["suites"]) == {"gust-front", "degraded-train:5:2"}
    assert summary["suites"]["degraded-train:5:2"]["policies"]["kalman"]["episodes"] == 2
    comp = summary["comparison"]["gust-front"]
    pol = summary["suites"]["gust-front"]["policies"]
    assert comp["kalman"]["headroom_p95_N"] == pytest.approx(
        pol["kalman"]["peak_reaction_force_N"]["p95"]
        - pol["hindsight"]["peak_reaction_force_N"]["p95"])
    assert comp["kalman"]["headroom_p95_N"] >= 0.0
    found = json.loads((out / "hindsight_gust-front.json").read_text())
    assert found["episodes"] == 2 and len(found["best_by_generation"][0]) == 2
    assert all(s <= min(a, b) for s, a, b in zip(found["score"], found["score_oracle"],
                                                 found["score_kalman"], strict=True))
    report = (out / "report.md").read_text()
    assert "## The gap table" in report and "| gust-front |" in report
    rows = [row for row in csv.DictReader(open(out / "episodes.csv", newline=""))
            if row["policy"] == "hindsight"]
    assert len(rows) == 4
    for row in rows:
        traj = load_trajectory(out / "traj" / "hindsight" /
                               f"{slug(row['scenario'])}_{row['seed']}.traj.npz")
        assert traj.meta["policy"] == "hindsight"
        assert traj.meta["events"]["peak_reaction_force_N"] == pytest.approx(
            float(row["peak_reaction_force_N"]), rel=1e-12)
