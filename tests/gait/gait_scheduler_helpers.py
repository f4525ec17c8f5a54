"""Shared set-up of the gait scheduler tests (``test_gait_*.py``, ``test_swing_footholds.py``):
a quadruped's geometry, the scheduler's config, the planar base state and phase distances.

Units: m, s, rad; world frame, z up; leg order FL, FR, RL, RR.
"""

from __future__ import annotations

import math

import numpy as np

from lta_control.gait.gait_table import Gait
from lta_control.gait.scheduler import PlanarBaseState, SchedulerConfig, TransitionMethod

DT = 0.002
G = 9.81
LEG = 0.5  # max leg length, m (h of eq 4.2)
HIP = 0.42  # hip height, m (h of Ω_stab)
BASE_H = 0.42  # nominal base height, m
GROUND = 0.02
NOMINAL = ((0.32, 0.2), (0.32, -0.2), (-0.37, 0.2), (-0.37, -0.2))
FEET0 = np.array([[x, y, GROUND] for x, y in NOMINAL])
ALL_GAITS = tuple(Gait)


def config(method: TransitionMethod = TransitionMethod.bio, **kw) -> SchedulerConfig:
    return SchedulerConfig(
        dt=DT,
        max_leg_length=LEG,
        hip_height=HIP,
        nominal_base_height=BASE_H,
        nominal_feet=NOMINAL,
        ground_z=GROUND,
        method=method,
        **kw,
    )


def speed_for(omega: float) -> float:
    """v with v²/(g h) = Ω (eq 4.2)."""
    return math.sqrt(omega * G * LEG)


def state(
    vx: float = 0.0, x: float = 0.0, y: float = 0.0, yaw: float = 0.0, vy: float = 0.0
) -> PlanarBaseState:
    return PlanarBaseState((x, y, BASE_H), yaw, (vx, vy, 0.0), 0.0)


def circ_dist(a: float, b: float) -> float:
    d = (a - b) % 1.0
    return min(d, 1.0 - d)
