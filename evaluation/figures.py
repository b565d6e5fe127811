"""Figures of recorded episodes (``*.traj.npz``), like the papers' (matplotlib, Agg).

Every figure function takes ONE trajectory or SEVERAL (:class:`~envs.recording.Trajectory`
objects or paths of ``*.traj.npz`` files, ``docs/replay.md``), overlays them in the same
axes, one colour per trajectory, with a legend from ``meta.label`` (policies or cases
compared; earlier trajectories drawn wider, so identical curves stay visible), and returns
the :class:`~matplotlib.figure.Figure` (not registered with pyplot: nothing to close); with
``path`` it also saves it (atomically, :func:`evaluation.io.atomic_write`; the format from
the suffix). Vertical
lines in each trajectory's colour mark its lift-off (dash-dot) and touchdown (dotted) from
``meta.events``. The quantities are P2's: height is ``uav_height_m`` (the UAV's reference
point above where it sits on a cart resting on the rails, so that before lift-off it is the
cart's levitation gap), speeds are ground speeds, pitch is nose-up positive, angles in rad.

The figures (file names of :data:`FIGURES`, written by the command line):

``trajectory.png`` (:func:`trajectory_figure`)
    cart and UAV trajectories: a side view along the track (x against altitude above the
    rails, with the rails), a top view (x against y, the rails, as seen from above), and a
    side view relative to the cart around touchdown or lift-off with the cart and the UAV
    drawn at that instant (the parts of ``envs.scene``'s list, as the renderers draw them):
    P2's trajectory figures of the take-off (section 3.1) and landing (section 3.2)
    simulations.
``heights.png`` (:func:`heights_figure`)
    UAV height and the cart's mean levitation gap over time: P2's take-off height figure
    and the landing altitude history.
``speeds.png`` (:func:`speeds_figure`)
    UAV and cart speed over time: P2's speed figures (the cart follows, carries or brakes).
``pitch_aoa.png`` (:func:`pitch_aoa_figure`)
    UAV pitch, angle of attack and cart pitch over time: P2's pitch-angle, angle-of-attack
    and cart-pitch figures of the take-off cases.
``reaction_force.png`` (:func:`reaction_force_figure`)
    the capture element's force on the UAV around touchdown, magnitude and its three
    components in ``f`` (x along the track, y right, z down): P2's landing force figure.
``gaps.png`` (:func:`gaps_figure`)
    the four boxes' gaps above the rails over time, panels placed as seen from above
    (front to the right): the cart's heave and pitch vibration after touchdown or lift-off
    (P1's vibration check, P2's landing finding on off-centre touchdowns).

``python -m evaluation.figures FILE... --out DIR [--prefix P] [--only NAME ...]`` writes
``DIR/P<name>`` for every name of :data:`FIGURES` (or those given).
"""

from __future__ import annotations

import argparse
import os
import sys
import zipfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon
from scipy.spatial import ConvexHull

from envs.physics.frames import quat_to_matrix
from envs.recording import Trajectory, TrajectoryFormatError, load_trajectory
from envs.scene import drawn_parts
from evaluation.io import atomic_write

TrajectoryLike: TypeAlias = "Trajectory | str | os.PathLike[str]"
Trajectories: TypeAlias = "TrajectoryLike | Sequence[TrajectoryLike]"

#: colours of the trajectories in order (matplotlib's tab10)
COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22", "#17becf")
DPI = 110
#: reaction-force window around touchdown [s] (from, to)
FORCE_WINDOW_S = (-0.1, 0.6)
#: angle of attack is not drawn below this airspeed [m/s] (undefined at rest)
ALPHA_MIN_AIRSPEED_MPS = 2.0
#: box order of ``box_gaps_m`` (docs/replay.md)
BOX_NAMES = ("front right", "front left", "rear right", "rear left")
_RAIL_COLOUR = "#6b6e78"
_EVENT_STYLE = {"liftoff_time_s": ("-.", "lift-off"), "touchdown_time_s": (":", "touchdown")}


# ---- inputs -----------------------------------------------------------------------------
def load_trajectories(trajectories: Trajectories) -> list[tuple[Trajectory, str]]:
    """The trajectories with their legend labels, files read.

    Labels are ``meta.label`` (else the file's name, else ``trajectory N``); repeated labels
    get `` #2``, `` #3`` so that every legend entry names one trajectory. A missing or
    invalid file raises :class:`FileNotFoundError` / :class:`TrajectoryFormatError` naming
    the path.
    """
    items = [trajectories] if isinstance(trajectories, Trajectory | str | os.PathLike) \
        else list(trajectories)
    if not items:
        raise ValueError("no trajectories given: pass one or several Trajectory objects or "
                         "*.traj.npz paths")
    out: list[tuple[Trajectory, str]] = []
    for i, item in enumerate(items):
        if isinstance(item, Trajectory):
            traj, fallback = item, f"trajectory {i + 1}"
        elif isinstance(item, str | os.PathLike):
            traj, fallback = read_trajectory(item), Path(item).name.removesuffix(".traj.npz")
            if not traj.meta.get("label"):  # our own copy: keep the file's name as its label
                traj.meta["label"] = fallback
        else:
            raise TypeError(f"trajectory {i + 1} is a {type(item).__name__}: give a Trajectory "
                            f"or the path of a *.traj.npz file")
        out.append((traj, str(traj.meta.get("label") or fallback)))
    seen: dict[str, int] = {}
    labelled = []
    for traj, label in out:
        seen[label] = seen.get(label, 0) + 1
        labelled.append((traj, label if seen[label] == 1 else f"{label} #{seen[label]}"))
    return labelled


def read_trajectory(path: str | os.PathLike[str]) -> Trajectory:
    """:func:`envs.recording.load_trajectory` with every failure's message naming ``path``."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"trajectory file {str(p)!r} does not exist"
                                + (" (it is a folder)" if p.is_dir() else ""))
    try:
        return load_trajectory(p)
    except (TrajectoryFormatError, ValueError, OSError, KeyError, zipfile.BadZipFile) as e:
        msg = str(e)
        if str(p) not in msg:
            msg = f"{p}: {msg}"
        raise TrajectoryFormatError(f"trajectory file {str(p)!r} is not valid: {msg}") from e


def _events(traj: Trajectory) -> dict[str, float]:
    ev = traj.meta.get("events") or {}
    return {k: float(v) for k, v in ev.items() if isinstance(v, int | float) and np.isfinite(v)}


def _scene(traj: Trajectory) -> dict[str, Any] | None:
    """The trajectory's scene, else one from its parameter set, else None."""
    scene = traj.meta.get("scene")
    if scene:
        return scene
    name = traj.meta.get("params")
    if not name:
        return None
    try:
        from envs.physics import load_params
        from envs.scene import scene_description

        return scene_description(load_params(name, warn=False))
    except Exception:  # an unknown set: draw without the geometry
        return None


def _prepare(trajectories: Trajectories) -> list[tuple[Trajectory, str, str]]:
    return [(t, label, COLOURS[i % len(COLOURS)])
            for i, (t, label) in enumerate(load_trajectories(trajectories))]


def _lw(k: int, n: int, base: float = 1.3) -> float:
    """Line width of trajectory ``k`` of ``n``: earlier ones wider, so overlaps stay visible."""
    return base + (0.9 * (n - 1 - k) / (n - 1) if n > 1 else 0.0)


def _mark_events(ax: Any, traj: Trajectory, colour: str, shift: float = 0.0) -> None:
    ev = _events(traj)
    for key, (ls, _) in _EVENT_STYLE.items():
        if key in ev:
            ax.axvline(ev[key] - shift, color=colour, ls=ls, lw=1.0, alpha=0.8,
                       label="_event")


def _legend(ax: Any, items: list[tuple[Trajectory, str, str]], events: bool = True) -> None:
    handles, labels = ax.get_legend_handles_labels()
    if events:
        present = {k for t, _, _ in items for k in _events(t)}
        for key, (ls, name) in _EVENT_STYLE.items():
            if key in present:
                handles.append(Line2D([], [], color="k", ls=ls, lw=1.0))
                labels.append(name)
    ax.legend(handles, labels, fontsize=8, loc="best")


def _finish(fig: Figure, path: str | os.PathLike[str] | None, dpi: int) -> Figure:
    if path is not None:
        save_figure(fig, path, dpi)
    return fig


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = DPI) -> Path:
    """Write ``fig`` to ``path`` atomically (format from the suffix: png, pdf, svg)."""
    p = Path(path)
    fmt = p.suffix.lstrip(".").lower() or "png"
    atomic_write(p, lambda fh: fig.savefig(fh, format=fmt, dpi=dpi), mode="wb")
    return p


def _new(nrows: int, ncols: int, size: tuple[float, float], **kw: Any) -> tuple[Figure, Any]:
    fig = Figure(figsize=size, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    return fig, axes


def _time_series(trajectories: Trajectories, panels: list[tuple[str, str, float]],
                 title: str, path: Any, dpi: int, size: tuple[float, float] = (7.5, 6.0),
                 mask: Callable[[Trajectory, str], np.ndarray] | None = None) -> Figure:
    """Panels ``(channel, y label, scale)`` over time, stacked with a shared time axis."""
    items = _prepare(trajectories)
    fig, axes = _new(len(panels), 1, (size[0], size[1]), sharex=True)
    for ax, (channel, ylabel, scale) in zip(axes[:, 0], panels, strict=True):
        for k, (traj, label, colour) in enumerate(items):
            y = np.asarray(traj[channel], dtype=float) * scale
            if mask is not None:
                y = np.where(mask(traj, channel), y, np.nan)
            ax.plot(traj["t"], y, color=colour, lw=_lw(k, len(items)), label=label)
            _mark_events(ax, traj, colour)
        ax.set_ylabel(ylabel)
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title(title)
    _legend(axes[0, 0], items)
    return _finish(fig, path, dpi)


# ---- the figures ------------------------------------------------------------------------
def heights_figure(trajectories: Trajectories, path: str | os.PathLike[str] | None = None,
                   *, dpi: int = DPI) -> Figure:
    """UAV height (P2's definition) and the cart's mean levitation gap over time."""
    return _time_series(trajectories, [
        ("uav_height_m", "UAV height [m]", 1.0),
        ("cart_gap_m", "cart levitation gap\n(mean of 4 boxes) [mm]", 1e3),
    ], "UAV height above its seat on a resting cart; cart gap", path, dpi)


def speeds_figure(trajectories: Trajectories, path: str | os.PathLike[str] | None = None,
                  *, dpi: int = DPI) -> Figure:
    """UAV ground speed and cart speed along the track over time."""
    return _time_series(trajectories, [
        ("uav_speed_mps", "UAV speed [m/s]", 1.0),
        ("cart_speed_mps", "cart speed [m/s]", 1.0),
    ], "speeds", path, dpi)


def _alpha_mask(traj: Trajectory, channel: str) -> np.ndarray:
    if channel != "alpha_rad":
        return np.ones(len(traj), dtype=bool)
    return np.asarray(traj["uav_airspeed_mps"], float) >= ALPHA_MIN_AIRSPEED_MPS


def pitch_aoa_figure(trajectories: Trajectories, path: str | os.PathLike[str] | None = None,
                     *, dpi: int = DPI) -> Figure:
    """UAV pitch, angle of attack (not drawn below 2 m/s airspeed) and cart pitch."""
    return _time_series(trajectories, [
        ("uav_pitch_rad", "UAV pitch θ [rad]", 1.0),
        ("alpha_rad", "angle of attack α [rad]", 1.0),
        ("cart_pitch_rad", "cart pitch [mrad]", 1e3),
    ], "pitch and angle of attack (nose up positive)", path, dpi, size=(7.5, 7.5),
        mask=_alpha_mask)


def reaction_force_figure(trajectories: Trajectories,
                          path: str | os.PathLike[str] | None = None, *, dpi: int = DPI,
                          window_s: tuple[float, float] = FORCE_WINDOW_S) -> Figure:
    """Reaction force on the UAV around touchdown: magnitude and components in ``f``.

    Time is from each trajectory's touchdown (``meta.events``), in ``window_s``; a
    trajectory without a touchdown is drawn over its whole episode against ``t``. A cross
    marks each sampled peak of the magnitude within the window; the text gives
    ``meta.events.peak_reaction_force_N`` (the peak over every physics step, which the
    samples can miss).
    """
    lo, hi = window_s
    if not lo < hi:
        raise ValueError(f"window_s = {window_s!r} is not allowed: must be (from, to) with "
                         f"from < to")
    items = _prepare(trajectories)
    fig, axes = _new(2, 2, (9.0, 6.5), sharex=True)
    panels = [(axes[0, 0], None, "|F| [N]"), (axes[0, 1], 0, "F_x (along the track) [N]"),
              (axes[1, 0], 1, "F_y (right) [N]"), (axes[1, 1], 2, "F_z (down; negative: up) [N]")]
    aligned = unaligned = 0
    for n, (traj, label, colour) in enumerate(items):
        f = np.asarray(traj["reaction_force_f"], dtype=float)
        t = np.asarray(traj["t"], dtype=float)
        td = _events(traj).get("touchdown_time_s")
        if td is None:
            keep = np.ones(len(t), dtype=bool)
            x = t
            unaligned += 1
        else:
            x = t - td
            keep = (x >= lo) & (x <= hi)
            aligned += 1
        for ax, comp, _ in panels:
            y = np.linalg.norm(f, axis=1) if comp is None else f[:, comp]
            ax.plot(x[keep], y[keep], color=colour, lw=_lw(n, len(items)), label=label)
            if comp is None and keep.any():
                k = int(np.argmax(np.where(keep, y, -np.inf)))
                ax.plot([x[k]], [y[k]], "x", color=colour, ms=7, label="_peak")
    peaks = [(colour, _events(traj)["peak_reaction_force_N"])
             for traj, _, colour in items if _events(traj).get("peak_reaction_force_N")]
    for k, (colour, peak) in enumerate(peaks[:6]):
        axes[0, 0].text(0.98, 0.70 - 0.07 * k, f"peak {peak:.0f} N (every physics step)",
                        transform=axes[0, 0].transAxes, ha="right", va="top", fontsize=8,
                        color=colour)
    for ax, _, ylabel in panels:
        ax.set_ylabel(ylabel)
        if aligned:
            ax.axvline(0.0, color="k", ls=":", lw=1.0, label="_touchdown")
    xlabel = "time from touchdown [s]" if aligned else "t [s]"
    if aligned and unaligned:
        xlabel += " (t for episodes without touchdown)"
    for ax in axes[1]:
        ax.set_xlabel(xlabel)
    fig.suptitle("reaction force of the capture element on the UAV"
                 + ("" if aligned else " (no touchdown in these episodes)"))
    _legend(axes[0, 0], items, events=False)
    return _finish(fig, path, dpi)


def gaps_figure(trajectories: Trajectories, path: str | os.PathLike[str] | None = None,
                *, dpi: int = DPI) -> Figure:
    """The four boxes' gaps above the rails, panels as seen from above (front right)."""
    items = _prepare(trajectories)
    fig, axes = _new(2, 2, (9.0, 6.0), sharex=True, sharey=True)
    # seen from above with the track running to the right: the cart's left at the top
    where = {"rear left": (0, 0), "front left": (0, 1), "rear right": (1, 0),
             "front right": (1, 1)}
    for j, name in enumerate(BOX_NAMES):
        ax = axes[where[name]]
        for k, (traj, label, colour) in enumerate(items):
            ax.plot(traj["t"], 1e3 * np.asarray(traj["box_gaps_m"], float)[:, j],
                    color=colour, lw=_lw(k, len(items), 1.1), label=label)
            _mark_events(ax, traj, colour)
        ax.set_title(f"{name} box", fontsize=10)
    for ax in axes[:, 0]:
        ax.set_ylabel("gap above the rail [mm]")
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("box gaps (as seen from above, travel to the right)")
    _legend(axes[0, 0], items)
    return _finish(fig, path, dpi)


def _rotate_all(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (T, 3, 3) of quaternions (T, 4) (normalised here)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    return np.stack(quat_to_matrix(tuple(q.T)), axis=-1).reshape(-1, 3, 3)


def _focus(traj: Trajectory) -> tuple[int, str]:
    """Sample index and name of the instant the close-up shows."""
    ev = _events(traj)
    t = np.asarray(traj["t"], float)
    for key, name in (("touchdown_time_s", "touchdown"), ("liftoff_time_s", "lift-off")):
        if key in ev:
            return int(np.clip(np.searchsorted(t, ev[key]), 0, len(t) - 1)), name
    d = np.linalg.norm(np.asarray(traj["uav_pos_f"], float)
                       - np.asarray(traj["cart_pos_f"], float), axis=1)
    return int(np.argmin(d)), "closest approach"


def _reference_x(traj: Trajectory, scene: dict[str, Any] | None) -> np.ndarray:
    """Along-track position of the UAV's reference point (its centre of mass plus offset)."""
    x = np.asarray(traj["uav_pos_f"], float)[:, 0]
    if scene is None:
        return x
    ref = np.asarray(scene["uav"]["reference_b"], float)
    if not ref.any():
        return x
    return x + _rotate_all(traj["uav_quat"])[:, 0, :] @ ref


def _outline(part: dict[str, Any], r: np.ndarray, p: np.ndarray, plane: tuple[int, int]
             ) -> np.ndarray:
    """A part's box posed by ``r``, ``p`` in ``f``, seen in two of its axes (z drawn up)."""
    lo, hi = part["min_m"], part["max_m"]
    corners = np.array([[(lo, hi)[(k >> j) & 1][j] for j in range(3)] for k in range(8)])
    pts = (corners @ r.T + p)[:, plane] * [-1.0 if a == 2 else 1.0 for a in plane]
    return pts[ConvexHull(pts).vertices]


def _draw_parts(ax: Any, scene: dict[str, Any], body: str, plane: tuple[int, int],
                pose: tuple[np.ndarray, np.ndarray] | None = None, shift: float = 0.0,
                only: str = "", **style: Any) -> None:
    """The parts of ``body`` named ``only...`` from the renderers' list (``envs.scene``).

    Posed by ``pose`` (rotation, centre of mass; the track: none), seen in ``plane`` (two
    axes of ``f``), x less ``shift``.
    """
    r, p = pose if pose is not None else (np.eye(3), np.zeros(3))
    for part in drawn_parts(scene):
        if part["body"] == body and part["name"].startswith(only):
            pts = _outline(part, r, p, plane) - [shift, 0.0]
            ax.add_patch(Polygon(pts, closed=True, gid=part["name"], **style))


def _pose(traj: Trajectory, body: str, i: int) -> tuple[np.ndarray, np.ndarray]:
    return (_rotate_all(traj[f"{body}_quat"][i:i + 1])[0],
            np.asarray(traj[f"{body}_pos_f"][i], float))


def trajectory_figure(trajectories: Trajectories, path: str | os.PathLike[str] | None = None,
                      *, dpi: int = DPI, closeup_m: float = 1.2) -> Figure:
    """Cart and UAV trajectories: side view, top view, and a close-up relative to the cart.

    Top: x along the track against altitude above the rails (UAV reference point: line;
    cart centre of mass: thick line; the rails: grey band), the UAV's position at the
    close-up instant marked. Middle: the same from above (x against y; y to the right of
    the track, drawn downwards as seen from above), with the rails. Bottom: the UAV's
    reference point relative to the cart's centre of mass, within ``closeup_m`` before and
    after the cart, with the cart's and the UAV's parts (``envs.scene``) drawn at touchdown,
    else lift-off, else the closest approach, each trajectory in its colour (true scale).
    """
    items = _prepare(trajectories)
    fig = Figure(figsize=(9.0, 9.5), layout="constrained")
    side, top, close = fig.subplots(3, 1, gridspec_kw={"height_ratios": [1.0, 0.7, 0.9]})
    for ax in (side, top, close):
        ax.grid(alpha=0.3)
    xs_all: list[float] = []
    ys_all: list[float] = []
    scenes = []
    z_close: list[float] = []
    focus_x: list[float] = []
    for k, (traj, label, colour) in enumerate(items):
        lw = _lw(k, len(items), 1.4)
        scene = _scene(traj)
        scenes.append(scene)
        ux = _reference_x(traj, scene)
        cart_p = np.asarray(traj["cart_pos_f"], float)
        uav_p = np.asarray(traj["uav_pos_f"], float)
        i, what = _focus(traj)
        side.plot(ux, traj["uav_altitude_m"], color=colour, lw=lw, label=label)
        side.plot(cart_p[:, 0], -cart_p[:, 2], color=colour, lw=3.0, alpha=0.5,
                  solid_capstyle="butt", label="_cart")
        side.plot([ux[i]], [traj["uav_altitude_m"][i]], "o", color=colour, ms=5,
                  label="_focus")
        top.plot(ux, uav_p[:, 1], color=colour, lw=lw, label=label)
        top.plot(cart_p[:, 0], cart_p[:, 1], color=colour, lw=3.0, alpha=0.5,
                 solid_capstyle="butt", label="_cart")
        rel = ux - cart_p[:, 0]
        near = np.abs(rel) <= closeup_m
        close.plot(np.where(near, rel, np.nan), traj["uav_altitude_m"], color=colour, lw=lw,
                   label=f"{label} ({what} at {traj['t'][i]:.2f} s)")
        close.plot([rel[i]], [traj["uav_altitude_m"][i]], "o", color=colour, ms=5,
                   label="_focus")
        if near.any():
            z_close.append(float(np.nanmax(np.asarray(traj["uav_altitude_m"])[near])))
        focus_x.append(float(cart_p[i, 0]))
        for body in ("cart", "uav") if scene is not None else ():
            _draw_parts(close, scene, body, (0, 2), _pose(traj, body, i), float(cart_p[i, 0]),
                        facecolor=colour, alpha=0.3, edgecolor=colour, lw=0.8, zorder=3)
        xs_all += [float(np.min(ux)), float(np.max(ux)), float(cart_p[:, 0].min()),
                   float(cart_p[:, 0].max())]
        ys_all += [float(np.min(uav_p[:, 1])), float(np.max(uav_p[:, 1]))]
    x0, x1 = min(xs_all), max(xs_all)
    pad = 0.03 * (x1 - x0) + 0.5
    scene = next((s for s in scenes if s is not None), None)
    rails = {"only": "rail", "color": _RAIL_COLOUR, "alpha": 0.6, "lw": 0, "zorder": 1}
    if scene is not None:
        _draw_parts(side, scene, "track", (0, 2), **rails)
        _draw_parts(close, scene, "track", (0, 2), shift=focus_x[0], **rails)
        _draw_parts(top, scene, "track", (0, 1), **rails)
        ys_all += [min(scene["track"]["rails_y_m"]), max(scene["track"]["rails_y_m"])]
    side.set_xlim(x0 - pad, x1 + pad)
    side.set_xlabel("x along the track [m]")
    side.set_ylabel("altitude above the rails [m]")
    side.set_title("side view (UAV reference point; thick: cart; grey: rails; dot: the "
                   "close-up's instant)")
    yc, yh = 0.5 * (min(ys_all) + max(ys_all)), 0.5 * (max(ys_all) - min(ys_all)) + 0.5
    top.set_xlim(x0 - pad, x1 + pad)
    top.set_ylim(yc + yh, yc - yh)  # y (right of the track) downwards: as seen from above
    top.set_xlabel("x along the track [m]")
    top.set_ylabel("y, right of the track [m]")
    top.set_title("top view (seen from above; grey: rails)")
    # close-up
    close.set_xlim(-closeup_m, closeup_m)
    zmax = max([0.4, *[min(z, 0.6) for z in z_close]]) + 0.05
    close.set_ylim(-0.06, zmax)
    close.set_aspect("equal", adjustable="box")
    close.set_xlabel("x relative to the cart's centre of mass [m]")
    close.set_ylabel("altitude above the rails [m]")
    close.set_title("close-up relative to the cart (cart drawn at the marked instant, "
                    "true scale)")
    close.legend(fontsize=8, loc="upper left")
    _legend(side, items, events=False)
    return _finish(fig, path, dpi)


# ---- the figures reproduce_paper and evaluate write ---------------------------------------
def tight_figure(size: tuple[float, float], nrows: int = 1, ncols: int = 1, **kw: Any
                 ) -> tuple[Figure, Any]:
    """A figure for :func:`save_tight` and its gridded axes (as ``Figure.subplots`` gives them)."""
    fig = Figure(figsize=size)
    axes = fig.subplots(nrows, ncols, **kw)
    for ax in np.atleast_1d(axes).flat:
        ax.grid(alpha=0.3)
    return fig, axes


def save_tight(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """:func:`save_figure` after a tight layout (the figures below and ``evaluation.plots``)."""
    fig.tight_layout()
    return save_figure(fig, path)


def paper_figures(cases: Mapping[str, Any], out: str | os.PathLike[str]) -> list[Path]:
    """P2's take-off and landing figures and P1's heave check for one parameter set.

    ``cases``: case name (``sim1``-``sim3``, ``landing``, ``vibration``) -> its
    ``evaluation.paper_cases.CaseResult``. Writes every figure of :data:`FIGURES` of the
    take-offs (overlaid; no reaction force) as ``out/takeoff_<name>`` and of the landing as
    ``out/landing_<name>``, and the vibration's ``out/vibration_gaps.png``.
    """
    groups = {"takeoff_": (("sim1", "sim2", "sim3"), [n for n in FIGURES
                                                       if n != "reaction_force.png"]),
              "landing_": (("landing",), list(FIGURES)),
              "vibration_": (("vibration",), ["gaps.png"])}
    written = []
    for prefix, (names, figures) in groups.items():
        trajs = [cases[c].trajectory for c in names if c in cases]
        if trajs:
            written += all_figures(trajs, out, prefix=prefix, names=figures)
    return written


def evaluation_figures(histories: Mapping[tuple[str, str], Any], out: str | os.PathLike[str]
                       ) -> list[Path]:
    """A landing evaluation's ``force_SUITE.png`` and ``trajectories_SUITE.png`` in ``out``.

    ``histories``: ``(policy, suite) -> (rows, history)``, the rows and the
    ``agents.rollout.history_of`` the recorded episodes that ``run_landing`` returns. The
    reaction force from first contact (the first three episodes of each policy), and the
    cart's and UAV's positions and the cart's speed in each policy's first episode.
    """
    out, written = Path(out), []
    for suite in dict.fromkeys(s for _, s in histories):
        items = [(p, *histories[(p, s)]) for p, s in histories if s == suite]
        tag = suite.replace(":", "_")
        fig, ax = tight_figure((6.4, 4.0))
        for p, rows, h in items:
            for j in range(min(3, len(rows))):
                t_td = rows[j]["time_to_capture_s"]
                if t_td is None or t_td != t_td:
                    continue
                t = h["t"][:, j]
                keep = (t >= t_td - 0.1) & (t <= t_td + 0.5)
                ax.plot(t[keep] - t_td, h["force"][keep, j], lw=1, label=p if j == 0 else None)
        ax.set(xlabel="time from first contact [s]", ylabel="peak capture force per step [N]",
               title=f"reaction force at touchdown, {suite}")
        ax.legend()
        written.append(save_tight(fig, out / f"force_{tag}.png"))
        fig, axes = tight_figure((6.4, 6.4), 2, 1, sharex=True)
        for p, _rows, h in items:
            t = h["t"][:, 0]
            line = axes[0].plot(t, h["cart_x"][:, 0], label=f"{p}: cart")
            axes[0].plot(t, h["uav_x"][:, 0], ls="--", color=line[0].get_color(),
                         label=f"{p}: UAV")
            axes[1].plot(t, h["cart_speed"][:, 0], color=line[0].get_color(), label=p)
        axes[0].set(ylabel="along-track position [m]", title=f"first episode of {suite}")
        axes[1].set(ylabel="cart speed [m/s]", xlabel="t [s]")
        axes[0].legend(fontsize=7)
        written.append(save_tight(fig, out / f"trajectories_{tag}.png"))
    return written


#: the command line's figures: file name -> function
FIGURES: dict[str, Callable[..., Figure]] = {
    "trajectory.png": trajectory_figure,
    "heights.png": heights_figure,
    "speeds.png": speeds_figure,
    "pitch_aoa.png": pitch_aoa_figure,
    "reaction_force.png": reaction_force_figure,
    "gaps.png": gaps_figure,
}


def all_figures(trajectories: Trajectories, out: str | os.PathLike[str], *, prefix: str = "",
                names: Sequence[str] | None = None, dpi: int = DPI) -> list[Path]:
    """Write every figure of :data:`FIGURES` (or ``names``) as ``out/<prefix><name>``."""
    names = list(FIGURES) if names is None else list(names)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ValueError(f"figures {unknown} are not known: choose from {list(FIGURES)}")
    loaded = [t for t, _ in load_trajectories(trajectories)]
    out = Path(out)
    written = []
    for name in names:
        fig = FIGURES[name](loaded, out / f"{prefix}{name}", dpi=dpi)
        fig.clear()
        written.append(out / f"{prefix}{name}")
    return written


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point (see the module docstring)."""
    ap = argparse.ArgumentParser(
        prog="python -m evaluation.figures",
        description="Figures of recorded episodes (*.traj.npz), several overlaid: "
                    + ", ".join(FIGURES) + ".")
    ap.add_argument("files", nargs="+", type=Path, metavar="FILE",
                    help="trajectory files (*.traj.npz); several are overlaid")
    ap.add_argument("--out", required=True, type=Path, help="output folder")
    ap.add_argument("--prefix", default="", help="prefix of the file names (e.g. fig_landing_)")
    ap.add_argument("--only", nargs="+", choices=list(FIGURES), metavar="NAME",
                    help=f"write only these of {', '.join(FIGURES)}")
    ap.add_argument("--dpi", type=int, default=DPI, help=f"resolution (default {DPI})")
    args = ap.parse_args(argv)
    if args.dpi <= 0:
        ap.error(f"--dpi {args.dpi} is not allowed: must be > 0")
    if os.sep in args.prefix or (os.altsep and os.altsep in args.prefix):
        ap.error(f"--prefix {args.prefix!r} is not allowed: it must not contain a path "
                 f"separator")
    if args.out.exists() and not args.out.is_dir():
        ap.error(f"--out {str(args.out)!r} is not allowed: it exists and is not a folder")
    trajs = []
    for f in args.files:
        try:
            trajs.append(read_trajectory(f))
        except (FileNotFoundError, TrajectoryFormatError) as e:
            ap.error(str(e))
    for p in all_figures(trajs, args.out, prefix=args.prefix, names=args.only, dpi=args.dpi):
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
