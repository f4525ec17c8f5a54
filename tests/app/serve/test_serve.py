"""``lta-console serve`` as a process, without a browser: lifecycle, input modes, the
control process and its real-time structure. State is read from the status endpoint.

How fast it exits, how close to 500 Hz it runs and how often it misses a deadline are
measured in ``bench/serve_loop.py`` and ``bench/serve_guard.py``, not asserted here.
"""

from __future__ import annotations

import os
import signal
import socket
import time
from pathlib import Path

import numpy as np
import pytest
from serve_helpers import CLIP, PATIENCE, REPO, Served, free_port, run_cli, wait_until


def test_standing_robot_has_its_centre_of_pressure_inside_the_feet():
    s = Served()
    st = s.ticks_after(500, "500 ticks")
    feet = np.array([st["feet"][k][:2] for k in ("FL", "FR", "RL", "RR")])
    cop = np.array(st["cop"])
    assert np.all(cop > feet.min(axis=0)) and np.all(cop < feet.max(axis=0)), (cop, feet)
    assert np.linalg.norm(cop - np.array(st["com"][:2])) < 0.05
    assert st["loop_hz"] > 0.0 and "real-time off" in st["scheduling"]


def _bind(port: int) -> None:
    """Listen on ``port`` as a restarted server would (SO_REUSEADDR passes TIME_WAIT, not a
    listener): raises OSError while something still listens there."""
    with socket.socket() as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(("127.0.0.1", port))
        sock.listen()


def test_sigint_exits_zero_and_frees_the_port():
    s = Served()
    s.ticks_after(10, "the loop to run")
    for port in (s.port, s.status_port):  # taken while it runs: so "freed" below means something
        with pytest.raises(OSError):
            _bind(port)
    s.proc.send_signal(signal.SIGINT)
    rc = s.proc.wait(PATIENCE)
    assert rc == 0, "".join(s.lines)
    for port in (s.port, s.status_port):
        _bind(port)  # raises if something still listens


def test_remote_bind_warns_and_generates_a_token():
    p = run_cli("serve", "--no-realtime", "--host", "0.0.0.0", "--duration", "1",
                "--port", str(free_port()), "--status-port", str(free_port()))  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert "WARNING" in p.stderr and "view-only until they enter the token: " in p.stderr
    assert len(p.stderr.split("token: ")[1].split()[0]) >= 8


def test_replay_mode_drives_the_robot_through_the_clip():
    s = Served("--mocap", f"replay:{CLIP}")
    st = wait_until(lambda: (x := s.state())["strategy"] == "TS1a" and x, "the clip's TS1a")
    assert st["replay_t"] > 1.0 and not st["estop"]


def test_unknown_backend_is_refused_naming_the_choices():
    p = run_cli("serve", "--no-realtime", "--backend", "nope", "--port", str(free_port()))
    assert p.returncode == 2, p.stdout + p.stderr
    assert "--backend 'nope': choose one of ['mujoco', 'zenoh']" in p.stderr and "Traceback" not in p.stderr


def test_broken_replay_file_is_refused_with_file_and_line(tmp_path):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    p = run_cli("serve", "--mocap", f"replay:{bad}", "--port", str(free_port()))
    assert p.returncode == 2, p.stdout + p.stderr
    assert f"{bad}:4" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr


def _children(pid: int) -> list[int]:
    out: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        out += [int(c) for c in (task / "children").read_text().split()]
    return out


def _cmdline(pid: int) -> str:
    return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()


def _control_and_filler(serve_pid: int) -> tuple[int, list[int]]:
    loops = [k for k in _children(serve_pid) if "spawn_main" in _cmdline(k)]
    assert len(loops) == 1, [_cmdline(k) for k in _children(serve_pid)]
    return loops[0], [k for k in _children(loops[0]) if "app.serve.idle_filler" in _cmdline(k)]


def test_control_process_exits_when_the_console_process_is_killed():
    """No orphaned loop: SIGKILL the parent, its control process must stop (and its filler)."""
    s = Served(realtime=True)
    kids = _children(s.proc.pid)
    _, fillers = _control_and_filler(s.proc.pid)
    s.proc.kill()
    s.proc.wait(PATIENCE)
    gone = kids + fillers
    wait_until(lambda: not any(Path(f"/proc/{k}").exists() for k in gone), "the control process to exit")


def test_realtime_loop_owns_a_cpu_with_its_filler_and_the_default_shares_all():
    """Real-time (the ``serve`` default): the loop is pinned to one CPU, the SCHED_IDLE
    filler beside it on that CPU; ``--no-realtime``: neither pinned nor filled."""
    if len(os.sched_getaffinity(0)) < 2:  # one CPU: nothing to pin, no filler
        s = Served(realtime=True)
        assert _control_and_filler(s.proc.pid)[1] == []
        return
    s = Served(realtime=True)
    try:
        loop, fillers = _control_and_filler(s.proc.pid)
        loop_cpus = os.sched_getaffinity(loop)
        assert len(loop_cpus) == 1 and len(fillers) == 1, (loop_cpus, fillers)
        assert os.sched_getaffinity(fillers[0]) == loop_cpus  # pinned by its spawner
        wait_until(lambda: os.sched_getscheduler(fillers[0]) == os.SCHED_IDLE, "SCHED_IDLE")
        assert "idle filler" in s.state()["scheduling"]  # the status says how the loop runs
        assert os.sched_getscheduler(loop) == os.SCHED_FIFO
    finally:
        s.close()
    assert s.proc.returncode == 0
    wait_until(lambda: not any(Path(f"/proc/{k}").exists() for k in fillers), "the filler to exit")
    plain = Served()
    loop, fillers = _control_and_filler(plain.proc.pid)
    assert fillers == [] and os.sched_getaffinity(loop) == os.sched_getaffinity(0)
    assert os.sched_getscheduler(loop) == os.SCHED_OTHER


def test_a_stalled_loop_reports_its_missed_periods():
    """A loop stopped for 0.15 s (SIGSTOP, as a host that takes the vCPU would) shows the
    stall in the status: every 2 ms period it swallowed counts as missed (skipped, not
    caught up), and the tick it hit ended > 0.1 s past its deadline. A slower host only
    adds misses, so the lower bounds hold anywhere."""
    s = Served()
    loop, _ = _control_and_filler(s.proc.pid)
    before = s.state()
    os.kill(loop, signal.SIGSTOP)
    try:
        time.sleep(0.15)  # the stimulus: a 150 ms stall of the loop process
    finally:
        os.kill(loop, signal.SIGCONT)
    # the timing figures are refreshed once per 500 ticks
    after = s.ticks_after(1000, "1000 more ticks")
    assert after["deadline_misses"] - before["deadline_misses"] >= 60, (before, after["deadline_misses"])
    assert after["timing"]["skipped_periods"] >= 60
    # wherever in the tick the stop fell (its work, its rest, its book-keeping); the last
    # 64 misses may no longer hold it on a busy host (the loop sleeps, and misses more)
    assert after["timing"]["over_us_max"] > 100_000, after["timing"]


def test_live_suit_stream_drives_the_robot_and_a_stalled_or_dropped_stream_holds_it():
    """``--mocap axis:HOST:PORT``: a recording streamed like Axis Neuron's BVH broadcast over
    a real TCP socket drives the service; when the stream stalls the robot holds (TS0), and a
    dropped connection is shown and retried."""
    from axis_server import AxisServer

    server = AxisServer(CLIP, frames=350, gated=True)  # 7 s at 50 Hz
    s = Served("--mocap", f"axis:127.0.0.1:{server.port}")
    try:
        # The stream starts once the loop ticks and the client is connected: on a loaded
        # host the service's start-up could otherwise eat the clip's TS1a.
        wait_until(lambda: (x := s.state())["ticks"] > 0 and x["live"]["state"] == "connected", "connected")
        server.start.set()
        st = wait_until(lambda: (x := s.state())["strategy"] == "TS1a" and x, "the streamed TS1a")
        assert st["mocap_source"] == "live" and st["live"]["state"] == "connected"
        assert st["live"]["frames"] > 100 and st["live"]["invalid_frames"] == 0
        wait_until(server.done.is_set, "the end of the stream")
        # connected but silent: the frames go stale and the controller holds the robot
        st = wait_until(lambda: (x := s.state())["strategy"] == "TS0" and x, "TS0 on a stalled stream")
        # (TS0 once no frame came for the stream timeout, 0.1 s)
        assert st["live"]["state"] == "connected" and st["mocap_age_s"] > 0.09
        server.release.set()  # the Axis software goes away
        st = wait_until(lambda: (x := s.state())["live"]["state"] != "connected" and x, "the drop")
        assert st["strategy"] == "TS0" and not st["estop"]
    finally:
        server.release.set()


def test_bad_live_address_or_template_is_refused_clearly():
    p = run_cli("serve", "--mocap", "axis:localhost", "--port", str(free_port()))
    assert p.returncode == 2, p.stdout + p.stderr
    assert "axis:HOST:PORT" in p.stderr and "Traceback" not in p.stderr
    hand_only = REPO.parent / "shared" / "mocap" / "manipnet_teapot3_rightHand.bvh"  # no hips
    p = run_cli("serve", "--mocap", "axis:127.0.0.1:7001", "--mocap-template", str(hand_only),
                "--port", str(free_port()))  # fmt: skip
    assert p.returncode == 2, p.stdout + p.stderr
    assert f"mocap template {hand_only}" in p.stderr and "Traceback" not in p.stderr
