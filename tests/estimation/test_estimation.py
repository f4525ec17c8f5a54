"""Proprioceptive state estimator (thesis §4.2.1) against MuJoCo ground truth.

Real physics, no mocks: MuJoCo runs the robot (1 kHz) and its IMU/touch sensors;
the estimator sees only what a robot would (IMU, joint encoders, contact) and is
compared with the simulator's base state. Recordings (500 Hz, module fixtures):

* ``push``: b1_z1 standing on its PD joints (TS0 hold) while sinusoidal forces and
  torques push the trunk (±4° roll, ±1° pitch, ±4° yaw, 6-10 cm sway), 8 s;
* ``crawl``: b1_z1 TS4 static crawl driven by the teleop controller, 12 s (0.22 m);
* ``anymal_push``: anymal_kinova pushed the same way, 4 s (its IMU sits 20 cm off the base origin).

Measured on these runs (default config; figures next to each assertion):
roll/pitch error ≤ 0.16° (push, ±4° roll) / 0.14° (crawl), yaw drift ≤ 0.008°;
crawl position drift 1.3 mm over 12 s and 0.22 m travelled (IMU only: 0.40 m xy,
1.4 m z), velocity error rms ≤ 3.4 mm/s.

``python tests/test_estimation.py`` prints the timing figures (20000 calls each).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from app.backends.mujoco_sim import MujocoSim
from lta_control.estimation.base_kalman import BaseKalmanFilter, KalmanConfig
from lta_control.estimation.leg_odometry import LegOdometry
from lta_control.estimation.orientation_filter import OrientationFilterConfig
from lta_control.estimation.state_estimator import (
    EstimatedState,
    EstimatorConfig,
    InvalidMeasurementError,
    StateEstimator,
)
from lta_control.teleop.controller import TeleopController
from lta_control.types import HandPose, ImuSample, OperatorFrame
from robots import registry
from robots.description import FOOT_ORDER, RobotDescription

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


@pytest.fixture(scope="module")
def b1() -> RobotDescription:
    return registry.get("b1_z1")


@pytest.fixture(scope="module")
def push(b1) -> Recording:
    return record_push(b1, 8.0)


@pytest.fixture(scope="module")
def crawl(b1) -> Recording:
    return record_crawl(b1, 12.0)


@pytest.fixture(scope="module")
def push_track(b1, push) -> Track:
    return estimate(b1, push)


@pytest.fixture(scope="module")
def crawl_track(b1, crawl) -> Track:
    return estimate(b1, crawl)


# -- the IMU of the simulator ------------------------------------------------------------------


def test_imu_sample_reads_the_mujoco_gyro_and_accelerometer(b1, push):
    R = Rotation.from_quat(push.quat)
    # specific force = Rᵀ (a + g e_z) (b1_z1's IMU is at the base origin); a from the true velocity
    a_world = np.diff(push.vel, axis=0) / DT
    expect = R[1:].inv().apply(a_world + np.array([0.0, 0.0, 9.81]))
    assert np.sqrt(np.mean((push.acc[1:] - expect) ** 2)) < 0.05  # measured 0.02 m/s²
    assert np.abs(a_world).max() > 0.5  # with real accelerations
    # gyro = body angular velocity (sensors are one physics step, 1 ms, older than the state)
    w_body = R.inv().apply(push.angvel)
    assert np.sqrt(np.mean((push.gyro - w_body) ** 2)) < 2e-3
    assert np.abs(w_body).max() > 0.1  # the pushes really rotate the body
    imu = ImuSample(np.zeros(3), np.zeros(3))
    with pytest.raises(AttributeError):
        imu.gyro = np.ones(3)  # type: ignore[misc]


# -- leg odometry ------------------------------------------------------------------------------


def test_leg_odometry_equals_full_floating_base_fk_in_the_base_frame(b1):
    odo = LegOdometry(b1)
    full = pin.buildModelFromXML(b1.urdf_xml, pin.JointModelFreeFlyer())
    data = full.createData()
    rng = np.random.default_rng(3)
    names = [j.name for j in b1.joints]
    lo = np.array([j.lower for j in b1.joints])
    hi = np.array([j.upper for j in b1.joints])
    for _ in range(20):
        q_joints = rng.uniform(lo, hi)  # arm and gripper too: they must not matter
        dq_joints = rng.normal(0.0, 2.0, len(names))
        M = pin.SE3(Rotation.random(random_state=rng).as_matrix(), rng.normal(0.0, 1.0, 3))
        q = pin.neutral(full)
        q[:7] = pin.SE3ToXYZQUAT(M)
        for n, v in zip(names, q_joints, strict=True):
            q[full.idx_qs[full.getJointId(n)]] = v
        pin.framesForwardKinematics(full, data, q)
        odo.update(q_joints, dq_joints)
        for i, k in enumerate(FOOT_ORDER):
            p_world = data.oMf[full.getFrameId(b1.foot_frames[k])].translation
            expect = M.rotation.T @ (p_world - M.translation)
            assert np.abs(odo.p_base_foot[i] - expect).max() < 1e-9, k
        # foot velocity (base at rest) = d/dt FK along dq: central difference
        P0, V0, W0 = odo.p_base_foot.copy(), odo.v_base_foot.copy(), odo.w_base_foot.copy()
        h = 1e-6
        rots = []
        for sgn in (1.0, -1.0):
            odo.update(q_joints + sgn * h * dq_joints, dq_joints)
            rots.append(odo.p_base_foot.copy())
        assert np.abs((rots[0] - rots[1]) / (2 * h) - V0).max() < 1e-5
        # the 12-leg vector gives the same as the full one
        legs = np.array([q_joints[names.index(n)] for n in b1.leg_joints])
        dlegs = np.array([dq_joints[names.index(n)] for n in b1.leg_joints])
        odo.update(legs, dlegs)
        assert np.array_equal(odo.p_base_foot, P0) and np.array_equal(odo.v_base_foot, V0)
        assert np.array_equal(odo.w_base_foot, W0)


def test_leg_odometry_foot_angular_velocity_vs_finite_difference(b1):
    odo = LegOdometry(b1)
    full = pin.buildModelFromXML(b1.urdf_xml, pin.JointModelFreeFlyer())
    data = full.createData()
    rng = np.random.default_rng(5)
    names = [j.name for j in b1.joints]
    q_joints = np.array([j.home for j in b1.joints]) + rng.normal(0.0, 0.2, len(names))
    dq_joints = rng.normal(0.0, 1.0, len(names))
    odo.update(q_joints, dq_joints)
    h = 1e-6

    def foot_rotations(qj):
        q = pin.neutral(full)
        for n, v in zip(names, qj, strict=True):
            q[full.idx_qs[full.getJointId(n)]] = v
        pin.framesForwardKinematics(full, data, q)
        return [data.oMf[full.getFrameId(b1.foot_frames[k])].rotation.copy() for k in FOOT_ORDER]

    Rp, Rm = foot_rotations(q_joints + h * dq_joints), foot_rotations(q_joints - h * dq_joints)
    for i in range(4):
        w = pin.log3(Rp[i] @ Rm[i].T) / (2 * h)  # base-frame angular velocity
        assert np.abs(w - odo.w_base_foot[i]).max() < 1e-5


@pytest.mark.parametrize("robot", ["b1_z1", "go2_z1", "anymal_kinova"])
def test_imu_lever_arm_from_the_urdf_is_the_mujoco_imu_site(robot):
    desc = registry.get(robot)
    m = mujoco.MjModel.from_xml_string(desc.mjcf_xml)
    site = m.site("imu")
    assert m.body(m.site_bodyid[site.id]).name == desc.base_frame
    assert np.allclose(site.quat, [1, 0, 0, 0])  # IMU axes = base axes
    assert np.abs(LegOdometry(desc).p_base_imu - site.pos).max() < 1e-9


def test_leg_odometry_rejects_a_joint_vector_of_the_wrong_length(b1):
    odo = LegOdometry(b1)
    with pytest.raises(ValueError, match=r"12 \(legs\) or 19"):
        odo.update(np.zeros(7), np.zeros(7))


# -- orientation filter ------------------------------------------------------------------------


def test_orientation_standing_is_exact_and_does_not_drift(push, push_track):
    e = ypr_error_deg(push, push_track)[push.t < 0.5]
    assert e[:, 1:].max() < 0.06  # pitch, roll (measured 0.034°)
    assert e[:, 0].max() < 0.01  # yaw


@pytest.mark.parametrize("which", ["push", "crawl"])
def test_orientation_tracks_a_moving_body(request, which):
    rec, track = request.getfixturevalue(which), request.getfixturevalue(f"{which}_track")
    e = ypr_error_deg(rec, track)
    # measured max roll/pitch 0.16/0.14° (push, ±4° roll) and 0.05/0.14° (crawl);
    # the floor (~0.1°) is MuJoCo's 500 Hz chatter seen by 1-of-2 sensor samples
    assert e[:, 1:].max() < 0.3
    assert e[-1, 0] < 0.03  # yaw drift over 8-12 s (gyro only; measured 0.008° / 0.002°)
    truth = np.degrees(np.abs(Rotation.from_quat(rec.quat).as_euler("ZYX")))
    if which == "push":
        assert truth[:, 2].max() > 3.0  # the body did roll


def test_velocity_aiding_removes_the_body_acceleration_from_the_tilt(b1, push, push_track):
    plain = estimate(b1, push, EstimatorConfig(velocity_aided=False))
    e_plain = ypr_error_deg(push, plain)[:, 1:].max()
    e_aided = ypr_error_deg(push, push_track)[:, 1:].max()
    # measured 1.25° without aiding (k_P = 1: the pushes' accelerations read as tilt), 0.16° with
    assert e_plain > 3.0 * e_aided
    assert e_plain < 2.0


def test_orientation_recovers_tilt_and_learns_the_gyro_bias(b1, push):
    bias = np.array([0.01, -0.01, 0.005])  # rad/s, a poor MEMS gyro
    q0 = (Rotation.from_quat(push.quat[0]) * Rotation.from_rotvec(np.radians([3.0, -2.0, 0.0]))).as_quat()
    est = StateEstimator(b1)
    est.reset(push.pos[0], q0, push.vel[0])
    tilt = []
    for i in range(len(push.t)):
        s = est.update(ImuSample(push.gyro[i] + bias, push.acc[i]), push.q[i], push.dq[i], push.contact[i])
        R_est, R_true = s.R_world_base, Rotation.from_quat(push.quat[i]).as_matrix()
        tilt.append(math.degrees(math.acos(min(1.0, float(R_est[2] @ R_true[2])))))  # angle between "up"s
    tilt = np.array(tilt)
    assert tilt[0] > 3.0
    # critically damped at 0.5 1/s: 3.6° -> measured 0.3° after 3 s, ≤ 0.35° over the last 2 s
    assert tilt[(push.t > 6.0)].max() < 0.6
    b = est.orientation.bias
    assert np.abs(b[:2] - bias[:2]).max() < 0.3 * 0.01  # roll/pitch bias learnt within 30 %


# -- Kalman filter -----------------------------------------------------------------------------


class TextbookKF:
    """The 18-state filter written plainly (state [p, v, f1..f4], world), as a reference."""

    def __init__(self, c: KalmanConfig, dt: float, g: float) -> None:
        self.c, self.dt, self.g = c, dt, g
        self.x = np.zeros(18)
        self.P = np.zeros((18, 18))

    def step(self, sf_world, y_rel, y_vel, u, contact) -> None:
        c, dt = self.c, self.dt
        a = sf_world + np.array([0.0, 0.0, -self.g])
        F = np.eye(18)
        F[0:3, 3:6] = dt * np.eye(3)
        self.x = F @ self.x
        self.x[0:3] += 0.5 * dt * dt * a
        self.x[3:6] += dt * a
        q = [c.sigma_pos**2] * 3 + [c.sigma_acc**2] * 3
        for s in contact:
            q += [(c.sigma_foot_stance if s else c.sigma_foot_swing) ** 2] * 3
        for i in range(4):
            self.x[6 + 3 * i : 9 + 3 * i] += dt * u[i]
        self.P = F @ self.P @ F.T + np.diag(q) * dt
        H, y, r = [], [], []
        for i in range(4):
            for k in range(3):
                h = np.zeros(18)
                h[6 + 3 * i + k], h[k] = 1.0, -1.0
                H.append(h), y.append(y_rel[i, k]), r.append(c.sigma_kin_pos**2)
            if contact[i]:
                for k in range(3):
                    h = np.zeros(18)
                    h[3 + k] = 1.0
                    H.append(h), y.append(y_vel[i, k]), r.append(c.sigma_kin_vel**2)
                if c.use_foot_height:
                    h = np.zeros(18)
                    h[6 + 3 * i + 2] = 1.0
                    H.append(h), y.append(c.ground_z + c.foot_height), r.append(c.sigma_height**2)
        H, y = np.array(H), np.array(y)
        S = H @ self.P @ H.T + np.diag(r)
        K = self.P @ H.T @ np.linalg.inv(S)
        self.x = self.x + K @ (y - H @ self.x)
        self.P = (np.eye(18) - K @ H) @ self.P


def test_batched_per_axis_kalman_equals_the_textbook_18_state_filter():
    c = KalmanConfig(foot_height=0.04)
    kf = BaseKalmanFilter(c, DT, 9.81)
    ref = TextbookKF(c, DT, 9.81)
    rng = np.random.default_rng(11)
    p0 = np.array([0.1, -0.2, 0.5])
    feet0 = p0 + rng.normal(0.0, 0.3, (4, 3))
    kf.reset(p0, np.array([0.1, 0.0, -0.05]), feet0)
    ref.x[0:3], ref.x[3:6], ref.x[6:] = p0, [0.1, 0.0, -0.05], feet0.reshape(12)
    ref.P = np.zeros((18, 18))
    for b in range(2):  # same initial covariance, expanded to 18 states
        for k in [0, 1] if b == 0 else [2]:
            idx = [k, 3 + k] + [6 + 3 * i + k for i in range(4)]
            ref.P[np.ix_(idx, idx)] = kf.P[b]
    patterns = [15, 15, 14, 13, 0, 11, 7, 15, 5, 10, 15]
    for step in range(330):
        contact = [(patterns[step // 30] >> i) & 1 == 1 for i in range(4)]
        sf = np.array([0.0, 0.0, 9.81]) + rng.normal(0.0, 0.5, 3)
        y_rel = feet0 - p0 + rng.normal(0.0, 0.01, (4, 3))
        y_vel = rng.normal(0.0, 0.05, (4, 3))
        u = rng.normal(0.0, 0.01, (4, 3))
        kf.set_inputs(sf, y_rel, y_vel, u)
        kf.step(kf.pattern(contact))
        ref.step(sf, y_rel, y_vel, u, contact)
        x = np.concatenate([kf.position, kf.velocity, kf.feet.reshape(12)])
        assert np.abs(x - ref.x).max() < 1e-9, step
    for k in range(3):
        idx = [k, 3 + k] + [6 + 3 * i + k for i in range(4)]
        assert np.abs(kf.P[0 if k < 2 else 1] - ref.P[np.ix_(idx, idx)]).max() < 1e-12
    # the axes are uncoupled in the reference too
    assert np.abs(ref.P[0, [1, 2, 4, 5]]).max() < 1e-15


def test_kalman_crawl_position_drift_and_velocity_error(b1, crawl, crawl_track):
    assert crawl.pos[-1, 0] - crawl.pos[0, 0] > 0.1  # the robot crawled forward
    assert crawl.contact.all(axis=1).mean() < 0.75  # with feet in swing a quarter of the time
    err = crawl_track.pos - crawl.pos
    # measured: final xy drift 1.3 mm (2 mm max) over 12 s; z 2.7 mm bias = MuJoCo's soft-contact
    # penetration under load (the filter takes the sphere centre at foot radius above the ground)
    assert np.linalg.norm(err[-1, :2]) < 0.01
    assert np.abs(err[:, 2]).max() < 0.006
    v = vel_rms(crawl, crawl_track)
    assert v.max() < 0.006, v  # measured (0.8, 0.6, 2.9) mm/s
    # Without leg information (all feet "swing") the same filter is dead reckoning on the
    # IMU. The simulated IMU is exact, so give both runs a consumer-MEMS accelerometer bias
    # (0.02-0.03 m/s²): that is what dead reckoning cannot remove and the legs can.
    acc_bias = np.array([0.02, -0.02, 0.03])
    errb = estimate(b1, crawl, acc_bias=acc_bias).pos - crawl.pos
    err0 = estimate(b1, crawl, legs=False, acc_bias=acc_bias).pos - crawl.pos
    assert np.linalg.norm(errb[-1]) < 0.01  # measured 2.9 mm
    assert np.linalg.norm(err0[-1, :2]) > 20 * np.linalg.norm(errb[-1, :2])  # measured 0.56 m vs 1.1 mm
    assert abs(err0[-1, 2]) > 0.5  # measured 1.35 m
    # without the rolling-foot model the foot centres "slip" by ρ·Δθ: measured 8.8 mm drift
    no_roll = estimate(b1, crawl, EstimatorConfig(rolling_feet=False))
    assert np.linalg.norm(no_roll.pos[-1, :2] - crawl.pos[-1, :2]) > 2.0 * np.linalg.norm(err[-1, :2])


def test_kalman_push_position_and_velocity_error(push, push_track):
    err = push_track.pos - push.pos
    assert np.abs(err[:, :2]).max() < 0.006  # measured 2.2 mm with 6-10 cm sway
    assert np.abs(err[:, 2]).max() < 0.006  # measured 2.7 mm (contact penetration)
    v = vel_rms(push, push_track)
    assert v.max() < 0.008, v  # measured (1.6, 3.4, 0.6) mm/s
    assert np.abs(push.vel).max() > 0.05  # the base really moved
    # estimated stance feet sit on the ground (sphere centre one radius up, minus penetration)
    assert np.abs(push_track.feet[-1, :, 2] - 0.04).max() < 0.006


def test_imu_lever_arm_is_accounted_for():
    """anymal_kinova's IMU is 20 cm from the base origin: its accelerometer reads α×r + ω×(ω×r)."""
    desc = registry.get("anymal_kinova")
    rec = record_push(desc, 4.0, amp=3.0)
    right = estimate(desc, rec, legs=False)
    wrong = estimate(desc, rec, EstimatorConfig(imu_position=(0.0, 0.0, 0.0)), legs=False)
    # IMU-only dead reckoning isolates the lever arm: measured rms (1.6, 3.6, 5.1) vs (12, 22, 9.7) mm/s
    assert vel_rms(rec, right).max() < 0.5 * vel_rms(rec, wrong).max()
    assert vel_rms(rec, right).max() < 0.008
    with_legs = estimate(desc, rec)
    assert np.abs(with_legs.pos - rec.pos).max() < 0.006
    assert ypr_error_deg(rec, with_legs)[:, 1:].max() < 0.3


# -- bad input ---------------------------------------------------------------------------------


def test_non_finite_samples_are_counted_and_skipped(b1, push):
    est = StateEstimator(b1)
    est.reset(push.pos[0], push.quat[0])
    good = [ImuSample(push.gyro[i], push.acc[i]) for i in range(200)]
    nan_gyro = ImuSample(np.array([np.nan, 0.0, 0.0]), push.acc[0])
    inf_acc = ImuSample(push.gyro[0], np.array([0.0, np.inf, 9.8]))
    last = None
    for i in range(200):
        last = est.update(good[i], push.q[i], push.dq[i], push.contact[i])
    assert last is not None
    for bad_imu, q in ((nan_gyro, push.q[200]), (inf_acc, push.q[200]), (good[0], push.q[200] * np.nan)):
        s = est.update(bad_imu, q, push.dq[200], push.contact[200])
        assert not s.valid
        assert np.array_equal(s.base_pos, last.base_pos) and np.array_equal(s.base_quat, last.base_quat)
    assert est.rejected == 3
    assert np.all(np.isfinite(est.kalman.X)) and np.all(np.isfinite(est.kalman.P))
    assert np.all(np.isfinite(est.orientation.quat_xyzw))
    # a NaN in an arm joint cannot move a foot: accepted
    q_arm_nan = push.q[201].copy()
    q_arm_nan[b1.joints.index(b1.joint(b1.arm_joints[0]))] = np.nan
    s = est.update(good[1], q_arm_nan, push.dq[201], push.contact[201])
    assert s.valid and np.all(np.isfinite(s.base_pos))
    # and the estimator carries on
    s = est.update(good[2], push.q[202], push.dq[202], push.contact[202])
    assert s.valid and np.abs(s.base_pos - push.pos[202]).max() < 0.01


def test_raise_on_invalid_names_the_bad_sample(b1, push):
    est = StateEstimator(b1, EstimatorConfig(raise_on_invalid=True))
    est.reset(push.pos[0], push.quat[0])
    with pytest.raises(InvalidMeasurementError, match=r"gyro=\[nan"):
        est.update(
            ImuSample(np.array([np.nan, 0.0, 0.0]), push.acc[0]), push.q[0], push.dq[0], push.contact[0]
        )
    assert np.all(np.isfinite(est.kalman.X))


def test_configs_validate_their_values(b1):
    with pytest.raises(ValueError, match="dt"):
        EstimatorConfig(dt=0.0)
    with pytest.raises(ValueError, match="sigma_acc"):
        KalmanConfig(sigma_acc=-1.0)
    with pytest.raises(ValueError, match="kp"):
        OrientationFilterConfig(kp=-1.0)
    with pytest.raises(ValueError, match="imu_position"):
        StateEstimator(b1, EstimatorConfig(imu_position=(0.0, float("nan"), 0.0)))
    est = StateEstimator(b1)
    with pytest.raises(ValueError, match="quaternion"):
        est.reset(np.zeros(3), np.zeros(4))


def test_estimated_state_is_a_snapshot(b1, push):
    est = StateEstimator(b1)
    est.reset(push.pos[0], push.quat[0])
    a = est.update(ImuSample(push.gyro[0], push.acc[0]), push.q[0], push.dq[0], push.contact[0])
    b = est.update(ImuSample(push.gyro[1], push.acc[1]), push.q[1], push.dq[1], push.contact[1])
    assert isinstance(a, EstimatedState)
    assert a.base_pos is not b.base_pos and a.feet is not b.feet
    assert abs(b.t - a.t - DT) < 1e-12
    assert np.allclose(Rotation.from_quat(a.base_quat).as_matrix(), a.R_world_base, atol=1e-12)
