"""Rerun telemetry (issue 15): a saved recording passes ``rerun rrd verify`` (the CLI that
ships with rerun-sdk) and holds the expected entities, also after a SIGTERM mid-run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from serve_helpers import free_port, wait_until

from app.replay.run import ReplayConfig, run_replay
from app.sinks import rerun_scene as scene
from app.sinks.rerun_target import RerunTarget, RerunTargetError, parse_target

REPO = Path(__file__).resolve().parents[3]
CLIP = REPO / "recordings" / "sample_all_strategies.bvh"
RERUN = Path(sys.executable).parent / "rerun"


def _verify(path: Path) -> None:
    out = subprocess.run([str(RERUN), "rrd", "verify", str(path)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


def _entities(path: Path, check: bool = True) -> dict[str, int]:
    """Entity path -> rows in the recording, from ``rerun rrd print`` (``check=False``: of
    a recording still being written, as far as it goes)."""
    out = subprocess.run([str(RERUN), "rrd", "print", str(path)], capture_output=True, text=True, check=check)
    rows: dict[str, int] = {}
    for line in out.stdout.splitlines():
        if line.startswith("Chunk(") and " - /" in line:
            n = int(line.split(" with ")[1].split(" rows")[0])
            ent = line.split(" - /")[1].split(" - ")[0]
            rows[ent] = rows.get(ent, 0) + n
    return rows


def test_targets_parse_and_bad_ones_are_named() -> None:
    assert parse_target("spawn") == RerunTarget("spawn")
    assert parse_target("serve=9999").port == 9999
    assert parse_target("connect=rerun+http://127.0.0.1:9876/proxy").url.endswith("/proxy")
    assert parse_target("save=out/x.rrd").path == Path("out/x.rrd")
    for bad in ("save=x.txt", "serve=abc", "connect", "record"):
        with pytest.raises(RerunTargetError, match=bad.split("=")[0]):
            parse_target(bad)


def test_saved_replay_recording_verifies_and_holds_the_telemetry(tmp_path: Path) -> None:
    rrd = tmp_path / "replay.rrd"
    seconds = 2.0
    run_replay(
        ReplayConfig(
            clip=CLIP, duration_s=seconds, metrics_process=False, rerun=(RerunTarget("save", path=rrd),)
        )
    )
    _verify(rrd)
    rows = _entities(rrd)
    ticks = round(seconds / 0.002)
    for ent in ("plots/timing/tick_us", "plots/timing/qp_us", "plots/errors/ee_mm", "plots/teleop/strategy"):
        assert rows.get(ent) == ticks, (ent, rows.get(ent))  # every tick, none dropped
    for ent in (scene.EE_TARGET, scene.EE_MEASURED, scene.COM, scene.FEET):
        assert rows.get(ent) == ticks, ent
    assert rows.get(scene.SUPPORT) == ticks // 10  # with the body transforms
    assert rows.get(scene.CONTACTS) == ticks // 10
    assert rows.get("plots/teleop/codes") == ticks and rows.get("plots/foot_force") == ticks
    assert rows.get(scene.STRATEGY_LOG, 0) >= 1  # at least the first strategy
    # the model once (the URDF's meshes, static) and the bodies moved every 10th tick
    assert rows.get(f"{scene.ROBOT}/trunk/mesh", 0) >= 1
    assert f"{scene.ROBOT}/trunk/box" not in rows  # a meshed body draws no primitives
    assert rows.get(f"{scene.ROBOT}/trunk") == ticks // 10


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_a_signal_mid_replay_still_closes_the_recording(tmp_path: Path, sig: signal.Signals) -> None:
    """SIGTERM: the replay exits through its ``finally`` blocks (exit 143). SIGKILL: the
    sender process sees its pipe end and closes the recording itself."""
    rrd = tmp_path / "killed.rrd"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "replay", str(CLIP), "--rerun", f"save={rrd}"],
        cwd=REPO,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        # the model (meshes) comes first; wait for ticks to follow it
        wait_until(
            lambda: rrd.exists() and _entities(rrd, check=False).get("plots/timing/tick_us", 0) > 0,
            "ticks in the recording",
            every=0.5,
        )
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == (143 if sig == signal.SIGTERM else -9), err
    verify = [str(RERUN), "rrd", "verify", str(rrd)]
    wait_until(lambda: subprocess.run(verify, capture_output=True).returncode == 0, "the recording's footer")
    assert _entities(rrd).get("plots/timing/tick_us", 0) > 0


def test_serve_streams_from_its_control_process_and_closes_the_recording(tmp_path: Path) -> None:
    """``serve --rerun``: the sink lives in the control process (which may start the sender
    process); the recording is complete once serve has stopped by itself."""
    rrd = tmp_path / "serve.rrd"
    ports = ["--port", str(free_port()), "--status-port", str(free_port())]
    cmd = [sys.executable, "-m", "app.cli", "serve", "--no-realtime", "--duration", "4", *ports,
           "--rerun", f"save={rrd}"]  # fmt: skip
    out = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    _verify(rrd)
    rows = _entities(rrd)
    assert rows.get("plots/timing/tick_us", 0) > 0 and rows.get(f"{scene.ROBOT}/trunk", 0) > 0
