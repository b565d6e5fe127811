"""Throughput of the physics core (and, once they exist, of the environments).

``python -m evaluation.benchmark [--num-envs 1,64,1024,4096] [--json FILE]``

Physics: N copies of a landing approach (random per copy, seeded: UAV at 18-27 m/s on a
-0.03 to -0.08 rad glide that meets the resting cart 0.1-1.0 s after the start), stepped
for 1 s simulated with fixed-step RK4 at the default 2 ms, so the timed window mixes free
flight, first contacts (events) and captured copies as a landing episode does. Reported
per N: physics substeps per second summed over copies (env.substeps/s) and simulated
copy-seconds per wall-clock second.

Reference: one copy of the same scenario integrated with ``scipy.integrate.solve_ivp``
(RK45, rtol 1e-6, atol 1e-9, the papers' ode45 way, on the same right-hand side and with
the same events), measured in the same run; the ratio is batch sim-s/s over reference
sim-s/s.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from envs.physics import LauncherSim, Phase, load_params, rest_state, uav_flight_state
from envs.physics.prediction import predict_touchdown
from envs.physics.reference import simulate_reference
from evaluation.io import write_json

DEFAULT_N = (1, 64, 1024, 4096)


def landing_batch(n: int, seed: int = 0) -> tuple[LauncherSim, np.ndarray]:
    """N seeded landing approaches, each touching down on the cart 0.1-1.0 s from the start."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        params = load_params("gabriel", {"uav.thrust_N": 1.5})
    rng = np.random.default_rng(seed)
    sim = LauncherSim(params, n)
    y = rest_state(sim.model, 0.0, loaded=False)
    speed = rng.uniform(18.0, 27.0, n)
    gamma = rng.uniform(-0.08, -0.03, n)
    tau = rng.uniform(0.1, 1.0, n)  # time to touchdown (straight-line estimate)
    plane = float(-sim.model.platform_z - y[2, 0]) + 0.04
    alt = plane + speed * np.sin(-gamma) * tau
    x0 = -speed * np.cos(gamma) * tau
    uav = uav_flight_state(alt, speed, gamma, gamma + rng.uniform(0.0, 0.03, n), x0,
                           rng.uniform(-0.03, 0.03, n))
    pred = predict_touchdown(sim.model.params, uav, t_max_s=1.5)
    uav[0] -= np.where(pred.reached, pred.x_m, 0.0)  # touch down on the cart centre
    y[13:] = uav
    sim.set_state(y, Phase.FREE)
    return sim, y


def bench_physics(n: int, substeps: int | None = None, repeats: int = 3) -> dict[str, Any]:
    """Time ``substeps`` physics steps of N copies (best of ``repeats``)."""
    substeps = substeps or 500  # 1 s simulated: copies are free, then captured
    best = np.inf
    for r in range(repeats):
        sim, y = landing_batch(n, seed=r)
        sim.step(0.0, substeps=10)  # warm-up: first allocations
        t0 = time.perf_counter()
        sim.step(0.0, substeps=substeps)
        best = min(best, time.perf_counter() - t0)
    captured = float(np.mean(~np.isnan(sim.events.touchdown_time_s)))
    rate = n * substeps / best
    return {"num_envs": n, "substeps_per_s": rate, "sim_s_per_s": rate * sim.dt,
            "wall_s": best, "substeps": substeps, "captured_fraction": captured}


def bench_reference(t_end: float = 1.0, rtol: float = 1e-6, atol: float = 1e-9
                    ) -> dict[str, Any]:
    """One copy of the same scenario with ``solve_ivp`` (RK45)."""
    sim, y = landing_batch(1, seed=0)
    t0 = time.perf_counter()
    res = simulate_reference(sim.params, y[:, 0], Phase.FREE, t_end, 0.0, rtol=rtol, atol=atol,
                             method="RK45")
    wall = time.perf_counter() - t0
    return {"sim_s_per_s": t_end / wall, "wall_s": wall, "method": "RK45", "rtol": rtol,
            "atol": atol, "nfev": res.nfev, "sim_s": t_end,
            "touchdown_time_s": res.events.get("touchdown_time_s")}


def machine() -> dict[str, Any]:
    """What the numbers were measured on."""
    return {"python": sys.version.split()[0], "numpy": np.__version__,
            "platform": platform.platform(), "cpu_count": os.cpu_count()}


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(prog="python -m evaluation.benchmark",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--num-envs", default=",".join(map(str, DEFAULT_N)),
                    help="comma-separated batch sizes (default %(default)s)")
    ap.add_argument("--json", type=Path, help="also write the results to this JSON file")
    args = ap.parse_args(argv)
    try:
        sizes = [int(s) for s in args.num_envs.split(",") if s.strip()]
    except ValueError:
        ap.error(f"--num-envs = {args.num_envs!r} is not allowed: comma-separated integers")
    if not sizes or min(sizes) < 1:
        ap.error(f"--num-envs = {args.num_envs!r} is not allowed: batch sizes must be >= 1")

    physics = []
    print(f"{'N':>6} {'env.substeps/s':>16} {'sim s/s':>10} {'captured':>9}")
    for n in sizes:
        r = bench_physics(n)
        physics.append(r)
        print(f"{n:>6} {r['substeps_per_s']:>16,.0f} {r['sim_s_per_s']:>10.1f} "
              f"{r['captured_fraction']:>9.2f}")
    ref = bench_reference()
    print(f"reference solve_ivp (RK45, rtol {ref['rtol']:g}), one copy: "
          f"{ref['sim_s_per_s']:.3f} sim s/s ({ref['nfev']} evaluations for {ref['sim_s']} s)")
    for r in physics:
        r["ratio_to_reference"] = r["sim_s_per_s"] / ref["sim_s_per_s"]
        print(f"  N = {r['num_envs']:>5}: {r['ratio_to_reference']:,.0f} x the reference")
    out = {"physics": physics, "reference": ref, "machine": machine()}
    if args.json:
        write_json(args.json, out)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
