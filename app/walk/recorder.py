"""Scoring a walk: seeded sensor noise, and the simulator's ground truth → falls, tracking,
estimator drift, biomechanics metrics and the report (a sink of the control loop)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from app.walk.config import WalkConfig
from lta_control.metrics.external_work import rigid_body_energy
from lta_control.metrics.locomotion_metrics import LocomotionMetrics
from lta_control.types import ImuSample


class SensorNoise:
    """Seeded Gaussian noise on the IMU and the joint encoders."""

    def __init__(self, rng: np.random.Generator, cfg: WalkConfig) -> None:
        self.rng, self.cfg = rng, cfg

    def imu(self, imu: ImuSample) -> ImuSample:
        r, c = self.rng, self.cfg
        return ImuSample(imu.gyro + r.normal(0.0, c.gyro_noise, 3), imu.acc + r.normal(0.0, c.acc_noise, 3))

    def encoders(self, q: np.ndarray) -> np.ndarray:
        return q + self.rng.normal(0.0, self.cfg.encoder_noise, q.shape)


class WalkRecorder:
    """Ground truth from the simulator → falls, tracking, estimator drift, metrics, report."""

    def __init__(
        self,
        model: pin.Model,
        iq: np.ndarray,
        iv: np.ndarray,
        metrics: LocomotionMetrics,
        z_nom: float,
        dt: float,
    ) -> None:
        self.model, self.data = model, model.createData()
        self.g = float(np.linalg.norm(model.gravity.linear))
        self.iq, self.iv = iq, iv
        self.metrics = metrics
        self.z_nom, self.dt = z_nom, dt
        self.vel_err: list[float] = []
        self.yaw_err: list[float] = []
        self.se_pos: list[float] = []
        self.se_vel: list[float] = []
        self.tick_us: list[float] = []
        self.max_roll = self.max_pitch = 0.0
        self.fell = False
        self.t_fall: float | None = None
        self.gait_time: dict[str, float] = {}
        self.ticks = 0
        self._q = np.zeros(model.nq)
        self._v = np.zeros(model.nv)
        self._phase0 = 0.0
        self.start: np.ndarray | None = None
        self.last: np.ndarray | None = None
        self.heading_change = 0.0  # unwrapped yaw travelled, rad
        self._yaw: float | None = None

    def record(self, t, m, est_pos, est_vel, s, c_ref, gait_name: str, phase0: float, tau) -> bool:
        """Book one tick; returns True when the robot has fallen (the run should stop)."""
        self.ticks += 1
        if self.start is None:
            self.start = m.base_pos.copy()
        self.last = m.base_pos
        R = pin.Quaternion(m.base_quat[3], *m.base_quat[:3]).toRotationMatrix()
        roll = float(np.arctan2(R[2, 1], R[2, 2]))
        pitch = float(-np.arcsin(np.clip(R[2, 0], -1.0, 1.0)))
        self.max_roll, self.max_pitch = max(self.max_roll, abs(roll)), max(self.max_pitch, abs(pitch))
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
        if self._yaw is not None:
            self.heading_change += float(np.angle(np.exp(1j * (yaw - self._yaw))))
        self._yaw = yaw
        c, sn = np.cos(yaw), np.sin(yaw)
        v = m.base_lin_vel
        vbx, vby = c * v[0] + sn * v[1], -sn * v[0] + c * v[1]
        self.vel_err.append(float(np.hypot(vbx - s.vx, vby - s.vy)))
        self.yaw_err.append(abs(float(m.base_ang_vel[2]) - s.wz))
        self.se_pos.append(float(np.linalg.norm(est_pos - m.base_pos)))
        self.se_vel.append(float(np.linalg.norm(est_vel - v)))
        self.gait_time[gait_name] = self.gait_time.get(gait_name, 0.0) + self.dt
        q, vf = self._q, self._v
        q[:3], q[3:7] = m.base_pos, m.base_quat
        q[self.iq] = m.q
        vf[:3] = R.T @ v
        vf[3:6] = R.T @ m.base_ang_vel
        vf[self.iv] = m.dq
        e_k, e_p = self._body_energy(q, vf)
        cycle_start = phase0 < self._phase0
        self._phase0 = phase0
        self.metrics.update(
            t, tau, m.dq, np.array([s.vx, s.vy, s.wz]), v, c_ref, m.foot_contact, e_k, e_p, cycle_start
        )
        if abs(roll) > 0.8 or abs(pitch) > 0.8 or m.base_pos[2] < 0.5 * self.z_nom:
            self.fell, self.t_fall = True, t
        return self.fell

    def _body_energy(self, q: np.ndarray, v: np.ndarray) -> tuple[float, float]:
        """(E_k, E_p) of the body as one rigid body, J: ½ m|v_com|² + ½ ωᵀ I_G ω, m g z_com.

        The external work of eq 5.13 is that of the centre of mass (Cavagna); the whole
        robot's kinetic energy would add the legs' swing (internal work). ω is the
        centroidal angular velocity I_G⁻¹ h_ang (pinocchio ccrba, world axes at the CoM).
        """
        model, data = self.model, self.data
        pin.ccrba(model, data, q, v)
        m = data.Ig.mass
        h = data.hg
        v_com = h.linear / m
        L = h.angular
        I_G = data.Ig.inertia
        omega = np.linalg.solve(I_G, L)
        e_k, _ = rigid_body_energy(m, v_com, omega, I_G, 0.0, self.g)
        return e_k, m * self.g * float(data.com[0][2])

    def report(self, head: dict, transitions: list[dict], qp_failures: int, wall_s: float) -> dict:
        summary = self.metrics.summary("run")
        sim_s = self.ticks * self.dt
        return {
            **head,
            "sim_time_s": sim_s,
            "fell": self.fell,
            "t_fall": self.t_fall,
            "distance_m": float(np.linalg.norm((self.last - self.start)[:2]))
            if self.last is not None
            else 0.0,
            "heading_change_rad": self.heading_change,
            "gait_time_s": {k: round(v, 4) for k, v in self.gait_time.items()},
            "transitions": transitions,
            "velocity_tracking_error": _stats(self.vel_err),
            "yaw_rate_tracking_error": _stats(self.yaw_err),
            "max_roll_rad": self.max_roll,
            "max_pitch_rad": self.max_pitch,
            "c_err_avg_mean": summary["c_err_avg_mean"],
            "cot_mean": summary["cot_mean"],
            "cot_ch4_mean": summary["cot_ch4_mean"],
            "tau_pct_mean": summary["tau_pct_mean"],
            "w_ext_mean": summary["w_ext_mean"],
            "stride_cv": summary["stride_cv"],
            "froude_mean": summary["froude_mean"],
            "se_drift": {
                "position_m": max(self.se_pos, default=0.0),
                "position_final_m": self.se_pos[-1] if self.se_pos else 0.0,
                "velocity_mps": float(np.sqrt(np.mean(np.square(self.se_vel)))) if self.se_vel else 0.0,
            },
            "qp_failures": qp_failures,
            "tick_us": _stats(self.tick_us, p99=True),
            "realtime_factor": sim_s / wall_s if wall_s > 0 else None,
        }


def _stats(x: list[float], p99: bool = False) -> dict[str, float]:
    if not x:
        return {"median": 0.0, "max": 0.0}
    a = np.asarray(x)
    out = {"median": float(np.median(a)), "max": float(np.max(a))}
    if p99:
        out["p99"] = float(np.percentile(a, 99))
    return out
