"""Contact-tracking error c_err_avg = |c_err| / 4 (thesis §5.2.5, "Stability").

c_err = c_ref − c_meas over the four feet; with boolean contact states |c_err| is the number
of feet whose measured contact differs from the gait scheduler's reference. Measured every
control tick, it stands in for the stride-duration CV when commands change within a stride.
"""

from __future__ import annotations

import numpy as np


def contact_error_avg(c_ref: np.ndarray, c_meas: np.ndarray) -> float:
    """Fraction of feet whose contact state mismatches the reference: 0, 0.25, …, 1.

    |c_err| is read as the L1 norm of c_ref − c_meas with booleans as 0/1, i.e. the count of
    mismatched feet; it is divided by the number of feet (4 for a quadruped, as in the thesis).

    Args:
        c_ref: reference contact state per foot (4,), bool (True = stance), FOOT_ORDER.
        c_meas: measured contact state per foot (4,), bool, same order.
    """
    ref = np.asarray(c_ref, dtype=bool)
    meas = np.asarray(c_meas, dtype=bool)
    if ref.shape != meas.shape or ref.ndim != 1 or ref.size == 0:
        raise ValueError(f"c_ref {ref.shape} and c_meas {meas.shape} must be equal (n_feet,) arrays")
    return np.count_nonzero(ref != meas) / ref.size
