"""evaluation.compare: rliable's estimates against hand values, the gap closed, the CLI's
tables against evaluate's, determinism and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import stats

pytest.importorskip("rliable")

from evaluation import compare  # noqa: E402
from evaluation.evaluate import main as evaluate_main  # noqa: E402


def test_iqm_and_its_interval():
    v = np.array([3.0, 9.0, 1.0, 4.0, 7.0, 2.0, 8.0, 5.0])
    e = compare.iqm_interval(v, 500, seed=1)
    assert e["iqm"] == pytest.approx(stats.trim_mean(v, 0.25))  # 4.5: the middle half's mean
    assert e["lo"] < e["iqm"] < e["hi"] and v.min() <= e["lo"] and e["hi"] <= v.max()
    assert compare.iqm_interval(v, 500, seed=1) == e  # a seeded generator: same numbers
    assert compare.iqm_interval(v, 500, seed=2) != e
    one = compare.iqm_interval(np.array([7.5]), 200, seed=0)  # a baseline: one run
    assert one == {"iqm": 7.5, "lo": 7.5, "hi": 7.5}


def test_probability_of_improvement():
    x, y = np.array([5.0, 6.0, 7.0]), np.array([1.0])
    assert compare.improvement(x, y, 300, 0)["p"] == 1.0
    assert compare.improvement(-x, y, 300, 0)["p"] == 0.0
    p = compare.improvement(np.array([0.0, 2.0, 3.0, 4.0]), np.array([1.0]), 300, 0)
    assert p["p"] == pytest.approx(0.75) and p["lo"] <= 0.75 <= p["hi"]


def test_performance_profile_counts_landings_at_or_below_tau():
    f = np.array([[10.0, 20.0, np.inf], [30.0, 20.0, 5.0]])
    p = compare.profile(f, np.array([0.0, 10.0, 20.0, 100.0]), 300, 0)
    assert p["fraction"] == pytest.approx([0.0, 2 / 6, 4 / 6, 5 / 6])  # a miss never counts
    assert all(lo <= m <= hi for lo, m, hi in zip(p["lo"], p["fraction"], p["hi"],
                                                  strict=True))


def _rows(group, run, forces, captured=None):
    captured = captured or [True] * len(forces)
    return [{"group": group, "run": run, "suite": "s", "scenario": "a", "captured": c,
             "success": c, compare.FORCE: f if c else None}
            for f, c in zip(forces, captured, strict=True)]


def test_gap_closed_and_p95_per_run():
    ref = [40.0] * 19 + [100.0]
    floor = [30.0] * 19 + [60.0]
    rows = _rows("kalman", 0, ref) + _rows("hindsight", 0, floor)
    learned = [[35.0] * 19 + [80.0], [35.0] * 19 + [100.0], [35.0] * 19 + [70.0]]
    for i, f in enumerate(learned):
        rows += _rows("res", i, f, captured=[True] * 19 + [i != 2])
    groups = {"res": ["a", "b", "c"], "kalman": ["kalman"], "hindsight": ["hindsight"]}
    r = compare.analyse(rows, groups, ["s"], True, "kalman", "hindsight", 400)
    e = r["suites"]["s"]
    p95 = [float(np.percentile(f[:19] + ([f[19]] if i != 2 else []), 95))
           for i, f in enumerate(learned)]
    assert e["res"]["force_p95_N"]["per_run"] == pytest.approx(p95)
    f_ref, f_floor = np.percentile(ref, 95), np.percentile(floor, 95)
    assert e["res"]["gap_closed"]["headroom_N"] == pytest.approx(f_ref - f_floor)
    assert e["res"]["gap_closed"]["per_run"] == pytest.approx(
        [(f_ref - f) / (f_ref - f_floor) for f in p95])
    assert e["res"]["capture_rate"]["per_run"] == pytest.approx([1.0, 1.0, 0.95])
    assert e["res"]["improvement_over_reference"]["p"] == 1.0  # every run below kalman
    assert "gap_closed" not in e["kalman"] and "improvement_over_reference" not in e["kalman"]
    # the same rows, the same numbers
    assert json.dumps(compare.analyse(rows, groups, ["s"], True, "kalman", "hindsight", 400)) \
        == json.dumps(r)


def test_cli_tables_agree_with_evaluate(tmp_path):
    args = ["--suite", "random:5:6", "--out"]
    zips = "agents/pretrained/landing-ppo.zip,agents/pretrained/landing-sac.zip"
    assert compare.main(["--env", "landing", "--runs", f"res={zips}", "--baselines",
                         "kalman,intercept", "--reps", "200", *args,
                         str(tmp_path / "c")]) == 0
    assert evaluate_main(["--env", "landing", "--policies",
                          "pretrained:landing-ppo,pretrained:landing-sac,kalman,intercept",
                          *args, str(tmp_path / "e")]) == 0
    c = json.loads((tmp_path / "c" / "compare.json").read_text())["suites"]["random:5:6"]
    e = json.loads((tmp_path / "e" / "summary.json").read_text())["policies"]
    for i, name in enumerate(("pretrained:landing-ppo", "pretrained:landing-sac")):
        assert c["res"]["force_p95_N"]["per_run"][i] == pytest.approx(
            e[name]["peak_reaction_force_N"]["p95"])
        assert c["res"]["success_rate"]["per_run"][i] == e[name]["success_rate"]
    assert c["kalman"]["force_p95_N"]["iqm"] == pytest.approx(
        e["kalman"]["peak_reaction_force_N"]["p95"])
    text = (tmp_path / "c" / "report.md").read_text()
    assert "| res | 2 |" in text and "P(better than kalman)" in text
    for f in ("episodes.csv", "intervals_random-5-6.png", "profile_random-5-6.png"):
        assert (tmp_path / "c" / f).stat().st_size > 0


def test_bad_input_names_it(tmp_path, capsys):
    base = ["--env", "landing", "--suite", "nominal", "--out", str(tmp_path / "x")]
    run = tmp_path / "run"
    run.mkdir()
    for extra, msg in (
            (["--runs", "nothing"], "NAME=PATH"),
            (["--runs", f"a={tmp_path}/none*"], "matches nothing"),
            (["--runs", f"a={run}"], "has no best_model.zip"),
            (["--runs", "a=agents/pretrained/landing-ppo.zip", "--reference", "oracle"],
             "--reference 'oracle'"),
            (["--runs", "a=agents/pretrained/landing-ppo.zip", "--baselines", "kalman",
              "--floor", "hindsight"], "--floor 'hindsight'"),
            (["--baselines", "kalman"], "--runs is required")):
        assert compare.main([*base, *extra]) == 2
        assert msg in capsys.readouterr().err, extra
    assert not (tmp_path / "x").exists()


def test_takeoff_scores_and_objective_gap():
    def rows(group, run, returns, crashed=()):
        return [{"group": group, "run": run, "suite": "random:1:4", "scenario": "drawn",
                 "success": i not in crashed, "crashed": i in crashed, "return": x}
                for i, x in enumerate(returns)]
    data = rows("optimizer", 0, [-0.5, -0.5, -0.6, -0.6]) \
        + rows("sac", 0, [-0.5, -0.6, -0.6, -0.6]) + rows("sac", 1, [-0.5, -0.5, -0.6, -12.6],
                                                          crashed=(3,))
    r = compare.analyse(data, {"sac": ["a", "b"], "optimizer": ["optimizer"]},
                        ["random:1:4"], False, "optimizer", None, 300)["suites"]["random:1:4"]
    assert r["sac"]["return_mean"]["per_run"] == pytest.approx([-0.575, -3.55])
    assert r["sac"]["crash_rate"]["per_run"] == [0.0, 0.25]
    assert r["sac"]["objective_gap"]["per_run"] == pytest.approx(
        [(-0.575 + 0.55) / 0.55, (-3.55 + 0.55) / 0.55])
    assert r["sac"]["improvement_over_reference"]["p"] == 0.0
    assert "profile" not in r["sac"]
