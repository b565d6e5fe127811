"""The UAV's control inputs: elevator, aileron and propeller thrust, each a first-order lag.

A :class:`Controller` (an autopilot) returns commands ``(3, N)`` from the UAV's state at
every physics step; :class:`Actuators` clips them to the limits of the parameter set
(``actuators.*``: surfaces +-limit, thrust 0 to ``thrust_max_N``) and moves the actuator
positions toward them as first-order lags, discretised exactly for a command held over the
step (servo time constant for the surfaces, propulsion time constant for the thrust). The
positions are then held over the RK4 step (``Inputs.controls``).

Rows: 0 elevator [rad] (trailing edge down positive: nose-down moment), 1 aileron [rad]
(positive rolls the right wing down), 2 thrust [N] along the body x axis. Without a
controller the UAV flies with the papers' fixed controls (``Inputs.controls = None``); a
controller that commands the neutral positions (0, 0, ``uav.thrust_N``) reproduces that
flight bit for bit.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from .model import PhysicsModel
from .stateful import Stateful

ELEVATOR, AILERON, THRUST = 0, 1, 2


class Controller(Protocol):
    """What the simulator asks for the UAV's control inputs (an autopilot)."""

    def command(self, t: np.ndarray, uav: np.ndarray, wind_f: np.ndarray | None, dt: Any,
                captured: np.ndarray | None) -> np.ndarray:
        """Commands ``(3, N)`` from the UAV rows ``(13, N)`` at times ``t``.

        ``wind_f``: the wind ``(3, N)`` over the coming step (``None``: calm); ``dt``: the
        step about to be taken (float or per copy); ``captured``: copies whose UAV is
        caught on the cart (``None`` in UAV-only flights). Called once per physics step.
        """

    def take(self, idx: np.ndarray) -> Controller:
        """The controller of copies ``idx`` (its per-copy memory copied)."""


class KernelController:
    """A :class:`Controller` whose law the compiled physics path runs itself.

    ``kernel_law()`` returns the law's per-copy rows ``(N, K)`` and its memory ``(M, N)``
    (the layout of :mod:`envs.physics.kernel`'s autopilot); the kernel updates the memory in
    place, so the controller's own NumPy ``command`` and the kernel share one state.
    """

    def kernel_law(self) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError


def neutral(model: PhysicsModel, n: int) -> np.ndarray:
    """The papers' fixed controls ``(3, n)``: surfaces neutral, thrust ``uav.thrust_N``."""
    out = np.zeros((3, n))
    out[THRUST] = model.thrust0
    return out


class Actuators(Stateful):
    """Actuator positions ``(3, N)`` of N copies (start neutral)."""

    STATE = ("position",)

    def __init__(self, model: PhysicsModel):
        self.position = neutral(model, model.num_copies)

    def reset(self, idx: Any, model: PhysicsModel, values: np.ndarray | None = None) -> None:
        """Set copies ``idx`` to ``values`` ``(3, k)`` (default neutral); ``model``: theirs."""
        idx = np.atleast_1d(np.asarray(idx))
        self.position[:, idx] = neutral(model, idx.size) if values is None else values

    def update(self, model: PhysicsModel, command: np.ndarray, dt: Any) -> np.ndarray:
        """Move toward ``command`` (clipped to the limits) over ``dt``; returns the positions."""
        pos = self.position
        de = np.minimum(np.maximum(command[ELEVATOR], -model.elevator_limit),
                        model.elevator_limit)
        da = np.minimum(np.maximum(command[AILERON], -model.aileron_limit), model.aileron_limit)
        th = np.minimum(np.maximum(command[THRUST], 0.0), model.thrust_max)
        a_s = -np.expm1(-dt / model.servo_tau)
        a_t = -np.expm1(-dt / model.thrust_tau)
        pos[ELEVATOR] += a_s * (de - pos[ELEVATOR])
        pos[AILERON] += a_s * (da - pos[AILERON])
        pos[THRUST] += a_t * (th - pos[THRUST])
        return pos
