"""The teleoperation controller's IK problem: its own tasks and limits plus a strategy's.

The controller always keeps the joint task (eq 3.11), the stance feet halted in
position (eq 3.3) with low-weight shank-orientation holds, the CoM polygon (eq 3.7) over
three or more stance feet, and optionally the camera task. A strategy's
:class:`~lta_control.teleop.problem.Problem` goes on top of these, and its
:class:`~lta_control.teleop.problem.StrategyUpdate` changes the stance and swing tasks
tick by tick. Every task and constraint is held by its handle. Frames: world, metres.

:class:`DirectIkProblem` is the Fig. 3.5 baseline's: only the commanded limb's tasks.
"""

from __future__ import annotations

import numpy as np

from lta_control.model.robot_frames import RobotFrames
from lta_control.teleop.config import TeleopConfig
from lta_control.teleop.problem import Pose, Problem, StrategyUpdate
from lta_control.wbc.constraints import ComPolygonConstraint, HaltConstraint
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.solver import WholeBodyIK
from lta_control.wbc.tasks import ComTask, FramesOrientationTask, FrameTask, JointTask
from robots.description import RobotDescription

_POS = np.array([1, 1, 1, 0, 0, 0], dtype=bool)


class IkProblem:
    """The WBC problem of :class:`~lta_control.teleop.controller.TeleopController`."""

    def __init__(
        self,
        desc: RobotDescription,
        config: TeleopConfig,
        kin: KinematicModel,
        frames: RobotFrames,
        ik: WholeBodyIK,
    ) -> None:
        self.desc, self.config, self.kin, self.frames, self.ik = desc, config, kin, frames, ik
        self.joint_task: JointTask | None = None
        self.stance: tuple[str, ...] = ()
        self.halts: dict[str, HaltConstraint] = {}  # stance foot -> its halt
        self.polygon: ComPolygonConstraint | None = None
        self.ee_halt: HaltConstraint | None = None
        self.ee_target: Pose | None = None
        self.foot_orientation = FramesOrientationTask(kin, np.zeros(3), config.foot_gain)
        self._foot_orientation = True
        self.measured_feet: dict[str, np.ndarray] | None = None
        self._poly_tick = 0
        #: per tick, the fraction of the IK-vs-measured base pose error the controller
        #: removes: the installed problem's, else the config's
        self.base_feedback = config.base_feedback

    # -- building ---------------------------------------------------------------------
    def reset(self, stance: tuple[str, ...], foot_orientation: bool = True) -> None:
        """Fresh problem: joint task, halted stance feet, CoM polygon, camera task.

        ``foot_orientation``: add the low-weight stance-shank orientation holds (not
        while crawling: a swing leg lands with whatever shank angle the step left).
        """
        cfg = self.config
        self.ik.clear()
        self.halts, self.polygon, self.ee_halt, self.ee_target = {}, None, None, None
        self._foot_orientation = foot_orientation
        self.base_feedback = cfg.base_feedback
        assert self.joint_task is not None, "reset before the joint task was set"
        self.ik.add_task(self.joint_task)
        self.foot_orientation = FramesOrientationTask(
            self.kin,
            np.array([1.0, 1.0, 0.0]) * cfg.w_foot_orientation,
            cfg.foot_gain,
            name="feet_orientation",
        )
        if cfg.w_foot_orientation > 0.0 and foot_orientation:
            self.ik.add_task(self.foot_orientation)
        self.stance = ()
        self.set_stance(stance)
        if cfg.camera_task:
            self.ik.add_task(
                FrameTask(
                    self.kin,
                    self.desc.camera_frame,
                    np.array([0, 0, 0] + [cfg.w_camera] * 3),
                    cfg.base_gain,
                    name="camera",
                )
            )

    def install(self, problem: Problem) -> None:
        """Replace the problem with the controller's own parts plus ``problem``'s."""
        self.reset(problem.stance, problem.foot_orientation)
        for t in problem.tasks + problem.limb:
            self.ik.add_task(t)
        for c in problem.constraints:
            self.ik.add_constraint(c)
        self.ee_halt = problem.ee_halt
        if problem.base_feedback is not None:
            self.base_feedback = problem.base_feedback

    def set_stance(self, stance: tuple[str, ...]) -> None:
        """Halt the stance feet in position (latched where they are now) and bound the CoM."""
        cfg = self.config
        for k in self.stance:
            if k not in stance:
                self.ik.remove_constraint(self.halts.pop(k))
                self.foot_orientation.remove(k)
        for k in stance:
            if k not in self.halts:
                self.halts[k] = self.ik.add_constraint(
                    HaltConstraint(
                        self.kin,
                        self.desc.foot_frames[k],
                        _POS,
                        name=f"halt:{k}",
                        rolling_radius=self.desc.foot_radius if cfg.rolling_feet else 0.0,
                    )
                )
                if cfg.w_foot_orientation > 0.0 and self._foot_orientation:
                    # Low-weight shank-orientation hold: a sphere foot whose shank pitches
                    # rolls, and its centre moves by r Δθ; holding the orientation softly
                    # lets the QP prefer motions that do not roll the stance feet.
                    self.foot_orientation.add(k, self.desc.foot_frames[k])
        self.stance = tuple(stance)
        if len(stance) >= 3:
            if self.measured_feet is not None:
                pts = np.array([self.measured_feet[k][:2] for k in stance])
            else:
                pts = np.array([self.halts[k].p_lock[:2] for k in stance])
            self.polygon = self.ik.replace_constraint(
                self.polygon, ComPolygonConstraint(pts, margin=cfg.com_margin)
            )
        elif self.polygon is not None:
            self.ik.remove_constraint(self.polygon)
            self.polygon = None

    def apply(self, u: StrategyUpdate) -> None:
        """A strategy's tick: new problem, stance, swing tasks and the EE target."""
        if u.problem is not None:
            self.install(u.problem)
        if u.stance is not None and u.stance != self.stance:
            self.set_stance(u.stance)
        for t in u.remove:
            self.ik.remove_task(t)
        for t in u.add:
            self.ik.add_task(t)
        if u.ee_target is not None:
            self.ee_target = u.ee_target

    # -- per tick ----------------------------------------------------------------------
    def follow_measured_feet(self, feet: dict[str, np.ndarray] | None) -> None:
        """This tick's measured feet (None: no measurement): the stance halts latch on them
        (``halt_feet_at_measured``) and the CoM polygon is rebuilt from them at 50 Hz.

        Stance feet move by millimetres per second at most, hence 50 Hz (and whenever
        the stance set changes, in :meth:`set_stance`).
        """
        self.measured_feet = feet
        if feet is None:
            return
        if self.config.halt_feet_at_measured:
            # A halted foot is where the robot's foot really is: the lock follows the
            # measured foot (rolling of the sphere, PD lag), so the IK solves the legs
            # around the real contacts instead of pulling toward a stale belief.
            for k in self.stance:
                h = self.halts.get(k)
                if h is not None:
                    h.p_lock = feet[k]
        self._poly_tick += 1
        if self.polygon is not None and len(self.stance) >= 3 and self._poly_tick >= 10:
            self._poly_tick = 0
            self.polygon.set_polygon(np.array([feet[k][:2] for k in self.stance]))

    @property
    def com_task(self) -> ComTask | None:
        """The CoM task of the current problem, if any (eq 3.13's residual is computed on it)."""
        for t in self.ik.tasks:
            if isinstance(t, ComTask):
                return t
        return None

    @property
    def ee_halted(self) -> bool:
        return self.ik.has_constraint(self.ee_halt)

    def retune(self, frame: str, gain: float) -> int:
        """Set the gain K (1/s) of the running Cartesian tasks on ``frame``; how many."""
        n = 0
        for t in self.ik.tasks:
            if isinstance(t, FrameTask) and t.frame == frame:
                t.gain = float(gain)
                n += 1
        return n


class DirectIkProblem(IkProblem):
    """Fig. 3.5: no whole-body tasks, halts or CoM polygon; only the commanded limb moves."""

    def reset(self, stance: tuple[str, ...], foot_orientation: bool = True) -> None:
        self.ik.clear()
        self.halts, self.polygon, self.ee_halt, self.ee_target = {}, None, None, None
        self._foot_orientation = foot_orientation
        self.stance = stance
        self.base_feedback = self.config.base_feedback

    def install(self, problem: Problem) -> None:
        self.reset(problem.stance, problem.foot_orientation)
        for t in problem.limb:
            self.ik.add_task(t)
        if problem.base_feedback is not None:
            self.base_feedback = problem.base_feedback

    def set_stance(self, stance: tuple[str, ...]) -> None:
        self.stance = stance
