"""A small, strict BVH reader with vectorised forward kinematics.

Why our own parser rather than ``bvhio`` (or ``bvh``): the format is tiny (a
brace-nested HIERARCHY and a table of numbers), and what we need from a parser
is exactly what generic ones do not give:

* **strict, located errors** -- every header problem raises :class:`BvhError`
  whose message starts with ``"<path>:<line>: "``; a garbage or non-BVH file
  raises instead of yielding an empty skeleton;
* **non-fatal motion damage** -- a motion line with the wrong number of values
  or with non-numeric / non-finite values is counted
  (:attr:`BvhClip.invalid_lines`) and its frame marked invalid
  (:attr:`BvhClip.valid`), a short file is recorded
  (:attr:`BvhClip.missing_frames`); the consumer decides what to do;
* **every quirk of the files we get** -- any per-joint channel set and rotation
  order, 6-channel joints everywhere (Axis Neuron "displacement"), CRLF, a
  blank line between ``MOTION`` and ``Frames:``, tabs after ``Frames:`` /
  ``Frame Time:``, trailing spaces, ``Frames: 0``, namespaced joint names;
* **vectorised forward kinematics** over all frames at once in numpy (one loop
  over joints, none over frames), computing only the joints asked for and
  their ancestors.

Conventions (the usual BVH semantics):

* A joint's local transform is ``T(translation) @ R(rotations)``. Rotation
  channels compose in the order listed: ``Zrotation Xrotation Yrotation``
  gives ``R = Rz(a) @ Rx(b) @ Ry(c)`` (intrinsic), angles in degrees in the
  file. Translation channels *replace* the matching OFFSET component (that is
  how Axis Neuron, Bandai Namco and MotionBuilder exports behave: the root's
  Yposition already contains the hip height).
* ``p_world[j] = p_world[parent] + R_world[parent] @ t_local[j]`` and
  ``R_world[j] = R_world[parent] @ R_local[j]``. Units and axes are the file's
  (see :mod:`mocap_adapters.skeleton` for metres and robot axes).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mocap_adapters.bvh_clip import (  # the clip types are re-exported from here
    _CHANNEL_BY_LOWER,
    _HEADER_KEYWORDS,
    CHANNEL_NAMES,
    BvhClip,
    BvhError,
    BvhJoint,
)

__all__ = ["CHANNEL_NAMES", "BvhClip", "BvhError", "BvhJoint", "load_bvh", "parse_bvh"]


def load_bvh(path: str | Path) -> BvhClip:
    """Read and parse a BVH file (any line endings; UTF-8, undecodable bytes replaced)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as e:
        raise BvhError(str(path), 0, f"cannot read file: {e.strerror or e}") from e
    return parse_bvh(data.decode("utf-8-sig", errors="replace"), path=str(path))


@dataclass
class _Node:
    name: str
    parent: int
    line: int
    offset: np.ndarray | None = None
    channels: tuple[str, ...] = ()
    has_channels_line: bool = False
    end_site: np.ndarray | None = None


def _short(s: str, n: int = 40) -> str:
    return repr(s if len(s) <= n else s[:n] + "...")


def parse_bvh(text: str, path: str = "<string>") -> BvhClip:
    """Parse BVH text. ``path`` only labels error messages and :attr:`BvhClip.path`."""
    lines = [ln.rstrip("\r") for ln in text.split("\n")]
    if lines and lines[-1] == "":  # the newline ending the last line does not start a new one
        lines.pop()
    nlines = len(lines)

    def err(line: int, msg: str) -> BvhError:
        return BvhError(path, line, msg)

    def next_nonblank(i: int) -> int:
        while i < nlines and not lines[i].strip():
            i += 1
        return i

    i = next_nonblank(0)
    if i >= nlines:
        raise err(1, "empty file (expected 'HIERARCHY')")
    if lines[i].strip() != "HIERARCHY":
        raise err(i + 1, f"not a BVH file: expected 'HIERARCHY', got {_short(lines[i].strip())}")
    i += 1

    nodes: list[_Node] = []
    # stack entries: node index, or -1 for an End Site block
    stack: list[int] = []
    pending: tuple[str, int, int] | None = None  # ("joint"|"end", node index or parent, line)
    root_done = False
    in_end_site = False
    end_offset_set = False
    while True:
        if i >= nlines:
            what = f"joint {nodes[stack[-1]].name!r}" if stack and stack[-1] >= 0 else "End Site"
            if not nodes:
                raise err(nlines, "unexpected end of file: no ROOT in HIERARCHY")
            if stack or pending:
                raise err(nlines, f"unexpected end of file inside HIERARCHY ({what} not closed)")
            raise err(nlines, "unexpected end of file: expected 'MOTION'")
        raw = lines[i]
        lineno = i + 1
        i += 1
        tok = raw.split()
        if not tok:
            continue
        if pending is not None and tok != ["{"]:
            kind, _, pline = pending
            label = "End Site" if kind == "end" else f"{kind} {nodes[pending[1]].name!r}"
            raise err(lineno, f"expected '{{' after {label} (line {pline}), got {_short(raw.strip())}")
        kw = tok[0]
        if kw in ("ROOT", "JOINT"):
            if len(tok) == 3 and tok[2] == "{":
                tok = tok[:2]
                opens = True
            else:
                opens = False
            if len(tok) != 2:
                raise err(lineno, f"{kw} needs exactly one name, got {_short(raw.strip())}")
            if kw == "ROOT":
                if root_done or stack:
                    raise err(lineno, "a second ROOT is not supported (one skeleton per file)")
                parent = -1
            else:
                if not stack:
                    raise err(lineno, f"JOINT {tok[1]!r} outside of any ROOT/JOINT block")
                if in_end_site:
                    raise err(lineno, f"JOINT {tok[1]!r} inside an End Site block")
                parent = stack[-1]
            if any(n.name == tok[1] for n in nodes):
                raise err(lineno, f"duplicate joint name {tok[1]!r}")
            nodes.append(_Node(tok[1], parent, lineno))
            pending = ("ROOT" if kw == "ROOT" else "JOINT", len(nodes) - 1, lineno)
            if opens:
                stack.append(pending[1])
                pending = None
        elif kw == "End":
            if len(tok) < 2 or tok[1] != "Site" or len(tok) > 3 or (len(tok) == 3 and tok[2] != "{"):
                raise err(lineno, f"expected 'End Site', got {_short(raw.strip())}")
            if not stack or in_end_site:
                raise err(lineno, "End Site outside of a JOINT block")
            if nodes[stack[-1]].end_site is not None:
                raise err(lineno, f"second End Site in joint {nodes[stack[-1]].name!r}")
            pending = ("end", stack[-1], lineno)
            if len(tok) == 3:
                stack.append(-1)
                in_end_site, end_offset_set, pending = True, False, None
        elif kw == "{":
            if len(tok) != 1 or pending is None:
                raise err(lineno, "unexpected '{'")
            if pending[0] == "end":
                stack.append(-1)
                in_end_site, end_offset_set = True, False
            else:
                stack.append(pending[1])
            pending = None
        elif kw == "}":
            if len(tok) != 1 or not stack:
                raise err(lineno, "unexpected '}'")
            top = stack.pop()
            if top == -1:
                if not end_offset_set:
                    raise err(lineno, "End Site without OFFSET")
                in_end_site = False
            else:
                node = nodes[top]
                if node.offset is None:
                    raise err(lineno, f"joint {node.name!r} (line {node.line}) has no OFFSET")
                if not node.has_channels_line and node.parent < 0:
                    raise err(lineno, f"ROOT {node.name!r} (line {node.line}) has no CHANNELS")
                if not stack:
                    root_done = True
        elif kw == "OFFSET":
            if not stack:
                raise err(lineno, "OFFSET outside of a joint block")
            if len(tok) != 4:
                raise err(lineno, f"OFFSET needs 3 numbers, got {len(tok) - 1}")
            try:
                off = np.array([float(x) for x in tok[1:]])
            except ValueError:
                raise err(lineno, f"OFFSET values are not numbers: {_short(raw.strip())}") from None
            if not np.all(np.isfinite(off)):
                raise err(lineno, f"OFFSET values are not finite: {_short(raw.strip())}")
            if in_end_site:
                if end_offset_set:
                    raise err(lineno, "second OFFSET in End Site")
                nodes[stack[-2]].end_site = off
                end_offset_set = True
            else:
                node = nodes[stack[-1]]
                if node.offset is not None:
                    raise err(lineno, f"second OFFSET in joint {node.name!r}")
                node.offset = off
        elif kw == "CHANNELS":
            if not stack or in_end_site:
                raise err(lineno, "CHANNELS outside of a ROOT/JOINT block")
            node = nodes[stack[-1]]
            if node.has_channels_line:
                raise err(lineno, f"second CHANNELS line in joint {node.name!r}")
            try:
                count = int(tok[1]) if len(tok) > 1 else -1
            except ValueError:
                count = -1
            if count < 0 or count > 6:
                raise err(lineno, f"CHANNELS needs a count 0..6, got {_short(' '.join(tok[1:2]))}")
            names = tok[2:]
            if len(names) != count:
                raise err(
                    lineno,
                    f"CHANNELS declares {count} channels but lists {len(names)} for joint {node.name!r}",
                )
            chans = []
            for c in names:
                cc = _CHANNEL_BY_LOWER.get(c.lower())
                if cc is None:
                    raise err(lineno, f"unknown channel {c!r}; valid: {', '.join(CHANNEL_NAMES)}")
                if cc in chans:
                    raise err(lineno, f"channel {cc} listed twice for joint {node.name!r}")
                chans.append(cc)
            node.channels = tuple(chans)
            node.has_channels_line = True
        elif kw == "MOTION":
            if not root_done:
                raise err(lineno, "MOTION before the HIERARCHY is complete")
            break
        else:
            if root_done:
                raise err(lineno, f"expected 'MOTION' after the hierarchy, got {_short(raw.strip())}")
            raise err(lineno, f"unexpected {_short(kw)} in HIERARCHY; expected one of {_HEADER_KEYWORDS}")

    # ------------------------------------------------------------ MOTION header
    i = next_nonblank(i)
    if i >= nlines:
        raise err(nlines, "unexpected end of file: expected 'Frames:' after MOTION")
    tok = lines[i].split()
    if len(tok) != 2 or tok[0] != "Frames:":
        raise err(i + 1, f"expected 'Frames: <count>', got {_short(lines[i].strip())}")
    try:
        declared = int(tok[1])
    except ValueError:
        raise err(i + 1, f"Frames count is not an integer: {tok[1]!r}") from None
    if declared < 0:
        raise err(i + 1, f"Frames count is negative: {declared}")
    frames_line = i + 1
    i = next_nonblank(i + 1)
    if i >= nlines:
        raise err(nlines, "unexpected end of file: expected 'Frame Time: <seconds>'")
    tok = lines[i].split()
    if len(tok) != 3 or tok[0] != "Frame" or tok[1] != "Time:":
        raise err(i + 1, f"expected 'Frame Time: <seconds>', got {_short(lines[i].strip())}")
    try:
        frame_time = float(tok[2])
    except ValueError:
        raise err(i + 1, f"Frame Time is not a number: {tok[2]!r}") from None
    if not (np.isfinite(frame_time) and frame_time > 0.0):
        raise err(i + 1, f"Frame Time must be a positive number of seconds, got {tok[2]!r}")
    i += 1

    # ------------------------------------------------------------ joints table
    joints: list[BvhJoint] = []
    col = 0
    for n in nodes:
        assert n.offset is not None  # checked when the block closed
        joints.append(BvhJoint(n.name, n.parent, n.offset, n.channels, col, n.end_site, n.line))
        col += len(n.channels)
    n_ch = col

    # ------------------------------------------------------------- motion data
    rows_tok: list[list[str]] = []
    row_lines: list[int] = []
    extra = 0
    for k in range(i, nlines):
        t = lines[k].split()
        if not t:
            continue
        if len(rows_tok) >= declared:
            extra += 1
            continue
        rows_tok.append(t)
        row_lines.append(k + 1)
    n_rows = len(rows_tok)
    values = np.full((n_rows, n_ch), np.nan)
    valid = np.zeros(n_rows, dtype=bool)
    problems: list[str] = []
    good = [r for r in range(n_rows) if len(rows_tok[r]) == n_ch]
    for r in range(n_rows):
        if len(rows_tok[r]) != n_ch and len(problems) < 1:
            problems.append(f"line {row_lines[r]} has {len(rows_tok[r])} values, expected {n_ch}")
    if good:
        try:
            values[good] = np.array([rows_tok[r] for r in good], dtype=np.float64)
        except ValueError:  # some token is not a number: locate row by row
            for r in good:
                try:
                    values[r] = np.array(rows_tok[r], dtype=np.float64)
                except ValueError:
                    values[r] = np.nan
                    if len(problems) < 1:
                        problems.append(f"line {row_lines[r]} has a non-numeric value")
        finite = np.all(np.isfinite(values[good]), axis=1)
        valid[good] = finite
        if not np.all(finite) and not problems:
            problems.append(f"line {row_lines[good[int(np.argmin(finite))]]} has a non-finite value")
    values[~valid] = np.nan
    invalid_lines = tuple(row_lines[r] for r in range(n_rows) if not valid[r])
    if declared > 0 and not np.any(valid):
        if n_rows == 0:
            raise err(frames_line, f"'Frames: {declared}' but the file has no motion lines")
        raise err(row_lines[0], f"all {n_rows} motion lines are invalid ({problems[0] if problems else '?'})")
    return BvhClip(
        path=path,
        joints=tuple(joints),
        frame_time=frame_time,
        values=values,
        valid=valid,
        declared_frames=declared,
        invalid_lines=invalid_lines,
        missing_frames=max(0, declared - n_rows),
        extra_lines=extra,
        frame_lines=np.asarray(row_lines, dtype=np.int64),
    )
