"""Where and when a free UAV would come down on the platform plane of a resting cart.

The UAV flies uncontrolled, so its flight up to first contact does not depend on the cart:
a UAV-only run of the same forces (``dynamics.uav_derivative``) gives the instant at which
its contact point P reaches the platform plane of a level cart resting at its equilibrium
gap, and where along the track that happens. The papers' landing (the cart waits beneath
the calm-air touchdown point), the scenario screening and the oracle baseline start from
this prediction. With the simulator's step it reproduces the full model's flight to
rounding; a coarser ``dt_s`` serves screening.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import kernel
from . import quantities as qty
from ._alloc import tune_malloc
from .actuators import Actuators, Controller, KernelController
from .dynamics import uav_derivative
from .equilibrium import equilibrium_gap_m
from .integrator import RK4
from .model import PhysicsModel
from .params import BatchParams, LauncherParams

Wind = np.ndarray | Callable[[np.ndarray], np.ndarray] | None


@dataclass
class TouchdownPrediction:
    """Per copy: time, along-track and lateral position of P and the UAV's velocity there."""

    time_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    velocity_f: np.ndarray  #: (3, N) velocity of the UAV's centre of mass
    reached: np.ndarray  #: False where P stayed above the plane until ``t_max_s``
    #: (3, N) velocity of P itself (centre of mass plus rotation), and the UAV's attitude
    #: (roll, pitch) there; NaN where not reached
    velocity_p_f: np.ndarray | None = None
    attitude_rad: np.ndarray | None = None
    #: the UAV touched the ground (a skid or a wing tip) before P reached the plane
    crashed: np.ndarray | None = None


def platform_altitude_m(model: PhysicsModel) -> np.ndarray:
    """Height of the platform plane above the rails for a level cart at rest, unloaded."""
    return equilibrium_gap_m(model, False) + model.box_z - model.platform_z


def predict_touchdown(params: LauncherParams | BatchParams | PhysicsModel,
                      uav_rows: np.ndarray, wind_f: Wind = None, t_max_s: float = 30.0,
                      dt_s: float | None = None, x_max_m: Any = np.inf,
                      controller: Controller | None = None,
                      controls0: np.ndarray | None = None,
                      skids: bool = False) -> TouchdownPrediction:
    """Fly the UAV rows ``(13, N)`` alone and locate P's crossing of the platform plane.

    ``wind_f``: a constant wind ``(3,)``/``(3, N)``, or ``wind_f(t) -> (3, N)`` evaluated at
    the start of each step for all copies. ``dt_s``: the step (default: the parameter
    set's physics step). ``x_max_m``: copies whose P passes this along-track position
    (scalar or per copy) stop as not reached. ``controller``: the UAV's autopilot, asked
    at every step as in ``LauncherSim.step`` (through the same actuator lags, starting at
    ``controls0`` ``(3, N)``, default neutral); ``None``: the papers' fixed controls.
    ``skids``: touchdown is when the lowest skid pad reaches the plane (the platform contact)
    rather than P; the position reported is P's at that instant either way.
    Finished copies leave the batch, so a few long flights do not keep the whole batch
    running.
    """
    tune_malloc()
    y = np.array(uav_rows, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    n = y.shape[1]
    if isinstance(params, PhysicsModel):
        model = params
    else:
        model = PhysicsModel(params if isinstance(params, BatchParams) else params.batch(n))
    dt = float(model.params.base.numerics.dt_s if dt_s is None else dt_s)
    if UavFlight.usable(controller):
        return _predict_compiled(model, y, wind_f, t_max_s, dt, x_max_m, controller,
                                 controls0, skids)
    plane = np.broadcast_to(platform_altitude_m(model), (n,))
    x_max = np.broadcast_to(np.asarray(x_max_m, dtype=float), (n,))
    out_t, out_x, out_y = (np.full(n, np.nan) for _ in range(3))
    out_v = np.full((3, n), np.nan)
    reached = np.zeros(n, dtype=bool)
    active = np.arange(n)  # copies still flying, in batch order
    sub, plane_a, xmax_a = model, plane, x_max
    rk = RK4(n, rows=13)
    t = 0.0

    def p_alt(state: np.ndarray) -> tuple[Any, Any, Any]:
        r_b = qty.quat_to_matrix(tuple(state[3:7]))
        c = sub.contact_rel
        arm = [r_b[3 * i] * c[0] + r_b[3 * i + 1] * c[1] + r_b[3 * i + 2] * c[2] for i in range(3)]
        if skids:
            sx, sy, sz = sub.skid_rel
            low = (state[2] + r_b[6] * sx + r_b[7] * sy + r_b[8] * sz).max(axis=0)
            return state[0] + arm[0], state[1] + arm[1], -low - plane_a
        return state[0] + arm[0], state[1] + arm[1], -(state[2] + arm[2]) - plane_a

    crashed = np.zeros(n, dtype=bool)

    prev = p_alt(y)
    y_next = np.empty_like(y)
    out_vp = np.full((3, n), np.nan)
    out_att = np.full((2, n), np.nan)
    act = None
    if controller is not None:
        act = Actuators(model)
        if controls0 is not None:
            act.position[:] = np.asarray(controls0, dtype=float)
    for _ in range(int(np.ceil(t_max_s / dt)) + 1):
        done_now = prev[2] <= 0.0
        gone = ~done_now & (prev[0] > xmax_a)
        ground = ~done_now & (qty.uav_lowest_point_z_f(_full(y), sub) >= sub.ground_z)
        crashed[active[ground]] = True
        finish = done_now | gone | ground
        if finish.any():
            keep = ~finish
            active, y, plane_a, xmax_a = active[keep], y[:, keep], plane_a[keep], xmax_a[keep]
            prev = tuple(c[keep] for c in prev)
            if active.size == 0:
                break
            sub = model.take(active)
            rk = RK4(active.size, rows=13)
            y_next = np.empty_like(y)
            if act is not None:
                controller = controller.take(np.flatnonzero(keep))
                pos = act.position[:, keep]
                act = Actuators(sub)
                act.position[:] = pos
        if t >= t_max_s:
            break
        wind = wind_f(np.full(n, t)) if callable(wind_f) else wind_f
        if wind is not None:
            wind = np.ascontiguousarray(np.broadcast_to(
                np.asarray(wind, dtype=float).reshape(3, -1), (3, n))[:, active])
        controls = None
        if act is not None:
            cmd = controller.command(np.full(active.size, t), y, wind, dt, None)
            controls = act.update(sub, cmd, dt)
        rk.step(lambda tt, yy, o, _a, w=wind, m=sub, c=controls: uav_derivative(
            tt, yy, m, w, o, c), t, y, dt, y_next)
        q = y_next[3:7]
        q /= np.sqrt(np.sum(q * q, axis=0))
        cur = p_alt(y_next)
        hit = cur[2] <= 0.0
        if hit.any():
            g0, g1 = prev[2][hit], cur[2][hit]
            f = np.where(g0 > 0.0, g0 / np.where(g0 > 0.0, g0 - g1, 1.0), 0.0)
            i = active[hit]
            out_t[i] = t + f * dt
            out_x[i] = prev[0][hit] + f * (cur[0][hit] - prev[0][hit])
            out_y[i] = prev[1][hit] + f * (cur[1][hit] - prev[1][hit])
            out_v[:, i] = y[7:10, hit] + f * (y_next[7:10, hit] - y[7:10, hit])
            ye = y[:, hit] + f * (y_next[:, hit] - y[:, hit])
            out_vp[:, i] = np.stack(qty.point_velocity_f(ye, sub.contact_rel))
            r_e = qty.quat_to_matrix(tuple(ye[3:7]))
            out_att[0, i] = np.arctan2(r_e[7], r_e[8])
            out_att[1, i] = -np.arcsin(np.clip(r_e[6], -1.0, 1.0))
            reached[i] = True
        prev = cur
        y, y_next = y_next, y
        t += dt
    return TouchdownPrediction(out_t, out_x, out_y, out_v, reached, out_vp, out_att, crashed)


class UavFlight:
    """Free UAVs flown alone on the compiled path (``kernel.fly``).

    The simulator's forces, integrator and autopilot, with the crossing of the platform
    plane located per step. ``uav``: the rows ``(13, N)`` (flown in place); ``plane``: the
    platform plane's height above the rails per copy; ``skids``: the lowest skid pad
    reaches the plane (else P); ``controller``: a
    :class:`~envs.physics.actuators.KernelController` (the autopilot, asked with
    ``captured`` false) or ``None`` (the papers' fixed controls), starting at actuator
    positions ``controls0``.
    """

    def __init__(self, model: PhysicsModel, uav: np.ndarray, dt: float, plane: Any,
                 skids: bool, controller: KernelController | None = None,
                 controls0: np.ndarray | None = None):
        n = uav.shape[1]
        self.model, self.n, self.dt, self.skids = model, n, float(dt), bool(skids)
        self.uav = np.array(uav, dtype=float, order="C")
        self.before = np.zeros_like(self.uav)
        self.t = np.zeros(n)
        self.live = np.ones(n, dtype=bool)
        self.hit = np.zeros(n, dtype=bool)
        self.t_hit = np.full(n, np.nan)
        self.crashed = np.zeros(n, dtype=bool)
        self.plane = kernel.per_copy(plane, (n,))
        self.packed = kernel.pack(model)
        self.skid = kernel.points(model.skid_rel)
        self.tips = kernel.points(model.tip_rel)
        self.diag_b = kernel.diagonal(model.I_b)
        self.scratch = kernel.scratch(n)
        self.act = np.zeros((3, n))
        if controller is None:
            self.mode, self.law = kernel.CTRL_NONE, (np.zeros((1, 1)), np.zeros((1, 1)))
        else:
            self.mode, self.law = kernel.CTRL_AUTOPILOT, controller.kernel_law()
            self.act[:] = Actuators(model).position if controls0 is None else controls0
        self.h_prev = np.empty(n)
        kernel.heights(self.uav, self.packed, self.skid, self.skids, self.plane, self.h_prev)

    @staticmethod
    def usable(controller: Any) -> bool:
        """Whether the compiled path can fly this controller (and is the backend in use)."""
        from .simulator import resolve_backend

        return resolve_backend(None) == "compiled" and (
            controller is None or isinstance(controller, KernelController))

    def fly(self, wind: Any, steps: int, *, stop_below: bool = False, x_max: Any = np.inf,
            ground: bool = False, t_max: float = np.inf) -> np.ndarray:
        """Fly the live copies ``steps`` steps in the wind ``(3, N)``; the copies that hit."""
        w = np.zeros((3, self.n)) if wind is None else kernel.per_copy(wind, (3, self.n))
        hit0 = self.hit.copy()
        xm = kernel.per_copy(x_max, (self.n,))
        fly = kernel.fly_parallel if self.n >= kernel.PARALLEL_FROM else kernel.fly
        fly(self.uav, self.t, self.live, self.packed, self.skid, self.tips, self.skids,
                   self.plane, self.dt, int(steps), w, self.diag_b, self.mode,
                   self.act, self.law[0], self.law[1], self.h_prev, self.hit, self.t_hit,
                   self.before, self.scratch, bool(stop_below), xm, bool(ground),
                   self.crashed, float(t_max))
        return np.flatnonzero(self.hit & ~hit0)

    def fraction(self, idx: np.ndarray) -> np.ndarray:
        """Where inside its last step copy ``idx`` met the plane (linear in the height)."""
        h0 = np.empty(idx.size)
        kernel.heights(np.ascontiguousarray(self.before[:, idx]), self.packed[idx], self.skid,
                       self.skids, self.plane[idx], h0)
        h1 = self.h_prev[idx]
        return np.where(h0 > 0.0, h0 / np.where(h0 > 0.0, h0 - h1, 1.0), 0.0)


def _predict_compiled(model: PhysicsModel, y: np.ndarray, wind_f: Wind, t_max_s: float,
                      dt: float, x_max_m: Any, controller: Any, controls0: Any,
                      skids: bool) -> TouchdownPrediction:
    """:func:`predict_touchdown` on the compiled path (same steps and checks)."""
    n = y.shape[1]
    flight = UavFlight(model, y, dt, platform_altitude_m(model), skids, controller, controls0)
    steps = int(np.ceil(t_max_s / dt)) + 1
    if callable(wind_f):  # the wind is asked at the start of every step
        for _ in range(steps):
            if not (flight.live & (flight.t < t_max_s)).any():
                break
            flight.fly(wind_f(flight.t.copy()), 1, stop_below=True, x_max=x_max_m, ground=True,
                       t_max=t_max_s)
        flight.fly(None, 1, stop_below=True, x_max=x_max_m, ground=True, t_max=t_max_s)
    else:
        flight.fly(wind_f, steps, stop_below=True, x_max=x_max_m, ground=True, t_max=t_max_s)
    out_t, out_x, out_y = (np.full(n, np.nan) for _ in range(3))
    out_v, out_vp = np.full((3, n), np.nan), np.full((3, n), np.nan)
    out_att = np.full((2, n), np.nan)
    i = np.flatnonzero(flight.hit)
    if i.size:
        f = flight.fraction(i)
        a, b = flight.before[:, i], flight.uav[:, i]
        sub = model.take(i)
        pa, pb = _p_xy(a, sub), _p_xy(b, sub)
        out_t[i] = flight.t_hit[i] + f * dt
        out_x[i] = pa[0] + f * (pb[0] - pa[0])
        out_y[i] = pa[1] + f * (pb[1] - pa[1])
        out_v[:, i] = a[7:10] + f * (b[7:10] - a[7:10])
        ye = a + f * (b - a)
        out_vp[:, i] = np.stack(qty.point_velocity_f(ye, sub.contact_rel))
        r_e = qty.quat_to_matrix(tuple(ye[3:7]))
        out_att[0, i] = np.arctan2(r_e[7], r_e[8])
        out_att[1, i] = -np.arcsin(np.clip(r_e[6], -1.0, 1.0))
    return TouchdownPrediction(out_t, out_x, out_y, out_v, flight.hit.copy(), out_vp, out_att,
                               flight.crashed.copy())


def _p_xy(state: np.ndarray, model: PhysicsModel) -> tuple[Any, Any]:
    """P's along-track and lateral position from UAV rows."""
    r_b = qty.quat_to_matrix(tuple(state[3:7]))
    c = model.contact_rel
    return (state[0] + (r_b[0] * c[0] + r_b[1] * c[1] + r_b[2] * c[2]),
            state[1] + (r_b[3] * c[0] + r_b[4] * c[1] + r_b[5] * c[2]))


def _full(uav: np.ndarray) -> np.ndarray:
    """A ``(26, N)`` state whose UAV rows are ``uav`` (for the quantities of the full state)."""
    y = np.zeros((26, uav.shape[1]))
    y[13:] = uav
    return y
