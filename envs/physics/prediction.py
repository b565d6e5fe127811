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
    rather than P; the position reported is P's at that instant either way. A copy stops
    once it is down, gone past ``x_max_m`` or on the ground (:class:`UavFlight`).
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
    flight = UavFlight(model, y, dt, platform_altitude_m(model), skids, controller, controls0)
    steps = int(np.ceil(t_max_s / dt)) + 1
    checks = {"stop_below": True, "x_max": x_max_m, "ground": True, "t_max": t_max_s}
    if callable(wind_f):  # the wind is asked at the start of every step
        for _ in range(steps):
            if not (flight.live & (flight.t < t_max_s)).any():
                break
            flight.fly(wind_f(flight.t.copy()), 1, **checks)
        flight.fly(None, 1, **checks)
    else:
        flight.fly(wind_f, steps, **checks)
    i = np.flatnonzero(flight.hit)
    at = flight.crossing(i)
    out = {k: np.full((3, n) if k in ("velocity_f", "velocity_p_f") else
                      (2, n) if k == "attitude_rad" else n, np.nan)
           for k in ("time_s", "x_m", "y_m", "velocity_f", "velocity_p_f", "attitude_rad")}
    for k, v in out.items():
        v[..., i] = at[k]
    return TouchdownPrediction(out["time_s"], out["x_m"], out["y_m"], out["velocity_f"],
                               flight.hit.copy(), out["velocity_p_f"], out["attitude_rad"],
                               flight.crashed.copy())


class UavFlight:
    """Free UAVs flown alone, the crossing of the platform plane located per step.

    The simulator's forces, integrator and autopilot (``predict_touchdown``, the oracle's
    ``LandingTask.replay_touchdown``). ``uav``: the rows ``(13, N)`` (flown in place);
    ``plane``: the platform plane's height above the rails per copy; ``skids``: the
    lowest skid pad reaches the plane (else P); ``controller``: the autopilot (asked with
    ``captured`` false) or ``None`` (the papers' fixed controls), from actuator positions
    ``controls0``. The compiled path (``kernel.fly``) needs a
    :class:`~envs.physics.actuators.KernelController`; the NumPy path (the ``numpy``
    backend, or numba absent) runs the same steps and checks over the whole batch.
    """

    def __init__(self, model: PhysicsModel, uav: np.ndarray, dt: float, plane: Any,
                 skids: bool, controller: Controller | None = None,
                 controls0: np.ndarray | None = None):
        from .simulator import resolve_backend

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
        self._full = np.zeros((26, n))  # a full state around the UAV rows, for quantities
        self.controller = controller
        self.act = Actuators(model)
        if controls0 is not None:
            self.act.position[:] = controls0
        self.compiled = resolve_backend(None) == "compiled" and (
            controller is None or isinstance(controller, KernelController))
        if self.compiled:
            self.packed = kernel.pack(model)
            self.skid = kernel.points(model.skid_rel)
            self.tips = kernel.points(model.tip_rel)
            self.diag_b = kernel.diagonal(model.I_b)
            self.scratch = kernel.scratch(n)
            self.mode, self.law = (kernel.CTRL_NONE, (np.zeros((1, 1)), np.zeros((1, 1)))) \
                if controller is None else (kernel.CTRL_AUTOPILOT, controller.kernel_law())
        else:
            self._rk, self._next = RK4(n, rows=13), np.empty_like(self.uav)
        self.h_prev = self.heights(self.uav)

    def heights(self, uav: np.ndarray, idx: Any = slice(None)) -> np.ndarray:
        """Height above the platform plane of P (or of its lowest skid), rows of copies idx."""
        if self.compiled:
            out = np.empty(uav.shape[1])
            kernel.heights(np.ascontiguousarray(uav), self.packed[idx], self.skid, self.skids,
                           self.plane[idx], out)
            return out
        model = self.model if isinstance(idx, slice) else self.model.take(idx)
        if not self.skids:
            return -qty.point_f(uav, model.contact_rel)[2] - self.plane[idx]
        r, (sx, sy, sz) = qty.quat_to_matrix(tuple(uav[3:7])), model.skid_rel
        return -(uav[2] + r[6] * sx + r[7] * sy + r[8] * sz).max(axis=0) - self.plane[idx]

    def on_ground(self) -> np.ndarray:
        """Copies whose skid or wing tip touches the ground now."""
        self._full[13:] = self.uav
        return qty.uav_lowest_point_z_f(self._full, self.model) >= self.model.ground_z

    def fly(self, wind: Any, steps: int, *, stop_below: bool = False, x_max: Any = np.inf,
            ground: bool = False, t_max: float = np.inf) -> np.ndarray:
        """Fly the live copies ``steps`` steps in the wind ``(3, N)``; the copies that hit.

        A copy whose height comes down through zero inside a step stops there (``hit``,
        ``t_hit`` the step's start, ``before`` its rows then, ``uav`` those at its end).
        Before each step a copy also stops: with ``stop_below`` when on or below the plane,
        with ``ground`` (``crashed``) when a skid or wing tip touches the ground, when P has
        passed ``x_max`` along the track, and (staying live) at ``t_max``.
        """
        w = np.zeros((3, self.n)) if wind is None else kernel.per_copy(wind, (3, self.n))
        hit0 = self.hit.copy()
        xm = kernel.per_copy(x_max, (self.n,))
        if self.compiled:
            fly = kernel.fly_parallel if self.n >= kernel.PARALLEL_FROM else kernel.fly
            fly(self.uav, self.t, self.live, self.packed, self.skid, self.tips, self.skids,
                self.plane, self.dt, int(steps), w, self.diag_b, self.mode, self.act.position,
                self.law[0], self.law[1], self.h_prev, self.hit, self.t_hit, self.before,
                self.scratch, bool(stop_below), xm, bool(ground), self.crashed, float(t_max))
        else:
            for _ in range(int(steps)):
                if not self._step(w, stop_below, xm, ground, t_max):
                    break
        return np.flatnonzero(self.hit & ~hit0)

    def _step(self, wind: np.ndarray, stop_below: bool, x_max: np.ndarray, ground: bool,
              t_max: float) -> bool:
        """One step of the NumPy path; whether any copy stepped."""
        m, dt, y = self.model, self.dt, self.uav
        if stop_below:
            self.live &= self.h_prev > 0.0
        if ground:
            down = self.live & self.on_ground()
            self.crashed |= down
            self.live &= ~down
        if np.isfinite(x_max).any():
            self.live &= ~(qty.point_f(y, m.contact_rel)[0] > x_max)
        move = self.live & (self.t < t_max)
        if not move.any():
            return False
        controls = None
        if self.controller is not None:  # held copies keep their memory and actuators
            held = np.flatnonzero(~move)
            memory, position = self.controller.memory[:, held], self.act.position[:, held]
            cmd = self.controller.command(self.t, y, wind, dt, None)
            controls = self.act.update(m, cmd, dt)
            self.controller.memory[:, held] = memory
            self.act.position[:, held] = position
        nxt = self._next
        self._rk.step(lambda tt, yy, o, _a: uav_derivative(tt, yy, m, wind, o, controls),
                      self.t, y, dt, nxt)
        q = nxt[3:7]
        q /= np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        h1 = self.heights(nxt)
        hit = move & (h1 <= 0.0) & (self.h_prev > 0.0)
        self.before[:, hit] = y[:, hit]
        self.t_hit[hit] = self.t[hit]
        self.hit |= hit
        self.live &= ~hit
        self.h_prev = np.where(move, h1, self.h_prev)
        y[:, move] = nxt[:, move]
        self.t = np.where(move, self.t + dt, self.t)
        return True

    def crossing(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        """Copies ``idx`` (that hit) where they met the plane, linear inside the step.

        ``time_s``; P's ``x_m``, ``y_m``; the centre of mass' ``velocity_f`` ``(3, k)`` and
        ``com_y_m``; P's ``velocity_p_f``; ``attitude_rad`` (roll, pitch) ``(2, k)``.
        """
        a, b = self.before[:, idx], self.uav[:, idx]
        h0, h1 = self.heights(a, idx), self.h_prev[idx]
        f = np.where(h0 > 0.0, h0 / np.where(h0 > 0.0, h0 - h1, 1.0), 0.0)
        sub = self.model.take(idx)
        pa, pb = _p_xy(a, sub), _p_xy(b, sub)
        ye = a + f * (b - a)
        r_e = qty.quat_to_matrix(tuple(ye[3:7]))
        return {"time_s": self.t_hit[idx] + f * self.dt,
                "x_m": pa[0] + f * (pb[0] - pa[0]), "y_m": pa[1] + f * (pb[1] - pa[1]),
                "com_y_m": a[1] + f * (b[1] - a[1]),
                "velocity_f": a[7:10] + f * (b[7:10] - a[7:10]),
                "velocity_p_f": np.stack(qty.point_velocity_f(ye, sub.contact_rel)),
                "attitude_rad": np.stack([np.arctan2(r_e[7], r_e[8]),
                                          -np.arcsin(np.clip(r_e[6], -1.0, 1.0))])}


def _p_xy(state: np.ndarray, model: PhysicsModel) -> tuple[Any, Any]:
    """P's along-track and lateral position from UAV rows."""
    r_b = qty.quat_to_matrix(tuple(state[3:7]))
    c = model.contact_rel
    return (state[0] + (r_b[0] * c[0] + r_b[1] * c[1] + r_b[2] * c[2]),
            state[1] + (r_b[3] * c[0] + r_b[4] * c[1] + r_b[5] * c[2]))
