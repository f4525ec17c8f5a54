"""Bad arguments stop at the edge: every value of every ``lta-console`` subcommand (found by
walking :func:`app.cli.build_parser`, so a new subcommand or flag is covered without
editing this file) is checked where argparse parses it.

- Every option and positional takes a :class:`~app.commands.checks.Check`, ``choices``,
  or is a flag (``store_true``), or is in :data:`FREE_TEXT` with its reason.
- Every value a flag's checker lists as bad (``Check.bad``), and a made-up choice, gives
  exit status 2 in-process, a message naming the flag, no traceback, and the command
  never runs.
- ``--help`` of the root, of every subcommand and of every ``train`` step exits 0.
- Each checker accepts its example value and refuses its bad ones.
"""

from __future__ import annotations

import argparse
import os
import signal
import threading

import pytest

from app import cli
from app.commands import checks, specs
from app.commands.checks import Check
from app.commands.serve import StartupInterrupt, startup_guard

#: (command path, dest) of values any text is good for, and why.
FREE_TEXT = {
    ("train card", "commands"): "a command line that made the policy, recorded as written",
    ("train card", "note"): "free text for the model card (default empty)",
}
#: Actions that take no value.
FLAGS = (argparse._StoreTrueAction, argparse._StoreFalseAction, argparse._CountAction, argparse._HelpAction)


def parsers(
    parser: argparse.ArgumentParser | None = None, path: tuple[str, ...] = ()
) -> list[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    """(command path, parser) of the root and every subcommand below it."""
    parser = parser or cli.build_parser()
    out = [(path, parser)]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                out += parsers(sub, (*path, name))
    return out


def value_actions(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    return [a for a in parser._actions if not isinstance(a, (*FLAGS, argparse._SubParsersAction))]


def flag_name(action: argparse.Action) -> str:
    return "/".join(action.option_strings) or str(action.metavar or action.dest)


def test_the_walk_sees_every_subcommand_and_train_step():
    paths = {" ".join(p) for p, _ in parsers()}
    for verb in ("serve", "replay", "walk", "record", "dataset check", "dataset replay", "calibrate"):
        assert verb in paths
    for verb in ("mocap-serve", "robot-sim", "robots", "evaluate"):
        assert verb in paths
    assert {f"train {s}" for s in ("imitate", "clone", "ppo", "export", "card", "curve")} <= paths


def test_every_value_is_checked_where_it_is_parsed():
    unchecked, seen = [], 0
    for path, parser in parsers():
        for a in value_actions(parser):
            seen += 1
            if isinstance(a.type, Check) or a.choices is not None:
                continue
            if (" ".join(path), a.dest) not in FREE_TEXT:
                unchecked.append(f"lta-console {' '.join(path)} {flag_name(a)}")
    assert unchecked == []
    assert seen >= 100  # the walk reached the flags


def test_no_flag_overwrites_the_name_of_its_subcommand():
    """``args.command`` (and ``args.step``...) say which subcommand runs: a flag with the
    same dest would replace it."""
    walk = parsers()
    names = {a.dest for _, p in walk for a in p._actions if isinstance(a, argparse._SubParsersAction)}
    assert {"command", "step", "dataset_command"} <= names
    clashes = [
        f"{' '.join(path)} {flag_name(a)}" for path, p in walk for a in value_actions(p) if a.dest in names
    ]
    assert clashes == []


def _bad_cases() -> list[tuple[list[str], str]]:
    """(argv, the flag its message must name) for every bad value of every checked value."""
    cases = []
    for path, parser in parsers():
        earlier: list[str] = []  # good values of the positionals before this one
        for a in value_actions(parser):
            bads = a.type.bad if isinstance(a.type, Check) else ("no-such-choice",) if a.choices else ()
            fill = a.type.good if isinstance(a.type, Check) else next(iter(a.choices or ("x",)))
            extra = [fill] * (a.nargs - 1) if isinstance(a.nargs, int) else []
            for bad in bads:
                if a.option_strings:
                    cases.append(([*path, a.option_strings[0], bad, *extra], flag_name(a)))
                else:
                    cases.append(([*path, *earlier, bad, *extra], flag_name(a)))
            if not a.option_strings:
                earlier.append(fill)
    return cases


BAD = _bad_cases()


def test_there_are_bad_values_for_every_kind_of_flag():
    assert len(BAD) >= 300
    flags = {f for _, f in BAD}
    for flag in ("--port", "--status-port", "--root", "--rate", "--seed", "--duration", "--connect",
                 "--listen", "--host", "--rerun", "--mocap", "--tcp", "--udp", "--time-scale"):  # fmt: skip
        assert flag in flags, flag


@pytest.fixture
def no_command_runs(monkeypatch):
    """Every subcommand's ``run`` replaced: a value that got through would be recorded."""
    ran: list[argparse.Namespace] = []
    for module in cli.COMMANDS:
        monkeypatch.setattr(module, "run", lambda args: ran.append(args) or 99)
    return ran


@pytest.mark.parametrize("argv, flag", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_a_bad_value_stops_at_its_flag(argv, flag, capsys, no_command_runs):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert f"lta-console {argv[0]}" in err and "error:" in err, err
    assert flag in err, err
    assert "Traceback" not in err
    assert no_command_runs == []


@pytest.mark.parametrize("path", [p for p, _ in parsers()], ids=lambda p: " ".join(p) or "lta-console")
def test_help_of_every_command_exits_0(path, capsys):
    assert cli.main([*path, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: lta-console {' '.join(path)}".rstrip())
    if path[:1] == ("train",) and len(path) == 2:  # each step says what it is for
        from app.commands.train import STEPS

        purpose = {step.NAME: step.HELP for step in STEPS}[path[1]]
        assert " ".join(purpose.split()) in " ".join(out.split())


def test_train_without_a_step_lists_the_steps_and_exits_2(capsys):
    assert cli.main(["train"]) == 2
    err = capsys.readouterr().err
    for step in ("imitate", "clone", "ppo", "export", "card", "curve"):
        assert f"  {step} " in err
    assert cli.main(["train", "nope"]) == 2
    assert "invalid choice: 'nope'" in capsys.readouterr().err


def _all_checks() -> list[tuple[str, Check]]:
    found = {}
    for module in (checks, specs):
        for name, obj in vars(module).items():
            if isinstance(obj, Check):
                found[f"{module.__name__}.{name}"] = obj
    for path, parser in parsers():
        for a in value_actions(parser):
            if isinstance(a.type, Check):
                found.setdefault(f"{' '.join(path)} {flag_name(a)}", a.type)
    return sorted(found.items())


@pytest.mark.parametrize("name, check", _all_checks(), ids=lambda x: x if isinstance(x, str) else "")
def test_each_checker_takes_its_example_and_refuses_its_bad_values(name, check):
    check(check.good)
    assert check.bad, name
    for bad in check.bad:
        with pytest.raises(checks.CheckError):
            check(bad)


@pytest.mark.parametrize(
    "check, text, says",
    [
        (checks.PORT, "99999", "99999: a TCP/UDP port, a whole number 1 to 65535"),
        (checks.PORT_OR_FREE, "0", None),
        (checks.SEED, str(2**32), "a random seed"),
        (checks.DURATION_S, "0", "0: seconds, > 0"),
        (checks.FRACTION, "1.5", "1.5: a fraction, in [0, 1]"),
        (checks.TIME_SCALE, "nan", "nan: robot seconds per wall second, in (0, 1]"),
        (checks.OUTPUT_DIR, "/proc/nope", "/proc/nope: cannot write in /proc"),
        (checks.OUTPUT_FILE, "/proc/nope/r.json", "cannot write in /proc"),
        (checks.EXISTING_FILE, "/nonexistent/x.bvh", "/nonexistent/x.bvh: no such file"),
        (specs.HOST_PORT, "nohostport", "{flag} HOST:PORT: cannot read host and port"),
        (specs.MOCAP, "axis:localhost", "{flag} axis:HOST:PORT: cannot read host and port"),
        (specs.MOCAP, "axis-udp:0", None),  # bound to 127.0.0.1, any free port
        (specs.ZENOH_LISTEN, "tcp/127.0.0.1:0", None),
        (specs.ZENOH_CONNECT, "tcp/127.0.0.1:0", "port 1 to 65535"),
        (specs.ZENOH_CONNECT, "tcp/[::1]:7447", None),
        (specs.HOST, "::", None),
        (specs.BACKEND, "nope", "'nope': choose one of ['mujoco', 'zenoh']"),
        (specs.RERUN, "serve=0", "{flag} 'serve=0': serve=PORT needs a port number"),
    ],
)
def test_checker_messages_name_the_value_and_what_it_should_be(check, text, says):
    if says is None:
        check(text)
        return
    with pytest.raises(checks.CheckError) as e:
        check(text)
    assert says in str(e.value)


def test_a_creatable_path_probes_its_nearest_existing_folder(tmp_path):
    deep = tmp_path / "a" / "b" / "report.json"
    assert checks.OUTPUT_FILE(str(deep)) == deep
    assert checks.OUTPUT_DIR(str(tmp_path / "new")) == tmp_path / "new"
    assert not (tmp_path / "a").exists() and list(tmp_path.iterdir()) == []  # nothing left behind
    (tmp_path / "f").write_text("")
    with pytest.raises(checks.CheckError, match="is a file, not a folder"):
        checks.OUTPUT_FILE(str(tmp_path / "f" / "x.json"))
    with pytest.raises(checks.CheckError, match="a folder; name a file"):
        checks.OUTPUT_FILE(str(tmp_path))


def test_a_thread_that_dies_while_the_servers_start_interrupts_the_start():
    """viser's constructor waits without a timeout for its server thread; if that thread
    fails, the guard interrupts the wait (the semaphore's timeout is only a backstop)."""
    before = signal.getsignal(signal.SIGTERM)
    stop, failures = threading.Event(), []
    ready = threading.Semaphore(0)
    with pytest.raises(StartupInterrupt), startup_guard(stop, failures):
        threading.Thread(target=lambda: 1 / 0, name="server").start()
        ready.acquire(timeout=120)
    assert failures == ["server failed: ZeroDivisionError: division by zero"]
    assert stop.is_set()
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_signal_while_the_servers_start_interrupts_the_start():
    stop, failures = threading.Event(), []
    with pytest.raises(StartupInterrupt), startup_guard(stop, failures):
        os.kill(os.getpid(), signal.SIGINT)
        threading.Semaphore(0).acquire(timeout=120)
    assert stop.is_set() and failures == []
