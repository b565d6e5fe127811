"""evaluation.loads: the force split recovers known coefficients and refuses too few rows."""

import csv
import json

import numpy as np
import pytest

from evaluation import loads

KEYS = [k for _, k in loads.TERMS]


def _rows(n, coef, c0, rng, noise=0.0, captured=True):
    rows = []
    for _ in range(n):
        x = {"touchdown_sink_rate_mps": rng.uniform(0.2, 1.0),
             "touchdown_rel_speed_along_mps": rng.uniform(-0.5, 0.5),
             "touchdown_offset_m": rng.uniform(-0.1, 0.1),
             "touchdown_pitch_rad": rng.uniform(-0.05, 0.1)}
        f = c0 + sum(c * abs(x[k]) for c, k in zip(coef, KEYS, strict=True))
        f += noise * rng.standard_normal()
        rows.append({"policy": "oracle", "suite": "s", "captured": str(captured),
                     "peak_reaction_force_N": f, **x})
    return rows


def test_split_recovers_the_coefficients_of_an_exact_linear_law():
    rng = np.random.default_rng(0)
    coef = (122.0, 30.0, -80.0, 200.0)
    out = loads.split(_rows(60, coef, 5.0, rng))
    assert out["episodes"] == 60
    assert out["r2"] == pytest.approx(1.0, abs=1e-12)
    assert out["intercept_N"] == pytest.approx(5.0, abs=1e-9)
    for (name, _), c in zip(loads.TERMS, coef, strict=True):
        t = out["terms"][name]
        assert t["coefficient"] == pytest.approx(c, rel=1e-9)
        assert t["mean_share_N"] == pytest.approx(c * t["mean_value"], rel=1e-12)
    # The shares and the constant add up to the mean force for an exact fit.
    total = out["intercept_N"] + sum(t["mean_share_N"] for t in out["terms"].values())
    assert total == pytest.approx(out["force_mean_N"], rel=1e-9)


def test_split_ignores_misses_and_refuses_too_few_captures():
    rng = np.random.default_rng(1)
    rows = _rows(5, (100.0, 0.0, 0.0, 0.0), 0.0, rng) + _rows(50, (1.0,) * 4, 0.0, rng,
                                                              captured=False)
    with pytest.raises(ValueError, match="5 captured episodes are too few"):
        loads.split(rows)


def test_cli_writes_the_split_and_names_a_missing_file(tmp_path, capsys):
    rng = np.random.default_rng(2)
    rows = _rows(40, (120.0, 20.0, 0.0, 50.0), 2.0, rng, noise=0.5)
    path = tmp_path / "episodes.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    assert loads.main(["--episodes", str(path), "--json", str(tmp_path / "s.json")]) == 0
    out = json.loads((tmp_path / "s.json").read_text())
    assert out["episodes"] == 40 and out["r2"] > 0.99
    assert out["terms"]["sink"]["coefficient"] == pytest.approx(120.0, rel=0.02)
    assert loads.main(["--episodes", str(tmp_path / "nope.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err
