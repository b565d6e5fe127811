"""Command-line tools: the files and keys that other tools rely on (``docs/tasks.md``)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from envs.physics import kernel
from envs.recording import load_trajectory
from evaluation.figures import FIGURES
from evaluation.reproduce_paper import CASES, SETS, print_table, write_outputs

KEYS = {
    "sim1": ("liftoff_time_s", "liftoff_speed_mps", "liftoff_distance_m"),
    "sim2": ("liftoff_time_s", "liftoff_speed_mps", "liftoff_distance_m"),
    "sim3": ("liftoff_time_s", "liftoff_speed_mps", "liftoff_distance_m"),
    "landing": ("touchdown_time_s", "touchdown_distance_m", "peak_reaction_force_N"),
    "vibration": ("period_s", "damping_ratio", "gap_loaded_mm", "gap_unloaded_mm"),
}


def run(*args, timeout=600):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True,
                          timeout=timeout)


def test_reproduce_paper_writes_summary_histories_and_figures(paper_results, tmp_path, capsys):
    results, summary = paper_results
    write_outputs(tmp_path, results, summary)
    data = json.loads((tmp_path / "summary.json").read_text())
    assert sorted(data) == sorted(SETS)
    for s in SETS:
        assert sorted(data[s]) == sorted(CASES)
        for case, keys in KEYS.items():
            for k in keys:
                assert isinstance(data[s][case][k], float), (s, case, k)
        for case in CASES:
            with open(tmp_path / s / f"{case}.csv", newline="") as fh:
                rows = list(csv.reader(fh))
            assert rows[0][:5] == ["t", "distance", "height", "speed", "theta"]
            t = [float(r[0]) for r in rows[1:]]
            assert max(b - a for a, b in zip(t, t[1:], strict=False)) <= 0.01 + 1e-9
            traj = load_trajectory(tmp_path / s / f"{case}.traj.npz")  # --record's files
            assert traj.meta["label"] == f"{case} ({s})" and traj.meta["source"] == "paper"
            hist = results[(s, case)].history
            assert len(traj) == len(hist["t"])
            np.testing.assert_allclose(traj["t"], hist["t"], atol=1e-12)
            for chan, col in (("uav_height_m", "height"), ("uav_speed_mps", "speed"),
                              ("uav_pitch_rad", "theta"), ("cart_gap_m", "gap_mean"),
                              ("uav_distance_m", "distance")):
                np.testing.assert_allclose(traj[chan], hist[col], rtol=1e-6, atol=1e-5,
                                           err_msg=f"{s}/{case}: {chan}")
            np.testing.assert_allclose(np.linalg.norm(traj["reaction_force_f"], axis=1),
                                       hist["reaction_force"], rtol=1e-5, atol=1e-3)
        figs = {f"takeoff_{f}.png" for f in ("trajectory", "heights", "speeds", "pitch_aoa",
                                            "gaps")}
        figs |= {f"landing_{f}" for f in FIGURES} | {"vibration_gaps.png"}
        assert {p.name for p in (tmp_path / s).glob("*.png")} == figs
        for fig in figs:
            png = (tmp_path / s / fig).read_bytes()
            assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert data["energies2023"]["sim1"]["table1_max_distance_error"] < 0.01
    print_table(summary)
    out = capsys.readouterr().out
    assert "sim1" in out and "Table 1" in out and "energies2023" in out


def test_reproduce_paper_requires_out():
    r = run("-m", "evaluation.reproduce_paper")
    assert r.returncode == 2
    assert "--out" in r.stderr


@pytest.mark.slow
def test_benchmark_json(tmp_path):
    out = tmp_path / "bench.json"
    r = run("-m", "evaluation.benchmark", "--num-envs", "2,8", "--env-num-envs", "2",
            "--json", str(out))
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    kinds = ["numpy", "compiled"] if kernel.AVAILABLE else ["numpy"]
    assert [(p["num_envs"], p["backend"]) for p in data["physics"]] == [
        (n, k) for n in (2, 8) for k in kinds]
    for p in data["physics"]:
        assert p["substeps_per_s"] > 0 and p["sim_s_per_s"] == pytest.approx(
            p["substeps_per_s"] * 0.002)
        assert p["captured_fraction"] > 0.5  # the timed window includes captures
    assert data["reference"]["sim_s_per_s"] > 0
    assert "x the reference" in r.stdout
    for task in ("landing", "landing-v1", "takeoff"):
        assert [(e["num_envs"], e["backend"]) for e in data["envs"][task]] == [
            (2, k) for k in kinds]
        assert all(e["steps_per_s"] > 0 for e in data["envs"][task])
    gym = data["envs"]["gymnasium.make"]
    assert [e["backend"] for e in gym] == kinds and all(e["steps"] > 0 for e in gym)


@pytest.mark.parametrize("bad", ["0,4", "a,b", ""])
def test_benchmark_rejects_bad_sizes(bad):
    r = run("-m", "evaluation.benchmark", "--num-envs", bad)
    assert r.returncode == 2
    assert "--num-envs" in r.stderr


def test_physics_core_does_not_import_rl_libraries():
    # with the RL libraries made unimportable, the core and the paper cases still run
    code = ("import sys; sys.modules.update(gymnasium=None, stable_baselines3=None, torch=None); "
            "import envs.physics, evaluation.paper_cases, evaluation.reproduce_paper; "
            "from envs.physics import LauncherSim; LauncherSim('gabriel', 2).step(0.0); "
            "print('ok')")
    r = run("-c", code)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stdout + r.stderr
