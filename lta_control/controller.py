"""The controller / policy seam: measured state + input → joint command, once a tick.

The teleoperation controller (input: an operator frame), the ``--controller direct``
baseline, the kinematic walker and learned locomotion policies (input: a velocity or
loco-manipulation command) all implement :class:`Controller`; the control loop
(``app/loop/runner.py``) drives any of them the same way.
"""

from __future__ import annotations

from typing import Protocol, TypeVar

from lta_control.types import JointCommand, MeasuredState

C_contra = TypeVar("C_contra", contravariant=True)


class Controller(Protocol[C_contra]):
    """One tick of control.

    ``step(t, state, command)``: t is the controller's time (s) at the tick's start,
    ``state`` the backend's latest measurement, ``command`` this controller's input for
    the tick (None where the source has nothing fresh: the controller holds the robot).
    Returns the PD set-point for the next period, in ``RobotDescription.joints`` order.
    """

    def step(self, t: float, state: MeasuredState, command: C_contra) -> JointCommand: ...


#: A learned or model-based locomotion policy is a controller whose input is a locomotion
#: command (velocity, gait, EE target); the name documents the role.
LocomotionPolicy = Controller
