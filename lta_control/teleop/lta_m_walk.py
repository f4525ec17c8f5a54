"""TS4 walking with the learned loco-manipulation policy π_LM (thesis Ch. 6), the EE held.

``TeleopConfig.ts4_locomotion = "lta-m"`` with a periodic ``ts4_gait``: the right hand's
offset is U_cmd as in :class:`~lta_control.teleop.strategies.GaitWalk`, but the legs come
from :class:`~lta_control.policies.lta_m_controller.LtaMController` (BGS → π_LM → Kalman →
loco-manipulation IK-WBC) and the EE holds the pose it had at TS4 entry through M_cmd:
p_cmd = [x, y] in the base-yaw frame and z a world height (eqs 6.1-6.3), θ_cmd the entry
orientation in the base-yaw frame, so the EE travels and turns with the base.

π_LM acts on the state estimator's base (never the backend's base pose, which on a real
robot does not exist): the strategy runs its own :class:`StateEstimator` on the measured
IMU, encoders and foot contacts, reset at entry to the base pose the controller has
then. Without a measurement (IK-only runs) there is nothing for π_LM to act on: TS4 holds.

Leaving is GaitWalk's: the gait goes back to *stand* and every foot must be down (planned
and measured) for ``SETTLE_TICKS`` before the next strategy starts. The handover is
bumpless in torque: π_LM's PD targets carry no gravity feed-forward and the teleop's hold
does, so handing over π_LM's set-points would add τ_ff on top of the joint sag that
already carries the weight (measured: a 33 N m step, the robot creeping after TS0
began). The controller's IK configuration follows the *measured* joints (base: the
estimate) while walking, and while settling the hold set-point
``q_meas + (τ_LM − τ_ff) / K_p`` at which the teleop's PD plus feed-forward gives the
torque π_LM's PD gives now; settling, the arm's q̇_d (the WBC's rates, up to 1.5 rad/s
while the arm holds the EE on the bobbing base) is dropped, as the hold has none.
"""

from __future__ import annotations

import math

import numpy as np

from lta_control.estimation.state_estimator import EstimatorConfig, StateEstimator
from lta_control.gait.gait_table import Gait
from lta_control.gait.scheduler import VelocityCommand
from lta_control.policies.ee_command import rot_z
from lta_control.policies.lta_m_controller import LtaMController, SensorInputs
from lta_control.teleop.problem import NO_UPDATE, StrategyUpdate
from lta_control.teleop.strategies import GaitWalk, _hand_velocity, anchor_walk
from lta_control.teleop.strategy_base import Strategy
from lta_control.types import HandPose
from lta_control.wbc.feedforward import GravityFeedForward


class LtaMWalk(Strategy):
    """TS4 with a periodic gait, legs from π_LM, EE pose held through M_cmd (module docstring)."""

    solves = False
    SETTLE_TICKS = GaitWalk.SETTLE_TICKS

    def enter(self, hand: HandPose | None) -> None:
        c = self.ctl
        self.lta_m: LtaMController = c.lta_m_controller()
        Mb = anchor_walk(self, hand)
        self._tau = np.zeros(len(c.desc.joints))
        self._feedforward = GravityFeedForward(c.kin)
        # M_cmd at entry: the EE pose the IK holds now, in the M_cmd frames (eqs 6.1-6.3).
        Me = c.kin.placement(c.frames.ee)
        yaw = math.atan2(float(Mb.rotation[1, 0]), float(Mb.rotation[0, 0]))
        d = Me.translation - Mb.translation
        cy, sy = math.cos(yaw), math.sin(yaw)
        self.p_cmd = np.array([cy * d[0] + sy * d[1], -sy * d[0] + cy * d[1], float(Me.translation[2])])
        self.theta_cmd = rot_z(yaw).T @ Me.rotation
        self.lta_m.reset(c.q, self.p_cmd, self.theta_cmd)
        self.estimator: StateEstimator | None = None
        m = c.measured
        if m is not None and m.imu is not None:
            self.estimator = StateEstimator(c.desc, EstimatorConfig(dt=c.config.dt))
            self.estimator.reset(c.q[:3].copy(), c.q[3:7].copy(), np.asarray(m.base_lin_vel, float).copy())

    @property
    def busy(self) -> bool:
        return self.estimator is not None and self.settled < self.SETTLE_TICKS

    def update(self, hand: HandPose | None) -> StrategyUpdate:
        c = self.ctl
        m = c.measured
        if self.estimator is None or m is None or m.imu is None:
            return NO_UPDATE  # nothing to act on: hold (module docstring)
        if hand is not None:
            self.hand = hand
        if self.finishing:
            v, wz, gait = np.zeros(2), 0.0, Gait.stand
        else:
            (v, wz), gait = _hand_velocity(c, self.map, self.hand), self.gait
            v, wz = _capped(v, wz, c.config.ts4_lta_m_max_speed)
        e = self.estimator.update(m.imu, m.q, m.dq, m.foot_contact)
        tau = self._tau if m.tau is None else m.tau
        sensors = SensorInputs(m.q, m.dq, tau, m.foot_contact)
        lm = self.lta_m
        command = lm.step(e.base(), sensors, VelocityCommand(float(v[0]), float(v[1]), wz, gait), self.p_cmd)
        ref = lm.reference
        assert ref is not None
        failures, error = lm.wbc.failures - self._failures, None
        if failures > 0:
            error = "loco-manipulation WBC QP infeasible (holding the last set-point)"
            self._failures = lm.wbc.failures
        s = lm.scheduler
        down = s.gait is Gait.stand and not s.in_transition and all(c.foot_in_contact(k) for k in c.all_feet)
        self.settled = self.settled + 1 if self.finishing and down else 0
        support = tuple(k for k, down in zip(c.all_feet, ref.c_ref, strict=True) if down)
        f = c.frames
        q = lm.q.copy()
        q[f.iq] = m.q  # the measured joints on the estimated base (module docstring)
        if self.finishing:  # the bumpless hold set-point (module docstring)
            command.dq[:] = 0.0  # the arm's rate term too: the hold has none
            tau_lm = command.kp * (command.q - m.q)
            tau_ff = self._feedforward.torques(c.q, [f.feet[k] for k in support])[f.iv - 6]
            q[f.iq] += (tau_lm - tau_ff) / f.kp
        return StrategyUpdate(
            command=command,
            q=q,
            velocity_command=np.array([v[0], v[1], wz]),
            support=support,
            qp_failures=failures,
            error=error,
        )


def _capped(v: np.ndarray, wz: float, caps: tuple[float, float]) -> tuple[np.ndarray, float]:
    """|v_xy| ≤ caps[0] m/s, |ω_z| ≤ caps[1] rad/s (π_LM's training envelope)."""
    n = math.hypot(float(v[0]), float(v[1]))
    if n > caps[0]:
        v = v * (caps[0] / n)
    return v, max(-caps[1], min(caps[1], wz))
