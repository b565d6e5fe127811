"""Figures like the papers' (matplotlib, no display needed)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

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
