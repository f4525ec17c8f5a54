"""Every disagreement between docs/wire.md and the codec (app/backends/wire.py): one check per
part of the page (:data:`CHECKS`), each reading the page and comparing it with the codec by
behaviour; :func:`drift_of` runs them on a copy of the page. A disagreement names the table, the
row and both values: "wire.md table 'X' row Y (field, line L): what: page says N, codec says M"."""

from __future__ import annotations

import re
import reprlib
import struct
import zlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from wire_messages import KINDS, SPECS, build_body, frame, outcome
from wire_page import Field, Page, PageError, ev, get, header_fields, layout, strings_size
from wire_receiver_checks import Mutation, mutations

from app.backends import wire
from app.backends.wire_filter import SequenceFilter
from app.backends.zenoh_session import Keys, control_publisher, state_publisher

_short = reprlib.Repr()
_short.maxstring = _short.maxother = 60
_short.maxtuple = 6
_short.maxlist = 12


@dataclass
class Drift:
    found: list[str] = field(default_factory=list)

    def note(self, msg: str) -> None:
        if msg not in self.found:
            self.found.append(msg)

    def check(self, where: str, what: str, page: object, codec: object) -> None:
        if page != codec:
            self.note(f"{where}: {what}: page says {_short.repr(page)}, codec says {_short.repr(codec)}")

    def missing_extra(self, where: str, what: str, page: Iterable, codec: Iterable) -> None:
        p, c = set(page), set(codec)
        if c - p:
            self.note(f"{where}: {what}: the page lacks {sorted(c - p)} (the codec has them)")
        if p - c:
            self.note(f"{where}: {what}: the page has {sorted(p - c)}, the codec does not")


# -- the checks: each reads the page, compares with the codec ------------------------------------
def check_constants(page: Page, drift: Drift) -> None:
    t = page.table("Constants")
    msg = SPECS["MODE"].encode({"mode": 1}, 3, 1)[0]
    crc_is_zlib = struct.unpack_from("<I", msg, len(msg) - 4)[0] == zlib.crc32(msg[:-4])
    str_max = (1 << 8 * struct.calcsize(wire._STR.format)) - 1

    def encodes(k: int) -> bool:
        try:
            wire.encode_claim(wire.ClaimAction.CLAIM, "x" * k, 0, 1, 0.0)
        except struct.error:
            return False
        return True

    codec = {
        "byte order": "little-endian" if wire.HEADER.format[0] == wire.CRC.format[0] == "<" else "?",
        "magic": wire.MAGIC.decode(),
        "schema version": wire.SCHEMA_VERSION,
        "header size": wire.HEADER.size,
        "trailer size": wire.CRC.size,
        "minimum message": wire.message_len(0),
        "CRC check value": zlib.crc32(b"123456789") if crc_is_zlib else "not zlib's crc32",
        "sequence window": SequenceFilter().window,
        "feet": wire.N_FEET,
        "max string": str_max if encodes(str_max) and not encodes(str_max + 1) else "?",
    }
    rows = {r["name"]: r for r in t.rows}
    drift.missing_extra(t.where, "constants", rows, codec)
    for name, want in codec.items():
        if name in rows:
            cell = rows[name]["value"]
            page: object = (
                int(cell, 0) if isinstance(want, int) and re.fullmatch(r"0x[0-9a-fA-F]+|\d+", cell) else cell
            )
            drift.check(rows[name].where, "value", page, want)


def check_versions(page: Page, drift: Drift) -> None:
    # prose (and code blocks) may name only the current version; history lives in the table
    for i, line in enumerate(page.text.splitlines(), 1):
        if line.lstrip().startswith("|"):
            continue
        for m in re.finditer(r"\bversion\b\s*(?:[=≠:]|!=)?\s*(\d+)", line, re.I):
            drift.check(
                f"wire.md line {i} (prose: {m[0]!r})", "schema version", int(m[1]), wire.SCHEMA_VERSION
            )
    t = page.table("Versions")
    got = [int(r["version"]) for r in t.rows]
    drift.check(t.where, "versions listed, oldest first", got, list(range(1, wire.SCHEMA_VERSION + 1)))


def check_kinds(page: Page, drift: Drift) -> None:
    t = page.table("Kinds")
    rows = {r["kind"]: r for r in t.rows}
    drift.missing_extra(t.where, "kinds", rows, wire.Kind.__members__)
    k = Keys("<id>")
    # where the link sends each kind (robot_link.py, zenoh_backend.py)
    keys = {"INFO": k.info, "STATE": k.state, "CMD": k.cmd, "MODE": k.mode, "CLAIM": k.claim,
            "CLAIM_REPLY": k.claim}  # fmt: skip
    for name, row in rows.items():
        if name not in wire.Kind.__members__:
            continue
        drift.check(row.where, "code", int(row["code"]), wire.Kind[name].value)
        drift.check(row.where, "key", row["key"], keys[name])
        spec = SPECS[name]
        for n in (0, 3, 19):
            v = spec.values(n)
            S = strings_size(v)
            msgs = spec.encode(v, n, 2)
            heads = [wire.decode_header(m) for m in msgs]
            body = len(msgs[0]) - wire.message_len(0)
            drift.check(
                row.where,
                f"header joints at n = {n}",
                ev(row["header joints"], row.where, n=n),
                heads[0].joints,
            )
            drift.check(row.where, f"body_len at n = {n}", ev(row["body_len"], row.where, n=n, S=S), body)
            if n == 19:
                page_len = ev(row["message at n = 19"], row.where, n=n, S=S, body_len=body)
                drift.check(row.where, "message at n = 19", page_len, len(msgs[0]))
        seqs = [int(x) for x in re.findall(r"\d+", row["header seq"])][:2]
        drift.check(
            row.where, "header seq of a stream's first two messages", (seqs * 2)[:2], [h.seq for h in heads]
        )
    if "STATE" in rows:  # the closed forms the codec uses
        drift.check(rows["STATE"].where, "body_len at n = 7", ev(rows["STATE"]["body_len"], "", n=7, S=0),
                    wire.state_body_len(7))  # fmt: skip
    if "CMD" in rows:
        drift.check(rows["CMD"].where, "body_len at n = 7", ev(rows["CMD"]["body_len"], "", n=7, S=0),
                    wire.cmd_body_len(7))  # fmt: skip


def check_values(page: Page, drift: Drift) -> None:
    t = page.table("Values")
    enums = {"mode": wire.WireMode, "trip_reason": wire.TripReason, "action": wire.ClaimAction}
    drift.missing_extra(t.where, "enumerated fields", {r["field"] for r in t.rows}, enums)
    for name, enum in enums.items():
        rows = [r for r in t.rows if r["field"] == name]
        page = {int(r["value"]): r["name"] for r in rows}
        codec = {int(m.value): m.name.lower() for m in enum}
        drift.missing_extra(t.where, f"{name} values", page, codec)
        for r in rows:
            if int(r["value"]) in codec:
                drift.check(r.where, "name", r["name"], codec[int(r["value"])])


HEADER_ORDER = ("magic", "version", "kind", "joints", "session", "body_len", "seq", "stamp")  # wire._pack


def _codec_header() -> list[tuple[int, int, str]]:
    """(offset, size, struct code) of each header field, from wire.HEADER's format."""
    out, prefix = [], "<"
    for count, code in re.findall(r"(\d*)([a-zA-Z?])", wire.HEADER.format.lstrip("<")):
        item = count + code
        out.append((struct.calcsize(prefix), struct.calcsize("<" + item), item))
        prefix += item
    return out


def check_header(page: Page, drift: Drift) -> None:
    t = page.table("Header")
    bl = 40
    fields = layout(t, body_len=bl)
    drift.check(t.where, "fields, in order", [f.name for f in fields], [*HEADER_ORDER, "body", "crc"])
    for f, name, (off, size, code) in zip(fields, HEADER_ORDER, _codec_header(), strict=False):
        drift.check(f.row.where, f"{name}: offset", f.offset, off)
        drift.check(f.row.where, f"{name}: size", f.size, size)
        drift.check(f.row.where, f"{name}: type", f.code, code)
    h = header_fields(page, bl)
    drift.check(h["body"].row.where, "offset", h["body"].offset, wire.HEADER.size)
    drift.check(h["body"].row.where, "size at body_len 40", h["body"].size, bl)
    drift.check(
        h["crc"].row.where, "offset at body_len 40", h["crc"].offset, wire.message_len(bl) - wire.CRC.size
    )
    drift.check(h["crc"].row.where, "size", h["crc"].size, wire.CRC.size)
    drift.check(h["crc"].row.where, "type", h["crc"].code, wire.CRC.format.lstrip("<"))
    # the codec's messages, read at the page's offsets
    for kind in KINDS:
        msg = SPECS[kind].encode(SPECS[kind].values(3), 3, 1)[0]
        d = wire.decode_header(msg)
        body_len = get(msg, 0, h["body_len"])
        hh = header_fields(page, body_len if isinstance(body_len, int) else 0)
        codec = {"magic": wire.MAGIC, "version": wire.SCHEMA_VERSION, "kind": int(d.kind), "joints": d.joints,
                 "session": d.session, "body_len": len(msg) - wire.message_len(0), "seq": d.seq,
                 "stamp": d.stamp}  # fmt: skip
        for name, want in codec.items():
            drift.check(hh[name].row.where, f"{name} read from a codec {kind}", get(msg, 0, hh[name]), want)
        c = hh["crc"]
        drift.check(c.row.where, f"message length of a codec {kind}", c.offset + c.size, len(msg))
        if c.offset + c.size == len(msg):
            drift.check(c.row.where, f"CRC-32 of the bytes before it, codec {kind}",
                        zlib.crc32(msg[: c.offset]), get(msg, 0, c))  # fmt: skip
    # the receiver checks column, tried on a MODE built from the page
    for f in header_fields(page, 8).values():
        for m in mutations(page, f, header=True):
            try_mutation(page, "MODE", f, m, drift)


# -- "receiver checks": what the page says passes must pass, what it says is refused, refused ----
def try_mutation(page: Page, kind: str, f: Field, m: Mutation, drift: Drift, n: int = 3) -> None:
    spec = SPECS[kind]
    body = m.body(build_body(page, kind, spec.values(n), n))
    buf = frame(page, kind, n, 1, body, over=m.header, crc_xor=m.crc_xor)
    got, want = outcome(spec.decode, buf, n), "accepted" if m.ok else "refused"
    if got != want:
        drift.note(
            f"{f.row.where}: receiver checks {f.row['receiver checks']!r}: {kind} with {m.label}: "
            f"page says {want}, codec says {got}"
        )


def check_body(kind: str) -> Callable[[Page, Drift], None]:
    def check(page: Page, drift: Drift) -> None:
        t, spec = page.body(kind), SPECS[kind]
        kinds = page.table("Kinds").row(kind)
        for n in (2, 19):
            v = spec.values(n)
            S = strings_size(v)
            fields = layout(t, n=n, S=S)
            names = [f.name for f in fields if f.type != "pad"]
            drift.missing_extra(t.where, "fields", names, v)
            end = 0
            for f in fields:
                if f.offset != end:
                    drift.note(
                        f"{f.row.where}: offset {f.offset} at n = {n}, but the row before ends at {end}"
                    )
                if f.type not in ("str", "pad", "bytes") and f.size != (want := f.count * f.item):
                    drift.note(f"{f.row.where}: size {f.size} at n = {n}, but {f.row['type']} is {want} B")
                end = f.offset + f.size
            drift.check(t.where, f"body length (the last row's end) at n = {n}",
                        end, ev(kinds["body_len"], kinds.where, n=n, S=S))  # fmt: skip
            known = [f for f in fields if f.type != "pad" and f.name in v]
            # the codec's message, read at the page's offsets
            msg = spec.encode(v, n, 1)[0]
            base = header_fields(page, len(msg) - wire.message_len(0))["body"].offset
            for f in known:
                what = (
                    f"{f.name} read as {f.row['type']} at offset {f.offset} (n = {n}) of the codec's message"
                )
                try:
                    got_f = get(msg, base, f)
                except (struct.error, UnicodeDecodeError) as exc:
                    got_f = f"unreadable: {exc}"
                drift.check(f.row.where, what, got_f, v[f.name])
            # a message built from the page's tables, decoded by the codec
            buf = frame(page, kind, n, 1, build_body(page, kind, v, n))
            got = outcome(spec.decode, buf, n)
            if got != "accepted":
                drift.note(f"{t.where}: a {kind} built from the page's tables (n = {n}): codec says {got}")
                continue
            dec = spec.decode(buf, n)
            for f in known:
                drift.check(f.row.where, f"{f.name} as the codec decodes it from the page's offset (n = {n})",
                            v[f.name], dec[f.name])  # fmt: skip
            if n == 2:
                for f in fields:
                    for m in mutations(page, f):
                        try_mutation(page, kind, f, m, drift, n)

    check.__name__ = f"check_body_{kind}"
    return check


def check_keys(page: Page, drift: Drift) -> None:
    t = page.table("Keys")
    k, sess = Keys("<id>"), 0x00C0FFEE
    rows = {r["key"].replace("<session hex8>", f"{sess:08x}"): r for r in t.rows}
    codec = [k.state, k.cmd, k.mode, k.info, k.claim, k.alive_robot, k.alive_console(sess)]
    drift.missing_extra(t.where, "keys", rows, codec)

    class Recorder:
        kw: dict

        def declare_publisher(self, key: str, **kw: object) -> None:
            self.kw = kw

    # who publishes on which key: robot_link.py (state), zenoh_backend.py (cmd, mode)
    pubs = {k.state: state_publisher, k.cmd: control_publisher, k.mode: control_publisher}
    for key, row in rows.items():
        page = [s.strip() for s in row["qos"].split(",") if s.strip()]
        codec_qos: list[str] = []
        if key in pubs:
            rec = Recorder()
            pubs[key](rec, key)  # type: ignore[arg-type]
            kw = rec.kw
            name = lambda x: str(x).rsplit(".", 1)[-1]  # noqa: E731
            codec_qos = [*(["express"] if kw.get("express") else []), name(kw["priority"]),
                         name(kw["congestion_control"])]  # fmt: skip
        drift.check(row.where, "QoS", page, codec_qos)


def check_example(page: Page, drift: Drift) -> None:
    t = page.table("Example")
    v = {r["field"]: r["value"] for r in t.rows}
    try:
        kind, n, session, seq = v["kind"], int(v["joints"]), int(v["session"], 0), int(v["seq"])
        stamp, mode = float(v["stamp"]), int(v["mode"])
    except (KeyError, ValueError) as exc:
        raise PageError(f"{t.where}: needs kind, joints, session, seq, stamp, mode ({exc})") from None
    hexes = re.findall(r"\b[0-9a-fA-F]{2}\b", page.fenced_after("Example"))
    shown = bytes(int(x, 16) for x in hexes)
    codec = wire.encode_mode(wire.WireMode(mode), n, session, seq, stamp)
    drift.check(t.where, "kind", kind, "MODE")
    for what, got in (("the codec's", codec), ("the tables'", None)):
        if got is None:
            body = build_body(page, "MODE", {"mode": mode}, n)
            got = frame(page, "MODE", n, seq, body, over={"session": session, "stamp": stamp})
        if shown != got:
            i = next(
                (i for i, (a, b) in enumerate(zip(shown, got, strict=False)) if a != b),
                min(len(shown), len(got)),
            )
            drift.note(
                f"wire.md example bytes (after '{t.name}'): {what} message differs from byte {i} on: "
                f"page says {shown[i : i + 8].hex(' ')} ({len(shown)} B), "
                f"{what} says {got[i : i + 8].hex(' ')} ({len(got)} B)"
            )


CHECKS: list[Callable[[Page, Drift], None]] = [
    check_constants,
    check_versions,
    check_kinds,
    check_values,
    check_header,
    *(check_body(k) for k in KINDS),
    check_keys,
    check_example,
]


def drift_of(text: str, checks: Iterable[Callable[[Page, Drift], None]] = CHECKS) -> list[str]:
    """Every disagreement between a copy of the page and the codec (empty: they agree)."""
    drift = Drift()
    try:
        page = Page(text)
    except PageError as exc:
        return [str(exc)]
    for check in checks:
        try:
            check(page, drift)
        except PageError as exc:
            drift.note(f"{check.__name__}: {exc}")
    return drift.found
