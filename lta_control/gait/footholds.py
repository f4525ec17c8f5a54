"""Raibert-heuristic footholds with a capture-point feedback term (thesis §4.2.1, §5.2.2).

For a swing foot (world frame, m)::

    lead      = t_touchdown + d·T/2                  (touchdown + half the stance)
    base_pred = p_base + R(ψ) v_cmd · lead           (commanded velocity, base-yaw frame -> world)
    ψ_pred    = ψ + ω_z,cmd · lead
    p_hip     = base_pred + R(ψ_pred) n_i            (n_i: nominal foot offset, base-yaw frame)
    p         = p_hip + k (v − R(ψ) v_cmd),  k = sqrt(h/g)

then clipped, in the base-yaw frame, to ±(0.3, 0.2, 0.1) m around the nominal foot
``p_base + R(ψ) n_i`` at the *current* base pose (thesis Ch. 5 limits). The ground
is flat at ``ground_z``, so the foothold height is ``ground_z``; a caller that knows
the terrain height passes ``terrain_z`` and gets it clipped to ``ground_z ± 0.1 m``.

The base is predicted with the current heading (a straight line, not the arc
∫R(ψ + ω t) v dt): over one stride at ω ≤ 1 rad/s the difference is millimetres.
The functions take and return plain floats: per-leg scalar maths in CPython is
several times faster with ``math`` than with (3,)-numpy arrays.
"""

from __future__ import annotations

import math

import numpy as np


def capture_gain(height_m: float, g: float = 9.81) -> float:
    """Capture-point feedback gain k = sqrt(h/g), s (h: pendulum/base height, m)."""
    return math.sqrt(height_m / g)


def lead_time_s(period_s: float, duty: float, swing_progress: float) -> float:
    """Time from now until the middle of the next stance, s.

    swing_progress: s in [0, 1] of the current swing (0 = lift-off); the swing lasts
    (1 − d)·T and the following stance d·T, of which half counts.
    """
    return period_s * ((1.0 - duty) * (1.0 - swing_progress) + 0.5 * duty)


def raibert_foothold(
    base_x: float,
    base_y: float,
    yaw: float,
    nominal_x: float,
    nominal_y: float,
    ground_z: float,
    vcmd_x: float,
    vcmd_y: float,
    wz_cmd: float,
    v_x: float,
    v_y: float,
    lead_s: float,
    k_fb: float,
    lim_x: float = 0.3,
    lim_y: float = 0.2,
    lim_z: float = 0.1,
    terrain_z: float | None = None,
) -> tuple[float, float, float]:
    """Foothold (x, y, z) in the world frame, m.

    base_x, base_y: base position, world, m. yaw: base heading ψ, rad.
    nominal_x, nominal_y: nominal foot offset from the base, base-yaw frame, m.
    ground_z: foothold height (flat ground), world, m.
    vcmd_x, vcmd_y: commanded base velocity, base-yaw frame, m/s. wz_cmd: rad/s.
    v_x, v_y: estimated base velocity, world frame, m/s.
    lead_s: prediction horizon (:func:`lead_time_s`), s. k_fb: :func:`capture_gain`, s.
    lim_x, lim_y, lim_z: clip around the current nominal foot, base-yaw frame, m.
    terrain_z: ground height under the foothold if known, m; None = flat ground
    (``ground_z``). Clipped to ground_z ± lim_z.
    """
    c = math.cos(yaw)
    s = math.sin(yaw)
    # commanded velocity in the world frame
    vcw_x = c * vcmd_x - s * vcmd_y
    vcw_y = s * vcmd_x + c * vcmd_y
    yaw_p = yaw + wz_cmd * lead_s
    cp = math.cos(yaw_p)
    sp = math.sin(yaw_p)
    fx = base_x + vcw_x * lead_s + cp * nominal_x - sp * nominal_y + k_fb * (v_x - vcw_x)
    fy = base_y + vcw_y * lead_s + sp * nominal_x + cp * nominal_y + k_fb * (v_y - vcw_y)
    # clip around the nominal foot at the current pose, in the base-yaw frame
    nx = base_x + c * nominal_x - s * nominal_y
    ny = base_y + s * nominal_x + c * nominal_y
    dx = fx - nx
    dy = fy - ny
    lx = c * dx + s * dy
    ly = -s * dx + c * dy
    lx = lim_x if lx > lim_x else (-lim_x if lx < -lim_x else lx)
    ly = lim_y if ly > lim_y else (-lim_y if ly < -lim_y else ly)
    if terrain_z is None:  # flat ground: the foothold is at the nominal foot height
        return nx + c * lx - s * ly, ny + s * lx + c * ly, ground_z
    dz = terrain_z - ground_z
    dz = lim_z if dz > lim_z else (-lim_z if dz < -lim_z else dz)
    return nx + c * lx - s * ly, ny + s * lx + c * ly, ground_z + dz


def foothold_world(
    base_pos_world: np.ndarray,
    yaw: float,
    nominal_xy: np.ndarray,
    ground_z: float,
    v_cmd_base: np.ndarray,
    wz_cmd: float,
    v_world: np.ndarray,
    lead_s: float,
    height_m: float,
    limits: tuple[float, float, float] = (0.3, 0.2, 0.1),
    g: float = 9.81,
) -> np.ndarray:
    """Array convenience wrapper around :func:`raibert_foothold`; returns (3,) world, m.

    base_pos_world: (≥2,) m. nominal_xy: (2,) base-yaw frame, m. v_cmd_base: (2,) m/s,
    base-yaw frame. v_world: (≥2,) estimated base velocity, world, m/s.
    height_m: capture-point height (nominal base height), m.
    """
    return np.array(
        raibert_foothold(
            float(base_pos_world[0]),
            float(base_pos_world[1]),
            float(yaw),
            float(nominal_xy[0]),
            float(nominal_xy[1]),
            float(ground_z),
            float(v_cmd_base[0]),
            float(v_cmd_base[1]),
            float(wz_cmd),
            float(v_world[0]),
            float(v_world[1]),
            float(lead_s),
            capture_gain(height_m, g),
            *limits,
        )
    )
