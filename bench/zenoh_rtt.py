"""The robot link over loopback: command → state round trip at 500 Hz, message rates and
sizes, the replay's deadline misses with the robot behind Zenoh vs in-process (issue 13;
target ≤ 1 ms median, ≤ 3 ms p99), and how soon the robot damps once its controller is killed.

    python bench/zenoh_rtt.py [--seconds 10] [--replay-s 20] [--kills 5] [--runs 1]
                              [--json out/bench_zenoh_rtt.json]

Part 1 starts ``lta-console robot-sim`` (1 kHz PD loop, a state message each step) as its
own process and drives it from this one at 500 Hz with the home pose (``PacedClock``,
sleeping through the slack) through :class:`~app.backends.zenoh_backend.ZenohBackend`.
A round trip is the time from a command's ``put`` to the arrival of the first state that
echoes its sequence number, on this process' clock: it includes up to one robot period
(1 ms) of waiting for the robot's next step. Part 2 replays the sample clip for
``--replay-s`` seconds twice, robot over Zenoh (paced) and in-process (MuJoCo, unpaced),
and reports each report's ``deadline_misses`` (controller ticks over 2 ms) and, over
Zenoh, the paced loop's misses and skipped periods. Part 3 (``--kills`` times) starts a
``replay --backend zenoh`` controller as a process, SIGKILLs it once the robot runs on its
commands, and reads the robot's own ``last_trip_reaction_ms`` (its clock, from the last
valid command's arrival to the damping tick; target < 100 ms, the robot's 50 ms watchdog
plus a period) and the trip's reason: median, p99 and max. Medians over ``--runs``.
"""

from __future__ import annotations

import argparse
import json
import signal
import statistics
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.backends import wire  # noqa: E402
from app.backends.options import BackendOptions  # noqa: E402
from app.backends.zenoh_backend import ZenohBackend  # noqa: E402
from app.loop.clocks import PacedClock  # noqa: E402
from app.loop.runner import ControlLoop  # noqa: E402
from app.replay.run import ReplayConfig, run_replay  # noqa: E402
from app.robot.robot_sim import home_configuration  # noqa: E402
from lta_control.types import JointCommand  # noqa: E402
from robots import registry  # noqa: E402

CLIP = ROOT / "recordings" / "sample_all_strategies.bvh"


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class _Robot:
    def __init__(self) -> None:
        self.endpoint = f"tcp/127.0.0.1:{_free_port()}"
        self.status_port = _free_port()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "app.cli", "robot-sim", "--listen", self.endpoint,
             "--status-port", str(self.status_port)],
            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()
        if "robot-sim:" not in line:
            raise SystemExit(f"robot-sim did not start: {line}")

    def state(self) -> dict:
        with urllib.request.urlopen(f"http://127.0.0.1:{self.status_port}/state", timeout=30) as r:
            return json.loads(r.read())

    def poll(self, pred, what: str, timeout: float = 120.0) -> dict:
        """The first state that satisfies ``pred`` (polled every 20 ms)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            s = self.state()
            if pred(s):
                return s
            time.sleep(0.02)
        raise SystemExit(f"robot-sim: gave up waiting for {what}")

    def close(self) -> None:
        self.proc.terminate()
        self.proc.wait(30)


class _Stand:
    def __init__(self, desc) -> None:
        n = len(desc.joints)
        kp, kd = np.array([j.kp for j in desc.joints]), np.array([j.kd for j in desc.joints])
        self.cmd = JointCommand(home_configuration(desc)[7:], np.zeros(n), np.zeros(n), kp, kd)

    def step(self, t, state, command) -> JointCommand:
        return self.cmd


def rtt_run(seconds: float) -> dict:
    desc = registry.get("b1_z1")
    robot = _Robot()
    try:
        b = ZenohBackend(desc, home_configuration(desc), BackendOptions(connect=(robot.endpoint,)))
        b.connect()
        ticks = round(seconds / 0.002)
        clock = PacedClock(0.002, 0.0, 1.0, spin=False, max_ticks=ticks)
        s0, t0 = b.states, time.perf_counter()
        th = threading.Thread(target=ControlLoop(b, _Stand(desc), lambda t: None, clock).run)
        th.start()
        th.join()
        wall = time.perf_counter() - t0
        rtt = b.rtt_s() * 1e3
        states = b.states - s0
        b.close()
    finally:
        robot.close()
    n = len(desc.joints)
    return {
        "rtt_ms_median": float(np.median(rtt)),
        "rtt_ms_p99": float(np.percentile(rtt, 99)),
        "rtt_n": int(rtt.size),
        "cmd_per_s": clock.ticks / wall,
        "state_per_s": states / wall,
        "cmd_bytes": wire.message_len(wire.cmd_body_len(n)),
        "state_bytes": wire.message_len(wire.state_body_len(n)),
        "loop_deadline_misses": clock.deadline_misses,
        "loop_ticks": clock.ticks,
    }


def replay_run(seconds: float) -> dict:
    robot = _Robot()
    try:
        z = run_replay(
            ReplayConfig(
                clip=CLIP, duration_s=seconds, backend="zenoh", link=BackendOptions(connect=(robot.endpoint,))
            )
        )
    finally:
        robot.close()
    m = run_replay(ReplayConfig(clip=CLIP, duration_s=seconds))
    return {
        "zenoh_deadline_misses": z["deadline_misses"],
        "zenoh_paced_misses": z["paced"]["deadline_misses"],
        "zenoh_skipped_periods": z["paced"]["skipped_periods"],
        "zenoh_ee_err_median_mm": z["ee_tracking_error_mm"]["median"],
        "zenoh_rtt_ms_median": z["link"]["rtt_ms"]["median"],
        "zenoh_rtt_ms_p99": z["link"]["rtt_ms"]["p99"],
        "zenoh_stale_events": z["link"]["alarms"]["stale_events"],
        "zenoh_reengages": z["link"]["alarms"]["reengages"],
        "inproc_deadline_misses": m["deadline_misses"],
        "inproc_ee_err_median_mm": m["ee_tracking_error_mm"]["median"],
        "ticks": round(seconds / 0.002),
    }


def kill_reaction(kills: int) -> dict:
    """SIGKILL a replay controller ``kills`` times (a fresh robot each): the robot's
    reaction from the last command to damping, ms, and the trips' reasons."""
    ms, reasons = [], {}
    for _ in range(kills):
        robot = _Robot()
        try:
            ctl = subprocess.Popen(
                [sys.executable, "-m", "app.cli", "replay", str(CLIP), "--backend", "zenoh",
                 "--connect", robot.endpoint, "--duration", "60"],
                cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            )  # fmt: skip
            try:
                s0 = robot.poll(lambda s: s["mode"] == "run" and s["commands"] > 200, "the controller to run")
                ctl.send_signal(signal.SIGKILL)
                ctl.wait(30)
                n0 = s0["watchdog_trips"]
                s = robot.poll(lambda s, n0=n0: s["mode"] == "damping" and s["watchdog_trips"] > n0, "damp")
            finally:
                ctl.kill()
            ms.append(float(s["last_trip_reaction_ms"]))
            reasons[s["last_trip_reason"]] = reasons.get(s["last_trip_reason"], 0) + 1
        finally:
            robot.close()
    a = np.asarray(ms)
    return {
        "kill_reaction_ms_median": float(np.median(a)),
        "kill_reaction_ms_p99": float(np.percentile(a, 99)),
        "kill_reaction_ms_max": float(a.max()),
        "kill_reaction_n": int(a.size),
        "kill_reasons": reasons,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=10.0, help="round-trip run length, s")
    ap.add_argument(
        "--replay-s", dest="replay_s", type=float, default=20.0, help="replay length, s (0: skip)"
    )
    ap.add_argument("--kills", type=int, default=5, help="controller kills per run (0: skip)")
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    runs = []
    for _ in range(args.runs):
        r = rtt_run(args.seconds)
        if args.replay_s > 0:
            r |= replay_run(args.replay_s)
        if args.kills > 0:
            r |= kill_reaction(args.kills)
        runs.append(r)
        print(json.dumps(r), flush=True)
    summary = {k: statistics.median(r[k] for r in runs) for k in runs[0] if k != "kill_reasons"}
    print(json.dumps({"median_over_runs": summary}, indent=2))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"runs": runs, "median": summary}, indent=2))


if __name__ == "__main__":
    main()
