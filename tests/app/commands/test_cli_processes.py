"""The CLI's edge as a process: a bad value or a port already taken ends ``lta-console``
with exit status 2 and one line naming the flag, never a traceback or a hang (each run
has a timeout); a console stopped by SIGTERM once it is up exits 0."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
#: Generous: a busy 2-core host is slow, not wrong. Only a hang reaches it.
PATIENCE = 300


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "app.cli", *args], cwd=REPO, capture_output=True,
                          text=True, timeout=PATIENCE)  # fmt: skip


@pytest.fixture
def taken_port():
    """A loopback port this test listens on (so nothing else can)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        yield s.getsockname()[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _refused(p: subprocess.CompletedProcess, says: str) -> None:
    assert p.returncode == 2, p.stdout + p.stderr
    assert says in p.stderr, p.stderr
    assert "Traceback" not in p.stderr + p.stdout


def test_serve_port_99999_is_refused_at_parse_time():
    # before: viser's OverflowError traceback from its server thread, then a hang that
    # ignored SIGINT and SIGTERM
    _refused(cli("serve", "--port", "99999"), "lta-console serve: error: --port 99999: a TCP/UDP port")


def test_record_root_under_proc_is_refused():
    p = cli("record", "--mocap", "virtual", "--task", "t", "--episode-time-s", "1", "--root", "/proc/nope")
    _refused(p, "--root /proc/nope: cannot write in /proc")


def test_serve_on_a_taken_port_is_refused_before_it_starts(taken_port):
    p = cli("serve", "--no-realtime", "--port", str(taken_port), "--status-port", str(free_port()))
    _refused(p, f"--port {taken_port}: cannot listen on 127.0.0.1:{taken_port}")
    assert "console at" not in p.stdout


def test_serve_on_a_taken_status_port_is_refused_before_it_starts(taken_port):
    p = cli("serve", "--no-realtime", "--port", str(free_port()), "--status-port", str(taken_port))
    _refused(p, f"--status-port {taken_port}: cannot listen")


def test_serve_with_a_port_from_its_config_names_where_it_came_from(tmp_path):
    (tmp_path / "serve.toml").write_text("port = 70000\n")
    p = cli("serve", "--config", str(tmp_path / "serve.toml"))
    _refused(p, f"--port (from --config {tmp_path / 'serve.toml'}) 70000: a TCP port, 1 to 65535")


def test_mocap_serve_and_robot_sim_on_a_taken_port_are_refused(taken_port):
    clip = REPO / "recordings" / "sample_all_strategies.bvh"
    _refused(cli("mocap-serve", str(clip), "--tcp", str(taken_port)), f"--tcp {taken_port}: cannot listen")
    p = cli("robot-sim", "--listen", f"tcp/127.0.0.1:{free_port()}", "--status-port", str(taken_port))
    _refused(p, f"--status-port {taken_port}: cannot listen")


def test_a_started_console_stops_on_sigterm():
    p = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "serve", "--no-realtime", "--port", str(free_port()),
         "--status-port", str(free_port())],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert p.stdout is not None
        lines = []
        for line in p.stdout:  # until the console says it is up
            lines.append(line)
            if "Ctrl-C to stop" in line:
                break
        assert lines and "Ctrl-C to stop" in lines[-1], "".join(lines) + p.stderr.read()
        p.send_signal(signal.SIGTERM)
        out, err = p.communicate(timeout=PATIENCE)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, err
    assert "lta-console: stopped" in out and "Traceback" not in err
