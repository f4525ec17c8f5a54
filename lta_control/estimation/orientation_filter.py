"""Attitude from the IMU alone: Mahony's explicit complementary filter with gyro-bias estimate.

Thesis §4.2.1 decouples orientation from base position/velocity: this filter
turns gyroscope and accelerometer readings into the body orientation, and the
linear Kalman filter (:mod:`lta_control.estimation.base_kalman`) uses it as a
known input.

Model (Mahony, Hamel, Pflimlin, *IEEE TAC* 2008, "explicit complementary filter"),
body frame ``b``, world frame ``w`` (z up), ``q`` = rotation b → w::

    v̂   = R(q)ᵀ e_z                       estimated world "up" in body axes
    â   = acc / |acc|                      measured "up" (specific force at rest = +g e_z)
    e   = â × v̂                            tilt error, rad (small-angle)
    ω   = gyro − b̂ + k_P·w_a·e             corrected body rate, rad/s
    b̂̇  = −k_I·w_a·e                        gyro-bias estimate, rad/s
    q  ← q ⊗ exp(ω dt / 2)                  exact for a constant rate over dt

The characteristic polynomial of the tilt loop is s² + k_P s + k_I: the defaults
(k_P = 1 1/s, k_I = 0.25 1/s², k_I = k_P²/4) make it critically damped with a
double root at −0.5 1/s, so a tilt error and a constant gyro bias are both
worked off with a ≈ 2 s time constant (a still-unlearnt bias b costs b/k_P of tilt).
A larger k_P lets more of the body's own acceleration into the tilt; measured on
the b1_z1 MuJoCo runs with velocity aiding (see the estimator) k_P = 0.5..1 gives
0.1-0.15° roll/pitch error, k_P = 2 about 0.3°. ``w_a`` ∈ [0, 1]
trusts the accelerometer less while the body accelerates: 1 when |acc| = g,
falling linearly to 0 at |acc| = g·(1 ± acc_gate). Yaw is not observable from
gravity: it integrates the gyro (the bias estimate has no yaw component unless
the body is tilted), so yaw drifts with the gyro's yaw bias.

The hot path works on Python floats (no numpy per tick): about 3 µs per update.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class OrientationFilterConfig:
    """Gains of the complementary filter.

    kp: accelerometer (tilt) correction gain, 1/s. ki: gyro-bias integral gain, 1/s².
    acc_gate: relative deviation of |acc| from ``gravity`` at which the accelerometer
    correction is switched off (linear fade from 0). bias_limit: clamp of each bias
    component, rad/s. gravity: m/s².
    """

    kp: float = 1.0
    ki: float = 0.25
    acc_gate: float = 0.15
    bias_limit: float = 0.2
    gravity: float = 9.81

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "bias_limit", "gravity"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"OrientationFilterConfig.{name} must be >= 0, got {getattr(self, name)}")
        if not self.acc_gate > 0.0:
            raise ValueError(f"OrientationFilterConfig.acc_gate must be > 0, got {self.acc_gate}")


class OrientationFilter:
    """Mahony complementary filter; quaternion state (x-y-z-w), rotation matrix out.

    Attributes (valid after :meth:`reset` / :meth:`update`):
        R: (3, 3) rotation base → world (``p_world = R @ p_base``), rewritten in place.
        omega_body: (3,) bias-corrected body angular velocity, rad/s (no k_P term).
        bias: (3,) gyro-bias estimate, rad/s.
        omega_floats, rotation_floats: the same as Python floats (row-major R), for callers
            that avoid numpy per tick.
    """

    def __init__(self, config: OrientationFilterConfig | None = None, R: np.ndarray | None = None) -> None:
        """``R``: optional C-contiguous (3, 3) float array to hold :attr:`R` (e.g. a view into a
        caller's buffer that it fills itself, see ``update(write_matrix=False)``)."""
        self.config = config or OrientationFilterConfig()
        self._gains_of = None
        if R is None:
            R = np.eye(3)
        elif R.shape != (3, 3) or R.dtype != np.float64 or not R.flags.c_contiguous:
            raise ValueError("R must be a C-contiguous (3, 3) float64 array")
        self.R = R
        self._R_flat = R.reshape(9)  # view: one slice assignment per tick
        self.reset((0.0, 0.0, 0.0, 1.0))

    def reset(self, quat_xyzw, bias=(0.0, 0.0, 0.0)) -> None:
        """Start from orientation ``quat_xyzw`` (normalised here) and gyro bias (rad/s)."""
        x, y, z, w = (float(c) for c in quat_xyzw)
        n = math.sqrt(x * x + y * y + z * z + w * w)
        if not n > 0.0 or not math.isfinite(n):
            raise ValueError(f"reset quaternion must be finite and non-zero, got {tuple(quat_xyzw)}")
        self._q = (x / n, y / n, z / n, w / n)
        self._b = tuple(float(c) for c in bias)
        self._w = (0.0, 0.0, 0.0)
        self._write_rotation()

    @property
    def quat_xyzw(self) -> np.ndarray:
        """(4,) orientation base → world, x-y-z-w, unit norm, w >= 0."""
        return np.array(self.quat_floats)

    @property
    def quat_floats(self) -> tuple[float, float, float, float]:
        """:attr:`quat_xyzw` as Python floats."""
        q = self._q
        return q if q[3] >= 0.0 else (-q[0], -q[1], -q[2], -q[3])

    @property
    def omega_body(self) -> np.ndarray:
        return np.array(self._w)

    @property
    def omega_floats(self) -> tuple[float, float, float]:
        return self._w

    @property
    def rotation_floats(self) -> tuple[float, ...]:
        return self._Rf

    @property
    def bias(self) -> np.ndarray:
        return np.array(self._b)

    def update(
        self,
        gyro: np.ndarray | Sequence[float],
        acc: np.ndarray | Sequence[float],
        dt: float,
        lin_acc_world: Sequence[float] | None = None,
        write_matrix: bool = True,
    ) -> None:
        """One step with body-frame ``gyro`` (rad/s) and specific force ``acc`` (m/s²) over ``dt`` (s).

        ``lin_acc_world``: the body's linear acceleration (world axes, m/s²) if known, e.g. from
        the velocity estimate; it is removed from ``acc`` before the tilt correction
        (velocity-aided attitude), so sustained body accelerations do not tilt the estimate.
        Inputs must be finite (the caller checks, e.g.
        :class:`~lta_control.estimation.state_estimator.StateEstimator`).
        ``write_matrix=False`` updates :attr:`rotation_floats` but leaves :attr:`R` to the caller
        (who copies ``rotation_floats`` into it, row-major, before anyone reads it).
        """
        cfg = self.config
        if cfg is not self._gains_of:
            self._set_gains()
        g, gate_g, kp, ki, lim = self._gains
        gx, gy, gz = gyro.tolist() if type(gyro) is np.ndarray else gyro
        ax, ay, az = acc.tolist() if type(acc) is np.ndarray else acc
        x, y, z, w = self._q
        bx, by, bz = self._b
        if lin_acc_world is not None:
            # acc − Rᵀ a_lin: rotate world → body with the conjugate quaternion
            lx, ly, lz = lin_acc_world
            tx = 2.0 * (y * lz - z * ly)
            ty = 2.0 * (z * lx - x * lz)
            tz = 2.0 * (x * ly - y * lx)
            ax -= lx - w * tx + (y * tz - z * ty)
            ay -= ly - w * ty + (z * tx - x * tz)
            az -= lz - w * tz + (x * ty - y * tx)
        an = math.sqrt(ax * ax + ay * ay + az * az)
        # accelerometer trust: 1 at |acc| = g, 0 beyond g·(1 ± acc_gate)
        wa = 1.0 - abs(an - g) / gate_g
        if wa > 0.0 and an > 0.0:
            ax, ay, az = ax / an, ay / an, az / an
            # v̂ = Rᵀ e_z (third row of R)
            vx = 2.0 * (x * z - w * y)
            vy = 2.0 * (y * z + w * x)
            vz = 1.0 - 2.0 * (x * x + y * y)
            ex = (ay * vz - az * vy) * wa
            ey = (az * vx - ax * vz) * wa
            ez = (ax * vy - ay * vx) * wa
            ki_dt = ki * dt
            bx = min(lim, max(-lim, bx - ki_dt * ex))
            by = min(lim, max(-lim, by - ki_dt * ey))
            bz = min(lim, max(-lim, bz - ki_dt * ez))
            self._b = (bx, by, bz)
            cx, cy, cz = kp * ex, kp * ey, kp * ez
        else:
            cx = cy = cz = 0.0
        wx, wy, wz = gx - bx, gy - by, gz - bz
        self._w = (wx, wy, wz)
        wx, wy, wz = wx + cx, wy + cy, wz + cz
        # q ← q ⊗ [sin(θ/2) n, cos(θ/2)], θ = |ω| dt
        th = math.sqrt(wx * wx + wy * wy + wz * wz) * dt
        if th > 1e-12:
            s = math.sin(0.5 * th) * dt / th
            c = math.cos(0.5 * th)
        else:
            s, c = 0.5 * dt, 1.0
        dx, dy, dz = wx * s, wy * s, wz * s
        x, y, z, w = (
            w * dx + x * c + y * dz - z * dy,
            w * dy - x * dz + y * c + z * dx,
            w * dz + x * dy - y * dx + z * c,
            w * c - x * dx - y * dy - z * dz,
        )
        n = 1.0 / math.sqrt(x * x + y * y + z * z + w * w)
        self._q = (x * n, y * n, z * n, w * n)
        self._write_rotation(write_matrix)

    def _set_gains(self) -> None:
        c = self.config
        self._gains = (c.gravity, c.acc_gate * c.gravity, c.kp, c.ki, c.bias_limit)
        self._gains_of = c

    def _write_rotation(self, write_matrix: bool = True) -> None:
        x, y, z, w = self._q
        xx, yy, zz = x * x, y * y, z * z
        xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
        self._Rf = Rf = (
            1.0 - 2.0 * (yy + zz),
            2.0 * (xy - wz),
            2.0 * (xz + wy),
            2.0 * (xy + wz),
            1.0 - 2.0 * (xx + zz),
            2.0 * (yz - wx),
            2.0 * (xz - wy),
            2.0 * (yz + wx),
            1.0 - 2.0 * (xx + yy),
        )
        if write_matrix:
            self._R_flat[:] = Rf

    def __repr__(self) -> str:
        c = self.config
        return f"OrientationFilter(mahony, kp={c.kp} 1/s, ki={c.ki} 1/s², bias={self.bias.round(5)} rad/s)"
