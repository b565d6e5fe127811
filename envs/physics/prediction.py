"""Where and when a free UAV would come down on the platform plane of a resting cart.

The UAV flies uncontrolled, so its flight up to first contact does not depend on the cart:
a UAV-only run of the same model (contact detection off) gives the exact instant at which
its contact point P reaches the platform plane of a level cart resting at its equilibrium
gap, and where along the track that happens. The papers' landing (the cart waits beneath
the calm-air touchdown point) and the oracle baseline both start from this prediction.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import quantities as qty
from .equilibrium import equilibrium_gap_m, rest_state
from .params import BatchParams, LauncherParams
from .simulator import LauncherSim
from .state import Phase


@dataclass
class TouchdownPrediction:
    """Per copy: time, along-track and lateral position and velocity of P at the plane."""

    time_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    velocity_f: np.ndarray  #: (3, N) velocity of the UAV's centre of mass
    reached: np.ndarray  #: False where P stayed above the plane until ``t_max_s``


def predict_touchdown(params: LauncherParams | BatchParams, uav_rows: np.ndarray,
                      wind_f: Any = None, t_max_s: float = 30.0) -> TouchdownPrediction:
    """Fly the UAV rows ``(13, N)`` alone and locate P's crossing of the platform plane.

    ``wind_f``: a constant wind ``(3,)``/``(3, N)``, or a callable ``wind_f(t) -> (3, N)``
    evaluated at each physics step (gusts). The plane is that of a level cart resting at
    its unloaded equilibrium gap.
    """
    uav_rows = np.asarray(uav_rows, dtype=float)
    if uav_rows.ndim == 1:
        uav_rows = uav_rows[:, None]
    n = uav_rows.shape[1]
    bp = params if isinstance(params, BatchParams) else params.batch(n)
    sim = LauncherSim(bp, contact=False)
    y = rest_state(sim.model, 0.0, loaded=False)
    y[13:] = uav_rows
    sim.set_state(y, Phase.FREE)
    gap = equilibrium_gap_m(sim.model, False)
    plane_alt = gap + sim.model.box_z - sim.model.platform_z  # above the rails
    out_t = np.full(n, np.nan)
    out_x = np.full(n, np.nan)
    out_y = np.full(n, np.nan)
    out_v = np.full((3, n), np.nan)

    def p_alt(state: np.ndarray) -> tuple[Any, Any, Any]:
        r_b = qty.uav_matrix(state)
        arm = [r_b[3 * i] * sim.model.contact_rel[0] + r_b[3 * i + 1] * sim.model.contact_rel[1]
               + r_b[3 * i + 2] * sim.model.contact_rel[2] for i in range(3)]
        return state[13] + arm[0], state[14] + arm[1], -(state[15] + arm[2]) - plane_alt

    prev = p_alt(sim.state)
    prev_v = sim.state[20:23].copy()
    done = prev[2] <= 0.0
    out_t[done], out_x[done], out_y[done] = 0.0, prev[0][done], prev[1][done]
    out_v[:, done] = prev_v[:, done]
    steps = int(np.ceil(t_max_s / sim.dt))
    for _ in range(steps):
        if done.all():
            break
        wind = wind_f(sim.t) if callable(wind_f) else wind_f
        sim.step(0.0, wind)
        cur = p_alt(sim.state)
        hit = ~done & (cur[2] <= 0.0)
        if hit.any():
            g0, g1 = prev[2][hit], cur[2][hit]
            f = g0 / (g0 - g1)
            out_t[hit] = sim.t[hit] - sim.dt + f * sim.dt
            out_x[hit] = prev[0][hit] + f * (cur[0][hit] - prev[0][hit])
            out_y[hit] = prev[1][hit] + f * (cur[1][hit] - prev[1][hit])
            v1 = sim.state[20:23]
            out_v[:, hit] = prev_v[:, hit] + f * (v1[:, hit] - prev_v[:, hit])
            done |= hit
        prev = cur
        prev_v = sim.state[20:23].copy()
    return TouchdownPrediction(out_t, out_x, out_y, out_v, done)
