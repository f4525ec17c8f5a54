"""The CLI's value checkers: argparse ``type=`` callables that refuse a bad value where it
is parsed, so ``lta-console X --flag BAD`` ends with ``lta-console X: error: --flag BAD:
why`` and exit status 2, before any work starts.

Each checker is a :class:`Check`: it turns the text into the value the command reads (a
number, a :class:`~pathlib.Path`, the text itself) or raises :class:`CheckError`, and
lists in ``bad`` a few values it refuses (``tests/app/commands`` feeds them to every flag
that uses it). Numbers: :func:`integer` and :func:`number` (finite, within bounds) and the
common ones below (:data:`PORT`, :data:`SEED`, :data:`DURATION_S`...). Paths:
:func:`existing_file`, :func:`existing_dir`, :func:`output_file`, :func:`output_dir` (its
nearest existing folder must take a new file: ``/proc/nope`` is refused). Address-like
values (Zenoh endpoints, ``--mocap``, ``--rerun``) are in :mod:`app.commands.specs`.

:class:`CliParser` is the ``ArgumentParser`` of ``lta-console`` and its sub-commands: it
puts the flag in front of a checker's message.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from lta_control.errors import LtaError


class CheckError(LtaError, argparse.ArgumentTypeError):
    """A value a checker refuses. The message follows the flag's name (``--port`` +
    ``"99999: a TCP port..."``), or holds ``{flag}`` where the name goes."""

    def for_flag(self, flag: str) -> str:
        text = str(self)
        return text.replace("{flag}", flag) if "{flag}" in text else f"{flag} {text}"


class Check:
    """An argparse ``type=``: ``check(text)`` is the parsed value or a CheckError.

    name: what the value is (argparse's metavar-like label, and ``repr``). bad: values
    it refuses. good: one value it accepts (a test fills the other values of a flag that
    takes several with it)."""

    def __init__(self, name: str, parse: Callable[[str], Any], bad: Sequence[str], good: str) -> None:
        self.__name__ = name
        self._parse = parse
        self.bad = tuple(bad)
        self.good = good

    def __call__(self, text: str) -> Any:
        return self._parse(text)

    def __repr__(self) -> str:
        return f"Check({self.__name__})"


class CliParser(argparse.ArgumentParser):
    """``ArgumentParser`` whose :class:`Check` errors read ``--flag VALUE: why``."""

    def _get_value(self, action: argparse.Action, arg_string: str) -> Any:
        if isinstance(action.type, Check):
            try:
                return action.type(arg_string)
            except CheckError as exc:
                flag = "/".join(action.option_strings) or action.metavar or action.dest
                raise argparse.ArgumentError(None, exc.for_flag(str(flag))) from None
        return super()._get_value(action, arg_string)


# -- numbers -----------------------------------------------------------------------


def integer(lo: int, hi: int | None, what: str) -> Check:
    """A whole number in ``lo..hi`` (``hi`` None: no upper bound)."""
    span = f"{lo} to {hi}" if hi is not None else f">= {lo}"

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise CheckError(f"{text!r}: {what}, a whole number {span}") from None
        if v < lo or (hi is not None and v > hi):
            raise CheckError(f"{text}: {what}, a whole number {span}")
        return v

    bad = [str(lo - 1), "1.5", "x"] + ([str(hi + 1)] if hi is not None else [])
    return Check(what, parse, bad, str(lo))


def number(
    lo: float | None = None, hi: float | None = None, what: str = "a number", *, open_lo: bool = False
) -> Check:
    """A finite float in ``[lo, hi]`` (``(lo, hi]`` with ``open_lo``; None: unbounded)."""
    if lo is not None and hi is not None:
        span = f"in {'(' if open_lo else '['}{lo:g}, {hi:g}]"
    elif lo is not None:
        span = f"{'>' if open_lo else '>='} {lo:g}"
    else:
        span = "finite"

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise CheckError(f"{text!r}: {what}, a number {span}") from None
        below = lo is not None and (v <= lo if open_lo else v < lo)
        if not math.isfinite(v) or below or (hi is not None and v > hi):
            raise CheckError(f"{text}: {what}, {span}")
        return v

    bad = ["nan", "inf", "x"]
    if lo is not None:
        bad.append(f"{lo:g}" if open_lo else f"{lo - 1:g}")
    if hi is not None:
        bad.append(f"{hi + 1:g}")
    good = f"{hi:g}" if hi is not None else f"{(lo or 0) + 1:g}"
    return Check(what, parse, bad, good)


PORT = integer(1, 65535, "a TCP/UDP port")
PORT_OR_FREE = integer(0, 65535, "a TCP/UDP port (0: any free one, printed)")
SEED = integer(0, 2**32 - 1, "a random seed")
COUNT = integer(1, None, "a count")
INDEX = integer(0, None, "an index")
POSITIVE = number(0.0, what="a positive number", open_lo=True)
NON_NEGATIVE = number(0.0, what="a number")
FINITE = number(what="a number")
DURATION_S = number(0.0, what="seconds", open_lo=True)
MILLISECONDS = number(0.0, what="milliseconds", open_lo=True)
RATE_HZ = number(0.0, 100_000.0, "a rate in Hz", open_lo=True)
SPEED = number(0.0, 1000.0, "a speed factor", open_lo=True)
FRACTION = number(0.0, 1.0, "a fraction")
TIME_SCALE = number(0.0, 1.0, "robot seconds per wall second", open_lo=True)
STD = number(0.0, 2.0, "an action std, normalised units", open_lo=True)


def _fps(text: str) -> int:
    from app.dataset.layout import MAX_FPS

    return integer(1, MAX_FPS, "frames per second (the loop runs at 500 Hz)")(text)


FPS = Check("frames per second", _fps, ("0", "501", "29.97", "x"), "30")


def _text(text: str) -> str:
    if not text.strip():
        raise CheckError(f"{text!r}: give some text")
    return text


TEXT = Check("text", _text, ("", "  "), "text")


# -- paths -------------------------------------------------------------------------


def _nonempty(text: str) -> Path:
    if not text:
        raise CheckError("'': an empty path")
    return Path(text)


def _write_problem(folder: Path) -> str | None:
    """Why no file can be made in the existing folder ``folder`` (None: one can). A file
    is made and removed: permissions alone say yes to root even on ``/proc``."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".lta-console-", dir=folder)
    except OSError as exc:
        return f"cannot write in {folder} ({exc.strerror or exc})"
    os.close(fd)
    os.unlink(probe)
    return None


def _creatable(path: Path, text: str) -> None:
    """A missing ``path``: its nearest existing ancestor must be a folder that takes files."""
    anc = path.absolute().parent
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise CheckError(f"{text}: {anc} is a file, not a folder")
    why = _write_problem(anc)
    if why is not None:
        raise CheckError(f"{text}: {why}")


def existing_file(kind: type = Path) -> Check:
    """A file that exists (``kind``: Path or str, what the command reads)."""

    def parse(text: str) -> Any:
        p = _nonempty(text)
        if p.is_dir():
            raise CheckError(f"{text}: a folder, not a file")
        if not p.is_file():
            raise CheckError(f"{text}: no such file")
        if not os.access(p, os.R_OK):
            raise CheckError(f"{text}: not readable")
        return kind(text)

    return Check("an existing file", parse, ("/nonexistent/lta-console.file", "/"), __file__)


def existing_dir(kind: type = Path) -> Check:
    """A folder that exists."""

    def parse(text: str) -> Any:
        p = _nonempty(text)
        if not p.exists():
            raise CheckError(f"{text}: no such folder")
        if not p.is_dir():
            raise CheckError(f"{text}: not a folder")
        return kind(text)

    return Check("an existing folder", parse, ("/nonexistent/lta-console.dir", "/dev/null"),
                 str(Path(__file__).parent))  # fmt: skip


def output_file(kind: type = Path, suffix: str | None = None) -> Check:
    """A file to write: an existing writable file, or one that can be created (missing
    folders included). ``suffix``: the extension it must have (``.png``)."""

    def parse(text: str) -> Any:
        p = _nonempty(text)
        if suffix is not None and p.suffix.lower() != suffix:
            raise CheckError(f"{text}: name a {suffix} file")
        if p.is_dir():
            raise CheckError(f"{text}: a folder; name a file")
        if p.exists():
            if not os.access(p, os.W_OK):
                raise CheckError(f"{text}: not writable")
        else:
            _creatable(p, text)
        return kind(text)

    return Check("a file to write", parse, ("/proc/nope/out" + (suffix or ".json"), "/"),
                 "out/lta-console" + (suffix or ".json"))  # fmt: skip


def output_dir(kind: type = Path) -> Check:
    """A folder to write in: an existing one that takes files, or one that can be made."""

    def parse(text: str) -> Any:
        p = _nonempty(text)
        if p.exists():
            if not p.is_dir():
                raise CheckError(f"{text}: a file, not a folder")
            why = _write_problem(p)
            if why is not None:
                raise CheckError(f"{text}: {why}")
        else:
            _creatable(p, text)
        return kind(text)

    return Check("a folder to write in", parse, ("/proc/nope", "/dev/null"), "out/lta-console")


EXISTING_FILE = existing_file()
EXISTING_DIR = existing_dir()
OUTPUT_FILE = output_file()
OUTPUT_DIR = output_dir()
