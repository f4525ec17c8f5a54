"""Froude numbers: dynamic similarity of gaits (thesis eq 4.2 and the Ω_stab of §5.2.2).

Both are dimensionless. Speeds in m/s, lengths in m, frequency in Hz, g in m/s².
"""

from __future__ import annotations

import math

G_EARTH = 9.81  # m/s²


def froude(v: float, h: float, g: float = G_EARTH) -> float:
    """Froude number Ω = v² / (g h) (eq 4.2).

    Args:
        v: base linear speed, m/s (the sign is irrelevant, v is squared). The thesis uses the
            state-estimated base velocity; :class:`LocomotionMetrics` passes the horizontal
            world-frame speed ``hypot(vx, vy)``.
        h: characteristic length, m. The thesis takes the *maximum leg length* (not the hip
            height, which is configurable on a robot).
        g: gravitational acceleration, m/s².
    """
    if not h > 0.0:
        raise ValueError(f"froude: h must be a positive length in m, got {h!r}")
    if not g > 0.0:
        raise ValueError(f"froude: g must be positive in m/s², got {g!r}")
    return v * v / (g * h)


def froude_stab(h: float, f: float, g: float = G_EARTH) -> float:
    """Stability Froude number Ω_stab = g / (h f²) (thesis §5.2.2, line ~1050).

    Characterises the inherent stability of a gait: a lower stride frequency gives a larger
    Ω_stab. Used for the transition resolution δ = 1 + Ω_stab / Ω_stab_next (eq 5.3).

    Args:
        h: hip height, m (here the thesis uses hip height, not leg length).
        f: gait (stride) frequency, Hz = 1 / gait period in s.
        g: gravitational acceleration, m/s².
    """
    if not h > 0.0:
        raise ValueError(f"froude_stab: h must be a positive hip height in m, got {h!r}")
    if not (f > 0.0 and math.isfinite(f)):
        raise ValueError(f"froude_stab: f must be a positive finite gait frequency in Hz, got {f!r}")
    return g / (h * f * f)
