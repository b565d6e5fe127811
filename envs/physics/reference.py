"""Single-copy reference integrator: ``scipy.integrate.solve_ivp`` on the same right-hand side.

This is how the papers' MATLAB code integrated the model (ode45, variable step). It serves
the tests (convergence of the batch RK4, event times) and the benchmark (the speed the
batch is compared with). Phase events are terminal ``solve_ivp`` events: separation when
the platform stops pushing, first contact when P comes down through the platform plane;
integration restarts in the new phase from the event state.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from . import quantities as qty
from .dynamics import Aux, Inputs, Modes, derivative
from .equilibrium import mount_uav
from .model import PhysicsModel
from .params import BatchParams, LauncherParams
from .state import NX, Phase

MotorLaw = Callable[[float, np.ndarray, int], float]


@dataclass
class ReferenceResult:
    """Dense output of a reference run."""

    t: np.ndarray
    y: np.ndarray  #: (26, T)
    phase: np.ndarray  #: (T,)
    events: dict[str, float] = field(default_factory=dict)
    nfev: int = 0


def simulate_reference(params: LauncherParams | BatchParams, y0: np.ndarray, phase0: Phase,
                       t_end: float, motor: MotorLaw | float = 0.0, *, contact: bool = True,
                       t_eval: np.ndarray | None = None, rtol: float = 1e-9,
                       atol: float = 1e-12, method: str = "RK45",
                       max_step: float = np.inf) -> ReferenceResult:
    """Integrate one copy from ``y0`` (26,) over ``[0, t_end]`` with ``solve_ivp``.

    ``motor``: a constant force or ``motor(t, y, phase) -> N`` (held piecewise smooth by
    the caller). The suspension is cooled at ``y0``. Returns the samples at ``t_eval``
    (default: the solver's own steps) and the event times.
    """
    bp = params if isinstance(params, BatchParams) else params.batch(1)
    model = PhysicsModel(bp)
    y = np.asarray(y0, dtype=float).reshape(NX, 1).copy()
    modes = Modes.empty(1)
    modes.phase[:] = phase0
    modes.refresh()
    if phase0 == Phase.ATTACHED:
        mount_uav(model, y, np.ones(1, dtype=bool))
    gap, lat = qty.box_gaps_and_lateral_m(y, model)
    r = qty.cart_attitude_in_track(y, model)
    modes.set_cooling(np.arange(1), model, lat, gap, r[6], r[7])
    out = np.empty((NX, 1))
    aux = Aux()
    events: dict[str, float] = {}
    motor_law = motor if callable(motor) else (lambda t, yy, ph, f=float(motor): f)
    armed = contact and phase0 == Phase.FREE

    def rhs(t: float, yy: np.ndarray) -> np.ndarray:
        u = Inputs(np.array([motor_law(t, yy, int(modes.phase[0]))]))
        derivative(np.array([t]), yy.reshape(NX, 1), model, u, modes, out, aux)
        return out[:, 0].copy()

    def push(t: float, yy: np.ndarray) -> float:
        rhs(t, yy)
        return float(aux.push_N[0])

    push.terminal, push.direction = True, -1  # type: ignore[attr-defined]

    def clearance(t: float, yy: np.ndarray) -> float:
        return float(qty.platform_clearance_m(yy.reshape(NX, 1), model)[0])

    clearance.terminal, clearance.direction = True, -1  # type: ignore[attr-defined]

    ts, ys, phs = [], [], []
    t0, state = 0.0, y[:, 0]
    nfev = 0
    while t0 < t_end:
        ev = []
        if modes.phase[0] == Phase.ATTACHED:
            ev.append(push)
        elif armed and modes.phase[0] == Phase.FREE:
            ev.append(clearance)
        seg_eval = None
        if t_eval is not None:
            seg_eval = t_eval[(t_eval >= t0) & (t_eval <= t_end)]
        sol = solve_ivp(rhs, (t0, t_end), state, method=method, t_eval=seg_eval, rtol=rtol,
                        atol=atol, events=ev or None, max_step=max_step, dense_output=False)
        nfev += sol.nfev
        if not sol.success:
            raise RuntimeError(f"reference integration failed at t = {sol.t[-1]}: {sol.message}")
        stop = sol.status == 1
        t_ev = float(sol.t_events[0][0]) if stop else None
        keep = sol.t < t_ev if stop else np.ones(sol.t.size, dtype=bool)
        ts.append(sol.t[keep])
        ys.append(sol.y[:, keep])
        phs.append(np.full(int(keep.sum()), int(modes.phase[0])))
        if not stop:
            break
        state = sol.y_events[0][0].copy()
        t0 = t_ev
        if modes.phase[0] == Phase.ATTACHED:
            events["liftoff_time_s"] = t_ev
            modes.phase[:] = Phase.FREE
            armed = False
        else:
            p = qty.contact_point_s(state.reshape(NX, 1), model)
            inside = abs(float(p[0][0])) <= 0.5 * model.cart_length and abs(
                float(p[1][0])) <= 0.5 * model.cart_width
            armed = False
            if inside:
                events["touchdown_time_s"] = t_ev
                modes.phase[:] = Phase.CAPTURED
                modes.anchor_s[:, 0] = [float(c[0]) for c in p]
            else:
                events["miss_time_s"] = t_ev
        modes.refresh()
    return ReferenceResult(np.concatenate(ts), np.concatenate(ys, axis=1),
                           np.concatenate(phs), events, nfev)

