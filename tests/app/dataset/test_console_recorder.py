"""Episodes recorded from ``serve`` (issue 15): the console's start / stop-and-keep /
discard commands and the operator's gesture, on the real serve loop (MuJoCo, the teleop
controller, the encoder process), read back with ``dataset check`` and pyarrow."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from serve_helpers import wait_until

from app.dataset.check import check_dataset
from app.serve.service import ControlService, ServeConfig
from mocap_adapters.bvh import load_bvh

REPO = Path(__file__).resolve().parents[3]
CLIP = REPO / "recordings" / "sample_all_strategies.bvh"


@pytest.fixture
def service(request, tmp_path):
    mocap = getattr(request, "param", "virtual")
    svc = ControlService(
        ServeConfig(mocap=mocap, realtime=False, dataset=str(tmp_path / "ds"), dataset_task="reach")
    )
    svc.start()
    yield svc, tmp_path / "ds"
    svc.stop(timeout=60.0)


def _rec(svc) -> dict:
    return svc.recorder.status()


def _recorded(svc, frames: int) -> None:
    wait_until(lambda: _rec(svc)["state"] == "recording", "the episode to start")
    wait_until(lambda: _rec(svc)["frames"] >= frames, f"{frames} frames")


def _ticks(svc, n: int) -> None:
    n0 = svc.ticks
    wait_until(lambda: svc.ticks >= n0 + n, f"{n} ticks")


def _idle(svc, saved: int) -> None:
    wait_until(
        lambda: _rec(svc)["state"] == "idle" and _rec(svc)["saved"] == saved, "the recorder to go idle"
    )


def test_start_keep_discard_commands_commit_only_kept_episodes(service) -> None:
    svc, root = service
    svc.submit("record", ("start", "pick the cube"))
    _recorded(svc, 20)
    svc.submit("record", ("keep",))
    _idle(svc, 1)
    svc.submit("record", ("start", None))
    _recorded(svc, 10)
    svc.submit("record", ("discard",))
    _idle(svc, 1)
    assert "discarded" in _rec(svc)["message"]
    svc.submit("record", ("keep",))  # nothing recording: refused, named
    wait_until(lambda: _rec(svc)["error"], "the refusal")
    assert "nothing is recording" in _rec(svc)["error"]
    svc.stop(timeout=60.0)
    info = json.loads((root / "meta/info.json").read_text())
    assert info["total_episodes"] == 1 and info["total_frames"] >= 20
    assert check_dataset(root)["episodes"] == 1
    t = pq.read_table(root / "data/chunk-000/file-000.parquet")
    n = t.num_rows
    assert n == info["total_frames"]
    ts = np.array(t.column("timestamp").to_pylist()).ravel()
    assert np.array_equal(ts, np.arange(n, dtype=np.float32) / np.float32(30))
    tasks = pq.read_table(root / "meta/tasks.parquet").to_pylist()
    assert [r["task_index"] for r in tasks] == [0] and "pick the cube" in json.dumps(tasks)
    action = np.array(t.column("action").to_pylist())
    assert action.shape == (n, 19) and np.isfinite(action).all()
    # the controller's tick reaches the sink: the strategy is TS0's index, not "unknown" (-1)
    assert set(np.array(t.column("teleop.strategy").to_pylist()).ravel()) == {0}
    assert not (root / "mocap").exists() or not any((root / "mocap").iterdir())  # virtual hands: no BVH


def test_the_operator_gesture_starts_keeps_and_discards(service) -> None:
    svc, root = service
    ok, three, open_ = ("11000", "11000"), ("10001", "10001"), ("00000", "00000")
    svc.submit("codes", ok)  # held: after 1 s the episode starts
    _recorded(svc, 5)
    assert svc.snapshot().strategy == "TS0"  # the gesture is no strategy: the robot holds
    svc.submit("codes", open_)
    _recorded(svc, 40)
    svc.submit("codes", ok)
    _idle(svc, 1)
    svc.submit("codes", open_)
    _ticks(svc, 20)  # released, so that the same posture fires again
    svc.submit("codes", ok)
    _recorded(svc, 5)
    svc.submit("codes", three)
    wait_until(lambda: "discarded" in _rec(svc)["message"], "the discard")
    _idle(svc, 1)
    svc.stop(timeout=60.0)
    assert check_dataset(root)["episodes"] == 1
    table = pq.read_table(root / "data/chunk-000/file-000.parquet")
    codes = np.array(table.column("teleop.hand_codes").to_pylist()).reshape(-1, 2, 5)
    assert codes[-1].tolist() == [[1, 1, 0, 0, 0], [1, 1, 0, 0, 0]]


@pytest.mark.parametrize("service", [f"replay:{CLIP}"], indirect=True)
def test_a_replayed_episode_keeps_the_clip_as_the_loop_read_it(service) -> None:
    svc, root = service
    svc.submit("record", ("start", None))
    _recorded(svc, 30)
    svc.submit("pause", True)  # a pause mid-episode: the kept BVH repeats the clip's line
    _ticks(svc, 100)
    svc.submit("pause", False)
    _recorded(svc, 60)
    svc.submit("record", ("keep",))
    _idle(svc, 1)
    svc.stop(timeout=60.0)
    info = json.loads((root / "meta/info.json").read_text())
    kept = load_bvh(root / "mocap" / "episode-000000.bvh")
    clip = load_bvh(CLIP)
    assert [j.name for j in kept.joints] == [j.name for j in clip.joints]
    seconds = info["total_frames"] / info["fps"]
    assert kept.values.shape[0] == pytest.approx(seconds / clip.frame_time, abs=3)
    # every kept line is one of the clip's, and the pause shows as repeated lines
    rows = {tuple(r) for r in np.round(clip.values, 3)}
    assert all(tuple(r) in rows for r in np.round(kept.values, 3))
    repeats = int((np.abs(np.diff(kept.values, axis=0)).max(axis=1) == 0).sum())
    assert repeats >= 0.1 / clip.frame_time


@pytest.mark.parametrize("fps", [0, 501, 2.5, "30"])
def test_a_bad_recording_rate_is_refused_naming_the_key(tmp_path, fps) -> None:
    from app.serve.service import ServiceError

    with pytest.raises(ServiceError, match=r"dataset_fps .*1\.\.500"):
        ControlService(ServeConfig(realtime=False, dataset=str(tmp_path / "ds"), dataset_fps=fps))
    assert not (tmp_path / "ds").exists()  # refused before anything was written
