"""Every command the README and ``docs/`` show runs as written.

The code blocks of ``README.md`` and ``docs/*.md`` are read line by line (a line that
starts with whitespace continues the one before). For each command:

- ``lta-console VERB [STEP] ...`` (also after ``torchrun ... -m app.cli``): the verb and
  its step exist in the CLI's parser, every ``--flag`` on the line is one of that
  (sub)command's options, and ``lta-console VERB [STEP] --help`` exits 0 and prints its
  usage. ``lta-console robots``, short, is run as written. A verb written as alternatives
  (``replay|walk|serve ...``) is checked for each.
- ``python`` with a script under ``bench/`` or ``scripts/``: the script exists and its ``--help``
  (run as a process) exits 0 and lists every ``--flag`` the line uses.
- ``make TARGET``: the Makefile defines the target.

Each check is shown to fire on a line that names a missing verb, flag or target.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from app import cli

REPO = Path(__file__).resolve().parents[1]
_FLAG = re.compile(r"(?<![\w-])(--[a-z][\w-]*)")


def code_lines(text: str) -> list[str]:
    """The commands in a Markdown text's fenced code blocks, continuation lines joined."""
    out: list[str] = []
    fenced = False
    for line in text.splitlines():
        if line.startswith("```"):
            fenced = not fenced
            continue
        if not fenced or not line.strip():
            continue
        if line[0].isspace() and out:
            out[-1] += " " + line.strip()
        else:
            out.append(line.strip())
    return out


def documented() -> list[tuple[str, str]]:
    """(page, command line) for every command line of the README and docs/."""
    pages = [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]
    return [(str(p.relative_to(REPO)), line) for p in pages for line in code_lines(p.read_text())]


def _without_comment(line: str) -> str:
    return re.sub(r"\s#\s.*$", "", line).rstrip(" &")


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _options(parser: argparse.ArgumentParser) -> set[str]:
    return {s for a in parser._actions for s in a.option_strings}


def cli_paths(line: str) -> list[tuple[list[str], str]]:
    """(verb path, the rest of the line) of an ``lta-console`` command, one per alternative."""
    words = _without_comment(line).split()
    if words[0] == "torchrun":
        words = ["lta-console", *words[words.index("app.cli") + 1 :]]
    verbs = words[1].split("|") if len(words) > 1 else [""]
    out = []
    for verb in verbs:
        path, rest = [verb], words[2:]
        if rest and not rest[0].startswith(("-", "[")):
            path.append(rest[0])
        out.append((path, " ".join(rest)))
    return out


def cli_problems(line: str, root: argparse.ArgumentParser) -> list[str]:
    """What in an ``lta-console`` line the CLI does not have; the verb paths it names."""
    bad = []
    for path, rest in cli_paths(line):
        parser = root
        named: list[str] = []
        for i, word in enumerate(path):
            subs = _subparsers(parser)
            if word in subs:
                parser = subs[word]
                named.append(word)
            elif i == 0 or subs:
                bad.append(f"no verb {' '.join(path[: i + 1])!r}")
                break
        else:
            opts = _options(parser)
            bad += [f"{' '.join(named)}: no flag {f}" for f in _FLAG.findall(rest) if f not in opts]
    return bad


def _run_cli(argv: list[str]) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        try:
            code = cli.main(argv)
        except SystemExit as e:
            code = e.code if isinstance(e.code, int) else 1
    return code, out.getvalue()


def _cli_lines() -> list[tuple[str, str]]:
    return [(p, s) for p, s in documented() if s.startswith(("lta-console ", "torchrun "))]


def test_the_docs_show_commands_of_every_kind():
    lines = [s for _, s in documented()]
    assert sum(s.startswith("lta-console ") for s in lines) >= 30  # 35 when written
    assert any(s.startswith("python bench/") for s in lines)
    assert any(s.startswith("make ") for s in lines)


def test_every_documented_lta_console_command_names_real_verbs_and_flags():
    root = cli.build_parser()
    bad = [f"{page}: {line}\n    {p}" for page, line in _cli_lines() for p in cli_problems(line, root)]
    assert bad == []


def _parser_path(path: list[str], root: argparse.ArgumentParser) -> tuple[str, ...]:
    """The words of ``path`` that name (sub)commands: a positional argument is dropped."""
    out, parser = [], root
    for word in path:
        subs = _subparsers(parser)
        if word not in subs:
            break
        out.append(word)
        parser = subs[word]
    return tuple(out)


def test_every_documented_verb_answers_help():
    root = cli.build_parser()
    paths = {_parser_path(p, root) for _, line in _cli_lines() for p, _ in cli_paths(line)}
    assert len(paths) >= 12
    for path in sorted(paths):
        code, text = _run_cli([*path, "--help"])
        assert code == 0 and "usage: lta-console" in text, (path, text[-500:])


def test_the_short_documented_command_runs_as_written():
    (line,) = {s for _, s in documented() if _without_comment(s) == "lta-console robots"}
    code, text = _run_cli(shlex.split(_without_comment(line))[1:])
    assert code == 0 and "b1_z1" in text and "(default)" in text


def test_every_documented_script_exists_and_knows_its_flags():
    scripts: dict[str, set[str]] = {}
    for _, line in documented():
        words = _without_comment(line).split()
        if words[0] == "python" and words[1].startswith(("bench/", "scripts/")):
            scripts.setdefault(words[1], set()).update(_FLAG.findall(" ".join(words[2:])))
    assert len(scripts) >= 10
    for script, flags in sorted(scripts.items()):
        assert (REPO / script).is_file(), script
        r = subprocess.run(
            [sys.executable, script, "--help"], cwd=REPO, capture_output=True, text=True, timeout=300
        )
        assert r.returncode == 0, (script, r.stderr[-800:])
        assert not [f for f in flags if f not in r.stdout], (script, flags, r.stdout)


def test_every_documented_make_target_exists():
    targets = set(re.findall(r"^([\w-]+):", (REPO / "Makefile").read_text(), re.M))
    used = {_without_comment(s).split()[1] for _, s in documented() if s.startswith("make ")}
    assert used and used <= targets, used - targets


@pytest.mark.parametrize(
    ("line", "expected"),
    [
        ("lta-console replay CLIP.bvh --no-such-flag", "replay: no flag --no-such-flag"),
        ("lta-console fly --high", "no verb 'fly'"),
        ("lta-console train teleport --out X", "no verb 'train teleport'"),
        ("lta-console replay|hover ... --rerun save=X.rrd", "no verb 'hover'"),
        ("lta-console dataset check DIR --deep   # a comment --ignored", "dataset check: no flag --deep"),
    ],
)
def test_a_command_the_cli_lacks_is_reported(line, expected):
    assert expected in cli_problems(line, cli.build_parser())


def test_continuation_lines_belong_to_their_command():
    text = "```\nlta-console walk [--gait G]\n        [--seed N]\nmake test\n```\nprose --not-a-flag\n"
    assert code_lines(text) == ["lta-console walk [--gait G] [--seed N]", "make test"]
