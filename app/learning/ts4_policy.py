"""The π_LM that TS4 walks with when ``TeleopConfig.ts4_locomotion`` is "lta-m".

The app loads it (``lta_control`` reads no files) and hands it to the
:class:`~lta_control.teleop.controller.TeleopController` (``ts4_policy``): the shipped
weights of ``lta_control/policies/weights`` (their model card beside them), trained for
b1_z1 only. Another robot may share its observation size (go2_z1 does) but not its
dynamics, so it is refused rather than run.
"""

from __future__ import annotations

from pathlib import Path

from lta_control.errors import LtaError
from lta_control.policies.mlp_policy import MlpPolicy
from lta_control.teleop.config import TeleopConfig

WEIGHTS = Path(__file__).resolve().parents[2] / "lta_control" / "policies" / "weights"
#: robot -> its shipped π_LM
SHIPPED_POLICIES = {"b1_z1": WEIGHTS / "lta_m_b1_z1.npz"}


class Ts4PolicyError(LtaError, ValueError):
    """No π_LM for this robot."""


def load_ts4_policy(teleop: TeleopConfig, robot: str = "b1_z1") -> MlpPolicy | None:
    """π_LM for ``robot`` under ``teleop`` (None when TS4 does not walk with it)."""
    if teleop.ts4_locomotion != "lta-m":
        return None
    path = SHIPPED_POLICIES.get(robot)
    if path is None:
        raise Ts4PolicyError(
            f'ts4_locomotion "lta-m": no shipped π_LM for {robot} (trained: {sorted(SHIPPED_POLICIES)})'
        )
    return MlpPolicy.load(path)
