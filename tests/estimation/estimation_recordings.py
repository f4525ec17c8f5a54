"""Recordings of the state estimator tests (``test_estimation.py``, fixtures in ``conftest.py``):
MuJoCo runs the robot (1 kHz physics, 500 Hz control ticks) and its IMU/touch sensors; a
:class:`Recording` keeps what a robot would sense and the simulator's ground truth, a
:class:`Track` what the estimator made of it, plus the error measures the tests compare.

Frames: world, z up (base quantities at the base origin); quaternions x-y-z-w; m, s, rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from app.backends.mujoco_sim import MujocoSim
from lta_control.estimation.state_estimator import EstimatorConfig, StateEstimator
from lta_control.teleop.controller import TeleopController
from lta_control.types import HandPose, ImuSample, OperatorFrame
from robots.description import RobotDescription

DT = 0.002
HAND0 = HandPose(np.array([0.35, -0.25, 0.25]), np.eye(3))
LEFT_HAND = HandPose(np.array([0.35, 0.25, 0.25]), np.eye(3))


# -- recordings --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Recording:
    """Per controller tick (after the physics of that tick): sensors and ground truth."""

    t: np.ndarray
    gyro: np.ndarray
    acc: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    contact: np.ndarray
    pos: np.ndarray  # base origin, world, m
    quat: np.ndarray  # x-y-z-w
    vel: np.ndarray  # base origin, world, m/s
    angvel: np.ndarray  # world, rad/s


class Recorder:
    def __init__(self) -> None:
        self.rows: dict[str, list] = {k: [] for k in Recording.__dataclass_fields__}

    def add(self, sim: MujocoSim) -> None:
        s, imu = sim.read(), sim.imu()
        for k, v in (
            ("t", s.t),
            ("gyro", imu.gyro),
            ("acc", imu.acc),
            ("q", s.q),
            ("dq", s.dq),
            ("contact", s.foot_contact),
            ("pos", s.base_pos),
            ("quat", s.base_quat),
            ("vel", s.base_lin_vel),
            ("angvel", s.base_ang_vel),
        ):
            self.rows[k].append(v)

    def done(self) -> Recording:
        return Recording(**{k: np.array(v) for k, v in self.rows.items()})


def make_sim(desc: RobotDescription) -> tuple[TeleopController, MujocoSim]:
    ctl = TeleopController(desc)
    q0 = ctl.frames.home_q()
    return ctl, MujocoSim(desc, np.concatenate([q0[:7], ctl.frames.joints_of(q0)]))


def record_push(desc: RobotDescription, seconds: float, amp: float = 1.0) -> Recording:
    """Stand on the home PD command; from 0.5 s ramp in sinusoidal trunk pushes (per kg of robot)."""
    ctl, sim = make_sim(desc)
    cmd = ctl.step(0.0, sim.read(), None)  # TS0: a constant hold command
    bid = sim.model.body(desc.base_frame).id
    mass = float(sim.model.body_subtreemass[bid])
    w = 2 * np.pi * np.array([0.4, 0.3, 0.0, 0.9, 0.55, 0.35])  # Hz -> rad/s
    a = amp * mass * np.array([0.06, 0.06, 0.0, 0.35, 0.5, 0.3])  # N, N m
    rec = Recorder()
    for i in range(round(seconds / DT)):
        t = i * DT
        ramp = min(1.0, max(0.0, (t - 0.5) / 1.0))
        sim.data.xfrc_applied[bid] = ramp * a * np.sin(w * t)
        sim.send(cmd)
        sim.advance(DT)
        rec.add(sim)
    return rec.done()


def flexion(code: str) -> np.ndarray:
    return np.array([1.3 if c == "1" else 0.0 for c in code])


def record_crawl(desc: RobotDescription, seconds: float) -> Recording:
    """Teleop TS4 (left 11111, right 10110): hand 7 cm forward -> crawl forward at ~6 cm/s commanded."""
    ctl, sim = make_sim(desc)
    rec = Recorder()
    for i in range(round(seconds / DT)):
        t = i * DT
        if t < 0.5:
            frame = OperatorFrame(t, HAND0, LEFT_HAND, None, flexion("00000"), flexion("00000"))
        else:
            dp = np.array([0.07, 0.0, 0.0]) if t > 1.0 else np.zeros(3)
            hand = HandPose(HAND0.position + dp, np.eye(3))
            frame = OperatorFrame(t, hand, LEFT_HAND, None, flexion("10110"), flexion("11111"))
        sim.send(ctl.step(t, sim.read(), frame))
        sim.advance(DT)
        rec.add(sim)
    assert ctl.strategy_name == "TS4"
    return rec.done()


@dataclass(frozen=True)
class Track:
    pos: np.ndarray
    quat: np.ndarray
    vel: np.ndarray
    angvel: np.ndarray
    feet: np.ndarray


def estimate(
    desc: RobotDescription,
    rec: Recording,
    config: EstimatorConfig | None = None,
    legs: bool = True,
    gyro_bias: np.ndarray | None = None,
    quat0: np.ndarray | None = None,
    acc_bias: np.ndarray | None = None,
) -> Track:
    """Run the estimator over a recording, started at the true pose (or at ``quat0``).

    ``legs=False``: every foot reported in swing, so no leg information enters (IMU only).
    """
    est = StateEstimator(desc, config or EstimatorConfig())
    est.reset(rec.pos[0], rec.quat[0] if quat0 is None else quat0, rec.vel[0])
    n = len(rec.t)
    out = {k: [] for k in Track.__dataclass_fields__}
    no_contact = np.zeros(4, dtype=bool)
    bias = np.zeros(3) if gyro_bias is None else gyro_bias
    abias = np.zeros(3) if acc_bias is None else acc_bias
    for i in range(n):
        s = est.update(
            ImuSample(rec.gyro[i] + bias, rec.acc[i] + abias),
            rec.q[i],
            rec.dq[i],
            rec.contact[i] if legs else no_contact,
        )
        assert s.valid
        out["pos"].append(s.base_pos)
        out["quat"].append(s.base_quat)
        out["vel"].append(s.base_lin_vel)
        out["angvel"].append(s.base_ang_vel)
        out["feet"].append(s.feet)
    return Track(**{k: np.array(v) for k, v in out.items()})


def ypr_error_deg(rec: Recording, track: Track) -> np.ndarray:
    """(n, 3) |yaw, pitch, roll error| in degrees (intrinsic Z-Y-X)."""
    e = Rotation.from_quat(track.quat).as_euler("ZYX") - Rotation.from_quat(rec.quat).as_euler("ZYX")
    e = (e + np.pi) % (2 * np.pi) - np.pi
    return np.degrees(np.abs(e))


def vel_rms(rec: Recording, track: Track, t0: float = 0.2) -> np.ndarray:
    """Per-axis rms velocity error after t0 (the robot settles on its PD legs at start), m/s."""
    k = rec.t > t0
    return np.sqrt(np.mean((track.vel[k] - rec.vel[k]) ** 2, axis=0))
