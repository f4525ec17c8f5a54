"""docs/wire.md against the codec (app/backends/wire.py): a peer written from the page alone
must interoperate, so every table on the page is parsed and checked by behaviour.

The page's tables (Constants, Versions, Kinds, Values, Header, one per body, Keys, the e-stop
example) are the source of truth for this test: a message the codec encodes is read back at
the page's offsets with the page's types; a message built from the page's tables alone is
decoded by the codec; every "receiver checks" cell is tried on the codec (what the page says
passes must pass, what it says is refused must be refused). A disagreement names the table,
the row and both values: "wire.md table 'X' row Y (field, line L): what: page says N, codec
says M".

The reading of the page is in ``wire_page.py``, the messages compared in ``wire_messages.py``,
the receiver checks as cases in ``wire_receiver_checks.py``, the checks in ``wire_page_drift.py``.
"""

from __future__ import annotations

import struct
import zlib

import pytest
from wire_messages import SPECS
from wire_page import PAGE
from wire_page_drift import CHECKS, drift_of

from app.backends import wire


@pytest.mark.parametrize("check", CHECKS, ids=lambda c: c.__name__.removeprefix("check_"))
def test_the_wire_page_agrees_with_the_codec(check):
    found = drift_of(PAGE.read_text(), [check])
    if found:
        pytest.fail(
            f"docs/wire.md disagrees with app/backends/wire.py ({len(found)}):\n  " + "\n  ".join(found),
            pytrace=False,
        )


WRONG = [  # (what the page says, a wrong copy, what the report must name)
    ("| 4 | 1 | u8 | version | schema version | = 2 |", "| 4 | 1 | u8 | version | schema version | = 1 |",
     "table 'Header' row 2 (version, line"),
    ("| 216 | 8n | f64[n] | q |", "| 208 | 8n | f64[n] | q |", "table 'STATE (kind 2)' row 16 (q, line"),
    ("| 40n |", "| 32n |", "table 'Kinds' row 3 (CMD, line"),
    ("| trip_reason | 3 | holder_lost |", "| trip_reason | 3 | holder_vanished |",
     "table 'Values' row 7 (trip_reason = 3, line"),
    ("| 16 | 8 | f64 | time_scale | robot seconds per wall second | in (0, 1] |",
     "| 16 | 8 | f64 | time_scale | robot seconds per wall second | in (0, 2] |",
     "table 'INFO (kind 1)' row 3 (time_scale, line"),
    ("version ≠ 2", "version ≠ 1", "(prose: 'version ≠ 1')"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("right", "wrong", "named"),
    WRONG,
    ids=["version", "state-q", "cmd-len", "trip-name", "info-scale", "prose"],
)
def test_a_wrong_copy_of_the_page_is_reported_naming_its_row(tmp_path, right, wrong, named):
    text = PAGE.read_text()
    assert text.count(right) == 1, f"docs/wire.md no longer has {right!r} once: update WRONG"
    copy = tmp_path / "wire.md"
    copy.write_text(text.replace(right, wrong))
    found = drift_of(copy.read_text())
    assert any(named in f and "page says" in f for f in found), "\n".join(found)


@pytest.mark.parametrize(
    ("kind", "body"),
    [("INFO", b""), ("CLAIM", b"\x02"), ("CLAIM_REPLY", b""), ("CLAIM_REPLY", b"\x01\0\0\0\0")],
)
def test_a_truncated_query_body_is_malformed_not_a_crash(kind, body):
    head = wire.HEADER.pack(wire.MAGIC, wire.SCHEMA_VERSION, wire.Kind[kind], 0, 1, len(body), 0, 0.0)
    msg = head + body + struct.pack("<I", zlib.crc32(head + body))
    with pytest.raises(wire.WireError):
        SPECS[kind].decode(msg, 0)
