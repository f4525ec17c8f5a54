"""Domain randomisation (thesis Table 5.3) and the p_cmd sampler (eqs 6.17-6.18).

Everything is drawn from a caller's ``numpy.random.Generator`` (seeded per environment),
so an episode is reproducible from its seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EpisodeRandomisation:
    """One episode's draws: friction coefficient, base mass offset (kg), Kp/Kd factors."""

    friction: float
    base_mass_offset: float
    kp_scale: float
    kd_scale: float


def sample_episode(rng: np.random.Generator) -> EpisodeRandomisation:
    """Table 5.3: μ = max(0.4, min(0.6 + 0.5N, 1)); m_B += max(−1, min(N, 3));
    Kp, Kd ×max(0.9, min(1 + 0.05N, 1.1))."""
    return EpisodeRandomisation(
        friction=float(np.clip(0.6 + 0.5 * rng.standard_normal(), 0.4, 1.0)),
        base_mass_offset=float(np.clip(rng.standard_normal(), -1.0, 3.0)),
        kp_scale=float(np.clip(1.0 + 0.05 * rng.standard_normal(), 0.9, 1.1)),
        kd_scale=float(np.clip(1.0 + 0.05 * rng.standard_normal(), 0.9, 1.1)),
    )


@dataclass(frozen=True)
class SensorNoiseSigma:
    """Table 5.3 σ of the estimator's input noise: ω_B and the accelerometer 0.015,
    q 0.005 rad, q̇ 0.15 rad/s, τ and foot forces 1 (N m, N)."""

    gyro: float = 0.015
    acc: float = 0.015
    q: float = 0.005
    dq: float = 0.15
    tau: float = 1.0
    force: float = 1.0


#: eq 6.18's blocking box (base-yaw frame about the base origin, m): the trunk, which the
#: EE command may not enter. The thesis' box text is garbled; this is the B1 trunk
#: (±0.5 m long, ±0.15 m wide, ±0.15 m high) grown by the collision security distance.
BLOCK_LB = np.array([-0.7, -0.35, -0.35])
BLOCK_UB = np.array([0.7, 0.35, 0.35])


def sample_p_cmd(
    rng: np.random.Generator,
    origin: np.ndarray,
    radius: float = 0.8,
    block: tuple[np.ndarray, np.ndarray] = (BLOCK_LB, BLOCK_UB),
    tries: int = 100,
) -> np.ndarray:
    """Eqs 6.17-6.18: p with p∘p ≤ U(0, ϑ)² (each component within ±U(0, ϑ), the sample
    inside the reach sphere |p| ≤ ϑ) about the arm's ``origin`` (base frame, m), outside
    the blocking box; rejection sampling. Returns the point relative to the base origin."""
    for _ in range(tries):
        r = rng.uniform(0.0, radius)
        p = rng.uniform(-r, r, 3)
        if np.linalg.norm(p) > radius:
            continue
        x = origin + p
        if np.all(x > block[0]) and np.all(x < block[1]):
            continue
        return x
    return origin + np.array([radius * 0.5, 0.0, 0.0])
