"""Proprioceptive state estimator (thesis §4.2.1) against MuJoCo ground truth.

Real physics, no mocks: MuJoCo runs the robot (1 kHz) and its IMU/touch sensors;
the estimator sees only what a robot would (IMU, joint encoders, contact) and is
compared with the simulator's base state. Recordings (500 Hz, module fixtures in
``conftest.py``, recorded by ``estimation_recordings.py``):

* ``push``: b1_z1 standing on its PD joints (TS0 hold) while sinusoidal forces and
  torques push the trunk (±4° roll, ±1° pitch, ±4° yaw, 6-10 cm sway), 8 s;
* ``crawl``: b1_z1 TS4 static crawl driven by the teleop controller, 12 s (0.22 m);
* ``anymal_push``: anymal_kinova pushed the same way, 4 s (its IMU sits 20 cm off the base origin).

Measured on these runs (default config; figures next to each assertion):
roll/pitch error ≤ 0.16° (push, ±4° roll) / 0.14° (crawl), yaw drift ≤ 0.008°;
crawl position drift 1.3 mm over 12 s and 0.22 m travelled (IMU only: 0.40 m xy,
1.4 m z), velocity error rms ≤ 3.4 mm/s.

Leg odometry against pinocchio: ``test_leg_odometry.py``; the Kalman filter's algebra against
the textbook 18-state filter: ``test_base_kalman.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from estimation_recordings import DT, estimate, record_push, vel_rms, ypr_error_deg
from scipy.spatial.transform import Rotation

from lta_control.estimation.base_kalman import KalmanConfig
from lta_control.estimation.orientation_filter import OrientationFilterConfig
from lta_control.estimation.state_estimator import (
    EstimatedState,
    EstimatorConfig,
    InvalidMeasurementError,
    StateEstimator,
)
from lta_control.types import ImuSample
from robots import registry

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
