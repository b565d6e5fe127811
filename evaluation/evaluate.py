"""Evaluate baselines and trained policies on scripted scenarios, all copies in one batch.

``python -m evaluation.evaluate --env landing|takeoff --policies P1,P2,... --suite SUITE
[--episodes-per-scenario K] [--seed S] --out DIR [--record]``

A policy is a baseline (landing: ``uncontrolled``, ``follow``, ``intercept``, ``oracle``;
take-off: ``optimizer``), a saved SB3 model (``.zip``), ``pretrained:NAME`` or a policy
exported to ONNX, ``onnx:FILE`` (``agents.export``). A SUITE is a
suite or scenario name or ``random:SEED:N``; several, comma-separated, are evaluated one
after the other. For every policy and suite, one batch runs every scenario ``K`` times:
copy ``j`` plays scenario ``j // K`` with seed ``S + j``, so all policies meet the same
episodes (same gusts and sensor noise).

Writes ``DIR/episodes.csv`` (one row per episode: policy, suite, scenario, seed and the
the metrics of ``docs/tasks.md``), ``DIR/summary.json`` (``{"policies": {NAME: {"episodes": n,
"success_rate": x, METRIC: {"mean", "p50", "p95", "max", "cvar90"}}}}`` over all suites,
and the same per suite under ``"suites"``), ``DIR/report.md`` (a table per suite) and plots.
With ``--record``, every episode's trajectory too: ``DIR/traj/POLICY/SCENARIO_SEED.traj.npz``
(``docs/replay.md``; replay them with ``python -m evaluation.replay``).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.hindsight import run_hindsight
from agents.rollout import (
    ENV_IDS,
    LANDING_METRICS,
    LANDING_V1_METRICS,
    TAKEOFF_METRICS,
    run_landing,
    run_takeoff,
    slug,
)
from envs.scenarios import is_draws
from evaluation.io import atomic_write, write_csv, write_json

#: the upright limit of the catch's rates (Landing-v1's ``upright_limit_rad``)
UPRIGHT_RAD = 0.5


def stats(values: np.ndarray) -> dict[str, float | None]:
    """mean, p50, p95, max and CVaR of the worst 10 % (the largest values) of a metric."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {k: None for k in ("mean", "p50", "p95", "max", "cvar90")}
    worst = np.sort(v)[-max(1, math.ceil(0.1 * v.size)):]
    return {"mean": float(v.mean()), "p50": float(np.percentile(v, 50)),
            "p95": float(np.percentile(v, 95)), "max": float(v.max()),
            "cvar90": float(worst.mean())}


def summarise(rows: list[dict[str, Any]], metrics: tuple[str, ...]) -> dict[str, Any]:
    """``{"policies": {NAME: {...}}}`` over ``rows``."""
    out: dict[str, Any] = {}
    for name in dict.fromkeys(r["policy"] for r in rows):
        mine = [r for r in rows if r["policy"] == name]
        entry: dict[str, Any] = {"episodes": len(mine),
                                 "success_rate": float(np.mean([bool(r["success"]) for r in mine]))}
        if "captured" in mine[0]:
            entry["capture_rate"] = float(np.mean([bool(r["captured"]) for r in mine]))
        if "box_strike" in mine[0]:  # the catch's rates (Landing-v1)
            caught = [r for r in mine if r["captured"]]
            n = max(len(caught), 1)
            entry["box_strike_rate_of_captures"] = sum(bool(r["box_strike"]) for r in caught) / n
            entry["upright_rate_of_captures"] = sum(
                r["max_tilt_after_touchdown_rad"] is not None
                and r["max_tilt_after_touchdown_rad"] < UPRIGHT_RAD for r in caught) / n
            entry["latched_rate"] = float(np.mean([bool(r["latched"]) for r in mine]))
        if "crashed" in mine[0]:  # Landing-v1 and take-off: the UAV touched the ground
            entry["crash_rate"] = float(np.mean([bool(r["crashed"]) for r in mine]))
        for metric in metrics:
            vals = np.array([np.nan if r.get(metric) is None else r[metric] for r in mine],
                            dtype=float)
            entry[metric] = stats(vals)
        out[name] = entry
    return {"policies": out}


#: relative intercept-oracle difference below which no gap closure is reported
GAP_TOLERANCE = 0.01


def _p95(entry: dict[str, Any], metric: str) -> float:
    v = entry[metric]["p95"]
    return float("nan") if v is None else float(v)


def compare(summary: dict[str, Any], env: str) -> dict[str, Any]:
    """How every policy stands against the baselines, per suite and named scenario.

    Landing: the p95 ``peak_reaction_force_N`` over each baseline's (``vs_uncontrolled``,
    ``vs_intercept``, ``vs_kalman``, ``vs_oracle``, ``vs_hindsight``: ratios), the gap closed
    towards the oracle, ``(intercept - policy) / (intercept - oracle)`` (1: at the oracle;
    0.5: half the gap; ``None`` where the intercept is within ``GAP_TOLERANCE`` of the
    oracle: no gap to close), and for ``kalman`` the headroom ``headroom_p95_N``, its p95
    force less hindsight's.
    Take-off: the mean return relative to the optimiser's, ``(policy - optimizer) /
    |optimizer|`` (the objective gap; negative: worse), and the decision cost ratio.
    Only baselines that were evaluated appear.
    """
    out: dict[str, Any] = {}
    groups = {**{s: v for s, v in summary["suites"].items()},
              **{f"scenario:{k}": v for k, v in summary.get("scenarios", {}).items()}}
    for group, entry in groups.items():
        pol = entry["policies"]
        res: dict[str, Any] = {}
        for name, e in pol.items():
            row: dict[str, float | None] = {}
            if env.startswith("landing"):
                f = _p95(e, "peak_reaction_force_N")
                for base in ("uncontrolled", "intercept", "kalman", "oracle", "hindsight"):
                    if base in pol and base != name:
                        row[f"force_p95_vs_{base}"] = f / _p95(pol[base], "peak_reaction_force_N")
                if "intercept" in pol and "oracle" in pol and name not in ("intercept", "oracle"):
                    fi = _p95(pol["intercept"], "peak_reaction_force_N")
                    fo = _p95(pol["oracle"], "peak_reaction_force_N")
                    row["force_p95_gap_closed"] = (fi - f) / (fi - fo) \
                        if abs(fi - fo) > GAP_TOLERANCE * abs(fo) else None
                if name == "kalman" and "hindsight" in pol:  # what cart-only control has left
                    row["headroom_p95_N"] = f - _p95(pol["hindsight"], "peak_reaction_force_N")
            elif "optimizer" in pol and name != "optimizer":
                r, ro = e["return"]["mean"], pol["optimizer"]["return"]["mean"]
                if r is not None and ro:
                    row["objective_gap"] = (r - ro) / abs(ro)
                ct, co = e["decision_time_s"]["mean"], pol["optimizer"]["decision_time_s"]["mean"]
                row["cost_ratio"] = co / ct if ct and co is not None else None
            res[name] = {k: (None if v is None or v != v else float(v)) for k, v in row.items()}
        out[group] = res
    return out


#: the gap table's columns (docs/agents.md, "The gap table"), in this order where evaluated
GAP_POLICIES = ("uncontrolled", "intercept", "kalman", "oracle", "hindsight")


def gap_table(summary: dict[str, Any]) -> list[str]:
    """Markdown of the gap table (docs/agents.md, "The gap table").

    Per suite and named scenario, for every evaluated policy of :data:`GAP_POLICIES`:
    capture and success rate, p95 peak platform force and p95 along-track touchdown speed;
    and the headroom ``kalman - hindsight`` (p95 force).
    """
    groups = {**summary["suites"], **summary.get("scenarios", {})}
    names = [p for p in GAP_POLICIES if any(p in g["policies"] for g in groups.values())]
    if len(names) < 2:
        return []
    lines = ["## The gap table", "", "capture / success [%], p95 peak force [N], p95 "
             "along-track touchdown speed [m/s]; headroom: kalman - hindsight, p95 force [N]",
             "", "| suite or scenario | " + " | ".join(names) + " | headroom |",
             "|---" * (len(names) + 2) + "|"]

    def cell(e: dict[str, Any] | None) -> str:
        if e is None:
            return ""
        f, v = e["peak_reaction_force_N"]["p95"], e["touchdown_rel_speed_along_mps"]["p95"]
        return (f"{100 * e.get('capture_rate', 0.0):.1f} / {100 * e['success_rate']:.1f}, "
                f"{'-' if f is None else f'{f:.1f}'}, {'-' if v is None else f'{v:.2f}'}")

    for group, entry in groups.items():
        pol = entry["policies"]
        room = ""
        if "kalman" in pol and "hindsight" in pol:
            gap = _p95(pol["kalman"], "peak_reaction_force_N") - _p95(
                pol["hindsight"], "peak_reaction_force_N")
            room = f"{gap:.1f}"
        lines.append(f"| {group} | " + " | ".join(cell(pol.get(p)) for p in names) +
                     f" | {room} |")
    lines.append("")
    return lines


def report(summary: dict[str, Any], suites: list[str], metrics: tuple[str, ...]) -> str:
    """Markdown: one table per suite, a row per policy."""
    show = [m for m in ("peak_reaction_force_N", "touchdown_rel_speed_along_mps",
                        "touchdown_offset_m", "touchdown_sink_rate_mps",
                        "touchdown_lateral_offset_m", "motor_energy_J",
                        "liftoff_distance_m", "peak_load_factor", "return", "task_return",
                        "decision_time_s") if m in metrics]
    lines = ["# Evaluation", ""]
    for suite in suites:
        pol = summary["suites"][suite]["policies"]
        lines += [f"## {suite}", "", "| policy | episodes | success | capture | " +
                  " | ".join(f"{m} p95" for m in show) + " |",
                  "|---" * (4 + len(show)) + "|"]
        for name, e in pol.items():
            cap = e.get("capture_rate")
            cells = [name, str(e["episodes"]), f"{e['success_rate']:.3f}",
                     "" if cap is None else f"{cap:.3f}"]
            for m in show:
                p95 = e[m]["p95"]
                cells.append("" if p95 is None else f"{p95:.4g}")
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    scen = summary.get("scenarios", {})
    if scen and "peak_reaction_force_N" in metrics:
        lines += ["## Per named scenario", "",
                  "| scenario | policy | episodes | capture | peak_reaction_force_N p95 | "
                  "touchdown_rel_speed_along_mps p95 |", "|---" * 6 + "|"]
        for k, entry in scen.items():
            for name, e in entry["policies"].items():
                cells = [k, name, str(e["episodes"]), f"{e.get('capture_rate', 0.0):.3f}"]
                for m in ("peak_reaction_force_N", "touchdown_rel_speed_along_mps"):
                    cells.append("" if e[m]["p95"] is None else f"{e[m]['p95']:.4g}")
                lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    lines += gap_table(summary)
    comp = summary.get("comparison", {})
    keys = list(dict.fromkeys(k for res in comp.values() for row in res.values() for k in row))
    if keys:
        lines += ["## Against the baselines", "",
                  "| suite or scenario | policy | " + " | ".join(keys) + " |",
                  "|---" * (2 + len(keys)) + "|"]
        for group, res in comp.items():
            for name, row in res.items():
                if row:
                    cells = [group, name] + ["" if row.get(k) is None else f"{row[k]:.3f}"
                                             for k in keys]
                    lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(prog="python -m evaluation.evaluate",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--env", required=True, choices=sorted(ENV_IDS))
    ap.add_argument("--policies", required=True, help="comma-separated policies")
    ap.add_argument("--suite", required=True, help="suite, scenario or random:SEED:N "
                    "(comma-separated for several)")
    ap.add_argument("--episodes-per-scenario", type=int, default=None,
                    help="episodes per named scenario (default 10); a random:SEED:N suite is "
                    "always its N draws, one episode each")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--record", action="store_true",
                    help="save every episode's trajectory as DIR/traj/POLICY/SCENARIO_SEED"
                    ".traj.npz (docs/replay.md)")
    args = ap.parse_args(argv)
    policies = [p.strip() for p in args.policies.split(",") if p.strip()]
    suites = [s.strip() for s in args.suite.split(",") if s.strip()]
    if not policies:
        ap.error("--policies is empty")
    if args.episodes_per_scenario is not None and args.episodes_per_scenario < 1:
        ap.error(f"--episodes-per-scenario = {args.episodes_per_scenario} is not allowed: >= 1")
    from agents.model_files import ModelFileError
    from agents.policies import PolicyError
    from envs.config import ConfigError

    if any(p.endswith(".zip") or p.startswith("pretrained:") for p in policies):
        import torch

        # one thread, as in training: the same inference from run to run, and no OpenMP
        # team spinning beside the physics kernel's threads
        torch.set_num_threads(1)
    landing = args.env.startswith("landing")
    metrics = TAKEOFF_METRICS if not landing else LANDING_METRICS \
        if ENV_IDS[args.env].endswith("v0") else (*LANDING_METRICS, *LANDING_V1_METRICS)
    rows: list[dict[str, Any]] = []
    histories: dict[tuple[str, str], Any] = {}
    t0 = time.perf_counter()
    try:
        for suite in suites:
            eps = 1 if is_draws(suite) else (args.episodes_per_scenario or 10)
            for p in policies:
                t1 = time.perf_counter()
                rec = args.out / "traj" / slug(p) if args.record else None
                if landing and p == "hindsight":
                    r, h, found = run_hindsight(suite, eps, args.seed, history=True,
                                                record=rec, version=ENV_IDS[args.env][-2:])
                    histories[(p, suite)] = (r, h)
                    write_json(args.out / f"hindsight_{slug(suite)}.json", found)
                elif landing:
                    r, h = run_landing(p, suite, eps, args.seed, history=True, record=rec,
                                       version=ENV_IDS[args.env][-2:])
                    histories[(p, suite)] = (r, h)
                else:
                    r = run_takeoff(p, suite, eps, args.seed, record=rec)
                rows += r
                print(f"{suite:>16} {p:>24}: {len(r)} episodes in "
                      f"{time.perf_counter() - t1:.1f} s", flush=True)
    except (PolicyError, ConfigError, ModelFileError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    summary = summarise(rows, metrics)
    summary["suites"] = {s: summarise([r for r in rows if r["suite"] == s], metrics)
                         for s in suites}
    named = [r for r in rows if not is_draws(r["suite"])]
    summary["scenarios"] = {k: summarise([r for r in named if r["scenario"] == k], metrics)
                            for k in dict.fromkeys(r["scenario"] for r in named)}
    summary["comparison"] = compare(summary, args.env)
    out = args.out
    cols = list(rows[0])
    write_csv(out / "episodes.csv", cols, ([r[c] for c in cols] for r in rows))
    write_json(out / "summary.json", summary)
    text = report(summary, suites, metrics)
    atomic_write(out / "report.md", lambda fh: fh.write(text + "\n"))
    from evaluation import figures, plots

    if landing:
        figures.evaluation_figures(histories, out)
        plots.touchdown_figures(rows, out)
    else:
        plots.takeoff_figures(rows, out)
    print(text)
    print(f"wrote {out}/episodes.csv, summary.json, report.md and plots in "
          f"{time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
