"""Cost of transport (dimensionless) from joint torques and velocities.

Two forms from the thesis:

* :func:`cot_ch4` (eq 4.3): P = Σ τ_i θ̇_i / (m g v), signed mechanical power — regenerative
  (negative) joint power cancels positive power, so it can be ≤ 0.
* :func:`cot_ch5` (eq 5.11): CoT = Σ max(τ_i q̇_i + 0.3 τ_i², 0) / (m g |v|). Each joint's
  power is augmented with a Joule-heating-like 0.3 τ² term and clipped at zero *per joint*
  (no joint gets credit for absorbing energy). The thesis takes v = magnitude of the base
  velocity *command* (as in treadmill studies); CoT is only defined when |v_cmd| > 0.

Units: τ in N m, q̇ in rad/s, m in kg, v in m/s, g in m/s². Joint arrays are in the same
(any) joint order; a trailing axis of length n is summed, so (T, n) batches also work.
"""

from __future__ import annotations

import math

import numpy as np

from lta_control.metrics.froude import G_EARTH

V_EPS = 1e-6  # m/s: speeds at or below this give nan (the metric is undefined at rest)
JOULE_COEFF = 0.3  # 1/(N m s): weight of the τ² term in eq 5.11, as adopted by the thesis


def _check_mass(mass: float, g: float, who: str) -> None:
    if not mass > 0.0:
        raise ValueError(f"{who}: mass must be positive in kg, got {mass!r}")
    if not g > 0.0:
        raise ValueError(f"{who}: g must be positive in m/s², got {g!r}")


def cot_ch5(
    tau: np.ndarray,
    dq: np.ndarray,
    mass: float,
    v_cmd_norm: float,
    g: float = G_EARTH,
    eps: float = V_EPS,
) -> float:
    """Cost of transport of eq 5.11, or ``nan`` when the command speed is ≤ ``eps``.

    CoT = Σ_i max(τ_i q̇_i + 0.3 τ_i², 0) / (m g |v_cmd|)

    Args:
        tau: joint torques (n,), N m.
        dq: joint velocities (n,), rad/s.
        mass: total robot mass, kg.
        v_cmd_norm: magnitude of the commanded base linear velocity, m/s (``abs`` is taken).
            :class:`LocomotionMetrics` uses ``hypot(vx_cmd, vy_cmd)``; the yaw-rate command is
            in rad/s and is not part of the speed.
        g: gravitational acceleration, m/s².
        eps: speed threshold, m/s. The thesis defines CoT only for |v_cmd| > 0; a tiny
            threshold avoids dividing by a round-off speed. At or below it the result is
            ``nan`` ("undefined", so it drops out of nan-aware means), never ``inf``.
    """
    _check_mass(mass, g, "cot_ch5")
    v = abs(v_cmd_norm)
    if not v > eps:
        return math.nan
    tau = np.asarray(tau, dtype=float)
    p_joint = tau * np.asarray(dq, dtype=float) + JOULE_COEFF * tau * tau  # W per joint
    return float(np.maximum(p_joint, 0.0).sum(axis=-1) / (mass * g * v))


def cot_ch4(
    tau: np.ndarray,
    dq: np.ndarray,
    mass: float,
    v: float,
    g: float = G_EARTH,
    eps: float = V_EPS,
) -> float:
    """Cost of transport of eq 4.3, P = Σ τ_i θ̇_i / (m g v), or ``nan`` when |v| ≤ ``eps``.

    Signed: joint power is summed without clipping or loss term, so braking joints offset
    driving ones and P may be negative.

    Args:
        tau: joint torques (n,), N m.
        dq: joint velocities (n,), rad/s.
        mass: total robot mass, kg.
        v: base speed, m/s (``abs`` is taken). Chapter 4 computes it from the state
            estimate; :class:`LocomotionMetrics` uses the horizontal world-frame base speed.
        g: gravitational acceleration, m/s².
        eps: speed threshold, m/s; at or below it the result is ``nan``.
    """
    _check_mass(mass, g, "cot_ch4")
    speed = abs(v)
    if not speed > eps:
        return math.nan
    power = float(np.dot(np.asarray(tau, dtype=float), np.asarray(dq, dtype=float)))  # W
    return power / (mass * g * speed)
