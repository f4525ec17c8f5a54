"""Regression clips: operator sessions that once broke a strategy's promise (issue 31), as
timelines of the sample clip's kind (``recordings/sample_clip_timeline.py``). A test writes
each as BVH (``recordings/make_sample_clip.py``, same skeleton and finger postures) and
replays it with every promise checked; ``lta-console replay`` replays the written file.

Hand offsets: hip frame (x forward, y left, z up), metres and radians, relative to the
hand's pose at the segment's start (they accumulate, as a real hand does not come back).
"""

from __future__ import annotations

from recordings.operator_sessions import CODES
from recordings.sample_clip_timeline import NO_OFFSET, Segment


def _seg(name: str, duration_s: float, *keys: tuple[float, tuple[float, ...]]) -> Segment:
    return Segment(name, duration_s, *CODES[name], keys)  # type: ignore[arg-type]


#: TS1c forward, TS1c up, TS2a with the hand 5 cm down (turning as a real hand turns), then
#: TS3a with the hand 5 cm up, then TS5. Before: TS2a pitched the base 0.12 rad, TS3a never
#: lifted its foot and said nothing, TS5 left the base pitched 0.04 rad.
LOWERED_THEN_FOOT = (
    _seg("TS0", 1.5),
    _seg("TS1c", 4.0, (1.5, (0.08, 0.0, 0.0, 0.0, 0.0, 0.0))),
    _seg("TS0", 1.0),
    _seg("TS1c", 4.0, (1.5, (0.0, 0.0, 0.06, 0.0, 0.0, 0.0))),
    _seg("TS0", 1.0, (0.8, (-0.08, 0.0, -0.06, 0.0, 0.0, 0.0))),
    _seg("TS2a", 5.0, (2.0, (0.0, 0.0, -0.05, 0.05, 0.12, 0.0))),
    _seg("TS3a", 8.0, (4.5, (0.0, 0.0, 0.05, 0.0, 0.0, 0.0))),
    _seg("TS5", 6.0),
    _seg("TS0", 2.0),
)

#: TS2b first, the hand 4 cm sideways and 3 cm down and turned, then TS0 (both hands
#: open), then TS3c. Before: TS2b stepped on for 6.7 s after TS0, its EE moved 23 cm in the
#: world (the report said 1.1 mm), and TS3c was entered only when TS2b let go.
SIDEWAYS_THEN_TS0 = (
    _seg("TS0", 1.5),
    _seg("TS2b", 6.0, (2.0, (0.0, -0.04, -0.03, 0.08, 0.05, 0.15))),
    _seg("TS0", 3.0),
    _seg("TS3c", 6.0, (3.5, (0.03, 0.0, 0.04, 0.0, 0.0, 0.0)), (5.5, NO_OFFSET)),
    _seg("TS0", 2.0),
)

#: Seeds of ``recordings/operator_sessions.py`` replayed by ``make test`` (bench/session_fuzz.py
#: runs many more).
FUZZ_SEEDS = (1, 2)
