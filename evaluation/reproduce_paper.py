"""Reproduce the GABRIEL papers' simulations with both parameter sets.

``python -m evaluation.reproduce_paper --out DIR [--record]`` runs sim1, sim2, sim3, landing and
vibration (``evaluation.paper_cases``) with the parameter sets ``gabriel`` and
``energies2023`` and writes

- ``DIR/summary.json``: ``{SET: {CASE: {key results}}}``;
- ``DIR/SET/CASE.csv``: the time history at 0.01 s (vibration: at the physics step), read
  from the case's recorded trajectory (``CaseResult.history``), with
  the columns ``t, distance, height, speed, theta`` as in P2's tables plus ``alpha``,
  ``altitude``, the cart's position, speed and pitch, the smallest and mean support gap,
  the reaction force and the phase;
- ``DIR/SET/takeoff_*.png``, ``landing_*.png``, ``vibration_gaps.png``: the papers' figures
  (``evaluation.figures.paper_figures``: each figure of ``evaluation.figures`` of sim1-sim3
  overlaid and of the landing; the boxes' gaps after unloading);
- with ``--record``, ``DIR/SET/CASE.traj.npz``: each case's trajectory at the same
  instants as the CSV (``docs/replay.md``; ``python -m evaluation.replay`` shows it);
- and prints a table of ours against the papers'.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from envs.recording import SUFFIX, save_trajectory
from evaluation.io import write_columns_csv, write_json
from evaluation.paper_cases import CaseResult, run_landing, run_takeoff, run_vibration

SETS = ["gabriel", "energies2023"]
CASES = ["sim1", "sim2", "sim3", "landing", "vibration"]

#: P2 Table 1 (sim1): t -> (distance m, height m, speed m/s, theta rad)
TABLE1 = {
    0.5: (3.0441, 0.0044, 12.1460, 0.0004),
    1.0: (12.0982, 0.0049, 24.0420, 0.0002),
    2.0: (47.5198, 0.0053, 46.4800, 0.0026),
    2.5: (73.3234, 0.0063, 56.6600, 0.0052),
    2.6: (79.0863, 0.0069, 57.6130, 0.0064),
    2.7: (84.9216, 0.0901, 57.5958, 0.0825),
    2.8: (90.7088, 0.5985, 56.6019, 0.1664),
    2.9: (96.3392, 1.5342, 55.5602, 0.2425),
}
#: rows of Table 1 on the cart (before P2's lift-off); speeds after 2.5 s lag the table's
#: own distance column by about a row (``docs/model.md``, "The papers' cases"), so they
#: are shown but not scored.
TABLE1_ON_CART = (0.5, 1.0, 2.0, 2.5, 2.6)
TABLE1_SPEED_SCORED = (0.5, 1.0, 2.0, 2.5)

#: the papers' numbers (P2 text and tables; the distances of sims 2 and 3 from the tables,
#: the text's 21 m and 14.5 m do not fit their own times and speeds) and P1's period.
PAPER: dict[str, dict[str, Any]] = {
    "sim1": {"liftoff_time_s": 2.7, "liftoff_speed_mps": 58.5, "liftoff_distance_m": 85.0},
    "sim2": {"liftoff_time_s": 1.1, "liftoff_speed_mps": 28.0, "liftoff_distance_m": 15.8},
    "sim3": {"liftoff_time_s": 0.95, "liftoff_speed_mps": 24.0, "liftoff_distance_m": 11.5},
    "landing": {"touchdown_time_s": "4-5 (fifth second)", "touchdown_distance_m": 131.0,
                "peak_reaction_force_N": "about 700 (implied)"},
    "vibration": {"period_s": 0.07, "damping_ratio": "weak (about 0.004)"},
}


def table1_comparison(hist: dict[str, np.ndarray]) -> list[dict[str, Any]]:
    """Ours against P2 Table 1 at its sample times (sim1)."""
    rows = []
    for t, (d, h, v, th) in TABLE1.items():
        ours = {k: float(np.interp(t, hist["t"], hist[k])) for k in
                ("distance", "height", "speed", "theta")}
        rows.append({
            "t": t, "paper": {"distance": d, "height": h, "speed": v, "theta": th},
            "ours": ours,
            "distance_error": ours["distance"] / d - 1.0,
            "speed_error": ours["speed"] / v - 1.0,
            "on_cart": t in TABLE1_ON_CART,
            "speed_scored": t in TABLE1_SPEED_SCORED,
        })
    return rows


def run_all(record: bool = False) -> dict[tuple[str, str], CaseResult]:
    """Every case with both sets (``record``: keep each case's trajectory)."""
    results: dict[tuple[str, str], CaseResult] = {}
    results.update(run_takeoff(SETS, record=record))
    results.update(run_landing(SETS, record=record))
    results.update(run_vibration(SETS, record=record))
    return results


def summarise(results: dict[tuple[str, str], CaseResult]) -> dict[str, dict[str, Any]]:
    """The ``summary.json`` mapping ``{SET: {CASE: {...}}}``."""
    summary: dict[str, dict[str, Any]] = {}
    for s in SETS:
        summary[s] = {}
        for c in CASES:
            res = dict(results[(s, c)].results)
            if c == "sim1":
                rows = table1_comparison(results[(s, c)].history)
                res["table1"] = rows
                scored = [r for r in rows if r["on_cart"]]
                res["table1_max_distance_error"] = max(abs(r["distance_error"]) for r in scored)
                res["table1_max_speed_error"] = max(
                    abs(r["speed_error"]) for r in scored if r["speed_scored"])
            res["paper"] = PAPER[c]
            summary[s][c] = res
    return summary


def print_table(summary: dict[str, dict[str, Any]], file: Any = None) -> None:
    """Ours against the papers', one row per key result (to ``file``, default stdout)."""
    file = sys.stdout if file is None else file
    liftoff = ("liftoff_time_s", "liftoff_speed_mps", "liftoff_distance_m")
    keys = {**dict.fromkeys(("sim1", "sim2", "sim3"), liftoff),
            "landing": ("touchdown_time_s", "touchdown_distance_m", "peak_reaction_force_N"),
            "vibration": ("period_s", "damping_ratio", "gap_loaded_mm", "gap_unloaded_mm")}
    w = file.write
    w(f"{'case':<10} {'quantity':<24} {'paper':>20} {'gabriel':>10} {'energies2023':>13}\n")
    w("-" * 81 + "\n")
    for c, ks in keys.items():
        for k in ks:
            paper = PAPER[c].get(k, "")
            ours = [summary[s][c][k] for s in SETS]
            w(f"{c:<10} {k:<24} {paper!s:>20} {ours[0]:>10.4g} {ours[1]:>13.4g}\n")
    w("\nP2 Table 1 (sim1), energies2023 against the paper:\n")
    w(f"{'t':>5} {'distance':>9} {'ours':>9} {'err%':>7} {'speed':>8} {'ours':>8} {'err%':>7}"
      f" {'theta':>7} {'ours':>7}\n")
    for r in summary["energies2023"]["sim1"]["table1"]:
        p, o = r["paper"], r["ours"]
        mark = "" if r["on_cart"] else "  (after lift-off)"
        if r["on_cart"] and not r["speed_scored"]:
            mark = "  (paper's speed lags a row)"
        w(f"{r['t']:>5.1f} {p['distance']:>9.3f} {o['distance']:>9.3f} "
          f"{100 * r['distance_error']:>7.2f} {p['speed']:>8.3f} {o['speed']:>8.3f} "
          f"{100 * r['speed_error']:>7.2f} {p['theta']:>7.4f} {o['theta']:>7.4f}{mark}\n")


def write_outputs(out: Path, results: dict[tuple[str, str], CaseResult],
                  summary: dict[str, dict[str, Any]]) -> None:
    """Write summary.json, the CSV histories and the figures."""
    from evaluation import figures

    for (s, c), res in results.items():
        write_columns_csv(out / s / f"{c}.csv", res.history)
        if res.record:
            save_trajectory(out / s / f"{c}{SUFFIX}", res.trajectory)
    for s in SETS:
        figures.paper_figures({c: results[(s, c)] for c in CASES}, out / s)
    write_json(out / "summary.json", summary)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(prog="python -m evaluation.reproduce_paper",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, type=Path, help="output folder")
    ap.add_argument("--record", action="store_true",
                    help="also save every case's trajectory as DIR/SET/CASE.traj.npz "
                    "(docs/replay.md)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    results = run_all(args.record)
    summary = summarise(results)
    write_outputs(args.out, results, summary)
    print_table(summary)
    print(f"\nwrote {args.out}/summary.json, {len(results)} histories and figures "
          f"in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
