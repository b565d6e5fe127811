"""The papers' simulation cases (``docs/model.md``), run on the batched simulator.

Each runner takes a list of parameter sets and returns, per set, the case's episode recorded
by :class:`~envs.recording.TrajectoryRecorder` at ``SAMPLE_S`` and its key results; the CSV
history is read from the trajectory (:attr:`CaseResult.history`). Cases of several sets run as one
batch (per-copy parameters), so the whole reproduction is a handful of batches.

``sim1``/``sim2``/``sim3``
    take-off: UAV attached with P2's thrust and pitch, 60 N until lift-off, then the cart
    brakes at the motor limit; run until 2 s after lift-off.
``landing``
    P2's landing: UAV at 20 m, 21 m/s, thrust 1.96 N, flight path -0.0314 rad, pitch
    0.03 rad nose down, C_D0 = 0.0243; the cart waits at rest beneath the calm-air
    touchdown point (a UAV-only run), brakes after capture.
``vibration``
    P1's check: the 1.4049 kg cart carries the 1.5 kg UAV whose weight comes off linearly
    over 0.3 s (an upward force on the UAV ramping to its weight); the cart's heave after.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from envs.physics import LauncherSim, Phase, load_params, rest_state, uav_flight_state
from envs.physics.equilibrium import equilibrium_gap_m
from envs.physics.prediction import predict_touchdown
from envs.recording import Trajectory, TrajectoryRecorder
from envs.scene import scene_description

SAMPLE_S = 0.01

TAKEOFF_CASES: dict[str, dict[str, float]] = {
    "sim1": {"uav.thrust_N": 0.0, "uav.mount_pitch_rad": 0.0},
    "sim2": {"uav.thrust_N": 3.0, "uav.mount_pitch_rad": 0.03},
    "sim3": {"uav.thrust_N": 3.0, "uav.mount_pitch_rad": 0.043},
}
LANDING = {"altitude_m": 20.0, "airspeed_mps": 21.0, "thrust_N": 1.96,
           "flight_path_rad": -0.0314, "pitch_rad": -0.03, "drag_coefficient_0": 0.0243}
VIBRATION = {"cart_mass_kg": 1.4049, "ramp_s": 0.3, "duration_s": 1.0}
MOTOR_N = 60.0
AFTER_LIFTOFF_S = 2.0
TRACK_DRAWN_M = 250.0  # track length drawn in the recorded cases' scenes


@dataclass
class CaseResult:
    """One case and set: its recorded episode (every sample exact) and key results."""

    trajectory: Trajectory
    results: dict[str, Any]
    record: bool = False  #: save the trajectory with the outputs (``--record``)

    @property
    def history(self) -> dict[str, np.ndarray]:
        """The CSV's columns, read from the trajectory.

        P2's ``t, distance, height, speed, theta``, then ``alpha, altitude, cart_x,
        cart_speed, cart_pitch``, the smallest and mean support gap, the reaction force's
        magnitude and the phase.
        """
        tr = self.trajectory
        f = tr["reaction_force_f"]
        return {"t": tr["t"], "distance": tr["uav_distance_m"], "height": tr["uav_height_m"],
                "speed": tr["uav_speed_mps"], "theta": tr["uav_pitch_rad"],
                "alpha": tr["alpha_rad"], "altitude": tr["uav_altitude_m"],
                "cart_x": tr["cart_pos_f"][:, 0], "cart_speed": tr["cart_speed_mps"],
                "cart_pitch": tr["cart_pitch_rad"], "gap_min": tr["box_gaps_m"].min(axis=1),
                "gap_mean": tr["cart_gap_m"],
                "reaction_force": np.sqrt(f[:, 0] ** 2 + f[:, 1] ** 2 + f[:, 2] ** 2),
                "phase": tr["phase"].astype(float)}


def _batch_params(sets: list[str], per_set: list[dict[str, float]],
                  common: dict[str, Any] | None = None) -> tuple[Any, list[str]]:
    """One batch over ``sets x per_set``: per-copy overrides, copy order set-major.

    ``common``: scalar overrides applied to every set (e.g. ``numerics.dt_s``).
    """
    base = load_params(sets[0], common, warn=False)
    labels, overrides = [], {}
    rows = []
    for s in sets:
        p = load_params(s, common, warn=False)
        for ov in per_set:
            rows.append({"cart.mass_kg": p.cart.mass_kg, **ov})
            labels.append(s)
    for key in rows[0]:
        overrides[key] = np.array([r[key] for r in rows], dtype=float)
    others = [s for s in sets if s != sets[0]]
    for s in others:  # every set must differ from the first only in what is batched
        diff = _differences(base, load_params(s, common, warn=False))
        if set(diff) - set(overrides):
            raise ValueError(f"parameter sets {sets[0]} and {s} differ in {sorted(diff)}, "
                             f"which the batch does not carry per copy")
    return base.batch(len(rows), overrides), labels


def _differences(a: Any, b: Any) -> list[str]:
    da, db = a.as_dict(), b.as_dict()
    return [f"{g}.{k}" for g in da for k in da[g] if da[g][k] != db[g][k]]


def _recorder(sim: LauncherSim, case: str) -> TrajectoryRecorder:
    """Every copy's episode from now on (the first sample: the state now)."""
    rec = TrajectoryRecorder(sim, (), {"source": "paper", "case": case,
                                       "scene": scene_description(sim.params, TRACK_DRAWN_M)})
    rec.start()
    return rec


def _case(rec: TrajectoryRecorder, copy: int, label: str, record: bool,
          until: float | None = None) -> CaseResult:
    """Copy ``copy``'s episode (up to ``until``, s) as a case result, its results to come."""
    tr = rec.episode(copy, exact=True)
    if until is not None:
        tr = tr.head(int(np.searchsorted(tr["t"], until + 1e-9, side="right")))
    tr.meta["label"] = label
    return CaseResult(tr, {}, record)


def _brake(v: np.ndarray, limit: float) -> np.ndarray:
    """Saturated proportional speed loop to rest: full motor force above 0.5 m/s."""
    return -limit * np.clip(v / 0.5, -1.0, 1.0)


def run_takeoff(sets: list[str], common: dict[str, Any] | None = None,
                after_liftoff_s: float = AFTER_LIFTOFF_S, record: bool = False
                ) -> dict[tuple[str, str], CaseResult]:
    """Cases sim1-sim3 for every set, in one batch (``common``: overrides for all).

    ``record``: each case's trajectory is to be saved with the outputs (:attr:`CaseResult.record`).
    """
    names = list(TAKEOFF_CASES)
    bp, labels = _batch_params(sets, [TAKEOFF_CASES[c] for c in names], common)
    sim = LauncherSim(bp)
    sim.set_state(rest_state(sim.model, 0.0, loaded=True), Phase.ATTACHED)
    rec = _recorder(sim, "take-off")
    per_sample = round(SAMPLE_S / sim.dt)
    end = np.full(sim.n, np.inf)
    while sim.t[0] < 10.0 and not np.all(sim.t >= end):
        attached = sim.phase == Phase.ATTACHED
        motor = np.where(attached, MOTOR_N, _brake(sim.state[7], MOTOR_N))
        sim.step(motor, substeps=per_sample)
        rec.sample(motor)
        lifted = ~np.isnan(sim.events.liftoff_time_s)
        end = np.where(lifted, sim.events.liftoff_time_s + after_liftoff_s, np.inf)
    out = {}
    ev = sim.events
    for i, (s, case) in enumerate(zip(labels, names * len(sets), strict=True)):
        case_result = _case(rec, i, f"{case} ({s})", record, float(end[i]))
        hist = case_result.history
        lo = float(ev.liftoff_time_s[i])
        after = hist["t"] > lo
        h_lo = float(np.interp(lo, hist["t"], hist["height"]))
        case_result.results.update({
            "liftoff_time_s": lo,
            "liftoff_speed_mps": float(ev.liftoff_speed_mps[i]),
            "liftoff_distance_m": float(ev.liftoff_distance_m[i]),
            "min_height_after_liftoff_m": float(np.min(hist["height"][after], initial=np.inf)),
            "sinks_below_liftoff_height": bool(
                np.min(hist["height"][after], initial=np.inf) < h_lo - 1e-4),
            "max_pitch_within_0.3s_rad": float(np.max(
                hist["theta"][after & (hist["t"] <= lo + 0.3)], initial=-np.inf)),
            "max_cart_pitch_rad": float(np.abs(hist["cart_pitch"][hist["t"] <= lo]).max()),
            "gap_loaded_mm": float(1e3 * hist["gap_mean"][0]),
        })
        out[(s, case)] = case_result
    return out


def run_landing(sets: list[str], common: dict[str, Any] | None = None,
                t_after_capture_s: float = 4.0, record: bool = False
                ) -> dict[tuple[str, str], CaseResult]:
    """P2's landing for every set, in one batch (``common``: overrides for all)."""
    bp, labels = _batch_params(sets, [{"uav.thrust_N": LANDING["thrust_N"],
                                       "aero.drag_coefficient_0": LANDING["drag_coefficient_0"]}],
                               common)
    n = bp.num_copies
    uav = uav_flight_state(np.full(n, LANDING["altitude_m"]), LANDING["airspeed_mps"],
                           LANDING["flight_path_rad"], LANDING["pitch_rad"], 0.0)
    pred = predict_touchdown(bp, uav)
    if not pred.reached.all():
        raise RuntimeError("landing case: the UAV never reaches the platform plane")
    sim = LauncherSim(bp)
    y = rest_state(sim.model, 0.0, loaded=False)
    uav[0] -= pred.x_m  # the cart (at x = 0) waits beneath the predicted touchdown point
    y[13:] = uav
    sim.set_state(y, Phase.FREE)
    rec = _recorder(sim, "landing")
    per_sample = round(SAMPLE_S / sim.dt)
    limit = float(bp.base.motor.force_limit_N)
    while sim.t[0] < 30.0:
        captured = sim.phase == Phase.CAPTURED
        motor = np.where(captured, _brake(sim.state[7], limit), 0.0)
        sim.step(motor, substeps=per_sample)
        rec.sample(motor)
        td = sim.events.touchdown_time_s
        if np.all(~np.isnan(td) & (sim.t >= td + t_after_capture_s)) or np.all(
                ~np.isnan(sim.events.miss_time_s)):
            break
    out = {}
    ev = sim.events
    for i, s in enumerate(labels):
        vel = ev.touchdown_velocity_s[:, i]
        out[(s, "landing")] = _case(rec, i, f"landing ({s})", record)
        out[(s, "landing")].results.update({
            "touchdown_time_s": float(ev.touchdown_time_s[i]),
            "touchdown_distance_m": float(ev.touchdown_distance_m[i]),
            "peak_reaction_force_N": float(ev.peak_reaction_force_N[i]),
            "predicted_touchdown_time_s": float(pred.time_s[i]),
            "touchdown_rel_speed_along_mps": float(abs(vel[0])),
            "touchdown_sink_rate_mps": float(vel[2]),
            "min_support_gap_mm": float(1e3 * ev.min_support_gap_m[i]),
            "missed": bool(~np.isnan(ev.miss_time_s[i])),
        })
    return out


def run_vibration(sets: list[str], common: dict[str, Any] | None = None,
                  record: bool = False) -> dict[tuple[str, str], CaseResult]:
    """P1's vibration check for every set (cart mass 1.4049 kg in all), in one batch."""
    bp, labels = _batch_params(sets, [{"cart.mass_kg": VIBRATION["cart_mass_kg"]}], common)
    sim = LauncherSim(bp)
    sim.set_state(rest_state(sim.model, 0.0, loaded=True), Phase.ATTACHED)
    loaded = equilibrium_gap_m(sim.model, True)
    unloaded = equilibrium_gap_m(sim.model, False)
    weight = sim.model.m_b * sim.model.g
    rec = _recorder(sim, "vibration")
    ramp = VIBRATION["ramp_s"]
    steps = round(VIBRATION["duration_s"] / sim.dt)
    per_sample = 1  # the 0.07 s period needs fine sampling
    for _ in range(steps):
        frac = np.clip((sim.t + 0.5 * sim.dt) / ramp, 0.0, 1.0)
        lift = np.zeros((3, sim.n))
        lift[2] = -weight * frac
        sim.step(0.0, uav_force_f=lift, substeps=per_sample)
        rec.sample(np.zeros(sim.n))
    out = {}
    for i, s in enumerate(labels):
        case_result = _case(rec, i, f"vibration ({s})", record)
        hist = case_result.history
        period, zeta = heave_period_and_damping(hist["t"], hist["gap_mean"], ramp,
                                                float(unloaded[i]))
        m = VIBRATION["cart_mass_kg"]
        p = bp.base
        omega_lin = np.sqrt(p.environment.gravity_mps2 / p.levitation.decay_length_m
                            + p.motor.vertical_stiffness_Npm / m)
        case_result.results.update({
            "period_s": period,
            "damping_ratio": zeta,
            "gap_loaded_mm": float(1e3 * loaded[i]),
            "gap_unloaded_mm": float(1e3 * unloaded[i]),
            "linearised_period_s": float(2 * np.pi / omega_lin),
            "expected_damping_ratio": float(p.levitation.damping_Nspm / (2 * m * omega_lin)),
            "separation_time_s": float(sim.events.liftoff_time_s[i]),
        })
        out[(s, "vibration")] = case_result
    return out


def heave_period_and_damping(t: np.ndarray, gap: np.ndarray, t_start: float,
                             equilibrium: float) -> tuple[float, float]:
    """Period (mean spacing of maxima) and damping ratio (log decrement) after ``t_start``."""
    keep = t >= t_start
    tt, x = t[keep], gap[keep] - equilibrium
    i = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]) & (x[1:-1] > 0)) + 1
    if i.size < 3:
        raise RuntimeError("vibration case: fewer than three oscillation maxima")
    # parabolic refinement of each maximum
    den = x[i - 1] - 2 * x[i] + x[i + 1]
    off = np.where(den != 0, 0.5 * (x[i - 1] - x[i + 1]) / np.where(den != 0, den, 1), 0.0)
    dt = tt[1] - tt[0]
    tp = tt[i] + off * dt
    amp = x[i] - 0.25 * (x[i - 1] - x[i + 1]) * off
    period = float(np.mean(np.diff(tp)))
    delta = float(np.log(amp[0] / amp[-1]) / (amp.size - 1))
    zeta = delta / np.sqrt(4 * np.pi**2 + delta**2)
    return period, float(zeta)
