"""Reading docs/wire.md as the wire schema: its markdown tables and rows, the length and offset
expressions in them, and the fields a table lays out, written and read at the page's offsets
with the page's types. Anything the page does not let this read raises :class:`PageError`."""

from __future__ import annotations

import ast
import operator
import re
import struct
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

PAGE = Path(__file__).resolve().parents[3] / "docs" / "wire.md"


class PageError(AssertionError):
    """The page cannot be read as the schema: a table, row or column is missing or unparsable."""


@dataclass(frozen=True)
class Row:
    table: str
    index: int  # 1-based among the table's rows
    line: int
    cells: dict[str, str]

    def __getitem__(self, col: str) -> str:
        try:
            return self.cells[col]
        except KeyError:
            raise PageError(f"{self.where}: no column {col!r} (columns: {list(self.cells)})") from None

    @property
    def where(self) -> str:
        first = next(iter(self.cells.values()), "")
        label = self.cells.get("field", first)
        if "field" in self.cells and "value" in self.cells:
            label += f" = {self.cells['value']}"
        return f"wire.md table {self.table!r} row {self.index} ({label}, line {self.line})"


@dataclass(frozen=True)
class Table:
    name: str  # the heading it sits under
    line: int
    columns: list[str]
    rows: list[Row]

    @property
    def where(self) -> str:
        return f"wire.md table {self.name!r} (line {self.line})"

    def row(self, key: str, col: str | None = None) -> Row:
        col = col or self.columns[0]
        hits = [r for r in self.rows if r[col] == key]
        if len(hits) != 1:
            raise PageError(f"{self.where}: {len(hits)} rows with {col} = {key!r}, expected one")
        return hits[0]


def _cells(line: str) -> list[str]:
    return [c.strip().replace("`", "") for c in line.strip().strip("|").split("|")]


def parse_tables(text: str) -> list[Table]:
    """Every markdown pipe table outside code fences, named by the heading above it."""
    lines, tables, heading, fence, i = text.splitlines(), [], "", False, 0
    while i < len(lines):
        s = lines[i].strip()
        if s.startswith("```"):
            fence = not fence
        elif not fence and s.startswith("#"):
            heading = s.lstrip("#").strip()
        elif not fence and s.startswith("|"):
            start, block = i, []
            while i < len(lines) and lines[i].strip().startswith("|"):
                block.append(lines[i])
                i += 1
            cols = [c.lower() for c in _cells(block[0])]
            if len(block) < 2 or not all(re.fullmatch(r":?-+:?", c) for c in _cells(block[1])):
                raise PageError(f"wire.md line {start + 1}: a table without a --- separator row")
            rows = []
            for k, raw in enumerate(block[2:], 1):
                cells = _cells(raw)
                if len(cells) != len(cols):
                    raise PageError(
                        f"wire.md line {start + 2 + k}: {len(cells)} cells, table {heading!r} has {len(cols)}"
                    )
                rows.append(Row(heading, k, start + 2 + k, dict(zip(cols, cells, strict=True))))
            tables.append(Table(heading, start + 1, cols, rows))
            continue
        i += 1
    return tables


class Page:
    def __init__(self, text: str) -> None:
        self.text = text
        self.tables = parse_tables(text)

    def table(self, heading: str) -> Table:
        hits = [t for t in self.tables if t.name.startswith(heading)]
        if len(hits) != 1:
            have = sorted({t.name for t in self.tables})
            raise PageError(
                f"wire.md: {len(hits)} tables under a heading starting {heading!r}, expected one "
                f"(headings with tables: {have})"
            )
        return hits[0]

    def body(self, kind: str) -> Table:
        return self.table(f"{kind} (kind")

    def fenced_after(self, heading: str) -> str:
        """The first code fence after the heading that starts with ``heading``."""
        m = re.search(rf"^#+ {re.escape(heading)}.*?^```[^\n]*\n(.*?)^```", self.text, re.M | re.S)
        if m is None:
            raise PageError(f"wire.md: no code block after a heading starting {heading!r}")
        return m[1]


_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul}


def ev(expr: str, where: str, **names: int) -> int:
    """A page's length or offset expression (``216 + 16n``, ``32 + 8·(23 + 3n)``, ``24 + S``)."""
    s = expr.replace("·", "*").replace("×", "*").replace("−", "-")
    s = re.sub(r"(\d)\s*(?=[A-Za-z_(])", r"\1*", s)
    try:
        tree = ast.parse(s, mode="eval").body
    except SyntaxError:
        raise PageError(f"{where}: {expr!r} is not a length expression") from None

    def go(node: ast.expr) -> int:
        if isinstance(node, ast.Constant) and type(node.value) is int:
            return node.value
        if isinstance(node, ast.Name) and node.id in names:
            return names[node.id]
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](go(node.left), go(node.right))
        raise PageError(f"{where}: cannot evaluate {expr!r} (it may use {sorted(names)})")

    return go(tree)


# -- fields, written and read as the page says --------------------------------------------------
_TYPE = re.compile(r"(u8|u16|u32|u64|f64|bytes|str|pad)(?:\[(.+)\])?")
#: The struct code of each of the page's number types.
STRUCT_CODES = {"u8": "B", "u16": "H", "u32": "I", "u64": "Q", "f64": "d"}


@dataclass(frozen=True)
class Field:
    row: Row
    name: str
    type: str
    array: bool
    count: int
    offset: int
    size: int

    @property
    def code(self) -> str:
        """The struct code of the whole field (``4s``, ``B``, ``3d``)."""
        if self.type == "bytes":
            return f"{self.count}s"
        return f"{self.count}{STRUCT_CODES[self.type]}" if self.array else STRUCT_CODES[self.type]

    @property
    def item(self) -> int:
        return struct.calcsize("<" + STRUCT_CODES[self.type])


def layout(table: Table, **env: int) -> list[Field]:
    out = []
    for row in table.rows:
        m = _TYPE.fullmatch(row["type"].replace(" ", ""))
        if m is None:
            raise PageError(
                f"{row.where}: type {row['type']!r} is not u8/u16/u32/u64/f64[k]/bytes[k]/str[k]/pad"
            )
        count = ev(m[2], row.where, **env) if m[2] else 1
        off, size = ev(row["offset"], row.where, **env), ev(row["size"], row.where, **env)
        out.append(Field(row, row["field"], m[1], m[2] is not None, count, off, size))
    return out


def pack_strings(parts: Iterable[bytes]) -> bytes:
    """The page's ``str``: a u16 byte length, then that many UTF-8 bytes."""
    return b"".join(struct.pack("<H", len(p)) + p for p in parts)


def strings_size(values: dict) -> int:
    """S: the bytes of a message's strings."""
    return sum(
        2 + len(s.encode())
        for v in values.values()
        for s in (v if isinstance(v, tuple) else (v,))
        if isinstance(s, str)
    )


def put(buf: bytearray, base: int, f: Field, value: object) -> None:
    o = base + f.offset
    if f.type == "pad":
        return
    if f.type == "bytes":
        buf[o : o + f.count] = value  # type: ignore[index]
    elif f.type == "str":
        enc = pack_strings(s.encode() for s in (value if f.array else [value]))  # type: ignore[attr-defined]
        buf[o : o + len(enc)] = enc
    else:
        struct.pack_into("<" + f.code, buf, o, *(value if f.array else (value,)))  # type: ignore[arg-type]


def get(buf: bytes, base: int, f: Field) -> object:
    o = base + f.offset
    if f.type in ("bytes", "pad"):
        return bytes(buf[o : o + f.size])
    if f.type == "str":
        out = []
        for _ in range(f.count):
            (k,) = struct.unpack_from("<H", buf, o)
            out.append(bytes(buf[o + 2 : o + 2 + k]).decode())
            o += 2 + k
        return tuple(out) if f.array else out[0]
    vals = struct.unpack_from("<" + f.code, buf, o)
    return vals if f.array else vals[0]


# -- the header -----------------------------------------------------------------------------------
def header_fields(page: Page, body_len: int) -> dict[str, Field]:
    fields = {f.name: f for f in layout(page.table("Header"), body_len=body_len)}
    need = {"magic", "version", "kind", "joints", "session", "body_len", "seq", "stamp", "body", "crc"}
    if need - fields.keys():
        raise PageError(f"{page.table('Header').where}: no rows for {sorted(need - fields.keys())}")
    return fields


def _header_value(page: Page, name: str) -> str:
    """The VALUE of a Header row whose receiver check is ``= VALUE`` (magic, version)."""
    row = page.table("Header").row(name, "field")
    m = re.fullmatch(r"=\s*(\S+)", row["receiver checks"])
    if m is None:
        raise PageError(f"{row.where}: receiver check {row['receiver checks']!r} is not '= VALUE'")
    return m[1]


def page_magic(page: Page) -> bytes:
    return _header_value(page, "magic").encode()


def page_version(page: Page) -> int:
    return int(_header_value(page, "version"))
