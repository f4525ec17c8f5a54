"""``lta-console robot-sim``: the MuJoCo robot as its own process behind Zenoh.

The role ``unitree_mujoco`` plays for Unitree's SDK: the robot end of the link
(:class:`~app.robot.robot_link.RobotLink`) on a simulated robot that runs its PD loop in
real time (one physics step per period, ``--rate`` Hz), or slower on a host that cannot
keep up (``--time-scale``, which the console adopts from INFO). ``GET /state`` on
``--status-port`` reports the link's mode, watchdog trips and reaction, rejected
messages, rates and latencies.
"""

from __future__ import annotations

import signal
import sys
import threading
from dataclasses import dataclass

import numpy as np

from app.backends.mujoco_sim import MujocoSim
from app.backends.options import BackendOptions
from app.robot.robot_link import RobotLink, RobotLinkConfig
from app.sinks.status_http import StatusServer
from lta_control.types import JointCommand, MeasuredState
from robots import registry
from robots.description import RobotDescription


def home_configuration(desc: RobotDescription) -> np.ndarray:
    """[base xyz, quat xyzw, joints in desc.joints order] at the home pose (gripper open)."""
    joints = [desc.gripper_open if j.name == desc.gripper_joint else j.home for j in desc.joints]
    return np.array([0.0, 0.0, desc.home_base_height, 0.0, 0.0, 0.0, 1.0, *joints])


class SimIO:
    """A :class:`~app.robot.robot_link.RobotIO` on the in-process MuJoCo model: ``apply``
    sets the PD set-point, ``step`` runs one physics step of ``period_s``."""

    def __init__(self, sim: MujocoSim, period_s: float) -> None:
        self.sim, self.period_s = sim, period_s
        self._state: MeasuredState | None = None

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.sim.joint_names

    def read(self) -> MeasuredState:
        if self._state is None:
            self._state = self.sim.read()
        return self._state

    def apply(self, cmd: JointCommand) -> None:
        self.sim.send(cmd)

    def step(self) -> None:
        self.sim.advance(self.period_s)
        self._state = None


@dataclass(frozen=True)
class RobotSimConfig:
    robot: str = registry.DEFAULT
    robot_id: str | None = None  # key prefix lta/<robot_id>/ (default: the robot's name)
    listen: tuple[str, ...] = ("tcp/127.0.0.1:7447",)
    zenoh_config: str | None = None
    status_host: str = "127.0.0.1"
    status_port: int | None = None
    watchdog_ms: float = 50.0
    rate_hz: float = 1000.0
    time_scale: float = 1.0  # robot seconds per wall second (RobotLinkConfig.time_scale)


def run_robot_sim(cfg: RobotSimConfig) -> int:
    from pathlib import Path

    if not 0.0 < cfg.time_scale <= 1.0:  # (not NaN either)
        print(f"lta-console robot-sim: --time-scale {cfg.time_scale:g}: robot seconds per wall second, "
              "in (0, 1] (1: real time)", file=sys.stderr)  # fmt: skip
        return 2
    desc = registry.get(cfg.robot)
    sim = MujocoSim(desc, home_configuration(desc))
    period = 1.0 / cfg.rate_hz
    steps = period / sim.dt
    if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
        print(f"lta-console robot-sim: --rate {cfg.rate_hz}: the period must be a whole number of "
              f"{sim.dt * 1e3:g} ms physics steps", file=sys.stderr)  # fmt: skip
        return 2
    link = RobotLink(
        SimIO(sim, period),
        RobotLinkConfig(
            robot_id=cfg.robot_id or desc.name,
            rate_hz=cfg.rate_hz,
            time_scale=cfg.time_scale,
            watchdog_s=cfg.watchdog_ms * 1e-3,
            kp=tuple(j.kp for j in desc.joints),
            kd=tuple(j.kd for j in desc.joints),
            q_lower=tuple(j.lower for j in desc.joints),
            q_upper=tuple(j.upper for j in desc.joints),
        ),
        BackendOptions(listen=cfg.listen, zenoh_config=Path(cfg.zenoh_config) if cfg.zenoh_config else None),
    )
    status = None
    if cfg.status_port is not None:
        status = StatusServer(cfg.status_host, cfg.status_port, link.status)
        status.start()
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: (stop.set(), link.stop()))
    slow = f" of robot time, {cfg.time_scale:g}x real time" if cfg.time_scale != 1.0 else ""
    where = f"  (status: http://{cfg.status_host}:{status.port}/state)" if status else ""
    print(f"lta-console robot-sim: {desc.name} as lta/{link.keys.robot_id} on {', '.join(cfg.listen)}"
          f" at {cfg.rate_hz:g} Hz{slow}, watchdog {cfg.watchdog_ms:g} ms{where}", flush=True)  # fmt: skip
    try:
        link.run()
    finally:
        link.close()
        if status is not None:
            status.stop()
    print("lta-console robot-sim: stopped", flush=True)
    return 0
