"""The robot over Zenoh, between real processes on loopback: ``lta-console robot-sim``
(MuJoCo in real time behind Zenoh) and consoles (``ZenohBackend``, ``replay --backend
zenoh``). Watchdogs, rejected messages, joint-name checks and single-controller
arbitration. Nothing here asserts on wall-clock time: waits poll a condition
(``serve_helpers.wait_until``); the watchdog's timing, on an injected clock, is tested in
test_robot_link_watchdog.py, and how fast a real host's robot damps after a kill is
measured in ``bench/zenoh_rtt.py``."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest
from robot_sim_helpers import RobotSim
from serve_helpers import CLIP, REPO, free_port, run_cli, wait_until

from app.backends import wire
from app.backends.options import BackendOptions
from app.backends.zenoh_backend import RobotLinkError, ZenohBackend
from app.backends.zenoh_session import open_session
from app.loop.clocks import PacedClock
from app.loop.link_guard import LinkGuard
from app.loop.runner import ControlLoop
from app.robot.robot_sim import home_configuration
from lta_control.types import JointCommand, MeasuredState
from robots import registry

DESC = registry.get("b1_z1")


class _Stand:
    """The simplest controller: the home pose with the description's gains."""

    def __init__(self) -> None:
        n = len(DESC.joints)
        q = home_configuration(DESC)[7:]
        gains = np.array([j.kp for j in DESC.joints]), np.array([j.kd for j in DESC.joints])
        self.cmd = JointCommand(q, np.zeros(n), np.zeros(n), *gains)

    def step(self, t: float, state: MeasuredState, command: object) -> JointCommand:
        return self.cmd


def _backend(robot: RobotSim, **kw) -> ZenohBackend:
    b = ZenohBackend(DESC, home_configuration(DESC), BackendOptions(connect=(robot.endpoint,), **kw))
    b.connect()
    return b


def test_the_sample_clip_over_zenoh_visits_the_same_strategies_with_comparable_errors(
    tmp_path, b1_sample_replay
):
    """Watchdogs relaxed here (robot 1 s, console 300 ms): this test is about tracking
    over the link, and a 2-core host shared with other work stalls a process past 50 ms
    now and then (the watchdogs themselves are tested below). At 300 ms on the robot, a
    fresh-clone suite once ended with the robot in damping: a trip in the last few hundred
    ms is not re-engaged before the replay releases control, and a release leaves damping
    as it is (deliberately: only the guard's re-engage or an operator leaves it).

    The robot runs at half real time (``--time-scale 0.5``) and the console adopts that from
    INFO: on a 2-core host as slow as CI's can be, the console's tick over the link takes
    2.2-2.3 ms (median) against the 2 ms period, and a console that misses its deadlines
    drops ticks while the robot's physics goes on. Once such a run fell in TS4's crawl, and
    once it carried set-points past the limits; at half speed each tick has 4 ms of wall
    time. (A real robot runs at 1; nothing else about the link changes.)"""
    robot = RobotSim("--watchdog-ms", "1000", "--time-scale", "0.5")
    zr = tmp_path / "zenoh.json"
    p = run_cli("replay", str(CLIP), "--backend", "zenoh", "--connect", robot.endpoint, "--stale-ms", "300",
                "--report", str(zr))  # fmt: skip
    assert p.returncode == 0, p.stderr
    robot_state = robot.state()
    z, m = json.loads(zr.read_text()), b1_sample_replay[0]  # m: the same clip in MuJoCo, in process
    assert [s["name"] for s in z["strategies"]] == [s["name"] for s in m["strategies"]]
    assert not z["fell"] and not m["fell"] and z["joint_limit_violations"] == 0
    # comparable: the same tracking within a few mm (a real-time robot, sampled 2 ms apart)
    assert z["ee_tracking_error_mm"]["median"] < m["ee_tracking_error_mm"]["median"] + 2.0
    assert z["com_margin_mm"]["min"] > 0.5 * m["com_margin_mm"]["min"]
    link = z["link"]
    assert link["holds_control"] and link["rtt_ms"]["n"] > 1000 and link["rejected"]["malformed"] == 0
    assert z["paced"]["ticks"] == round(z["sim_time_s"] / 0.002)
    assert z["paced"]["time_scale"] == 0.5 == robot_state["time_scale"]  # adopted from INFO
    assert len(z["paced"]["gc_collections"]) == 3  # counted inside the frozen heap (app.loop.heap)
    # the robot applied the commands (and ended holding: the replay released control)
    assert robot_state["commands"] > 0.9 * z["paced"]["ticks"] and robot_state["mode"] == "hold", robot_state
    assert robot_state["holder"] is None


def test_killing_the_controller_damps_the_robot_and_frees_control():
    robot = RobotSim()
    ctl = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "replay", str(CLIP), "--backend", "zenoh", "--connect",
         robot.endpoint, "--duration", "60"],
        cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        s0 = wait_until(lambda: (s := robot.state())["mode"] == "run" and s["commands"] > 200 and s, "runs")
        ctl.send_signal(signal.SIGKILL)
        ctl.wait(30)
        s = wait_until(
            lambda: (
                (s := robot.state())["mode"] == "damping" and s["watchdog_trips"] > s0["watchdog_trips"] and s
            ),
            "the robot damps",
        )
    finally:
        ctl.kill()
    assert s["last_trip_reason"] in ("watchdog", "holder_lost")  # the trip after the kill
    assert s["last_trip_reaction_ms"] is not None  # timed from the killed console's last command
    assert wait_until(lambda: robot.state()["holder"] is None, "control is free again") is True


def test_stopping_the_robot_holds_the_controller_then_both_recover():
    robot = RobotSim()
    backend = _backend(robot)
    guard = LinkGuard(_Stand(), backend, stale_s=0.1)
    clock = PacedClock(0.002, 0.0, 1.0, spin=False)
    loop = ControlLoop(backend, guard, lambda t: None, clock)
    th = threading.Thread(target=loop.run, daemon=True)
    th.start()
    try:
        wait_until(lambda: robot.state()["mode"] == "run", "the robot runs")
        robot.proc.send_signal(signal.SIGSTOP)
        wait_until(lambda: guard.alarms.alarm is not None, "the console raises its stale-state alarm")
        held = guard.alarms.held_ticks
        wait_until(lambda: guard.alarms.held_ticks > held + 10, "the console holds")
        robot.proc.send_signal(signal.SIGCONT)
        s = wait_until(
            lambda: guard.alarms.alarm is None and (s := robot.state())["mode"] == "run" and s,
            "the link and the robot recover",
        )
    finally:
        robot.proc.send_signal(signal.SIGCONT)
        clock.stop()
        th.join(30)
        backend.close()
    assert guard.alarms.stale_events >= 1 and guard.alarms.longest_stale_ms > 100.0
    # a watchdog trip on the robot (its loop saw the old command first) was re-engaged
    assert guard.alarms.reengages >= s["watchdog_trips"]
    assert s["holder"] is not None


def test_mismatched_joint_names_refuse_to_start_with_a_clear_message():
    robot = RobotSim("--robot-id", "b1_z1", robot="anymal_kinova")
    p = run_cli("replay", str(CLIP), "--backend", "zenoh", "--connect", robot.endpoint, "--duration", "1")
    assert p.returncode == 2
    assert "disagree with the b1_z1 description" in p.stderr and "Refusing to start" in p.stderr
    assert robot.state()["commands"] == 0


def test_corrupted_duplicated_and_replayed_messages_are_dropped_and_counted_on_both_sides():
    robot = RobotSim()
    console_ep = f"tcp/127.0.0.1:{free_port()}"
    backend = _backend(robot, listen=(console_ep,))
    # one forger per end, each with a single path to it (so every count is exact)
    raw = open_session(BackendOptions(connect=(robot.endpoint,)))
    raw_console = open_session(BackendOptions(connect=(console_ep,)))
    try:
        n = backend.n
        enc = wire.CommandEncoder(n, backend.session_id)  # as if the holder sent them
        cmd = _Stand().cmd
        pub = raw.declare_publisher(backend.keys.cmd)
        # a put before this session knows of the subscriber goes nowhere
        wait_until(lambda: pub.matching_status, "the forger sees the robot's command subscriber")
        enc.seq = 99
        good = enc.encode(cmd, 0.0)  # seq 100
        enc.seq = 89
        late = enc.encode(cmd, 0.0)  # seq 90: overtaken
        enc.seq = 4
        old = enc.encode(cmd, 0.0)  # seq 5: a replay
        bad = bytearray(good)
        bad[40] ^= 0x10
        stranger = wire.CommandEncoder(n, backend.session_id ^ 1).encode(cmd, 0.0)
        for msg in (good, good, late, old, bytes(bad), b"junk", stranger):
            pub.put(msg)
        r = wait_until(
            lambda: (s := robot.state())["rejected"]["malformed"] >= 2 and s["not_holder"] >= 1 and s,
            "the robot counts what it dropped",
        )
        assert r["rejected"] == {"stale": 1, "duplicate": 1, "out_of_order": 1, "malformed": 2}
        assert r["commands"] == 1  # only seq 100 was applied
        # the console's side: a forged state stream under the robot's session
        spub = raw_console.declare_publisher(backend.keys.state)
        wait_until(lambda: spub.matching_status, "the forger sees the console's state subscriber")
        wait_until(lambda: backend.states > 200, "the robot's own sequence is past 200")
        sm = backend.read()
        senc = wire.StateEncoder(n, backend.robot_session)
        senc.seq = 1
        replayed = senc.encode(sm, wire.WireMode.RUN, 0, 0, 0.0, 0.0)  # seq 2: long gone
        earlier_run = wire.StateEncoder(n, backend.robot_session ^ 1).encode(
            sm, wire.WireMode.RUN, 0, 0, 0.0, 0.0
        )
        bad_state = bytearray(replayed)
        bad_state[-1] ^= 0xFF
        for msg in (replayed, earlier_run, bytes(bad_state), b""):
            spub.put(msg)
        rej = backend.rejected
        wait_until(lambda: rej.malformed >= 2 and rej.stale >= 2, "the console counts what it dropped")
        assert rej.malformed == 2 and rej.stale == 2  # (out_of_order: the link's own, if any)
    finally:
        raw.close()
        raw_console.close()
        backend.close()


def test_one_controller_at_a_time_while_view_only_consoles_watch():
    robot = RobotSim()
    a = _backend(robot, console="console-A")
    try:
        with pytest.raises(RobotLinkError, match="controlled by 'console-A'"):
            _backend(robot, console="console-B")
        viewer = _backend(robot, console="viewer", view_only=True)
        n0 = viewer.states
        wait_until(lambda: viewer.states > n0 + 50, "the viewer sees the robot's state")
        assert not viewer.holds_control and a.holds_control
        viewer.send(_Stand().cmd)  # a view-only console publishes nothing
        s = wait_until(
            lambda: len((s := robot.state())["consoles"]) == 2 and s, "B's token gone, A's and the viewer's"
        )
        assert s["holder"]["name"] == "console-A" and s["not_holder"] == 0
        viewer.close()
    finally:
        a.close()
    wait_until(lambda: robot.state()["holder"] is None, "A released control")
    b = _backend(robot, console="console-B")
    assert b.holds_control
    b.close()


@pytest.mark.parametrize("scale", ["0", "1.5", "nan"])
def test_robot_sim_refuses_a_time_scale_outside_0_to_1(scale):
    p = run_cli("robot-sim", "--listen", f"tcp/127.0.0.1:{free_port()}", "--time-scale", scale)
    assert p.returncode == 2 and f"--time-scale {scale}: robot seconds per wall second" in p.stderr


def test_an_unreachable_robot_is_named_with_its_endpoint():
    opts = BackendOptions(connect=("tcp/127.0.0.1:9",), connect_timeout_s=0.5)
    with pytest.raises(RobotLinkError, match=r"no robot 'b1_z1'.*tcp/127.0.0.1:9"):
        ZenohBackend(DESC, home_configuration(DESC), opts).connect()


def test_the_console_drives_a_remote_robot_and_shows_an_alarm_when_its_state_goes_stale():
    from serve_helpers import Served

    robot = RobotSim("--time-scale", "0.5")  # serve adopts it too (and shows it)
    served = Served("--backend", "zenoh", "--connect", robot.endpoint, "--duration", "300")
    try:
        served.ticks_after(200, "the console's loop runs on the remote robot")
        wait_until(lambda: served.state()["timing"].get("time_scale") == 0.5, "the robot's time scale")
        s = robot.state()
        assert s["mode"] == "run" and s["holder"] is not None and s["commands"] > 0
        assert abs(served.state()["base_pos"][2] - DESC.home_base_height) < 0.1  # the robot's pose
        robot.proc.send_signal(signal.SIGSTOP)
        st = wait_until(
            lambda: "holding (TS0)" in ((st := served.state())["last_error"] or "") and st,
            "the console's stale-state alarm",
        )
        assert st["strategy"] == "TS0"
        robot.proc.send_signal(signal.SIGCONT)
        wait_until(lambda: served.state()["last_error"] is None, "the alarm clears")
        wait_until(lambda: robot.state()["mode"] == "run", "the robot runs again")
    finally:
        robot.proc.send_signal(signal.SIGCONT)
        served.close()


def test_a_zenoh_config_file_gives_the_endpoints_and_a_bad_one_is_named(tmp_path):
    from app.backends.zenoh_session import LinkConfigError, zenoh_config

    assert zenoh_config(BackendOptions(zenoh_config=REPO / "docs" / "zenoh_example.json5")) is not None
    robot = RobotSim()
    cfg = tmp_path / "console.json5"
    cfg.write_text(
        f'{{ mode: "peer", connect: {{ endpoints: ["{robot.endpoint}"] }},'
        " scouting: { multicast: { enabled: false }, gossip: { enabled: false } } }"
    )
    b = ZenohBackend(DESC, home_configuration(DESC), BackendOptions(zenoh_config=cfg, view_only=True))
    b.connect()
    try:
        assert b.info is not None and b.info.joint_names == tuple(j.name for j in DESC.joints)
    finally:
        b.close()
    bad = tmp_path / "bad.json5"
    bad.write_text("{ mode: ")
    with pytest.raises(LinkConfigError, match=r"bad\.json5"):
        zenoh_config(BackendOptions(zenoh_config=bad))
