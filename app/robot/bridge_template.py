"""Template: the robot side of the link on a real robot, through its vendor SDK.

Same process structure as ``lta-console robot-sim`` (``app/robot/robot_sim.py``): a
:class:`~app.robot.robot_link.RobotLink` (Zenoh session, INFO / CLAIM, command filtering,
watchdog, modes, state publishing) drives a :class:`~app.robot.robot_link.RobotIO`. In the
simulator that IO is MuJoCo; here it is :class:`BridgeIO` on a :class:`LowLevelSdk`, and
**the one place where the vendor call replaces the simulator is** :meth:`BridgeIO.apply`
(``MujocoSim.send`` there, the SDK's low-level command here). Everything else — the wire
schema, the watchdog, damping, single-controller arbitration — is the link's and stays.

To port to a robot:

1. Implement :class:`LowLevelSdk` on the vendor SDK (for Unitree, ``unitree_sdk2py``: a
   ``ChannelSubscriber("rt/lowstate", LowState_)`` for :meth:`LowLevelSdk.read`, a
   ``ChannelPublisher("rt/lowcmd", LowCmd_)`` for :meth:`LowLevelSdk.write`, the SDK's
   500 Hz-1 kHz cycle for :meth:`LowLevelSdk.wait_period`).
2. Give :class:`BridgeIO` the motor index of each description joint (``motor_of``).
3. A real robot has no ground-truth base pose: run the state estimator
   (``lta_control.estimation.state_estimator.StateEstimator``) in :meth:`BridgeIO.read` on the IMU, joint
   encoders and foot contacts, as ``lta-console walk`` does, and publish its estimate.
4. Run it on the robot's computer: ``run_bridge(MySdk(), registry.get("b1_z1"),
   ("tcp/0.0.0.0:7447",))``; consoles then ``--backend zenoh --connect tcp/ROBOT:7447``.

The vendor's own safety layer (its damping mode, its joint and torque limits) stays on;
the link's damping is what this side does on its own when commands stop.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from app.backends.options import BackendOptions
from app.robot.robot_link import RobotLink, RobotLinkConfig
from lta_control.types import ImuSample, JointCommand, MeasuredState
from robots.description import RobotDescription


@dataclass
class LowState:
    """One low-level state sample in the SDK's motor order (rad, rad/s, N m; IMU in the
    base frame, quaternion x-y-z-w; foot forces N, FL FR RL RR)."""

    t: float
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    quat_xyzw: np.ndarray
    gyro: np.ndarray
    acc: np.ndarray
    foot_force: np.ndarray


class LowLevelSdk(Protocol):
    """What the bridge needs of a vendor SDK (motor order is the SDK's)."""

    def read(self) -> LowState: ...

    def write(self, q: np.ndarray, dq: np.ndarray, kp: np.ndarray, kd: np.ndarray, tau: np.ndarray) -> None:
        """Send one low-level command: per motor PD set-point, gains and feed-forward."""
        ...

    def wait_period(self) -> None:
        """Block until the SDK's next control period."""
        ...


class BridgeIO:
    """A :class:`~app.robot.robot_link.RobotIO` on a vendor SDK.

    motor_of[i]: the SDK motor index of ``desc.joints[i]``. contact_threshold_n: a foot
    force above it is a contact.
    """

    def __init__(
        self,
        sdk: LowLevelSdk,
        desc: RobotDescription,
        motor_of: tuple[int, ...],
        contact_threshold_n: float = 5.0,
    ) -> None:
        if len(motor_of) != len(desc.joints):
            raise ValueError(f"{desc.name}: {len(desc.joints)} joints need {len(desc.joints)} motor indices")
        self.sdk, self.desc = sdk, desc
        self.idx = np.asarray(motor_of)
        self.contact_threshold_n = contact_threshold_n
        self._names = tuple(j.name for j in desc.joints)
        self._state: MeasuredState | None = None
        n_motors = int(self.idx.max()) + 1
        self._q, self._dq = np.zeros(n_motors), np.zeros(n_motors)
        self._kp, self._kd, self._tau = np.zeros(n_motors), np.zeros(n_motors), np.zeros(n_motors)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._names

    def read(self) -> MeasuredState:
        if self._state is None:
            s, i = self.sdk.read(), self.idx
            zero3 = np.zeros(3)
            # Base position and velocities: the state estimator's here (see step 3 above).
            self._state = MeasuredState(
                t=s.t,
                base_pos=zero3.copy(),
                base_quat=s.quat_xyzw.copy(),
                base_lin_vel=zero3.copy(),
                base_ang_vel=zero3.copy(),
                q=s.q[i],
                dq=s.dq[i],
                foot_contact=s.foot_force > self.contact_threshold_n,
                tau=s.tau[i],
                imu=ImuSample(gyro=s.gyro.copy(), acc=s.acc.copy()),
                foot_force=s.foot_force.copy(),
            )
        return self._state

    def apply(self, cmd: JointCommand) -> None:
        """THE VENDOR CALL: where ``robot-sim`` sets MuJoCo's PD servos (``MujocoSim.send``),
        a real robot sends its low-level command. For Unitree's ``unitree_sdk2py`` this is::

            for i, m in enumerate(motor_of):
                low_cmd.motor_cmd[m].mode = 0x01      # servo (PMSM) mode
                low_cmd.motor_cmd[m].q, low_cmd.motor_cmd[m].dq = q[i], dq[i]
                low_cmd.motor_cmd[m].kp, low_cmd.motor_cmd[m].kd = kp[i], kd[i]
                low_cmd.motor_cmd[m].tau = tau_ff[i]
            low_cmd.crc = CRC().Crc(low_cmd)
            lowcmd_publisher.Write(low_cmd)

        Set-points are clipped to the joint range here (the robot's side never trusts the
        console for that); the drive clips the torque to its effort limit.
        """
        i, d = self.idx, self.desc
        lower = np.array([j.lower for j in d.joints])
        upper = np.array([j.upper for j in d.joints])
        self._q[i] = np.minimum(np.maximum(cmd.q, lower), upper)
        self._dq[i], self._kp[i], self._kd[i], self._tau[i] = cmd.dq, cmd.kp, cmd.kd, cmd.tau_ff
        self.sdk.write(self._q, self._dq, self._kp, self._kd, self._tau)

    def step(self) -> None:
        self.sdk.wait_period()
        self._state = None


def run_bridge(
    sdk: LowLevelSdk,
    desc: RobotDescription,
    listen: tuple[str, ...],
    motor_of: tuple[int, ...] | None = None,
    rate_hz: float = 1000.0,
    watchdog_s: float = 0.05,
) -> None:
    """Serve the robot behind ``sdk`` on ``listen`` until interrupted (as ``robot-sim``)."""
    io = BridgeIO(sdk, desc, motor_of or tuple(range(len(desc.joints))))
    link = RobotLink(
        io,
        RobotLinkConfig(
            robot_id=desc.name,
            rate_hz=rate_hz,
            watchdog_s=watchdog_s,
            kp=tuple(j.kp for j in desc.joints),
            kd=tuple(j.kd for j in desc.joints),
            q_lower=tuple(j.lower for j in desc.joints),
            q_upper=tuple(j.upper for j in desc.joints),
        ),
        BackendOptions(listen=listen),
    )
    try:
        link.run()
    finally:
        link.close()
