"""The teleoperation controller: operator frames in, PD joint commands out, 500 Hz.

Per tick: decode both hands (hysteresis + debounce) -> select the strategy ->
the strategy sets WBC targets -> one QP solve (eq 3.1) -> integrate the IK
model -> joint set-points with a quasi-static gravity feed-forward.

The IK model is integrated open loop (as in the thesis, whose recorded joint
trajectories were replayed on a simulator): the measured robot only closes the
loop through the joint PD. A failed QP holds the last safe command (zero joint
velocity, the IK state unchanged) and is counted.

The thesis' Fig. 3.5 baseline ("direct": EE-only IK, no whole-body tasks or
constraints) is its own class, :class:`~lta_control.teleop.direct_controller.DirectController`,
which overrides the hooks marked below.
"""

from __future__ import annotations

import time

import numpy as np

from lta_control.gait.gait_table import Gait
from lta_control.gait.moving_crawl import MovingCrawl
from lta_control.gait.static_crawl import StaticCrawl
from lta_control.model.measured_kinematics import MeasuredKinematics, pull_base_toward
from lta_control.model.robot_frames import RobotFrames
from lta_control.policies.kinematic_walker import KinematicWalker, WalkerConfig
from lta_control.policies.lta_m_controller import LtaMConfig, LtaMController
from lta_control.policies.mlp_policy import MlpPolicy
from lta_control.teleop.config import TeleopConfig, TeleopConfigError
from lta_control.teleop.crawl_problem import CrawlProblem
from lta_control.teleop.hand_code import Selection, StrategySelector
from lta_control.teleop.ik_problem import IkProblem
from lta_control.teleop.lta_m_walk import LtaMWalk
from lta_control.teleop.mapping import yaw_rotation
from lta_control.teleop.problem import Pose, StrategyUpdate
from lta_control.teleop.robot_readouts import RobotReadouts
from lta_control.teleop.strategies import Strategy, make_strategy
from lta_control.teleop.strategy_id import StrategyId
from lta_control.teleop.tick_record import TeleopTick
from lta_control.types import HandPose, JointCommand, MeasuredState, OperatorFrame
from lta_control.wbc.errors import InfeasibleQPError
from lta_control.wbc.feedforward import GravityFeedForward
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.manipulability import ManipulabilityGradient
from lta_control.wbc.solver import JointLimits, WholeBodyIK
from lta_control.wbc.tasks import JointTask
from robots.description import FOOT_ORDER, RobotDescription


class TeleopController(RobotReadouts):
    """Whole-body teleoperation of a legged manipulator (thesis Ch. 3).

    What strategies read of the robot (feet, base yaw, CoM, contacts) is inherited from
    :class:`~lta_control.teleop.robot_readouts.RobotReadouts`.
    """

    #: whole-body control (tasks, halts, CoM polygon); the direct baseline has none
    wbc = True
    #: the IK problem's class (the direct baseline's keeps only the commanded limb's tasks)
    problem_class: type[IkProblem] = IkProblem

    def __init__(
        self, desc: RobotDescription, config: TeleopConfig | None = None, ts4_policy: MlpPolicy | None = None
    ) -> None:
        """``ts4_policy``: π_LM for TS4 with ``ts4_locomotion = "lta-m"`` (the app loads it)."""
        self.desc = desc
        self.config = config or TeleopConfig()
        self.kin = KinematicModel(desc.urdf_xml)
        self.frames = RobotFrames(desc, self.kin)
        f = self.frames
        self.ik = WholeBodyIK(self.kin, JointLimits(f.lower, f.upper, f.velocity), self.config.dt)
        self.manipulability = ManipulabilityGradient(self.kin, f.limbs())
        self.feedforward = GravityFeedForward(self.kin)
        self.selector = StrategySelector(self.config.debounce_s, self.config.stream_timeout_s)
        self.all_feet: tuple[str, ...] = FOOT_ORDER
        self.walker: KinematicWalker | None = None  # TS4 with a periodic gait, built on first use
        self.ts4_policy = ts4_policy
        self.lta_m: LtaMController | None = None  # TS4 with ts4_locomotion "lta-m", on first use
        self.crawl_problem: CrawlProblem | None = None  # the last crawl's IK problem
        if self.config.ts4_gait not in ("crawl", "auto", *(g.value for g in Gait)):
            raise ValueError(
                f"ts4_gait {self.config.ts4_gait!r}: choose crawl, auto or one of {[g.value for g in Gait]}"
            )
        if self.config.ts4_locomotion == "lta-m":  # built now: a bad policy fails at start, not in TS4
            if ts4_policy is None:
                raise TeleopConfigError('ts4_locomotion "lta-m" needs π_LM: pass ts4_policy')
            try:
                self.lta_m_controller()
            except ValueError as exc:
                raise TeleopConfigError(f'ts4_locomotion "lta-m": {exc}') from exc
        self.reset(f.home_q())

    # -- lifecycle -----------------------------------------------------------------
    def reset(self, q: np.ndarray) -> None:
        """Start (again) from configuration q in TS0."""
        self.q = q.copy()
        self.dq = np.zeros(self.kin.nv)
        self.t = 0.0
        self.kin.update(self.q)
        home = self.frames.home_q()
        self.kin.update(home)
        Rz = yaw_rotation(self.kin.placement(self.frames.base).rotation)
        pb = self.kin.placement(self.frames.base).translation
        self._nominal = {
            k: (Rz.T @ (self.kin.placement(self.frames.feet[k]).translation - pb))[:2] for k in FOOT_ORDER
        }
        self._nominal_height = float(
            pb[2] - np.mean([self.kin.placement(self.frames.feet[k]).translation[2] for k in FOOT_ORDER])
        )
        self.kin.update(self.q)
        self.joint_task = JointTask(
            self.kin, self.config.w_joint, self.config.w_mnp, self.manipulability if self.wbc else None
        )
        self.problem = self.problem_class(self.desc, self.config, self.kin, self.frames, self.ik)
        self.problem.joint_task = self.joint_task
        self.gripper_closed = False
        self.gripper_q = self.desc.gripper_open
        self.strategy: Strategy = make_strategy(self, StrategyId.TS0)
        self.pending: Selection | None = None
        self.com_residual: np.ndarray | None = None
        self.velocity_command = np.zeros(3)
        self.auto_steps = 0
        self.qp_failures = 0
        self.last_error: str | None = None
        self.transitions: list[tuple[str, float]] = [(StrategyId.TS0, 0.0)]
        #: (t, strategy, reason) of each give-up (a strategy that stopped trying, the robot holding)
        self.give_ups: list[tuple[float, str, str]] = []
        #: seconds from each selection of TS0 (the operator's, or a lost stream's) to the robot's TS0
        self.ts0_latencies: list[float] = []
        self._ts0_asked: float | None = None
        self.qp_solve_us = 0.0  # task/constraint assembly + daqp, last tick
        self.kin_update_us = 0.0  # pinocchio kinematics + Jacobians, last tick
        self.tick_us = 0.0
        self.measured: MeasuredState | None = None
        self.last_tick: TeleopTick | None = None  # what the last step did (sinks read it)
        self.walk_crawl: MovingCrawl | None = None  # crawl_step's planner (no operator)
        self._own_command: JointCommand | None = None  # this tick's, from a strategy that drives
        self._hold_tick = False  # skip the solve this tick (a strategy was just built)
        self.measured_feet: dict[str, np.ndarray] | None = None
        self.measured_com: np.ndarray | None = None
        self.measured_kin = MeasuredKinematics(self.kin, self.frames)
        self.problem.reset(FOOT_ORDER)

    # -- what strategies read (StrategyContext) --------------------------------------
    @property
    def stance(self) -> tuple[str, ...]:
        """The stance feet (halted in the IK; a walker-driven TS4: its planned stance)."""
        return self.problem.stance

    @property
    def ee_target(self) -> Pose | None:
        """The EE pose the operator commands (world), while a strategy commands one."""
        return self.problem.ee_target

    def kinematic_walker(self) -> KinematicWalker:
        """TS4's walker for periodic gaits (BGS + its own IK-WBC), built on first use."""
        if self.walker is None:
            self.walker = KinematicWalker(self.desc, WalkerConfig(dt=self.config.dt))
        return self.walker

    def lta_m_controller(self) -> LtaMController:
        """TS4's π_LM stack (ts4_locomotion "lta-m"), built on first use."""
        if self.lta_m is None:
            self.lta_m = LtaMController(self.desc, self.ts4_policy, LtaMConfig(dt=self.config.dt))
        return self.lta_m

    def begin_crawl(self, crawl: StaticCrawl) -> None:
        """Problem for a static crawl (:class:`~lta_control.teleop.crawl_problem.CrawlProblem`)."""
        self.crawl_problem = CrawlProblem(self, crawl)

    def crawl_tick(self, crawl: StaticCrawl, v_body: np.ndarray, yaw_rate: float) -> None:
        """Advance the crawl one tick at body velocity ``v_body`` (m/s) and ``yaw_rate`` (rad/s)."""
        assert self.crawl_problem is not None, "crawl_tick before begin_crawl"
        self.crawl_problem.tick(crawl, v_body, yaw_rate)

    # -- the tick ----------------------------------------------------------------------
    def step(self, t: float, measured: MeasuredState | None, frame: OperatorFrame | None) -> JointCommand:
        """One controller tick at time t (s) on the measured state (None: kinematics only,
        open loop) with the latest operator frame (None: none arrived): the
        :class:`~lta_control.controller.Controller` seam, whose command is the frame.
        """
        t0 = time.perf_counter()
        self._begin_tick(t, measured)
        hand: HandPose | None = None
        if frame is None:
            sel = self.selector.stale(t)
        else:
            sel = self.selector.update(t, frame.left_flexion, frame.right_flexion, frame.valid)
            hand = frame.right_hand if frame.valid else None
            if hand is None and sel.strategy != StrategyId.TS0:
                sel = Selection(StrategyId.TS0)
        self._switch(sel, hand)
        if sel.gripper_closed is not None and self.strategy.name.family == "TS1":
            self.gripper_closed = sel.gripper_closed
        return self._solve_and_command(t0)

    def crawl_step(
        self, t: float, measured: MeasuredState | None, v_body: np.ndarray, yaw_rate: float
    ) -> JointCommand:
        """One tick of the static crawl (TS4's gait) at a commanded body velocity, no operator.

        ``lta-console walk --gait crawl`` drives this: U_cmd = (v_x, v_y, ω_z) in the
        base-yaw frame (m/s, rad/s; capped by ``MovingCrawlConfig``) instead of the hand offset.
        """
        t0 = time.perf_counter()
        self._begin_tick(t, measured)
        crawl = self.walk_crawl
        if crawl is None:
            crawl = self.walk_crawl = MovingCrawl(
                feet=self.foot_positions(),
                nominal=self.nominal_offsets(),
                base_xy=self.kin.placement(self.frames.base).translation[:2],
                base_yaw=self.base_yaw(),
                config=self.config.ts4_crawl,
            )
            self.crawl_problem = CrawlProblem(self, crawl)
            self.problem.install(self.crawl_problem.problem)
            # A label only (the crawl is driven here, not by a strategy's update).
            self.strategy = Strategy(self, StrategyId.TS4)
            self.transitions.append((StrategyId.TS4, t))
        assert self.crawl_problem is not None
        self._own_command = None
        self._apply(self.crawl_problem.tick(crawl, np.asarray(v_body, dtype=float), float(yaw_rate)))
        self.velocity_command = np.array([v_body[0], v_body[1], yaw_rate])
        return self._solve_and_command(t0)

    def _apply(self, u: StrategyUpdate) -> None:
        """A strategy's tick outcome: the IK problem's changes, then the controller's own."""
        self.problem.apply(u)
        if u.velocity_command is not None:
            self.velocity_command = u.velocity_command
        if u.auto_step:
            self.auto_steps += 1
        if u.q is not None:
            self.q = u.q
        if u.support is not None:
            self.problem.stance = u.support  # no halts: this IK is not solved while it drives
        if u.qp_failures:
            self.qp_failures += u.qp_failures
            self.last_error = u.error
        self._own_command = u.command

    def _solve_and_command(self, t0: float) -> JointCommand:
        own = self._own_command
        if own is not None:  # TS4 with a periodic gait: the walker (or π_LM's WBC) solved its own IK
            driver = self.lta_m if isinstance(self.strategy, LtaMWalk) else self.walker
            self.qp_solve_us = driver.tick_us if driver is not None else 0.0
            self.dq = np.zeros(self.kin.nv)
            self.joint_task.dq_prev = self.dq
            self.tick_us = (time.perf_counter() - t0) * 1e6
            self.last_tick = self._tick_record(False)
            return own
        dq = np.zeros(self.kin.nv)
        self.com_residual = None
        solves = self.strategy.solves and not self._hold_tick
        self._hold_tick = False
        failed = False
        if solves:
            ts = time.perf_counter()
            try:
                dq = self.ik.solve()
            except InfeasibleQPError as exc:
                failed = True
                self.qp_failures += 1
                self.last_error = str(exc)
                dq = np.zeros(self.kin.nv)
            self.qp_solve_us = (time.perf_counter() - ts) * 1e6
            com_task = self.problem.com_task
            if com_task is not None:
                self.com_residual = self.kin.J_com @ dq - com_task.desired_velocity
        else:
            self.qp_solve_us = 0.0
        self.joint_task.dq_prev = dq
        self.dq = dq
        stance_fids = [self.frames.feet[k] for k in self.stance]
        tau = self.feedforward.torques(self.q, stance_fids)
        if solves:
            self.q = self.kin.integrate(self.q, dq, self.config.dt)
        self._move_gripper()
        cmd = JointCommand(
            q=self.frames.joints_of(self.q),
            dq=dq[self.frames.iv],
            tau_ff=tau[self.frames.iv - 6],
            kp=self.frames.kp,
            kd=self.frames.kd,
        )
        self.tick_us = (time.perf_counter() - t0) * 1e6
        self.last_tick = self._tick_record(failed)
        return cmd

    def _tick_record(self, qp_failed: bool) -> TeleopTick:
        ee = self.problem.ee_target
        sel = self.selector
        measured = self.measured_feet is not None
        return TeleopTick(
            t=self.t,
            strategy=self.strategy.name,
            phase=str(getattr(self.strategy, "phase", "")),
            finishing=self.strategy.finishing,
            waiting=self.strategy.waiting,
            gave_up=self.strategy.gave_up,
            left_code=getattr(sel, "left_code", None),
            right_code=getattr(sel, "right_code", None),
            ee_target=None if ee is None else ee[0],
            ee_halted=self.problem.ee_halted,
            stance=self.stance,
            ee_measured=self.measured_kin.ee_position() if measured else None,
            com_measured=self.measured_com,
            feet_measured=self.measured_feet,
            qp_failed=qp_failed,
            tick_us=self.tick_us,
            qp_us=self.qp_solve_us,
        )

    def _begin_tick(self, t: float, measured: MeasuredState | None) -> None:
        """Time, measurement, base feedback, IK kinematics and measured kinematics.

        Base feedback: open loop, the IK never learns that the body sagged or crept on its
        PD legs; with the measured base pulled in (``base_feedback`` per tick), the CoM
        polygon and the CoM/base tasks act on the real body and the stance-foot halts
        re-solve the legs around it. The joints stay the IK's own (smooth set-points).
        """
        self.t = t
        self.measured = measured
        gain = self.problem.base_feedback  # the installed problem's (the moving crawl's own)
        if measured is not None and gain > 0.0:
            pull_base_toward(self.q, measured, gain)
        tk = time.perf_counter()
        self.kin.update(self.q)
        self.kin_update_us = (time.perf_counter() - tk) * 1e6
        self._measure(measured)

    def _measure(self, m: MeasuredState | None) -> None:
        """Measured feet and CoM by forward kinematics of the measured configuration.

        The support polygon of the CoM constraint is rebuilt from the measured stance
        feet every tick: with the thesis' PD gains the joints lag their set-points by
        a few centi-radians, and the IK's own idea of where the feet are is then off
        by 1-2 cm — a large part of a 3 cm stability margin.
        """
        if m is None:
            self.measured_feet, self.measured_com = None, None
            self.problem.follow_measured_feet(None)
            return
        self.measured_com, self.measured_feet = self.measured_kin.update(m)
        self.problem.follow_measured_feet(self.measured_feet)

    def emergency_hold(self) -> None:
        """Switch to TS0 at once, skipping any exit phase (e-stop). The IK state freezes
        where it is; the next posture re-anchors from there, so release never jumps."""
        if self.strategy.name is not StrategyId.TS0 or self.strategy.finishing:
            self.strategy = make_strategy(self, StrategyId.TS0)
            self.transitions.append((StrategyId.TS0, self.t))
        self.dq = np.zeros(self.kin.nv)
        self.joint_task.dq_prev = self.dq

    def _switch(self, sel: Selection, hand: HandPose | None) -> None:
        if sel.strategy != StrategyId.TS0:
            self._ts0_asked = None
        elif self._ts0_asked is None and self.strategy.name is not StrategyId.TS0:
            self._ts0_asked = self.t
        if sel.strategy == self.strategy.name and not self.strategy.finishing:
            self._update(hand)
            return
        if self.strategy.busy:
            self._apply(self.strategy.finish())
            return
        new = self._make(sel.strategy)
        self.strategy = new
        self.transitions.append((sel.strategy, self.t))
        if new.name is StrategyId.TS0 and self._ts0_asked is not None:
            self.ts0_latencies.append(self.t - self._ts0_asked)
            self._ts0_asked = None
        self._before_enter(new)
        problem = new.enter(hand)
        if problem is not None:
            self.problem.install(problem)
        self._after_enter(new)
        self._apply(new.update(hand))
        # Building a strategy's problem costs ~0.5-1 ms; that tick holds (dq = 0, as TS0
        # does) and the first solve runs on the next one, so the switch tick stays inside
        # the 2 ms deadline. A 2 ms pause at a switch that the 0.25 s debounce precedes.
        self._hold_tick = True

    def _update(self, hand: HandPose | None) -> None:
        """The running strategy's tick; a give-up it reports is logged once."""
        s = self.strategy
        tried = s.gave_up is None
        self._apply(s.update(hand))
        if tried and s.gave_up is not None:
            self.give_ups.append((self.t, str(s.name), s.gave_up))

    # -- hooks (the direct baseline overrides them) ----------------------------------------
    def _make(self, name: StrategyId | str) -> Strategy:
        cfg = self.config
        if name == StrategyId.TS4 and cfg.ts4_gait != "crawl" and cfg.ts4_locomotion == "lta-m":
            return LtaMWalk(self, StrategyId.TS4)
        return make_strategy(self, name)

    def _before_enter(self, s: Strategy) -> None:
        pass

    def _after_enter(self, s: Strategy) -> None:
        pass

    def _move_gripper(self) -> None:
        if self.frames.gripper_iq is None:
            return
        target = self.desc.gripper_closed if self.gripper_closed else self.desc.gripper_open
        step = 2.0 * self.config.dt  # rad per tick (2 rad/s gripper speed)
        self.gripper_q += min(max(target - self.gripper_q, -step), step)
        self.q[self.frames.gripper_iq] = self.gripper_q

    # -- read-outs ---------------------------------------------------------------------
    @property
    def strategy_name(self) -> str:
        return self.strategy.name
