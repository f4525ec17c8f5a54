"""Proprioceptive state estimator (thesis §4.2.1): orientation filter + linear Kalman filter.

Per tick (500 Hz by default)::

    R, ω_b   ← OrientationFilter(gyro, acc − Rᵀa_lin)        (Mahony, orientation_filter.py)
    r_i, ṙ_i ← LegOdometry(q, q̇)                            (body-frame foot kinematics)
    a        = R·acc + g                                     world acceleration of the IMU point
    y_i      = R (r_i − r_imu)                               foot relative to the IMU, world axes
    v̂_i      = −R (ṙ_i + ω_b × (r_i − r_imu)) + u_i          IMU velocity implied by stance foot i
    KF predict(a) / correct(y, v̂, contact)                  (base_kalman.py)
    base     = p_imu − R r_imu,  v_base = v_imu − ω_w × (R r_imu)
    a_lin    ← low-pass(d v_imu / dt)                         for the next tick's tilt correction

**Velocity aiding** (``velocity_aided``): the accelerometer is gravity *plus* the
body's acceleration, which a plain complementary filter reads as tilt (1.25° on
the b1_z1 push test). The Kalman velocity is anchored by the legs, so its
derivative is a drift-free estimate of that acceleration; it is removed from
the accelerometer before the tilt correction (0.16° on the same run). This is
the only coupling back from the Kalman filter to the orientation filter.

**IMU lever arm.** The IMU site is not at the base origin on every robot
(b1_z1 0, go2_z1 5 cm, anymal_kinova 20 cm), and the accelerometer then reads
α×r + ω×(ω×r) on top of the base acceleration. Instead of estimating α (a
differentiated gyro), the Kalman filter estimates the *IMU point*, whose
acceleration the accelerometer measures directly; the kinematic measurements
are taken relative to that point, and the base origin is recovered exactly
from the rigid offset ``r_imu`` (from the URDF IMU frame). The IMU axes are
assumed to be the base axes (as the MJCF ``imu`` site is built).

**Rolling feet** (``rolling_feet``): a stance sphere foot rolls without slipping;
its centre (the foot frame) then moves with ``u_i = ω_foot × (ρ e_z)`` (ρ the
sphere radius), which is fed both to the foot's process model and to its
velocity measurement. Without it the foot-centre velocity is taken as zero.

**Ground.** Stance feet are measured at ``ground_z + foot radius`` (flat ground, foot
frame = sphere centre). MuJoCo's soft contact lets a loaded b1_z1 foot sink
≈ 2.7 mm, which shows up as a +2.7 mm base-height bias in simulation (lower
``kalman.foot_height`` to remove it).

**Bad input.** A non-finite IMU sample or leg joint position/rate is counted in
:attr:`StateEstimator.rejected` and the tick is skipped: nothing is updated, the
previous estimate is returned again with ``valid=False`` (its ``t`` advanced).
With ``EstimatorConfig.raise_on_invalid`` it raises
:class:`InvalidMeasurementError` instead. Non-leg joints (arm, gripper) are not
read. The state never becomes non-finite through bad input. A wrong array
length is a programming error and raises ``ValueError``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from lta_control.errors import LtaError
from lta_control.estimation.base_kalman import BaseKalmanFilter, KalmanConfig
from lta_control.estimation.leg_odometry import LegOdometry
from lta_control.estimation.orientation_filter import OrientationFilter, OrientationFilterConfig
from lta_control.types import BaseState, ImuSample
from robots.description import RobotDescription

_BOOL = np.dtype(bool)


class EstimationError(LtaError):
    """Root of the state estimator's errors."""


class InvalidMeasurementError(EstimationError, ValueError):
    """An input sample was non-finite or malformed (message names it)."""


@dataclass(frozen=True)
class EstimatorConfig:
    """Configuration of :class:`StateEstimator`.

    dt: update period, s (500 Hz). gravity: m/s² (world −z).
    orientation, kalman: the two filters' configs.
    foot_height_from_radius: use the description's foot radius as ``kalman.foot_height``.
    rolling_feet: model stance sphere feet as rolling (see module docstring).
    velocity_aided: remove the body's linear acceleration (the Kalman velocity's
    derivative, low-passed with time constant ``lin_acc_tau`` s) from the accelerometer
    before the orientation filter's tilt correction.
    imu_position: IMU position in the base frame, m; None = from the URDF IMU frame.
    raise_on_invalid: raise on a bad sample instead of counting and skipping it.
    """

    dt: float = 0.002
    gravity: float = 9.81
    orientation: OrientationFilterConfig = field(default_factory=OrientationFilterConfig)
    kalman: KalmanConfig = field(default_factory=KalmanConfig)
    foot_height_from_radius: bool = True
    rolling_feet: bool = True
    velocity_aided: bool = True
    lin_acc_tau: float = 0.02
    imu_position: tuple[float, float, float] | None = None
    raise_on_invalid: bool = False

    def __post_init__(self) -> None:
        if not (self.dt > 0.0 and math.isfinite(self.dt)):
            raise ValueError(f"EstimatorConfig.dt must be finite and > 0 s, got {self.dt}")
        if not self.lin_acc_tau >= 0.0:
            raise ValueError(f"EstimatorConfig.lin_acc_tau must be >= 0 s, got {self.lin_acc_tau}")


@dataclass(slots=True)
class EstimatedState:
    """Snapshot of the estimate after one update (world frame z up, m, rad).

    Its arrays are fresh every tick (safe to keep; nothing writes into them later):
    base_pos, base_quat, base_lin_vel and base_ang_vel are disjoint views of one new
    13-float array per tick, the others are copies. Not frozen only because a frozen
    dataclass costs ~1.5 µs more to build per tick.

    base_pos: (3,) base-frame origin, m. base_quat: (4,) base → world, x-y-z-w.
    R_world_base: (3, 3) the same rotation. base_lin_vel: (3,) base-origin velocity,
    world axes, m/s. base_ang_vel: (3,) angular velocity, world axes, rad/s.
    feet: (4, 3) foot-frame positions (FOOT_ORDER), m. contact: (4,) the contact used.
    valid: False when the tick's input was rejected (the previous estimate is held).
    """

    t: float
    base_pos: np.ndarray
    base_quat: np.ndarray
    R_world_base: np.ndarray
    base_lin_vel: np.ndarray
    base_ang_vel: np.ndarray
    feet: np.ndarray
    contact: np.ndarray
    valid: bool = True

    def base(self) -> BaseState:
        """The estimated base (the same arrays)."""
        return BaseState(self.base_pos, self.base_quat, self.base_lin_vel, self.base_ang_vel)


class StateEstimator:
    """Decoupled proprioceptive estimator of a :class:`RobotDescription`.

    ``update(imu, q, dq, contact)`` once per control tick, ``dt`` apart; ``q``/``dq``
    are the 12 leg joints (``desc.leg_joints`` order) or all joints (``desc.joints``
    order). ``contact``: (4,) bool, FOOT_ORDER (e.g. the touch sensors).
    """

    # entries of the (10, 9) base-frame kinematics map rewritten per tick (see update)
    _MB_IDX = (
        (0, 4), (0, 5), (1, 3), (1, 5), (2, 3), (2, 4),  # Ω in d(yv)/dp
        (6, 4), (6, 5), (7, 3), (7, 5), (8, 3), (8, 4),  # C = [ρĝ]× in d(yv)/dw
        (6, 7), (6, 8), (7, 6), (7, 8), (8, 6), (8, 7),  # C in du/dw
        (9, 3), (9, 4), (9, 5), (9, 6), (9, 7), (9, 8),  # constant row
    )  # fmt: skip

    def __init__(self, desc: RobotDescription, config: EstimatorConfig | None = None) -> None:
        cfg = config or EstimatorConfig()
        self.desc = desc
        self.config = cfg
        self.odometry = LegOdometry(desc)
        kcfg = cfg.kalman
        if cfg.foot_height_from_radius:
            kcfg = replace(kcfg, foot_height=desc.foot_radius)
        # one per-tick work buffer, filled by one indexed assignment per tick (see update):
        # [Mb (10×9) | R (3×3) | ZB (13×3)]
        self._V = V = np.zeros(90 + 9 + 39)
        self.orientation = OrientationFilter(cfg.orientation, R=V[90:99].reshape(3, 3))
        self.kalman = BaseKalmanFilter(kcfg, cfg.dt, cfg.gravity)
        r_imu = self.odometry.p_base_imu if cfg.imu_position is None else np.asarray(cfg.imu_position, float)
        if r_imu.shape != (3,) or not np.all(np.isfinite(r_imu)):
            raise ValueError(f"imu_position must be 3 finite numbers (m), got {cfg.imu_position}")
        self.p_base_imu = r_imu.copy()
        self.p_base_imu.setflags(write=False)
        self._r_imu = tuple(float(v) for v in r_imu)
        self._rho = desc.foot_radius if cfg.rolling_feet else 0.0
        # base-frame map [p, v, w, 1] (4, 10) -> [y_rel, yv, u] (4, 9), see update()
        self._Mb = Mb = V[:90].reshape(10, 9)
        Mb[0:3, 0:3] = np.eye(3)
        Mb[9, 0:3] = -r_imu
        Mb[3:6, 3:6] = -np.eye(3)
        self._ZB = V[99:].reshape(13, 3)  # base-frame Kalman inputs, rotated by one product
        self._ZB_kin = self._ZB[:12].reshape(4, 9)
        # per tick: the Mb entries that depend on ω and R, then R (row-major), then acc (ZB row 12)
        self._V_idx = np.array([a * 9 + b for a, b in self._MB_IDX] + list(range(90, 99)) + [135, 136, 137])
        self._alpha = cfg.dt / (cfg.dt + cfg.lin_acc_tau)  # first-order low-pass of dv/dt
        # per-tick constants and views (the arrays they point into live as long as self)
        self._dt = cfg.dt
        self._inv_dt = 1.0 / cfg.dt
        self._aided = cfg.velocity_aided
        self._kin = self.odometry.kin
        self._kin_flat = self.odometry.kin.reshape(-1)  # view
        self._kin_ones = np.ones(self._kin_flat.shape[0])  # kin · 1 is finite iff every entry is
        self._Rt = self.orientation.R.T  # view, R is rewritten in place
        self._pv = self.kalman.X[:2]  # view: IMU position and velocity
        self.rejected = 0
        self.ticks = 0
        self.t = 0.0
        self._last: EstimatedState | None = None
        self.reset(np.array([0.0, 0.0, desc.home_base_height]), np.array([0.0, 0.0, 0.0, 1.0]))

    def reset(
        self,
        base_pos: np.ndarray,
        base_quat_xyzw: np.ndarray,
        base_lin_vel: np.ndarray | None = None,
        t: float = 0.0,
    ) -> None:
        """Start from a known base pose (m, x-y-z-w) and velocity (world, m/s; default 0).

        The feet are unknown until the first update, which anchors them by kinematics.
        """
        p = np.asarray(base_pos, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidMeasurementError(f"reset base_pos must be 3 finite numbers, got {base_pos}")
        self.orientation.reset(base_quat_xyzw)
        R = self.orientation.R
        self.kalman.reset(p + R @ self.p_base_imu, base_lin_vel)
        self.t = t
        self.ticks = 0
        self._v_prev = tuple(self.kalman.velocity.tolist())
        self._lin_acc = (0.0, 0.0, 0.0)
        self._last = self._state(True, np.zeros(4, dtype=bool))

    def update(self, imu: ImuSample, q: np.ndarray, dq: np.ndarray, contact: np.ndarray) -> EstimatedState:
        """Advance the estimate by one tick (``config.dt``) and return it.

        A non-finite IMU sample or leg joint value skips the tick (see module docstring).
        """
        gyro, acc = imu.gyro.tolist(), imu.acc.tolist()
        if len(gyro) != 3 or len(acc) != 3 or not math.isfinite(sum(gyro) + sum(acc)):
            return self._reject(imu, q, dq, contact)
        self.odometry.update(q, dq)
        if not math.isfinite(self._kin_flat.dot(self._kin_ones)):  # any NaN/inf in the kinematics
            return self._reject(imu, q, dq, contact)
        c0, c1, c2, c3 = contact.tolist() if type(contact) is np.ndarray else contact
        pat = (1 if c0 else 0) | (2 if c1 else 0) | (4 if c2 else 0) | (8 if c3 else 0)
        self.t = t = self.t + self._dt
        self.ticks = ticks = self.ticks + 1
        ori, kf = self.orientation, self.kalman
        ori.update(gyro, acc, self._dt, self._lin_acc if self._aided else None, write_matrix=False)
        wx, wy, wz = ori._w
        r = ori._Rf
        # Base-frame kinematics, one product [p_i, ṗ_i, w_i, 1] @ Mb (rows of the foot):
        #   y_rel_b = p_i − r_imu
        #   yv_b    = −ṗ_i − ω × (p_i − r_imu) + u_b       (IMU velocity implied by foot i)
        #   u_b     = (ω + w_i) × c,  c = ρ Rᵀe_z           (rolling sphere centre velocity)
        # and R itself and the accelerometer row of ZB, all in one assignment.
        rho = self._rho
        cx, cy, cz = rho * r[6], rho * r[7], rho * r[8]
        rx, ry, rz = self._r_imu
        sx, sy, sz = rx + cx, ry + cy, rz + cz
        ax, ay, az = acc
        self._V[self._V_idx] = (
            -wz, wy, wz, -wx, -wy, wx,
            -cz, cy, cz, -cx, -cy, cx,
            -cz, cy, cz, -cx, -cy, cx,
            wy * sz - wz * sy, wz * sx - wx * sz, wx * sy - wy * sx,
            wy * cz - wz * cy, wz * cx - wx * cz, wx * cy - wy * cx,
            *r, ax, ay, az,
        )  # fmt: skip
        np.matmul(self._kin, self._Mb, self._ZB_kin)
        np.matmul(self._ZB, self._Rt, kf.inputs)  # to world axes
        kf.step(pat)
        if ticks % 100 == 0:
            kf.symmetrise()
        (px, py, pz), (vx, vy, vz) = self._pv.tolist()
        if self._aided:
            ux, uy, uz = self._v_prev
            ax, ay, az = self._lin_acc
            k, inv_dt = self._alpha, self._inv_dt
            self._lin_acc = (
                ax + k * ((vx - ux) * inv_dt - ax),
                ay + k * ((vy - uy) * inv_dt - ay),
                az + k * ((vz - uz) * inv_dt - az),
            )
            self._v_prev = (vx, vy, vz)
        # the returned state (same arithmetic as _state)
        lx = r[0] * rx + r[1] * ry + r[2] * rz  # lever R r_imu
        ly = r[3] * rx + r[4] * ry + r[5] * rz
        lz = r[6] * rx + r[7] * ry + r[8] * rz
        ox = r[0] * wx + r[1] * wy + r[2] * wz  # ω_w = R ω
        oy = r[3] * wx + r[4] * wy + r[5] * wz
        oz = r[6] * wx + r[7] * wy + r[8] * wz
        qx, qy, qz, qw = ori._q
        if qw < 0.0:
            qx, qy, qz, qw = -qx, -qy, -qz, -qw
        buf = np.array(
            (
                px - lx, py - ly, pz - lz,
                vx - (oy * lz - oz * ly), vy - (oz * lx - ox * lz), vz - (ox * ly - oy * lx),
                ox, oy, oz,
                qx, qy, qz, qw,
            )
        )  # fmt: skip
        if type(contact) is np.ndarray and contact.dtype is _BOOL and contact.shape == (4,):
            contact = contact.copy()
        else:
            contact = np.array(contact, dtype=bool)
        self._last = s = EstimatedState(
            t, buf[0:3], buf[9:13], ori.R.copy(), buf[3:6], buf[6:9], kf.feet.copy(), contact, True
        )
        return s

    def _state(self, valid: bool, contact) -> EstimatedState:
        ori, kf = self.orientation, self.kalman
        (px, py, pz), (vx, vy, vz) = self._pv.tolist()
        r = ori.rotation_floats
        wx, wy, wz = ori.omega_floats
        rx, ry, rz = self._r_imu
        # lever = R r_imu, ω_w = R ω
        lx = r[0] * rx + r[1] * ry + r[2] * rz
        ly = r[3] * rx + r[4] * ry + r[5] * rz
        lz = r[6] * rx + r[7] * ry + r[8] * rz
        ox = r[0] * wx + r[1] * wy + r[2] * wz
        oy = r[3] * wx + r[4] * wy + r[5] * wz
        oz = r[6] * wx + r[7] * wy + r[8] * wz
        buf = np.array(
            (
                px - lx, py - ly, pz - lz,
                vx - (oy * lz - oz * ly), vy - (oz * lx - ox * lz), vz - (ox * ly - oy * lx),
                ox, oy, oz,
                *ori.quat_floats,
            )
        )  # fmt: skip
        return EstimatedState(
            self.t,
            buf[0:3],
            buf[9:13],
            ori.R.copy(),
            buf[3:6],
            buf[6:9],
            kf.feet.copy(),
            np.array(contact, dtype=bool),
            valid,
        )

    def _reject(self, imu: ImuSample, q, dq, contact) -> EstimatedState:
        if self.config.raise_on_invalid:
            raise InvalidMeasurementError(
                f"rejected estimator input at t={self.t:.4f} s: gyro={imu.gyro}, acc={imu.acc}, "
                f"legs q finite={bool(np.all(np.isfinite(self.odometry.legs(np.asarray(q)))))}, "
                f"dq finite={bool(np.all(np.isfinite(self.odometry.legs(np.asarray(dq)))))} "
                "(need a finite (3,) gyro and acc and finite leg joints)"
            )
        self.rejected += 1
        self.t += self.config.dt
        last = self._last
        assert last is not None
        self._last = s = replace(
            last,
            t=self.t,
            base_pos=last.base_pos.copy(),
            base_quat=last.base_quat.copy(),
            R_world_base=last.R_world_base.copy(),
            base_lin_vel=last.base_lin_vel.copy(),
            base_ang_vel=last.base_ang_vel.copy(),
            feet=last.feet.copy(),
            valid=False,
        )
        return s

    def __repr__(self) -> str:
        return (
            f"StateEstimator({self.desc.name}, dt={self.config.dt} s, imu at {self.p_base_imu.round(4)} m, "
            f"{self.orientation!r}, {self.kalman!r}, rejected={self.rejected})"
        )
