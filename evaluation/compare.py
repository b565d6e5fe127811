"""Compare learned policies over their training seeds with the baselines, with rliable.

``python -m evaluation.compare --env landing --suite random:2026:200,degraded
--runs NAME=PATH[,PATH...] [--runs ...] [--baselines kalman,intercept,hindsight]
[--reference kalman] [--floor hindsight] [--model best|final] [--episodes-per-scenario K]
[--seed S] [--reps R] --out DIR``

A ``--runs`` group is one configuration trained over several seeds: each PATH a run folder
(its ``best_model.zip``, or ``final_model.zip`` with ``--model final``), a saved model
(``.zip``), an exported ``onnx:FILE``, or a glob of those (``'runs/landing_ppo/seed*'``).
Every run and every baseline plays the same episodes (``evaluation.evaluate``'s seeds:
copy ``j`` of a suite with seed ``S + j``). A baseline is one deterministic run.

Per suite, and per named scenario of a named suite, every run gets its headline scores,
as ``evaluate``'s tables compute them over that group's episodes: landing, the p95 peak
platform force over the captured UAVs, the capture rate and the success rate; take-off,
the mean return, the success rate and the crash rate. Over a group's runs, with rliable
(Agarwal et al. 2021; ``rly.get_interval_estimates``, stratified bootstrap over the runs,
``--reps`` resamples, a fixed generator: the same command writes the same numbers):

- the interquartile mean (IQM) of every headline score with its 95 % interval;
- the probability of improvement over ``--reference`` (landing: a lower p95 force;
  take-off: a higher mean return), ``P(X > Y)`` with its interval; take-off also the
  objective gap ``(R_run - R_ref) / |R_ref|`` of the mean return, its IQM and interval;
- with ``--floor`` (landing: ``hindsight``), the share of the reference's gap to the floor
  that the group closes, ``(F_ref - F_run) / (F_ref - F_floor)`` per run, its IQM and
  interval, and the headroom ``F_ref - F_floor`` beside it;
- the performance profile of the peak force (landing): the fraction of landings whose
  peak force is at most tau (a UAV not caught never counts), over tau, with its interval
  (every episode a task, the runs resampled within it).

Writes ``DIR/episodes.csv`` (every episode of every run: ``group``, ``run``, ``model``),
``DIR/compare.json`` (every number above), ``DIR/report.md`` (the tables) and figures
``DIR/intervals_SUITE.png``, ``DIR/profile_SUITE.png`` (landing).
"""

from __future__ import annotations

import argparse
import glob
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.rollout import ENV_IDS, run_landing, run_takeoff, slug
from envs.scenarios import is_draws
from evaluation.io import atomic_write, write_csv, write_json

FORCE = "peak_reaction_force_N"
#: headline scores: name -> (higher is better, label)
LANDING_SCORES = {"force_p95_N": (False, "p95 peak force [N]"),
                  "capture_rate": (True, "capture [%]"),
                  "success_rate": (True, "success [%]")}
TAKEOFF_SCORES = {"return_mean": (True, "mean return"),
                  "success_rate": (True, "success [%]"),
                  "crash_rate": (False, "crash [%]")}
RATES = ("capture_rate", "success_rate", "crash_rate")


class CompareError(ValueError):
    """A ``--runs`` group or option that cannot be used (names it)."""


def run_models(text: str, model: str) -> tuple[str, list[str]]:
    """``NAME=PATH[,PATH...]`` -> the group's name and its model specs, in a stable order."""
    name, sep, paths = text.partition("=")
    if not sep or not name or not paths:
        raise CompareError(f"--runs {text!r} is not allowed: give NAME=PATH[,PATH...], e.g. "
                           "ppo='runs/landing_ppo/seed*'")
    specs: list[str] = []
    for item in paths.split(","):
        item = item.strip()
        if item.startswith(("onnx:", "pretrained:")):
            specs.append(item)
            continue
        hits = sorted(glob.glob(item)) if glob.has_magic(item) else [item]
        if not hits:
            raise CompareError(f"--runs {name}: {item!r} matches nothing")
        for hit in hits:
            p = Path(hit)
            if p.is_dir():
                z = p / f"{model}_model.zip"
                if not z.is_file():
                    raise CompareError(f"--runs {name}: run folder {hit!r} has no "
                                       f"{z.name} (not finished, or not a run folder)")
                specs.append(str(z))
            elif p.suffix == ".zip" and p.is_file():
                specs.append(str(p))
            else:
                raise CompareError(f"--runs {name}: {hit!r} is neither a run folder nor a "
                                   "saved model (.zip)")
    if len(set(specs)) != len(specs):
        raise CompareError(f"--runs {name}: a model is listed twice: {specs}")
    return name, specs


def scores_of(rows: list[dict[str, Any]], landing: bool) -> dict[str, float]:
    """One run's headline scores over ``rows`` (as ``evaluate``'s tables)."""
    if landing:
        caught = [r[FORCE] for r in rows if r["captured"] and r[FORCE] is not None]
        return {"force_p95_N": float(np.percentile(caught, 95)) if caught else float("nan"),
                "capture_rate": float(np.mean([bool(r["captured"]) for r in rows])),
                "success_rate": float(np.mean([bool(r["success"]) for r in rows]))}
    return {"return_mean": float(np.mean([r["return"] for r in rows])),
            "success_rate": float(np.mean([bool(r["success"]) for r in rows])),
            "crash_rate": float(np.mean([bool(r.get("crashed")) for r in rows]))}


def _bootstraps() -> tuple[type, type]:
    """The stratified bootstraps of rliable, drawing from their own seeded generator.

    rliable 1.2 accepts ``random_state`` and passes it to arch, but draws its resampling
    indices from NumPy's global generator (``np.random.choice`` in ``update_indices`` and
    ``_get_indices``), so its intervals change from call to call. These subclasses draw the
    same indices from the bootstrap's own generator (arch's ``generator``, the
    ``RandomState`` given), so that one command writes the same numbers every time.
    """
    from rliable import library as lib

    class Stratified(lib.StratifiedBootstrap):
        def update_indices(self) -> tuple[np.ndarray, ...]:
            idx = self.generator.choice(self._num_items, self._args_shape, replace=True)
            return (idx, *self._strata_indices)

    class StratifiedIndependent(lib.StratifiedIndependentBootstrap):
        def _get_indices(self, num_runs: int, array_shape: tuple[int, ...],
                         strata_indices: list[np.ndarray]) -> tuple[np.ndarray, ...]:
            return (self.generator.choice(num_runs, array_shape, replace=True),
                    *strata_indices)

    return Stratified, StratifiedIndependent


def _interval(score_dict: dict[str, Any], func: Any, reps: int, seed: int
              ) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """``rly.get_interval_estimates`` (percentile, 95 %, over runs), seeded (see above)."""
    import warnings

    stratified, independent = _bootstraps()
    points, cis = {}, {}
    with warnings.catch_warnings():
        # arch 7 warns that ``random_state`` will become ``generator`` (rliable's pin: arch<8)
        warnings.filterwarnings("ignore", "random_state is deprecated", FutureWarning)
        for key, scores in score_dict.items():
            rs = np.random.RandomState(seed)
            if isinstance(scores, np.ndarray):
                bs = stratified(scores, random_state=rs)
                points[key] = func(scores)
            else:
                bs = independent(*scores, random_state=rs)
                points[key] = func(*scores)
            cis[key] = bs.conf_int(func, reps=reps, size=0.95, method="percentile")
    return points, cis


def iqm_interval(values: np.ndarray, reps: int, seed: int) -> dict[str, float]:
    """IQM of one score over runs with its 95 % stratified-bootstrap interval."""
    from rliable import metrics

    v = np.asarray(values, float)
    if not np.all(np.isfinite(v)):
        return {"iqm": float("nan"), "lo": float("nan"), "hi": float("nan")}
    point, ci = _interval({"x": v[:, None]}, lambda x: np.array([metrics.aggregate_iqm(x)]),
                          reps, seed)
    return {"iqm": float(point["x"][0]), "lo": float(ci["x"][0, 0]),
            "hi": float(ci["x"][1, 0])}


def improvement(x: np.ndarray, y: np.ndarray, reps: int, seed: int) -> dict[str, float]:
    """P(X > Y) over runs (rliable's probability of improvement) with its interval."""
    from rliable import metrics

    x, y = np.asarray(x, float)[:, None], np.asarray(y, float)[:, None]
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        return {"p": float("nan"), "lo": float("nan"), "hi": float("nan")}
    point, ci = _interval({"x,y": (x, y)}, metrics.probability_of_improvement, reps, seed)
    lo, hi = np.ravel(ci["x,y"])
    return {"p": float(np.squeeze(point["x,y"])), "lo": float(lo), "hi": float(hi)}


def profile(forces: np.ndarray, taus: np.ndarray, reps: int, seed: int
            ) -> dict[str, list[float]]:
    """The fraction of landings with peak force <= tau, runs x episodes, with its interval.

    ``forces``: ``(runs, episodes)``, ``inf`` for a UAV not caught. Every episode is a task;
    the stratified bootstrap resamples the runs within each.
    """
    def frac(x: np.ndarray) -> np.ndarray:
        return np.mean(x.reshape(-1, 1) <= taus, axis=0)

    point, ci = _interval({"x": forces}, frac, reps, seed)
    return {"tau_N": taus.tolist(), "fraction": point["x"].tolist(),
            "lo": ci["x"][0].tolist(), "hi": ci["x"][1].tolist()}


def evaluate_groups(groups: dict[str, list[str]], suites: list[str], landing: bool,
                    version: str, episodes: int | None, seed: int) -> list[dict[str, Any]]:
    """Every episode of every run of every group on every suite (rows with group/run)."""
    from agents.hindsight import run_hindsight

    rows: list[dict[str, Any]] = []
    for suite in suites:
        eps = 1 if is_draws(suite) else (episodes or 10)
        for group, specs in groups.items():
            for i, spec in enumerate(specs):
                t0 = time.perf_counter()
                if landing and spec == "hindsight":
                    r, _, _ = run_hindsight(suite, eps, seed, version=version)
                elif landing:
                    r, _ = run_landing(spec, suite, eps, seed, version=version)
                else:
                    r = run_takeoff(spec, suite, eps, seed)
                for row in r:
                    row["policy"] = group
                rows += [{"group": group, "run": i, "model": spec, **row} for row in r]
                print(f"{suite:>16} {group:>16} run {i}: {len(r)} episodes in "
                      f"{time.perf_counter() - t0:.1f} s", flush=True)
    return rows


def analyse(rows: list[dict[str, Any]], groups: dict[str, list[str]], suites: list[str],
            landing: bool, reference: str | None, floor: str | None, reps: int,
            seed: int = 0) -> dict[str, Any]:
    """The statistics of the module docstring, per suite and named scenario."""
    score_names = LANDING_SCORES if landing else TAKEOFF_SCORES
    out: dict[str, Any] = {"reps": reps, "bootstrap_seed": seed, "groups": groups,
                           "reference": reference, "floor": floor, "suites": {}}
    for s_i, suite in enumerate(suites):
        mine = [r for r in rows if r["suite"] == suite]
        parts = {suite: mine}
        if not is_draws(suite):
            for sc in dict.fromkeys(r["scenario"] for r in mine):
                parts[f"{suite}/{sc}"] = [r for r in mine if r["scenario"] == sc]
        for p_i, (part, prow) in enumerate(parts.items()):
            base = seed + 1000 * s_i + 50 * p_i
            per_run = {g: [scores_of([r for r in prow if r["group"] == g and r["run"] == i],
                                     landing) for i in range(len(specs))]
                       for g, specs in groups.items()}
            entry: dict[str, Any] = {}
            for g_i, (g, runs) in enumerate(per_run.items()):
                e: dict[str, Any] = {"runs": len(runs)}
                for k_i, k in enumerate(score_names):
                    vals = np.array([r[k] for r in runs])
                    e[k] = {"per_run": vals.tolist(),
                            **iqm_interval(vals, reps, base + 7 * g_i + k_i)}
                if reference is not None and g != reference:
                    key = "force_p95_N" if landing else "return_mean"
                    sign = -1.0 if landing else 1.0
                    x = sign * np.array([r[key] for r in runs])
                    y = sign * np.array([r[key] for r in per_run[reference]])
                    e["improvement_over_reference"] = improvement(x, y, reps, base + 7 * g_i + 5)
                if not landing and reference is not None and g != reference:
                    r_ref = float(np.mean([r["return_mean"] for r in per_run[reference]]))
                    gap = np.array([(r["return_mean"] - r_ref) / abs(r_ref) if r_ref
                                    else np.nan for r in runs])
                    e["objective_gap"] = {"per_run": gap.tolist(),
                                          **iqm_interval(gap, reps, base + 7 * g_i + 6)}
                if landing and floor is not None and reference is not None \
                        and g not in (reference, floor):
                    f_ref = float(np.mean([r["force_p95_N"] for r in per_run[reference]]))
                    f_floor = float(np.mean([r["force_p95_N"] for r in per_run[floor]]))
                    room = f_ref - f_floor
                    closed = np.array([(f_ref - r["force_p95_N"]) / room if room > 0
                                       else np.nan for r in runs])
                    e["gap_closed"] = {"headroom_N": room,
                                       "headroom_share": room / f_ref if f_ref else None,
                                       "per_run": closed.tolist(),
                                       **iqm_interval(closed, reps, base + 7 * g_i + 6)}
                entry[g] = e
            if landing and part == suite:  # the profile: per suite
                forces = {g: np.array([[np.inf if not r["captured"] or r[FORCE] is None
                                        else r[FORCE] for r in prow
                                        if r["group"] == g and r["run"] == i]
                                       for i in range(len(groups[g]))]) for g in groups}
                finite = np.concatenate([f[np.isfinite(f)] for f in forces.values()])
                top = float(np.percentile(finite, 99)) * 1.05 if finite.size else 1.0
                taus = np.linspace(0.0, top, 61)
                for g_i, g in enumerate(groups):
                    entry[g]["profile"] = profile(forces[g], taus, reps, base + 7 * g_i + 4)
            out["suites"][part] = entry
    return out


def _fmt(e: dict[str, float], rate: bool, digits: int = 1) -> str:
    k = 100.0 if rate else 1.0
    if e.get("iqm") is None or e["iqm"] != e["iqm"]:
        return "-"
    if e["lo"] == e["hi"]:
        return f"{k * e['iqm']:.{digits}f}"
    return f"{k * e['iqm']:.{digits}f} [{k * e['lo']:.{digits}f}, {k * e['hi']:.{digits}f}]"


def report(result: dict[str, Any], landing: bool) -> str:
    """Markdown: one table per suite (and its scenarios' p95 force)."""
    names = LANDING_SCORES if landing else TAKEOFF_SCORES
    ref, floor = result["reference"], result["floor"]
    lines = ["# Comparison over training seeds (rliable)", "",
             f"IQM over each group's runs with 95 % stratified-bootstrap intervals "
             f"({result['reps']} resamples); a baseline is one run. Reference: {ref}"
             + (f"; floor: {floor}." if floor else "."), ""]
    for part, entry in result["suites"].items():
        if "/" in part:
            continue
        lines += [f"## {part}", ""]
        head = ["policy", "runs", *(names[k][1] for k in names)]
        if ref:
            head.append("P(better than " + ref + ")")
        if floor:
            head.append(f"gap {ref} - {floor} closed [%]")
        if ref and not landing:
            head.append(f"objective gap to {ref} [%]")
        lines += ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
        for g, e in entry.items():
            cells = [g, str(e["runs"]), *(_fmt(e[k], k in RATES, 1 if landing or k in RATES
                                               else 4) for k in names)]
            if ref:
                p = e.get("improvement_over_reference")
                cells.append("-" if p is None else
                             f"{p['p']:.2f} [{p['lo']:.2f}, {p['hi']:.2f}]")
            if floor:
                c = e.get("gap_closed")
                cells.append("-" if c is None else
                             f"{_fmt(c, True)} of {c['headroom_N']:.1f} N")
            if ref and not landing:
                o = e.get("objective_gap")
                cells.append("-" if o is None else _fmt(o, True, 2))
            lines.append("| " + " | ".join(cells) + " |")
        scen = {p.split("/", 1)[1]: v for p, v in result["suites"].items()
                if p.startswith(part + "/")}
        if scen:
            key = "force_p95_N" if landing else "return_mean"
            groups = list(entry)
            lines += ["", f"{names[key][1]} per scenario (IQM [95 % interval]):", "",
                      "| scenario | " + " | ".join(groups) + " |",
                      "|---" * (len(groups) + 1) + "|"]
            for sc, v in scen.items():
                lines.append(f"| {sc} | " + " | ".join(_fmt(v[g][key], False)
                                                       for g in groups) + " |")
        lines.append("")
    return "\n".join(lines)


def figures(result: dict[str, Any], out: Path, landing: bool) -> list[Path]:
    """Interval plots of the headline scores and the force's performance profiles."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from evaluation.figures import save_tight

    names = LANDING_SCORES if landing else TAKEOFF_SCORES
    written = []
    for part, entry in result["suites"].items():
        if "/" in part:
            continue
        groups = list(entry)
        fig, axes = plt.subplots(1, len(names), figsize=(4 * len(names), 0.5 * len(groups) + 1.5))
        for ax, k in zip(axes, names, strict=True):
            scale = 100.0 if k in RATES else 1.0
            for y, g in enumerate(groups):
                e = entry[g][k]
                if e["iqm"] != e["iqm"]:
                    continue
                ax.plot([scale * e["lo"], scale * e["hi"]], [y, y], lw=6, alpha=0.5,
                        color=f"C{y}")
                ax.plot([scale * e["iqm"]], [y], "k|", ms=14)
            ax.set_yticks(range(len(groups)), groups if ax is axes[0] else [""] * len(groups))
            ax.set_title(names[k][1] + " (IQM)", fontsize=10)
            ax.grid(axis="x", alpha=0.3)
        fig.suptitle(part, fontsize=11)
        written.append(save_tight(fig, out / f"intervals_{slug(part)}.png"))
        plt.close(fig)
        if landing and all("profile" in entry[g] for g in groups):
            fig, ax = plt.subplots(figsize=(6.5, 4.2))
            for y, g in enumerate(groups):
                p = entry[g]["profile"]
                ax.plot(p["tau_N"], p["fraction"], color=f"C{y}", label=g)
                ax.fill_between(p["tau_N"], p["lo"], p["hi"], color=f"C{y}", alpha=0.2)
            ax.set_xlabel("peak platform force tau [N]")
            ax.set_ylabel("fraction of landings with peak force <= tau")
            ax.set_title(f"{part}: performance profiles (a miss never counts)", fontsize=10)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            written.append(save_tight(fig, out / f"profile_{slug(part)}.png"))
            plt.close(fig)
    return written


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point (module docstring); exit 2 on bad input."""
    ap = argparse.ArgumentParser(prog="python -m evaluation.compare",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="landing", choices=sorted(ENV_IDS))
    ap.add_argument("--suite", required=True, help="suites, comma-separated")
    ap.add_argument("--runs", action="append", default=[], metavar="NAME=PATH[,PATH...]",
                    help="a group of runs (one per training seed): run folders, .zip models "
                    "or globs; repeatable")
    ap.add_argument("--baselines", default="",
                    help="baselines (one deterministic run each), comma-separated")
    ap.add_argument("--reference", help="the policy to beat (default: kalman for landing, "
                    "optimizer for take-off, where among the baselines)")
    ap.add_argument("--floor", help="landing: the force floor whose gap to the reference a "
                    "group closes (e.g. hindsight, among the baselines)")
    ap.add_argument("--model", choices=("best", "final"), default="best",
                    help="which model of a run folder (default %(default)s)")
    ap.add_argument("--episodes-per-scenario", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--reps", type=int, default=2000, help="bootstrap resamples")
    ap.add_argument("--out", required=True, type=Path)
    args = ap.parse_args(argv)
    landing = args.env.startswith("landing")
    suites = [s.strip() for s in args.suite.split(",") if s.strip()]
    baselines = [b.strip() for b in args.baselines.split(",") if b.strip()]
    if not suites:
        ap.error("--suite is empty")
    if args.reps < 100:
        ap.error(f"--reps = {args.reps} is not allowed: at least 100 resamples")
    if args.episodes_per_scenario is not None and args.episodes_per_scenario < 1:
        ap.error(f"--episodes-per-scenario = {args.episodes_per_scenario} is not allowed: >= 1")
    from agents.model_files import ModelFileError
    from agents.policies import PolicyError
    from envs.config import ConfigError

    try:
        groups: dict[str, list[str]] = {}
        for text in args.runs:
            name, specs = run_models(text, args.model)
            if name in groups or name in baselines:
                raise CompareError(f"--runs {name}: the name is used twice")
            groups[name] = specs
        for b in baselines:
            groups[b] = [b]
        if not args.runs:
            raise CompareError("--runs is required: at least one group of runs")
        reference = args.reference or next(
            (b for b in (("kalman",) if landing else ("optimizer",)) if b in baselines), None)
        if reference is not None and reference not in groups:
            raise CompareError(f"--reference {reference!r} is not allowed: it must be one of "
                               f"the groups or baselines {list(groups)}")
        if args.floor is not None and (not landing or args.floor not in baselines
                                       or reference is None):
            raise CompareError(f"--floor {args.floor!r} is not allowed: a landing baseline "
                               f"among --baselines {baselines}, with a reference")
        import torch

        torch.set_num_threads(1)
        t0 = time.perf_counter()
        rows = evaluate_groups(groups, suites, landing, ENV_IDS[args.env][-2:],
                               args.episodes_per_scenario, args.seed)
    except (CompareError, PolicyError, ConfigError, ModelFileError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    result = analyse(rows, groups, suites, landing, reference, args.floor, args.reps)
    out = args.out
    cols = list(dict.fromkeys(k for r in rows for k in r))
    write_csv(out / "episodes.csv", cols, ([r.get(c) for c in cols] for r in rows))
    write_json(out / "compare.json", result)
    text = report(result, landing)
    atomic_write(out / "report.md", lambda fh: fh.write(text + "\n"))
    figures(result, out, landing)
    print(text)
    print(f"wrote {out}/episodes.csv, compare.json, report.md and figures in "
          f"{time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
