"""Figures like the papers' (matplotlib, no display needed)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from evaluation.io import atomic_write  # noqa: E402


def _save(fig: Any, path: Path) -> None:
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110), mode="wb")
    plt.close(fig)


def paper_figures(cases: Mapping[str, Any], out: Path, title: str = "") -> list[Path]:
    """P2's take-off and landing figures and P1's heave check for one parameter set."""
    out = Path(out)
    written = []
    takeoff = {c: cases[c].history for c in ("sim1", "sim2", "sim3") if c in cases}
    if takeoff:
        panels = [
            ("takeoff_trajectory.png", "distance", "distance along the track [m]", "height",
             "height [m]"),
            ("takeoff_height.png", "t", "t [s]", "height", "height [m]"),
            ("takeoff_speed.png", "t", "t [s]", "speed", "UAV speed [m/s]"),
            ("takeoff_pitch.png", "t", "t [s]", "theta", "UAV pitch [rad]"),
            ("takeoff_alpha.png", "t", "t [s]", "alpha", "angle of attack [rad]"),
            ("takeoff_cart_pitch.png", "t", "t [s]", "cart_pitch", "cart pitch [rad]"),
        ]
        for name, xk, xl, yk, yl in panels:
            fig, ax = plt.subplots(figsize=(6.4, 4.0))
            for c, h in takeoff.items():
                lo = cases[c].results["liftoff_time_s"]
                ax.plot(h[xk], h[yk], label=f"{c} (lift-off {lo:.2f} s)")
            ax.set_xlabel(xl)
            ax.set_ylabel(yl)
            ax.set_title(f"take-off, {title}")
            ax.grid(alpha=0.3)
            ax.legend()
            _save(fig, out / name)
            written.append(out / name)
    if "landing" in cases:
        h = cases["landing"].history
        fig, axes = plt.subplots(3, 1, figsize=(6.4, 8.0), sharex=True)
        axes[0].plot(h["t"], h["altitude"], label="UAV reference point")
        axes[0].set_ylabel("altitude [m]")
        axes[1].plot(h["t"], h["speed"], label="UAV")
        axes[1].plot(h["t"], h["cart_speed"], label="cart")
        axes[1].set_ylabel("speed [m/s]")
        axes[2].plot(h["t"], h["reaction_force"])
        axes[2].set_ylabel("reaction force [N]")
        axes[2].set_xlabel("t [s]")
        for ax in axes:
            ax.grid(alpha=0.3)
        axes[1].legend()
        td = cases["landing"].results["touchdown_time_s"]
        axes[0].set_title(f"landing, {title}: touchdown at {td:.2f} s")
        _save(fig, out / "landing.png")
        written.append(out / "landing.png")
    if "vibration" in cases:
        h = cases["vibration"].history
        r = cases["vibration"].results
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        ax.plot(h["t"], 1e3 * h["gap_mean"])
        ax.axhline(r["gap_unloaded_mm"], ls="--", lw=0.8, color="k", label="unloaded equilibrium")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("levitation gap [mm]")
        ax.set_title(f"heave after unloading, {title}: period {1e3 * r['period_s']:.1f} ms")
        ax.grid(alpha=0.3)
        ax.legend()
        _save(fig, out / "vibration.png")
        written.append(out / "vibration.png")
    return written


def evaluation_figures(histories: Mapping[tuple[str, str], Any], out: Path) -> list[Path]:
    """Landing evaluation plots: force at touchdown, touchdown distributions, trajectories."""
    import numpy as np

    out = Path(out)
    written = []
    suites = list(dict.fromkeys(s for _, s in histories))
    for suite in suites:
        items = [(p, histories[(p, s)]) for p, s in histories if s == suite]
        tag = suite.replace(":", "_")
        # reaction force around touchdown, first episodes of each policy
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        for p, (rows, h) in items:
            for j in range(min(3, len(rows))):
                t_td = rows[j]["time_to_capture_s"]
                if t_td is None or t_td != t_td:
                    continue
                t = h["t"][:, j]
                keep = (t >= t_td - 0.1) & (t <= t_td + 0.5)
                ax.plot(t[keep] - t_td, h["force"][keep, j], lw=1,
                        label=p if j == 0 else None)
        ax.set_xlabel("time from first contact [s]")
        ax.set_ylabel("peak capture force per step [N]")
        ax.set_title(f"reaction force at touchdown, {suite}")
        ax.grid(alpha=0.3)
        ax.legend()
        _save(fig, out / f"force_{tag}.png")
        written.append(out / f"force_{tag}.png")
        # distributions of touchdown speed and offset
        fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.8))
        for p, (rows, _h) in items:
            sp = np.array([r["touchdown_rel_speed_along_mps"] for r in rows], dtype=float)
            off = np.array([r["touchdown_offset_m"] for r in rows], dtype=float)
            axes[0].hist(sp[np.isfinite(sp)], bins=20, alpha=0.5, label=p)
            axes[1].hist(off[np.isfinite(off)], bins=20, alpha=0.5, label=p)
        axes[0].set_xlabel("touchdown along-track relative speed [m/s]")
        axes[1].set_xlabel("touchdown offset from the cart's centre of mass [m]")
        for a in axes:
            a.set_ylabel("episodes")
            a.grid(alpha=0.3)
        axes[0].legend()
        fig.suptitle(suite)
        _save(fig, out / f"touchdown_{tag}.png")
        written.append(out / f"touchdown_{tag}.png")
        # trajectories of cart and UAV, first episode of each policy
        fig, axes = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
        for p, (_rows, h) in items:
            t = h["t"][:, 0]
            line = axes[0].plot(t, h["cart_x"][:, 0], label=f"{p}: cart")
            axes[0].plot(t, h["uav_x"][:, 0], ls="--", color=line[0].get_color(),
                         label=f"{p}: UAV")
            axes[1].plot(t, h["cart_speed"][:, 0], color=line[0].get_color(), label=p)
        axes[0].set_ylabel("along-track position [m]")
        axes[1].set_ylabel("cart speed [m/s]")
        axes[1].set_xlabel("t [s]")
        for a in axes:
            a.grid(alpha=0.3)
        axes[0].legend(fontsize=7)
        axes[0].set_title(f"first episode of {suite}")
        _save(fig, out / f"trajectories_{tag}.png")
        written.append(out / f"trajectories_{tag}.png")
    return written


def takeoff_figures(rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """Take-off evaluation: run to lift-off against the context, per policy."""
    out = Path(out)
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for p in dict.fromkeys(r["policy"] for r in rows):
        mine = [r for r in rows if r["policy"] == p]
        ax.scatter([r["return"] for r in mine], [r["liftoff_distance_m"] or float("nan")
                                                 for r in mine], s=10, label=p)
    ax.set_xlabel("return")
    ax.set_ylabel("run to lift-off [m]")
    ax.grid(alpha=0.3)
    ax.legend()
    _save(fig, out / "takeoff.png")
    return [out / "takeoff.png"]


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
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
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
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    _save(fig, Path(out))
    return Path(out)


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
