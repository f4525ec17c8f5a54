"""What a strategy hands back to the controller: its IK problem and each tick's outcome.

Strategies do not change the controller. On entry (and when they re-plan) they return a
:class:`Problem` — the stance and the tasks and constraints they add on top of the
controller's own (joint task, stance-foot halts, CoM polygon); each tick they return a
:class:`StrategyUpdate`, which the controller applies before it solves. Tasks and
constraints are typed handles (the objects themselves), never names. Frames: world,
metres, radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lta_control.types import JointCommand
from lta_control.wbc.constraints import Constraint, HaltConstraint
from lta_control.wbc.tasks import Task

Pose = tuple[np.ndarray, np.ndarray]  # (position (3,), rotation (3, 3)), world


@dataclass(frozen=True)
class Problem:
    """A strategy's IK problem, replacing the previous one when installed.

    stance: feet halted in position where they are now (the CoM polygon bounds them when
    there are three or more). tasks: the strategy's support tasks (base holds, CoM task, ...)
    in stacking order. limb: the tasks that move the limb the operator commands (the EE in
    TS1, the posture in TS5), stacked after ``tasks``; the direct baseline keeps only these.
    constraints: added after the stance halts, in order. ee_halt: the one among them that
    halts the EE in the world (reported as ``ee_halted``). foot_orientation: the low-weight
    stance-shank orientation holds (off while crawling). base_feedback: the fraction of
    the IK-vs-measured base pose error removed per tick while this problem is installed
    (None: ``TeleopConfig.base_feedback``; the moving crawl sets its own).
    """

    stance: tuple[str, ...]
    tasks: tuple[Task, ...] = ()
    limb: tuple[Task, ...] = ()
    constraints: tuple[Constraint, ...] = ()
    ee_halt: HaltConstraint | None = None
    foot_orientation: bool = True
    base_feedback: float | None = None


@dataclass(frozen=True)
class StrategyUpdate:
    """One tick's outcome of a strategy, applied in this order by the controller.

    problem: a new problem (TS2b starting or ending its automatic steps). stance: a new set
    of halted stance feet. remove, add: tasks leaving / joining the problem (a swing foot).
    ee_target: the EE pose the operator commands (reports track it). velocity_command:
    (v_x, v_y, ω_z) commanded to a gait, base-yaw frame, m/s and rad/s. auto_step: a TS2b
    automatic step began. For a strategy that drives the robot itself (TS4 on the kinematic
    walker): command, its joint command; q, the configuration its IK reached (pinocchio
    order); support, its planned stance feet (no halts here); qp_failures and error, the
    QP failures it had this tick and the last one's message.
    """

    problem: Problem | None = None
    stance: tuple[str, ...] | None = None
    remove: tuple[Task, ...] = ()
    add: tuple[Task, ...] = ()
    ee_target: Pose | None = None
    velocity_command: np.ndarray | None = None
    auto_step: bool = False
    command: JointCommand | None = None
    q: np.ndarray | None = None
    support: tuple[str, ...] | None = None
    qp_failures: int = 0
    error: str | None = None


#: Nothing to apply this tick.
NO_UPDATE = StrategyUpdate()
