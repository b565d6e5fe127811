"""Physics core of maglaunch: the coupled cart-UAV model, batched over copies.

Vectorised NumPy (and SciPy for the reference integrator), and the same model compiled
per copy with numba where it is installed (``kernel``, the simulator's default then);
knows nothing of Gymnasium or SB3. Data flows one way: parameters -> state -> forces ->
derivative -> integrator -> simulator.
"""

from .dynamics import Aux, Inputs, Modes, derivative
from .equilibrium import equilibrium_gap_m, mount_uav, rest_state, uav_flight_state
from .model import PhysicsModel
from .params import BatchParams, LauncherParams, ParameterError, available_sets, load_params
from .simulator import EventLog, LauncherSim, NonFiniteStateError
from .state import NX, Phase

__all__ = [
    "NX",
    "Aux",
    "BatchParams",
    "EventLog",
    "Inputs",
    "LauncherParams",
    "LauncherSim",
    "Modes",
    "NonFiniteStateError",
    "ParameterError",
    "Phase",
    "PhysicsModel",
    "available_sets",
    "derivative",
    "equilibrium_gap_m",
    "load_params",
    "mount_uav",
    "rest_state",
    "uav_flight_state",
]
