"""Physics core of maglaunch: the coupled cart-UAV model in vectorised NumPy.

Pure NumPy (and SciPy for the reference integrator); knows nothing of Gymnasium or SB3.
Data flows one way: parameters -> state -> forces -> derivative -> integrator -> simulator.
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
