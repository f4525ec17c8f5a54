"""Joint torque saturation τ% (thesis eq 5.12): the actuator-structural force proxy."""

from __future__ import annotations

import numpy as np


def check_tau_lim(tau_lim: np.ndarray) -> np.ndarray:
    """Return ``tau_lim`` as a read-only float (n,) array after checking it is positive and finite.

    Raises:
        ValueError: if it is not 1-D, empty, or any limit is ≤ 0 or non-finite (names them).
    """
    lim = np.array(tau_lim, dtype=float)
    if lim.ndim != 1 or lim.size == 0:
        raise ValueError(f"tau_lim must be a non-empty (n,) array in N m, got shape {lim.shape}")
    bad = np.flatnonzero(~(np.isfinite(lim) & (lim > 0.0)))
    if bad.size:
        raise ValueError(
            f"tau_lim must be positive and finite (N m); bad joints {bad.tolist()}: {lim[bad].tolist()}"
        )
    lim.setflags(write=False)
    return lim


def torque_saturation(tau: np.ndarray, tau_lim: np.ndarray) -> float:
    """Mean absolute torque-to-limit ratio τ% = (1/n) Σ_i |τ_i / τ_lim,i| (eq 5.12).

    A fraction: 0 with no torque, 1 when every joint sits at its limit, > 1 if a measured
    torque exceeds the (manufacturer's) limit — it is not clipped.

    Args:
        tau: joint torques (n,), N m.
        tau_lim: positive joint torque limits (n,), N m, same joint order.
    """
    lim = check_tau_lim(tau_lim)
    tau = np.asarray(tau, dtype=float)
    if tau.shape[-1:] != lim.shape:
        raise ValueError(f"tau has shape {tau.shape}, tau_lim has {lim.shape}: joint counts differ")
    return float(np.mean(np.abs(tau / lim), axis=-1))
