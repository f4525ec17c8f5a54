"""External mechanical work over a gait cycle (thesis eq 5.13, read as Cavagna's external work).

The thesis writes W_ext = Σ_{i=0}^{t_gait} (ΔE_k,i − ΔE_p,i). Read literally the sum
telescopes to (E_k,end − E_k,start) − (E_p,end − E_p,start), and a lossless exchange between
kinetic and potential energy (a frictionless pendulum, a ball in flight) does *not* give zero,
which contradicts the text's own motivation: "perfect exchange between kinetic and potential
energy ... net zero change in external work". This module implements the physically
meaningful reading, the external work of Cavagna: with E = E_k + E_p the total mechanical
energy of the body,

    W_ext = Σ_{i in cycle} |ΔE_i|,   ΔE_i = E_i − E_{i−1}  (one control step),

so energy injected *and* energy absorbed both count, and a perfect kinetic↔potential
exchange gives exactly 0. Units: J. E_k includes lateral and angular motion
(:func:`rigid_body_energy`), as the thesis specifies.
"""

from __future__ import annotations

import math

import numpy as np

from lta_control.metrics.froude import G_EARTH


def rigid_body_energy(
    mass: float,
    v_com: np.ndarray,
    omega: np.ndarray,
    inertia: np.ndarray,
    z_com: float,
    g: float = G_EARTH,
) -> tuple[float, float]:
    """Kinetic and potential energy (E_k, E_p) of a rigid body, J.

    E_k = ½ m |v_com|² + ½ ωᵀ I ω,   E_p = m g z_com.

    Args:
        mass: body mass, kg.
        v_com: centre-of-mass linear velocity (3,), m/s, world frame (forward, lateral and
            vertical components all count).
        omega: angular velocity (3,), rad/s, world frame.
        inertia: rotational inertia about the CoM (3, 3), kg m², expressed in the world-aligned
            frame (I_world = R I_body Rᵀ). ωᵀ I ω is frame-invariant, so body-frame ω with
            body-frame I gives the same number; only mixing frames is wrong.
        z_com: CoM height, m, world z (up). The zero of E_p is arbitrary; W_ext uses differences.
        g: gravitational acceleration, m/s².
    """
    v = np.asarray(v_com, dtype=float)
    w = np.asarray(omega, dtype=float)
    inertia_world = np.asarray(inertia, dtype=float)
    if v.shape != (3,) or w.shape != (3,) or inertia_world.shape != (3, 3):
        raise ValueError(
            f"rigid_body_energy: need v_com (3,), omega (3,), inertia (3, 3); "
            f"got {v.shape}, {w.shape}, {inertia_world.shape}"
        )
    e_k = 0.5 * mass * float(np.dot(v, v)) + 0.5 * float(w @ inertia_world @ w)
    e_p = mass * g * float(z_com)
    return e_k, e_p


class ExternalWork:
    """Accumulates W_ext = Σ |Δ(E_k + E_p)| per control step and closes it per gait cycle.

    Call :meth:`update` once per tick with that tick's energies, and :meth:`close_cycle` on
    the tick a new gait cycle starts (after that tick's ``update``: the step into the boundary
    sample belongs to the cycle that ends there, so consecutive cycles share their boundary
    sample and no step is lost or counted twice). State is a handful of floats; nothing is
    allocated per tick.
    """

    __slots__ = ("_e_prev", "_w", "cycles", "last_cycle_j")

    def __init__(self) -> None:
        self._e_prev = math.nan
        self._w = 0.0
        self.cycles = 0
        """Number of cycles closed so far."""
        self.last_cycle_j = math.nan
        """W_ext of the last closed cycle, J (nan before the first close)."""

    def __repr__(self) -> str:
        return (
            f"ExternalWork(cycles={self.cycles}, open_cycle={self._w:.6g} J, last={self.last_cycle_j:.6g} J)"
        )

    @property
    def open_cycle_j(self) -> float:
        """W_ext accumulated in the cycle still open, J."""
        return self._w

    def update(self, e_k: float, e_p: float) -> None:
        """Add one control step: kinetic energy ``e_k`` and potential energy ``e_p``, J."""
        e = e_k + e_p
        prev = self._e_prev
        if prev == prev:  # not nan: the first sample only sets the reference
            d = e - prev
            self._w += d if d >= 0.0 else -d
        self._e_prev = e

    def close_cycle(self) -> float:
        """End the current cycle; return its W_ext in J and start a new one at the last sample."""
        w = self._w
        self._w = 0.0
        self.cycles += 1
        self.last_cycle_j = w
        return w

    def reset(self) -> None:
        """Forget everything (the next :meth:`update` is a first sample again)."""
        self._e_prev = math.nan
        self._w = 0.0
        self.cycles = 0
        self.last_cycle_j = math.nan
