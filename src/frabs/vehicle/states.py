"""Names and indices of the 23 states and 5 controls of the double-track model.

The states are the paper's (Sec. II-A): planar pose, body velocities, the four
vertical loads, the steering angle at the ground, the four wheel speeds, and
the four side-slip angles and longitudinal slips as relaxation-length states.
Wheels are ordered front-left, front-right, rear-left, rear-right everywhere.
"""

from __future__ import annotations

from enum import IntEnum

WHEELS = ("fl", "fr", "rl", "rr")


class S(IntEnum):
    """Index of each state in the state vector (SI units)."""

    X = 0  # [m] global position of the centre of mass along the road
    Y = 1  # [m] global lateral position
    YAW = 2  # [rad] yaw angle psi
    VX = 3  # [m/s] longitudinal speed, body frame
    VY = 4  # [m/s] lateral speed, body frame
    YAW_RATE = 5  # [rad/s] Omega
    FZ_FL = 6  # [N] vertical loads
    FZ_FR = 7
    FZ_RL = 8
    FZ_RR = 9
    STEER = 10  # [rad] steering angle at the ground, delta
    OMEGA_FL = 11  # [rad/s] wheel spin speeds
    OMEGA_FR = 12
    OMEGA_RL = 13
    OMEGA_RR = 14
    ALPHA_FL = 15  # [-] tan of the transient side-slip angles (ISO sign)
    ALPHA_FR = 16
    ALPHA_RL = 17
    ALPHA_RR = 18
    KAPPA_FL = 19  # [-] transient longitudinal slips (positive in traction)
    KAPPA_FR = 20
    KAPPA_RL = 21
    KAPPA_RR = 22


class U(IntEnum):
    """Index of each control (SI units)."""

    TORQUE_FL = 0  # [N m] wheel torque: drive positive, brake negative (friction)
    TORQUE_FR = 1
    TORQUE_RL = 2
    TORQUE_RR = 3
    STEER_D = 4  # [rad] steering demand at the ground, delta_D


N_STATES = len(S)
N_CONTROLS = len(U)
STATE_NAMES = tuple(s.name.lower() for s in S)
CONTROL_NAMES = tuple(u.name.lower() for u in U)

# First index of each group of four per-wheel states.
FZ0 = int(S.FZ_FL)
OMEGA0 = int(S.OMEGA_FL)
ALPHA0 = int(S.ALPHA_FL)
KAPPA0 = int(S.KAPPA_FL)
