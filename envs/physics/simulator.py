"""The batched launcher simulator: RK4 steps, phase events and per-copy metrics.

:class:`LauncherSim` holds the ``(26, N)`` state, each copy's time and phase, and advances
them with fixed-step RK4. Phase switches happen per copy inside the batch:

separation (attached to free)
    when the platform's force on the UAV, normal to the platform, stops pushing. The
    crossing is located inside the substep by linear interpolation of that force between
    the step's first and last RK4 stage; the copy is integrated to the event, switched, and
    integrated over the rest of the substep.
first contact (free to captured, or a miss)
    when the UAV's contact point P comes down through the platform plane; located the same
    way from P's clearance at both ends of the substep. Inside the cart's footprint the
    anchor A is recorded and the capture spring-damper acts from then on; outside it is a
    miss (recorded; the UAV flies on). Detection is armed for copies that start free;
    a UAV that separated on take-off is not re-captured.

Copies with an event are re-integrated as a gathered subset, so a copy's arithmetic is the
same alone or in any batch (bit for bit). A non-finite state raises
:class:`NonFiniteStateError` naming the copies.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from . import kernel
from . import quantities as qty
from ._alloc import tune_malloc
from .actuators import Actuators, Controller, KernelController
from .dynamics import Aux, Inputs, Modes, derivative
from .equilibrium import mount_uav, rest_state
from .integrator import RK4
from .model import PhysicsModel
from .params import (
    BATCHABLE,
    GROUPS,
    BatchParams,
    LauncherParams,
    ParameterError,
    check_value,
    load_params,
)
from .state import NX, Phase
from .stateful import Stateful

BACKENDS = ("compiled", "numpy")


def resolve_backend(backend: str | None) -> str:
    """The physics backend to use: ``backend``, else ``$MAGLAUNCH_BACKEND``, else the best."""
    source = "backend"
    if backend is None:
        backend = os.environ.get("MAGLAUNCH_BACKEND") or None
        source = "MAGLAUNCH_BACKEND"
    if backend is None:
        return "compiled" if kernel.AVAILABLE else "numpy"
    if backend not in BACKENDS:
        raise ValueError(f"{source} = {backend!r} is not allowed: one of {list(BACKENDS)}")
    if backend == "compiled" and not kernel.AVAILABLE:
        raise ValueError(f"{source} = 'compiled' is not allowed here: numba is not installed "
                         "(pip install numba, or use 'numpy')")
    return backend


class NonFiniteStateError(FloatingPointError):
    """The state of some copies became NaN or infinite."""

    def __init__(self, copies: np.ndarray, time_s: np.ndarray):
        self.copies = copies
        shown = ", ".join(str(int(i)) for i in copies[:20])
        more = f" and {copies.size - 20} more" if copies.size > 20 else ""
        super().__init__(
            f"non-finite state in copies [{shown}]{more} at t = "
            f"{np.round(time_s[copies[:5]], 6).tolist()} s"
        )


@dataclass
class EventLog(Stateful):
    """Per-copy event records; NaN until the event happened."""

    STATE = ("liftoff_time_s", "liftoff_speed_mps", "liftoff_distance_m", "touchdown_time_s",
             "touchdown_distance_m", "touchdown_point_s", "touchdown_velocity_s",
             "crossing_point_s", "touchdown_uav_euler_rad", "touchdown_com_s", "miss_time_s",
             "box_contact_time_s", "latch_time_s", "unlatch_time_s", "crash_time_s",
             "peak_reaction_force_N", "peak_box_force_N", "min_support_gap_m",
             "step_peak_reaction_force_N")

    n: int
    liftoff_time_s: np.ndarray = field(init=False)
    liftoff_speed_mps: np.ndarray = field(init=False)
    liftoff_distance_m: np.ndarray = field(init=False)
    touchdown_time_s: np.ndarray = field(init=False)
    touchdown_distance_m: np.ndarray = field(init=False)
    touchdown_point_s: np.ndarray = field(init=False)  #: (3, N) P in s at first contact
    touchdown_velocity_s: np.ndarray = field(init=False)  #: (3, N) P relative to the cart
    #: (3, N) P in s where it first came down through the platform plane (inside or not)
    crossing_point_s: np.ndarray = field(init=False)
    #: (3, N) the UAV's roll, pitch, yaw at first contact (inside the footprint)
    touchdown_uav_euler_rad: np.ndarray = field(init=False)
    #: (3, N) the UAV's centre of mass in s (from the cart origin) at first contact
    touchdown_com_s: np.ndarray = field(init=False)
    miss_time_s: np.ndarray = field(init=False)
    box_contact_time_s: np.ndarray = field(init=False)
    #: platform contact: when the latch closed (last time) and let go; ground contact
    latch_time_s: np.ndarray = field(init=False)
    unlatch_time_s: np.ndarray = field(init=False)
    crash_time_s: np.ndarray = field(init=False)
    peak_reaction_force_N: np.ndarray = field(init=False)
    #: the largest contact force of a support box on the rails (the brittle bulks' load)
    peak_box_force_N: np.ndarray = field(init=False)
    min_support_gap_m: np.ndarray = field(init=False)
    #: peak capture force within the last ``LauncherSim.step`` call (all its substeps)
    step_peak_reaction_force_N: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.clear(np.arange(self.n))

    def clear(self, idx: Any) -> None:
        """Forget the events of copies ``idx``."""
        for name in ("liftoff_time_s", "liftoff_speed_mps", "liftoff_distance_m",
                     "touchdown_time_s", "touchdown_distance_m", "miss_time_s",
                     "box_contact_time_s", "latch_time_s", "unlatch_time_s", "crash_time_s"):
            if not hasattr(self, name):
                setattr(self, name, np.full(self.n, np.nan))
            getattr(self, name)[idx] = np.nan
        for name in ("touchdown_point_s", "touchdown_velocity_s", "crossing_point_s",
                     "touchdown_uav_euler_rad", "touchdown_com_s"):
            if not hasattr(self, name):
                setattr(self, name, np.full((3, self.n), np.nan))
            getattr(self, name)[:, idx] = np.nan
        if not hasattr(self, "peak_reaction_force_N"):
            self.peak_reaction_force_N = np.zeros(self.n)
            self.peak_box_force_N = np.zeros(self.n)
            self.min_support_gap_m = np.full(self.n, np.inf)
            self.step_peak_reaction_force_N = np.zeros(self.n)
        self.step_peak_reaction_force_N[idx] = 0.0
        self.peak_reaction_force_N[idx] = 0.0
        self.peak_box_force_N[idx] = 0.0
        self.min_support_gap_m[idx] = np.inf


def _as_batch(params: LauncherParams | BatchParams | str, num_copies: int | None,
              overrides: dict[str, Any] | None) -> BatchParams:
    if isinstance(params, str):
        params = load_params(params)
    if isinstance(params, BatchParams):
        if overrides:
            raise ParameterError("overrides are not allowed with BatchParams: build them in")
        if num_copies is not None and num_copies != params.num_copies:
            raise ParameterError(
                f"num_copies = {num_copies} is not allowed: the BatchParams hold "
                f"{params.num_copies} copies"
            )
        return params
    return params.batch(1 if num_copies is None else num_copies, overrides)


class LauncherSim(Stateful):
    """N copies of the coupled cart-UAV model, advanced together with fixed-step RK4.

    Parameters
    ----------
    params
        a parameter set (name, :class:`LauncherParams`) or per-copy :class:`BatchParams`.
    num_copies
        batch size N (default 1, or the size of ``params`` when it is a batch).
    overrides
        per-copy overrides ``{"group.field": scalar or (N,) array}``.
    contact
        whether first contact with the platform is detected (False for UAV-only runs).
    contact_model
        ``"point"``: the papers' capture spring-damper at the UAV's contact point P;
        ``"platform"``: the UAV's skid pads on the compliant platform with friction and a
        latch (docs/model.md).
    backend
        ``"compiled"``: the physics steps run in :mod:`envs.physics.kernel` (numba);
        ``"numpy"``: in :mod:`envs.physics.dynamics`; ``None`` (default): the environment
        variable ``MAGLAUNCH_BACKEND`` if set, else compiled where numba is installed.
    """

    #: checkpointed state (``envs.physics.stateful``); the per-copy parameters too
    STATE = ("_y", "t", "armed", "uav_x0", "_clearance", "_lag", "_lagging", "seated_s",
             "frozen")
    PARTS = ("modes", "events", "actuators")
    #: the other half of the state's double buffer, RK4's stages, the step's forces, the
    #: compiled path's view of the model
    TRANSIENT = ("_y_next", "_rk", "_aux0", "_aux1", "_compiled")
    FLEXIBLE = ("params.",)  # the per-copy parameters set so far

    def __init__(self, params: LauncherParams | BatchParams | str = "gabriel",
                 num_copies: int | None = None, overrides: dict[str, Any] | None = None, *,
                 contact: bool = True, contact_model: str = "point",
                 backend: str | None = None):
        if contact_model not in ("point", "platform"):
            raise ValueError(f"contact_model = {contact_model!r} is not allowed: 'point' or "
                             "'platform'")
        self.backend = resolve_backend(backend)
        self._compiled: tuple[Any, ...] | None = None
        tune_malloc()
        bp = _as_batch(params, num_copies, overrides)
        self.params = bp.base
        self.model = PhysicsModel(bp)
        self.n = bp.num_copies
        self.dt = float(self.params.numerics.dt_s)
        self.substeps = self.params.substeps
        self.contact = contact
        self.contact_model = contact_model
        self._y = np.zeros((NX, self.n))
        self._y_next = np.zeros((NX, self.n))
        self.t = np.zeros(self.n)
        self.modes = Modes.empty(self.n, platform=contact_model == "platform")
        self.armed = np.zeros(self.n, dtype=bool)
        self.uav_x0 = np.zeros(self.n)
        self._clearance = np.full(self.n, np.inf)
        self._lag = np.zeros(self.n)  # time a copy stopped at an event still has to make up
        self._lagging = False
        self.events = EventLog(self.n)
        self.actuators = Actuators(self.model)
        #: the ground under the track (a UAV touching it has crashed); checked at the end of
        #: every ``step`` call for copies that fly (not while attached)
        self._ground = True
        #: platform contact: how long each copy has sat on every skid, slow (the latch's dwell)
        self.seated_s = np.zeros(self.n)
        #: copies that :meth:`step` holds where they are (:meth:`freeze`)
        self.frozen = np.zeros(self.n, dtype=bool)
        self._rk = RK4(self.n)
        self._aux0 = Aux()
        self._aux1 = Aux()
        # start valid: carts at rest at their equilibrium gap with the UAV mounted
        self.set_state(rest_state(self.model, 0.0, loaded=True), Phase.ATTACHED)

    # ---- state --------------------------------------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """The current ``(26, N)`` state (a live view: copy it to keep it)."""
        return self._y

    @property
    def phase(self) -> np.ndarray:
        """Per-copy :class:`Phase` values (int8)."""
        return self.modes.phase

    def set_state(self, y: np.ndarray, phase: Any, idx: Any = None, *,
                  cooling_state: np.ndarray | None = None) -> None:
        """Start copies ``idx`` (default all) from state ``y`` (``(26, len(idx))``).

        The suspension is field-cooled at ``cooling_state`` (default: ``y`` itself): the
        lateral box positions, gaps and the roll/pitch attitude there are the flux-trapping
        references. Attached copies get their UAV rows from the mounting. Events and metrics
        of these copies are cleared.
        """
        idx = np.arange(self.n) if idx is None else np.atleast_1d(np.asarray(idx))
        y = np.asarray(y, dtype=float)
        if y.ndim == 1:
            y = y[:, None]
        if y.shape != (NX, idx.size):
            raise ValueError(f"state shape {y.shape} is not allowed: must be ({NX}, {idx.size})")
        phase = np.broadcast_to(np.asarray(phase, dtype=np.int8), (idx.size,))
        if not np.all(np.isin(phase, [p.value for p in Phase])):
            raise ValueError(f"phase = {phase} is not allowed: must be one of {list(Phase)}")
        if not np.all(np.isfinite(y)):
            bad = np.flatnonzero(~np.all(np.isfinite(y), axis=0))
            raise NonFiniteStateError(idx[bad], np.zeros(self.n))
        y = y.copy()
        for sl in (slice(3, 7), slice(16, 20)):
            y[sl] /= np.sqrt(np.sum(y[sl] ** 2, axis=0))
        sub = self.model.take(idx)
        att = phase == Phase.ATTACHED
        if att.any():
            mount_uav(sub, y, att)
        self._y[:, idx] = y
        self.t[idx] = 0.0
        self._lag[idx] = 0.0
        self._lagging = bool(self._lag.any())
        self.modes.phase[idx] = phase
        self.modes.anchor_s[:, idx] = 0.0
        self.modes.latched[idx] = False
        self.seated_s[idx] = 0.0
        self.frozen[idx] = False
        self._cool(idx, y if cooling_state is None else np.asarray(cooling_state, dtype=float),
                   sub)
        self.modes.refresh()
        self.armed[idx] = self.contact & (phase == Phase.FREE)
        self.uav_x0[idx] = qty.uav_reference_f(y, sub)[0]
        self._clearance[idx] = np.where(self.armed[idx], self._clearance_of(y, sub), np.inf)
        self.events.clear(idx)
        self.actuators.reset(idx, sub)

    def state_dict(self) -> dict[str, np.ndarray]:
        """The declared state, and the per-copy parameters as ``params.<group.field>``."""
        out = super().state_dict()
        bp = self.model.params
        out.update({f"params.{k}": np.array(bp.values[k]) for k in bp.per_copy})
        return out

    def _load(self, state: dict[str, np.ndarray]) -> None:
        params = {k[7:]: v for k, v in state.items() if k.startswith("params.")}
        for name, value in params.items():
            if name not in BATCHABLE or np.shape(value) != (self.n,):
                raise ValueError(f"state params.{name} of shape {np.shape(value)} is not "
                                 f"allowed: per-copy parameters are the names of BATCHABLE, "
                                 f"shape ({self.n},)")
        self.set_params(np.arange(self.n), params)  # validated; the model rebuilt
        super()._load(state)

    def freeze(self, idx: Any, frozen: bool = True) -> None:
        """Hold copies ``idx`` where they are (``frozen``), or let them run again.

        :meth:`step` does not advance a frozen copy: its state, time, phase, events, latch
        and actuators stay as they are, and so does the memory of a controller that the
        compiled path runs (the autopilot). An evaluation holds the copies whose episode
        has ended while the others run on; :meth:`set_state` lets a copy run again.
        """
        self.frozen[np.atleast_1d(np.asarray(idx))] = bool(frozen)

    def set_actuators(self, idx: Any, values: np.ndarray) -> None:
        """Set the actuator positions ``(3, len(idx))`` of copies ``idx``.

        Call it after :meth:`set_state` (which sets them neutral), e.g. with the trim of a
        UAV that starts in steady flight.
        """
        idx = np.atleast_1d(np.asarray(idx))
        values = np.asarray(values, dtype=float)
        if values.shape != (3, idx.size) or not np.all(np.isfinite(values)):
            raise ValueError(f"actuator values of shape {values.shape} are not allowed: must "
                             f"be finite, shape (3, {idx.size})")
        self.actuators.reset(idx, self.model.take(idx), values)

    def set_params(self, idx: Any, overrides: dict[str, Any]) -> None:
        """Change per-copy parameters of copies ``idx`` (e.g. a new episode's UAV thrust).

        ``overrides``: ``{"group.field": value or (len(idx),) array}`` for scalar fields
        (:data:`~envs.physics.params.BATCHABLE`), validated like any parameter. Call it before
        :meth:`set_state` for those copies: derived quantities (the attached body's inertia,
        ...) are recomputed.
        """
        idx = np.atleast_1d(np.asarray(idx))
        bp = self.model.params
        values = dict(bp.values)
        for path, value in overrides.items():
            if path not in BATCHABLE:
                group, _, name = path.partition(".")
                raise ParameterError(
                    f"{path!r} is not allowed as a per-copy parameter: choose from {BATCHABLE}"
                    if path not in values else f"{path} is shared by all copies (not per copy)")
            current = np.array(np.broadcast_to(np.asarray(values[path], dtype=float),
                                               (self.n,)), dtype=float)
            current[idx] = value
            group, _, name = path.partition(".")
            meta = {f.name: f for f in fields(GROUPS[group])}[name].metadata
            values[path] = np.asarray(check_value(path, current, meta), dtype=float)
        self.model = PhysicsModel(BatchParams(bp.base, self.n, values))

    def _clearance_of(self, y: np.ndarray, model: PhysicsModel) -> Any:
        """The first-contact event function: height above the platform plane.

        P's height for the point contact, the lowest skid's for the platform contact.
        """
        if self.modes.platform:
            return qty.skid_clearance_m(y, model)[0]
        return qty.platform_clearance_m(y, model)

    def _cool(self, idx: np.ndarray, y: np.ndarray, sub: PhysicsModel) -> None:
        gap, lat = qty.box_gaps_and_lateral_m(y, sub)
        r = qty.cart_attitude_in_track(y, sub)
        self.modes.set_cooling(idx, sub, lat, gap, r[6], r[7])

    # ---- stepping -----------------------------------------------------------------------
    def step(self, motor_force_N: Any, wind_f: Any = None, uav_force_f: Any = None,
             substeps: int = 1, controls: Controller | np.ndarray | None = None) -> None:
        """Advance every copy by ``substeps`` physics steps with inputs held constant.

        ``motor_force_N``: commanded motor thrust per copy (N,) or scalar (clipped to the
        motor limit); ``wind_f``: wind ``(3,)`` or ``(3, N)``; ``uav_force_f``: extra force on
        the UAV ``(3,)`` or ``(3, N)``; ``controls``: the UAV's control commands, either an
        array ``(3, N)`` held over the call or a :class:`~envs.physics.actuators.Controller`
        asked at every physics step (an autopilot's inner loop), both through the actuator
        lags; ``None``: the papers' fixed controls. On return every copy has advanced by
        exactly ``substeps * dt``.
        """
        n = self.n
        # contiguous copies: NumPy's loops over broadcast (stride-0) views are slow
        u = Inputs(kernel.per_copy(motor_force_N, (n,)),
                   None if wind_f is None else kernel.per_copy(wind_f, (3, n)),
                   None if uav_force_f is None else kernel.per_copy(uav_force_f, (3, n)))
        held = None
        if controls is not None and not hasattr(controls, "command"):
            held = np.asarray(controls, dtype=float)
            if held.shape != (3, n) or not np.all(np.isfinite(held)):
                raise ValueError(f"controls of shape {held.shape} are not allowed: a finite "
                                 f"(3, {n}) array of commands or a Controller")
        self.events.step_peak_reaction_force_N[:] = 0.0
        if self.backend == "compiled":
            self._step_compiled(u, held, controls, int(substeps))
            return
        kept = self._hold(controls) if self.frozen.any() else None
        for _ in range(int(substeps)):
            if controls is not None:
                h = self.dt + self._lag if self._lagging else self.dt
                cmd = held if held is not None else controls.command(
                    self.t, self._y[13:], u.wind_f, h, self.modes.captured)
                u.controls = self.actuators.update(self.model, cmd, h)
            self._substep(u)
        if self._lagging:
            self._catch_up(u)
        if self._ground:  # once per call: a falling UAV moves centimetres per control step
            self._ground_contact(self._y)
        if kept is not None:
            kept()
        if not np.isfinite(self._y).all():
            bad = np.flatnonzero(~np.isfinite(self._y).all(axis=0))
            raise NonFiniteStateError(bad, self.t)

    def _hold(self, controls: Any) -> Any:
        """The NumPy path's :meth:`freeze`: a function that puts the frozen copies back."""
        idx = np.flatnonzero(self.frozen)
        # by name: the state buffers swap at every substep
        names = [(owner, key) for owner in (self, self.modes, self.events, self.actuators)
                 for key, a in vars(owner).items()
                 if isinstance(a, np.ndarray) and a.shape[-1:] == (self.n,) and key != "frozen"]
        saved = [getattr(owner, key)[..., idx].copy() for owner, key in names]
        memory = controls.kernel_law()[1] if isinstance(controls, KernelController) else None
        kept_memory = None if memory is None else memory[:, idx].copy()

        def put_back() -> None:
            for (owner, key), value in zip(names, saved, strict=True):
                getattr(owner, key)[..., idx] = value
            if memory is not None:
                memory[:, idx] = kept_memory
            self.modes.refresh()

        return put_back

    def kernel_rows(self) -> np.ndarray:
        """The model's parameters as the compiled path reads them (``kernel.pack``)."""
        return self._kernel_inputs()[1]

    def _kernel_inputs(self) -> tuple[Any, ...]:
        """The compiled path's view of the model, rebuilt when the model changes."""
        if self._compiled is None or self._compiled[0] is not self.model:
            m = self.model
            diag = (kernel.diagonal(m.I_s), kernel.diagonal(m.I_b), kernel.diagonal(m.I_G))
            self._compiled = (m, kernel.pack(m), kernel.points(m.skid_rel),
                              kernel.points(m.tip_rel), diag, np.zeros((3, self.n)),
                              kernel.scratch(self.n), np.zeros(self.n, dtype=np.int64))
        return self._compiled

    def _step_compiled(self, u: Inputs, held: np.ndarray | None, controls: Any,
                       substeps: int) -> None:
        """:meth:`step` on the compiled path (same semantics, see envs.physics.kernel)."""
        _, packed, skid, tips, diag, zeros, work, flags = self._kernel_inputs()
        advance = kernel.advance_parallel if self.n >= kernel.PARALLEL_FROM else kernel.advance
        modes, ev = self.modes, self.events
        ev1 = tuple(getattr(ev, name) for name in kernel.EVENTS_1D)
        ev3 = tuple(getattr(ev, name) for name in kernel.EVENTS_3D)
        wind = zeros if u.wind_f is None else u.wind_f
        extra = zeros if u.uav_force_f is None else u.uav_force_f
        motor = u.motor_force_N

        def run(nsub: int, mode: int, ctrl: np.ndarray, finish: bool,
                law: tuple[np.ndarray, np.ndarray] = (zeros, zeros)) -> int:
            advance(
                self._y, self.t, self._lag, modes.phase, self.armed, self._clearance,
                modes.anchor_s, modes.cool_h_m, modes.cool_pitch, modes.cool_roll,
                modes.cool_y_sums, modes.latched, modes.latch_anchor_s, modes.latch_q0,
                self.seated_s, self.actuators.position, self.uav_x0, ev1, ev3, packed, skid,
                tips, bool(modes.platform), bool(self._ground), diag, float(self.dt), int(nsub),
                motor, wind, extra, mode, kernel.per_copy(ctrl, (3, self.n)), bool(finish),
                work, flags, law[0], law[1], self.frozen)
            return int(np.bitwise_or.reduce(flags)) if self.n > 1 else int(flags[0])

        status = 0
        if controls is None:
            status = run(substeps, kernel.CTRL_NONE, zeros, True)
        elif held is not None:
            status = run(substeps, kernel.CTRL_COMMAND, held, True)
        elif isinstance(controls, KernelController):  # the autopilot, inside the kernel
            rows, memory = controls.kernel_law()
            if rows.shape[0] != self.n:
                raise ValueError(f"controller of {rows.shape[0]} copies is not allowed: the "
                                 f"simulator has {self.n}")
            status = run(substeps, kernel.CTRL_AUTOPILOT, zeros, True, (rows, memory))
        else:  # a Controller is asked at every physics step, as on the NumPy path
            for s in range(substeps):
                lagging = bool(self._lag.any())
                h = self.dt + self._lag if lagging else self.dt
                cmd = controls.command(self.t, self._y[13:], u.wind_f, h, modes.captured)
                pos = self.actuators.update(self.model, cmd, h)
                st = run(1, kernel.CTRL_POSITION, pos, s == substeps - 1)
                if st & kernel.CHANGED:
                    modes.refresh()
                status |= st
        if status & kernel.CHANGED:
            modes.refresh()
        self._lagging = False
        if status & kernel.NONFINITE:
            bad = np.flatnonzero(~np.isfinite(self._y).all(axis=0))
            raise NonFiniteStateError(bad, self.t)

    def _rhs(self, model: PhysicsModel, u: Inputs, modes: Modes):  # noqa: ANN202
        def rhs(t: Any, y: np.ndarray, out: np.ndarray, aux: Aux | None) -> np.ndarray:
            return derivative(t, y, model, u, modes, out, aux)

        return rhs

    def _substep(self, u: Inputs) -> None:
        """One RK4 step for all copies; copies with an event stop at it.

        A copy whose phase switches inside the step is set to its state at the event
        (RK4's continuous extension, no extra evaluation) and switched there; it lags the
        other copies by the rest of the step, which its next step (``dt + lag``) or the
        catch-up at the end of :meth:`step` makes up.
        """
        y0, y1 = self._y, self._y_next
        modes, model, rk = self.modes, self.model, self._rk
        a0, a1 = self._aux0, self._aux1
        h = self.dt + self._lag if self._lagging else self.dt
        rk.step(self._rhs(model, u, modes), self.t, y0, h, y1, a0, a1)
        _finish_step(model, modes, y1)
        self._track(a0)
        t_old = self.t.copy() if self._lagging else None
        self.t += h
        self._lag[:] = 0.0
        self._lagging = False
        if modes.any_attached:
            p0, p1 = a0.push_N, a1.push_N
            sep = modes.attached & (p1 <= 0.0)
            if sep.any():
                idx = np.flatnonzero(sep)
                self._event("separation", idx, _crossing(p0[idx], p1[idx]), h, y0, y1, t_old)
        if self.armed.any():
            c1 = np.where(self.armed, self._clearance_of(y1, model), np.inf)
            hit = self.armed & (c1 <= 0.0)
            if hit.any():
                idx = np.flatnonzero(hit)
                self._event("contact", idx, _crossing(self._clearance[idx], c1[idx]), h, y0, y1,
                            t_old)
                c1[idx] = np.inf
            self._clearance = c1
        if modes.platform and modes.any_captured:
            self._latch(y1, a1)
        self._y, self._y_next = y1, y0

    def _latch(self, y: np.ndarray, aux: Aux) -> None:
        """Close the latch where two skids touch and the UAV is slow and level on the cart.

        Closing needs the slow contact within ``latch_tilt_rad`` of level for
        ``latch_dwell_s``; the latch lets go where its force exceeds its strength.
        """
        modes, model, ev = self.modes, self.model, self.events
        changed = False
        if modes.any_latched and aux.latch_f is not None:
            f = aux.latch_f
            broke = modes.latched & (np.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
                                     > model.latch_strength)
            if broke.any():
                modes.latched &= ~broke
                ev.unlatch_time_s[broke] = self.t[broke]
                changed = True
        if aux.pad_N is not None:
            rel = qty.uav_velocity_relative_to_cart_f(y)
            slow = (rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2) < model.latch_speed ** 2
            level = qty.uav_tilt_rad(y) < model.latch_tilt
            seated = modes.captured & ~modes.latched & (
                np.count_nonzero(aux.pad_N > 0.0, axis=0) >= 2) & slow & level
            self.seated_s = np.where(seated, self.seated_s + self.dt, 0.0)
            close = seated & (self.seated_s >= model.latch_dwell - 1e-12)
            if close.any():
                idx = np.flatnonzero(close)
                sub = model.take(idx)
                yy = y[:, idx]
                modes.latch_anchor_s[:, idx] = np.stack(qty.uav_com_in_cart_s(yy, sub))
                modes.latch_q0[:, idx] = np.stack(qty.uav_attitude_in_cart(yy))
                modes.latched[idx] = True
                ev.latch_time_s[idx] = self.t[idx]
                changed = True
        if changed:
            modes.refresh()

    def _ground_contact(self, y: np.ndarray) -> None:
        """A UAV whose skid or wing tip touches the ground has crashed: it lies there."""
        modes = self.modes
        low = qty.uav_lowest_point_z_f(y, self.model) >= self.model.ground_z
        # the papers' capture point holds a caught UAV on the cart whatever it touches
        hit = low & ~modes.crashed & ~modes.attached & (modes.captured <= modes.platform)
        if hit.any():
            self.events.crash_time_s[hit] = self.t[hit]
            modes.phase[hit] = Phase.CRASHED
            modes.latched[hit] = False
            y[20:26, hit] = 0.0
            self.armed[hit] = False
            modes.refresh()

    def _event(self, kind: str, idx: np.ndarray, theta: np.ndarray, h: Any, y0: np.ndarray,
               y1: np.ndarray, t_old: np.ndarray | None) -> None:
        """Stop copies ``idx`` at their event inside the step just taken and switch them."""
        hh = h[idx] if isinstance(h, np.ndarray) else h
        rk = self._rk
        ks = [k[:, idx] for k in (rk.k1, rk.k2, rk.k3, rk.k4)]
        ye = _dense_output(y0[:, idx], ks, theta, hh)
        model = self.model.take(idx)
        modes = self.modes.take(idx)
        _finish_step(model, modes, ye)
        t0 = self.t[idx] - hh if t_old is None else t_old[idx]
        te = t0 + theta * hh
        if kind == "separation":
            self.events.liftoff_time_s[idx] = te
            self.events.liftoff_speed_mps[idx] = qty.uav_speed_mps(ye)
            self.events.liftoff_distance_m[idx] = qty.uav_reference_f(ye, model)[0] - \
                self.uav_x0[idx]
            modes.phase[:] = Phase.FREE
        else:
            if self.modes.platform:  # the skid that touches first
                p, vel = (np.asarray(a) for a in qty.skid_point_and_velocity_s(ye, model))
            else:
                p, vel = (np.asarray(a) for a in qty.contact_point_and_velocity_s(ye, model))
            inside = (np.abs(p[0]) <= 0.5 * model.cart_length) & (
                np.abs(p[1]) <= 0.5 * model.cart_width)
            self.armed[idx] = False
            self.events.miss_time_s[idx[~inside]] = te[~inside]
            self.events.crossing_point_s[:, idx] = p
            if not inside.any():
                return  # a miss changes no dynamics: the full step stands
            if not inside.all():
                keep = np.flatnonzero(inside)
                idx, te, ye, p, vel = idx[keep], te[keep], ye[:, keep], p[:, keep], vel[:, keep]
                model, modes = model.take(keep), modes.take(keep)
            self.events.touchdown_time_s[idx] = te
            self.events.touchdown_point_s[:, idx] = p
            self.events.touchdown_velocity_s[:, idx] = vel
            self.events.touchdown_uav_euler_rad[:, idx] = np.stack(qty.uav_euler_rad(ye))
            self.events.touchdown_com_s[:, idx] = np.stack(qty.uav_com_in_cart_s(ye, model))
            self.events.touchdown_distance_m[idx] = qty.uav_reference_f(ye, model)[0] - \
                self.uav_x0[idx]
            modes.phase[:] = Phase.CAPTURED
            modes.anchor_s[:] = p
        y1[:, idx] = ye
        self._lag[idx] = self.t[idx] - te
        self.t[idx] = te
        self._lagging = True
        self.modes.put(idx, modes)

    def _catch_up(self, u: Inputs) -> None:
        """Bring copies that stopped at an event in the last step up to the common time."""
        idx = np.flatnonzero(self._lag > 0.0)
        if idx.size:
            model, modes, uu = self.model.take(idx), self.modes.take(idx), u.take(idx)
            y = self._y[:, idx]
            out = np.empty_like(y)
            RK4(idx.size).step(self._rhs(model, uu, modes), self.t[idx], y, self._lag[idx], out)
            _finish_step(model, modes, out)
            self._y[:, idx] = out
            self.t[idx] += self._lag[idx]
            if self.armed[idx].any():
                self._clearance[idx] = np.where(self.armed[idx], self._clearance_of(out, model),
                                                np.inf)
        self._lag[:] = 0.0
        self._lagging = False

    def _track(self, aux: Aux) -> None:
        ev = self.events
        g = aux.gaps_m
        gmin = np.minimum(np.minimum(g[0], g[1]), np.minimum(g[2], g[3]))
        np.minimum(ev.min_support_gap_m, gmin, out=ev.min_support_gap_m)
        if gmin.min() <= 0.0:
            touching = (gmin <= 0.0) & np.isnan(ev.box_contact_time_s)
            ev.box_contact_time_s[touching] = self.t[touching]
            np.maximum(ev.peak_box_force_N, self.model.k_contact * np.maximum(-gmin, 0.0),
                       out=ev.peak_box_force_N)
        if aux.reaction_f is not None:
            f = aux.reaction_f
            mag = np.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
            np.maximum(ev.peak_reaction_force_N, mag, out=ev.peak_reaction_force_N)
            np.maximum(ev.step_peak_reaction_force_N, mag, out=ev.step_peak_reaction_force_N)


def _crossing(g0: np.ndarray, g1: np.ndarray) -> np.ndarray:
    """Fraction of the step at which a function going from ``g0 > 0`` to ``g1 <= 0`` is 0."""
    g0 = np.maximum(g0, 0.0)
    denom = g0 - g1
    return np.clip(np.where(denom > 0.0, g0 / np.where(denom > 0.0, denom, 1.0), 0.0), 0.0, 1.0)


def _dense_output(y0: np.ndarray, k: list[np.ndarray], theta: np.ndarray, h: Any) -> np.ndarray:
    """RK4's continuous extension (third order) at ``t0 + theta h`` from the stage slopes."""
    t2, t3 = theta * theta, theta * theta * theta
    b1 = theta - 1.5 * t2 + (2.0 / 3.0) * t3
    b23 = t2 - (2.0 / 3.0) * t3
    b4 = -0.5 * t2 + (2.0 / 3.0) * t3
    return y0 + h * (b1 * k[0] + b23 * (k[1] + k[2]) + b4 * k[3])


def _finish_step(model: PhysicsModel, modes: Modes, y: np.ndarray) -> None:
    """Renormalise the quaternions and project attached UAVs back onto their mounting."""
    for a, b in ((3, 7), (16, 20)):
        q = y[a:b]
        q /= np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if modes.any_attached:
        mount_uav(model, y, modes.attached)
