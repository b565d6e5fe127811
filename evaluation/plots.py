"""Figures of evaluation metrics and training runs (matplotlib, no display needed).

The figures of recorded episodes, the papers' included, are in :mod:`evaluation.figures`;
here: touchdown distributions and take-off results of an evaluation (from its rows), and
``python -m evaluation.plots learning-curves`` (from a training run's logs).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from evaluation.figures import save_tight, tight_figure


def touchdown_figures(rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """A landing evaluation's ``touchdown_SUITE.png``: touchdown speed and offset, per policy."""
    out, written = Path(out), []
    for suite in dict.fromkeys(r["suite"] for r in rows):
        fig, axes = tight_figure((9.6, 3.8), 1, 2)
        for p in dict.fromkeys(r["policy"] for r in rows if r["suite"] == suite):
            mine = [r for r in rows if r["suite"] == suite and r["policy"] == p]
            sp = np.array([r["touchdown_rel_speed_along_mps"] for r in mine], dtype=float)
            off = np.array([r["touchdown_offset_m"] for r in mine], dtype=float)
            axes[0].hist(sp[np.isfinite(sp)], bins=20, alpha=0.5, label=p)
            axes[1].hist(off[np.isfinite(off)], bins=20, alpha=0.5, label=p)
        axes[0].set_xlabel("touchdown along-track relative speed [m/s]")
        axes[1].set_xlabel("touchdown offset from the cart's centre of mass [m]")
        for a in axes:
            a.set_ylabel("episodes")
        axes[0].legend()
        fig.suptitle(suite)
        written.append(save_tight(fig, out / f"touchdown_{suite.replace(':', '_')}.png"))
    return written


def takeoff_figures(rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """Take-off evaluation: run to lift-off against the context, per policy."""
    fig, ax = tight_figure((6.4, 4.0))
    for p in dict.fromkeys(r["policy"] for r in rows):
        mine = [r for r in rows if r["policy"] == p]
        ax.scatter([r["return"] for r in mine], [r["liftoff_distance_m"] or float("nan")
                                                 for r in mine], s=10, label=p)
    ax.set(xlabel="return", ylabel="run to lift-off [m]")
    ax.legend()
    return [save_tight(fig, Path(out) / "takeoff.png")]


def read_scalars(run: Path, tags: tuple[str, ...]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``tag -> (steps, values)`` from a run folder's tensorboard logs (all event files)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out: dict[str, dict[int, float]] = {t: {} for t in tags}
    for f in sorted(Path(run).rglob("events.out.tfevents.*")):
        ea = EventAccumulator(str(f), size_guidance={"scalars": 0})
        ea.Reload()
        for t in tags:
            if t in ea.Tags().get("scalars", []):
                out[t].update({e.step: e.value for e in ea.Scalars(t)})
    return {t: (np.array(sorted(v)), np.array([v[k] for k in sorted(v)])) for t, v in out.items()}


def learning_curves(runs: Mapping[str, Path], out: Path,
                    reference: Mapping[str, float] | None = None) -> Path:
    """Each run's periodic evaluation over training steps: return, and capture rate.

    The return is ``eval/task_return`` where the run logged it (landing: without the
    shaping terms), else ``eval/return``; ``reference`` draws horizontal lines (a
    baseline's value) on the return panel.
    """
    tags = ("eval/task_return", "eval/return", "eval/capture_rate", "eval/success_rate")
    fig, axes = tight_figure((11, 3.8), 1, 2)
    for label, run in runs.items():
        sc = read_scalars(Path(run), tags)
        task = sc["eval/task_return"][0].size > 0
        steps, ret = sc["eval/task_return"] if task else sc["eval/return"]
        axes[0].plot(steps, ret, marker="o",
                     label=f"{label} ({'task return' if task else 'return'})")
        rate, name = (sc["eval/capture_rate"], "capture") if sc["eval/capture_rate"][0].size \
            else (sc["eval/success_rate"], "success")
        axes[1].plot(rate[0], rate[1], marker="o", label=f"{label} ({name})")
    styles = ("--", ":", "-.")
    for i, (label, value) in enumerate((reference or {}).items()):
        axes[0].axhline(value, color="k", ls=styles[i % len(styles)], lw=1, label=label)
    axes[0].set(xlabel="training steps", ylabel="evaluation mean return")
    axes[1].set(xlabel="training steps", ylabel="capture or success rate")
    for ax in axes:
        ax.legend(fontsize=7)
    return save_tight(fig, out)


def main(argv: list[str] | None = None) -> int:
    """``python -m evaluation.plots learning-curves LABEL=RUN_DIR ... --out FILE.png``."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m evaluation.plots")
    sub = ap.add_subparsers(dest="cmd", required=True)
    lc = sub.add_parser("learning-curves", help="evaluation curves of training runs")
    lc.add_argument("runs", nargs="+", help="LABEL=RUN_DIR")
    lc.add_argument("--reference", action="append", default=[], help="LABEL=VALUE")
    lc.add_argument("--out", required=True, type=Path)
    args = ap.parse_args(argv)
    runs: dict[str, Path] = {}
    for item in args.runs:
        label, sep, run = item.partition("=")
        if not sep or not Path(run).is_dir():
            ap.error(f"run {item!r} is not allowed: give LABEL=RUN_DIR with an existing folder")
        runs[label] = Path(run)
    refs: dict[str, float] = {}
    for item in args.reference:
        label, sep, value = item.partition("=")
        try:
            refs[label] = float(value)
        except ValueError:
            ap.error(f"--reference {item!r} is not allowed: give LABEL=NUMBER")
    print(learning_curves(runs, args.out, refs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
