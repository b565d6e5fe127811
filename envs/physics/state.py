"""Layout of the batched state and of the per-copy phase.

The state of N copies is one float64 array of shape ``(26, N)``, component-major:

====== ======= ==========================================================
rows   name    meaning
====== ======= ==========================================================
0-2    x_s     cart centre of mass, ``f`` frame [m]
3-6    q_s     cart attitude quaternion ``(w, x, y, z)``, ``s`` to ``f``
7-9    v_s     cart centre-of-mass velocity, ``f`` frame [m/s]
10-12  w_s     cart angular velocity, ``s`` frame [rad/s]
13-15  x_b     UAV centre of mass, ``f`` frame [m]
16-19  q_b     UAV attitude quaternion, ``b`` to ``f``
20-22  v_b     UAV centre-of-mass velocity, ``f`` frame [m/s]
23-25  w_b     UAV angular velocity, ``b`` frame [rad/s]
====== ======= ==========================================================

While a copy is :attr:`Phase.ATTACHED` its UAV rows are kept equal to the pose and
velocity that the rigid mounting implies (they are integrated with the rigid-body
accelerations and projected back onto the mounting after every step).
"""

from __future__ import annotations

from enum import IntEnum

NX = 26

CART_POS = slice(0, 3)
CART_QUAT = slice(3, 7)
CART_VEL = slice(7, 10)
CART_OMEGA = slice(10, 13)
UAV_POS = slice(13, 16)
UAV_QUAT = slice(16, 20)
UAV_VEL = slice(20, 23)
UAV_OMEGA = slice(23, 26)
CART = slice(0, 13)
UAV = slice(13, 26)
#: single rows: the centres of mass' positions and velocities in ``f``, the UAV's body rates
CART_X, CART_Y, CART_Z = 0, 1, 2
CART_VX, CART_VY, CART_VZ = 7, 8, 9
UAV_X, UAV_Y, UAV_Z = 13, 14, 15
UAV_VX, UAV_VY, UAV_VZ = 20, 21, 22
UAV_P, UAV_Q, UAV_R = 23, 24, 25
QUATERNIONS = (CART_QUAT, UAV_QUAT)


class Phase(IntEnum):
    """Coupling of cart and UAV (``docs/model.md``, "Phases")."""

    ATTACHED = 0  #: UAV fixed on the platform; one rigid body of 6 DOF
    FREE = 1  #: two independent bodies, 12 DOF
    CAPTURED = 2  #: 12 DOF coupled by the capture spring-damper (or the platform contact)
    CRASHED = 3  #: the UAV touched the ground and lies there (its rows are held)
