"""Drops what a receiver must not act on, and counts it: stale, duplicate, out-of-order and
malformed messages (``docs/wire.md``, "Receiving").

Per stream (one sender session on one key), with ``last`` the newest sequence number
accepted so far:

- **duplicate**: ``seq == last`` (the same message again);
- **out_of_order**: ``last - window < seq < last`` (overtaken on the way: older than what
  the receiver already acted on, so useless for control);
- **stale**: ``seq <= last - window`` (a replay of an old message), or a session id other
  than the stream's (a message of an earlier run of the sender);
- **malformed**: anything :mod:`app.backends.wire` refuses (framing, CRC, shape, values).

Only a message newer than every one before it is accepted. Counters only grow.
"""

from __future__ import annotations

import enum
from dataclasses import asdict, dataclass


class Verdict(enum.Enum):
    ACCEPT = "accept"
    DUPLICATE = "duplicate"
    OUT_OF_ORDER = "out_of_order"
    STALE = "stale"


@dataclass
class Rejected:
    """How many messages a receiver dropped, by reason."""

    stale: int = 0
    duplicate: int = 0
    out_of_order: int = 0
    malformed: int = 0

    def count(self, verdict: Verdict) -> None:
        if verdict is Verdict.DUPLICATE:
            self.duplicate += 1
        elif verdict is Verdict.OUT_OF_ORDER:
            self.out_of_order += 1
        elif verdict is Verdict.STALE:
            self.stale += 1

    def to_json(self) -> dict[str, int]:
        return asdict(self)

    @property
    def total(self) -> int:
        return self.stale + self.duplicate + self.out_of_order + self.malformed


class SequenceFilter:
    """Accepts only messages newer than the newest accepted one from ``session``.

    session: the sender session this stream follows (None: adopt the first one seen);
    :meth:`follow` switches to a new one (a robot restart, a new command holder) and
    starts its sequence afresh. window: how far behind the newest a message may be and
    still count as overtaken rather than replayed.
    """

    def __init__(self, session: int | None = None, window: int = 64) -> None:
        self.session, self.window = session, window
        self.last: int | None = None

    def follow(self, session: int | None) -> None:
        self.session, self.last = session, None

    def check(self, session: int, seq: int) -> Verdict:
        """The verdict for a message; an accepted one becomes the newest."""
        if self.session is None:
            self.session = session
        elif session != self.session:
            return Verdict.STALE
        last = self.last
        if last is None or seq > last:
            self.last = seq
            return Verdict.ACCEPT
        if seq == last:
            return Verdict.DUPLICATE
        return Verdict.OUT_OF_ORDER if seq > last - self.window else Verdict.STALE
