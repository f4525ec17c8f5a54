"""The real-robot bridge template on a stand-in SDK (the one fake: hardware that cannot
exist here), behind a real Zenoh link: commands reach the vendor call in motor order,
clipped; the watchdog damps through it."""

from __future__ import annotations

import threading
import time

import numpy as np
from serve_helpers import free_port, wait_until

from app.backends.options import BackendOptions
from app.backends.zenoh_backend import ZenohBackend
from app.robot.bridge_template import BridgeIO, LowState
from app.robot.robot_link import RobotLink, RobotLinkConfig
from app.robot.robot_sim import home_configuration
from lta_control.types import JointCommand
from robots import registry

DESC = registry.get("b1_z1")
N = len(DESC.joints)


class _StandInSdk:
    """Motors in reversed order; the state follows the last command's set-point."""

    def __init__(self) -> None:
        self.q = home_configuration(DESC)[7:][::-1].copy()
        self.writes: list[tuple[np.ndarray, np.ndarray]] = []  # (q, kp) in motor order

    def read(self) -> LowState:
        z = np.zeros(N)
        return LowState(time.monotonic(), self.q.copy(), z, z, np.array([0, 0, 0, 1.0]), np.zeros(3),
                        np.array([0, 0, 9.81]), np.full(4, 100.0))  # fmt: skip

    def write(self, q, dq, kp, kd, tau) -> None:
        self.writes.append((q.copy(), kp.copy()))
        self.q[:] = q

    def wait_period(self) -> None:
        time.sleep(0.001)  # the stand-in hardware's 1 kHz cycle


def test_the_bridge_sends_commands_to_the_vendor_call_in_motor_order_and_damps_on_silence():
    sdk = _StandInSdk()
    io = BridgeIO(sdk, DESC, tuple(range(N - 1, -1, -1)))
    ep = f"tcp/127.0.0.1:{free_port()}"
    kp, kd = tuple(j.kp for j in DESC.joints), tuple(j.kd for j in DESC.joints)
    link = RobotLink(io, RobotLinkConfig("b1_z1", kp=kp, kd=kd, ramp_s=0.0), BackendOptions(listen=(ep,)))
    th = threading.Thread(target=link.run, daemon=True)
    th.start()
    b = ZenohBackend(DESC, home_configuration(DESC), BackendOptions(connect=(ep,)))
    try:
        b.connect()
        q = home_configuration(DESC)[7:].copy()
        q[0] = 10.0  # beyond FL_hip's range: the robot side clips it
        q[5] += 0.1
        cmd = JointCommand(q, np.zeros(N), np.zeros(N), np.array(kp), np.array(kd))
        sending = threading.Event()
        sending.set()

        def stream() -> None:  # a controller's 500 Hz command stream
            while sending.is_set():
                b.send(cmd)
                time.sleep(0.002)

        sender = threading.Thread(target=stream, daemon=True)
        sender.start()
        wait_until(lambda: link.mode.name == "RUN" and link.commands > 5, "the bridge runs")
        sending.clear()
        sender.join(10)
        mq, mkp = next(w for w in reversed(sdk.writes) if w[1].any())  # the last run write
        assert mq[N - 1] == DESC.joints[0].upper  # joint 0 is motor N-1, clipped to its range
        assert mq[N - 1 - 5] == q[5] and mkp[N - 1] == kp[0]
        np.testing.assert_array_equal(b.read().q, q.clip([j.lower for j in DESC.joints],
                                                         [j.upper for j in DESC.joints]))  # fmt: skip
        # silence: the watchdog damps through the same vendor call (kp 0)
        wait_until(lambda: link.mode.name == "DAMPING", "the watchdog trips")
        wait_until(lambda: not sdk.writes[-1][1].any(), "a damping command reaches the SDK")
        assert link.watchdog_trips == 1 and link.last_trip_reaction_ms >= 50.0
    finally:
        b.close()
        link.stop()
        th.join(10)
        link.close()
