"""The page's "receiver checks" column as cases to try on the codec: each check becomes the
:class:`Mutation` s of a message that it says must pass or must be refused."""

from __future__ import annotations

import math
import re
import struct
from collections.abc import Callable
from dataclasses import dataclass, field

from wire_page import STRUCT_CODES, Field, Page, PageError, pack_strings


@dataclass(frozen=True)
class Mutation:
    label: str
    ok: bool
    body: Callable[[bytes], bytes] = lambda b: b
    header: dict = field(default_factory=dict)
    crc_xor: int = 0


def _write(f: Field, value: object, idx: int = 0) -> Callable[[bytes], bytes]:
    def go(b: bytes) -> bytes:
        buf = bytearray(b)
        raw = {"pad": f"{f.size}s", "bytes": f"{f.count}s"}  # a pad is overwritten whole
        code = "<" + (raw[f.type] if f.type in raw else STRUCT_CODES[f.type])
        struct.pack_into(code, buf, f.offset + idx * (1 if f.type in ("bytes", "pad") else f.item), value)
        return bytes(buf)

    return go


def _bad_utf8(f: Field) -> Callable[[bytes], bytes]:
    def go(b: bytes) -> bytes:
        head, tail = b[: f.offset], b[f.offset :]
        (k,) = struct.unpack_from("<H", tail)
        return head + pack_strings([b"\xff\xfe"]) + tail[2 + k :]

    return go


def mutations(page: Page, f: Field, header: bool = False) -> list[Mutation]:
    """What ``f``'s receiver checks say of a body (or, with ``header``, a header) field."""
    out: list[Mutation] = []
    cell = f.row["receiver checks"]
    idxs = sorted({0, f.count - 1}) if f.array else [0]

    def put_(label: str, ok: bool, v: object) -> None:
        if header:
            out.append(Mutation(f"{f.name} = {v!r}", ok, header={f.name: v}))
        else:
            out.extend(
                Mutation(f"{f.name}[{i}] = {v!r}" if f.array else label, ok, _write(f, v, i)) for i in idxs
            )

    for token in (s.strip() for s in cell.split(";")):
        if token in ("", "see Bodies"):
            continue
        if token == "finite":
            for v in (math.nan, math.inf, -math.inf):
                put_(f"{f.name} = {v}", False, v)
        elif token == "≥ 0":
            put_(f"{f.name} = -1.0", False, -1.0)
            put_(f"{f.name} = 0.0", True, 0.0)
        elif m := re.fullmatch(r"in \(([^,]+), ([^\]]+)\]", token):
            lo, hi = float(m[1]), float(m[2])
            for v, ok in (
                (lo, False),
                ((lo + hi) / 2, True),
                (hi, True),
                (hi + 0.5, False),
                (math.nan, False),
            ):
                put_(f"{f.name} = {v}", ok, v)
        elif m := re.fullmatch(r"one of ([\d, ]+)", token):
            listed = [int(x) for x in m[1].split(",")]
            for v in listed:
                put_(f"{f.name} = {v}", True, v)
            put_(f"{f.name} = {max(listed) + 1}", False, max(listed) + 1)
        elif token == "a code in Kinds":
            codes = [int(r["code"]) for r in page.table("Kinds").rows]
            for v in (0, max(codes) + 1):
                put_(f"{f.name} = {v}", False, v)
        elif token == "—":
            put_(f"{f.name} = any", True, math.nan if f.type == "f64" else (1 << 8 * f.item) - 1)
        elif token == "ignored":
            put_(f"{f.name} = ff…", True, b"\xff" * f.size)
        elif token == "UTF-8":
            out.append(Mutation(f"{f.name}: a string that is not UTF-8", False, _bad_utf8(f)))
        elif token == "filling the body":
            out.append(Mutation(f"{f.name}: one byte after the last string", False, lambda b: b + b"\0"))
            out.append(Mutation(f"{f.name}: one string too many", False, lambda b: b + pack_strings([b"x"])))
        elif header and token == "= the link's for STATE, CMD, MODE":
            out.append(Mutation("joints = the link's + 1", False, header={"joints": 4}))
        elif header and token == "= message length − 36":
            out.append(Mutation("body_len = message length − 35", False, header={"body_len": 9}))
            out.append(Mutation("body_len = message length − 37", False, header={"body_len": 7}))
        elif header and token == "= the kind's (Kinds)":
            out.append(Mutation("MODE with 8 more body bytes", False, lambda b: b + bytes(8)))
        elif header and token.startswith("= CRC-32"):
            out.append(Mutation("crc with one bit flipped", False, crc_xor=1))
        elif header and (m := re.fullmatch(r"=\s*(\S+)", token)):
            if f.type == "bytes":
                good = m[1].encode()
                out.append(Mutation(f"{f.name} = {m[1]}", True, header={f.name: good}))
                bad = good[:-1] + bytes([good[-1] ^ 1])
                out.append(Mutation(f"{f.name} = {bad!r}", False, header={f.name: bad}))
            else:
                v = int(m[1])
                put_("", True, v)
                put_("", False, v + 1)
                if v > 0:
                    put_("", False, v - 1)
        else:
            raise PageError(f"{f.row.where}: receiver check {token!r} is not one this test knows")
    return out
