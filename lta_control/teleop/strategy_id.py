"""The teleoperation strategies of thesis Table 3.1, by name.

A :class:`StrategyId` is a ``StrEnum``: it compares equal to its name (``"TS1a"``),
serialises as it in JSON and prints as it, so reports, the status endpoint and the
console keep their strings while the code matches on members.
"""

from __future__ import annotations

from enum import StrEnum


class StrategyId(StrEnum):
    TS0 = "TS0"  # hold: no reference sent
    TS1A = "TS1a"  # EE pose follows the hand
    TS1B = "TS1b"  # EE orientation follows, position held
    TS1C = "TS1c"  # EE position follows, orientation held
    TS2A = "TS2a"  # base follows the hand, EE position halted
    TS2B = "TS2b"  # base follows, EE pose halted, automatic stepping
    TS3A = "TS3a"  # one foot follows the hand (FR)
    TS3B = "TS3b"  # (FL)
    TS3C = "TS3c"  # (RR)
    TS3D = "TS3d"  # (RL)
    TS4 = "TS4"  # locomotion from the hand's offset
    TS5 = "TS5"  # joints home

    @property
    def family(self) -> str:
        """ "TS0".."TS5": the Table 3.1 row without its variant letter."""
        return self.value[:3]
