"""LeRobot v3.0 datasets (issue 15): two episodes recorded headless from the sample clip,
their layout and schema read back with pyarrow, ``dataset check``, ``dataset replay``, and
a SIGKILL mid-episode followed by ``--resume``."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import av
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from serve_helpers import wait_until

from app.dataset import layout
from app.dataset.check import check_dataset
from app.dataset.record import RecordConfig, run_record
from app.dataset.replay import replay_episode

REPO = Path(__file__).resolve().parents[3]
CLIP = REPO / "recordings" / "sample_all_strategies.bvh"
FPS, SECONDS, W, H = 30, 1.5, 64, 48
VIDEOS = ("observation.images.front", "observation.images.wrist")


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("ds") / "reach"
    run_record(
        RecordConfig(
            mocap=f"replay:{CLIP}",
            task="reach with the arm",
            episodes=2,
            episode_time_s=SECONDS,
            root=root,
            fps=FPS,
            width=W,
            height=H,
        ),
        say=lambda s: None,
    )
    return root


def test_two_episodes_have_the_v3_layout_and_schema(dataset: Path) -> None:
    info = json.loads((dataset / "meta/info.json").read_text())
    n = round(SECONDS * FPS)
    assert info["codebase_version"] == "v3.0" and info["fps"] == FPS and info["robot_type"] == "b1_z1"
    assert (info["total_episodes"], info["total_frames"], info["total_tasks"]) == (2, 2 * n, 1)
    assert info["splits"] == {"train": "0:2"}
    feats = info["features"]
    for key in VIDEOS:
        assert feats[key]["dtype"] == "video" and feats[key]["shape"] == [H, W, 3]
        assert feats[key]["info"]["video.codec"] == "h264" and feats[key]["info"]["video.fps"] == FPS
    assert len(feats["observation.state"]["names"]) == feats["observation.state"]["shape"][0] == 19
    assert feats["teleop.strategy"]["labels"][:2] == ["TS0", "TS1a"]
    assert feats["teleop.hand_codes"]["shape"] == [2, 5]
    tasks = pq.read_table(dataset / "meta/tasks.parquet")
    assert tasks.to_pydict() == {"task_index": [0], "task": ["reach with the arm"]}
    assert json.loads(tasks.schema.metadata[b"pandas"])["index_columns"] == ["task"]
    for e in range(2):
        t = pq.read_table(dataset / f"data/chunk-000/file-{e:03d}.parquet")
        assert t.num_rows == n
        for key, ft in feats.items():
            if ft["dtype"] == "video":
                assert key not in t.column_names
                continue
            typ = {"float32": pa.float32(), "int64": pa.int64()}[ft["dtype"]]
            want = typ
            if ft["shape"] != [1]:
                for width in reversed(ft["shape"]):
                    want = pa.list_(want, width)
            assert t.schema.field(key).type == want, key
        fi = t.column("frame_index").to_numpy()
        assert np.array_equal(fi, np.arange(n))
        assert np.array_equal(t.column("timestamp").to_numpy(), (fi / FPS).astype(np.float32))
        assert np.array_equal(t.column("index").to_numpy(), e * n + fi)
        assert set(t.column("episode_index").to_numpy()) == {e}
        ep = pq.read_table(dataset / f"meta/episodes/chunk-000/file-{e:03d}.parquet").to_pylist()[0]
        assert (ep["episode_index"], ep["length"], ep["tasks"]) == (e, n, ["reach with the arm"])
        assert (ep["dataset_from_index"], ep["dataset_to_index"]) == (e * n, (e + 1) * n)
        assert (ep["data/chunk_index"], ep["data/file_index"]) == (0, e)
        for key in VIDEOS:
            assert ep[f"videos/{key}/from_timestamp"] == 0.0
            assert ep[f"videos/{key}/to_timestamp"] == pytest.approx(n / FPS)
            assert np.shape(ep[f"stats/{key}/mean"]) == (3, 1, 1)
            with av.open(str(dataset / f"videos/{key}/chunk-000/file-{e:03d}.mp4")) as c:
                assert sum(1 for _ in c.decode(video=0)) == n
        assert set(ep) >= {
            f"stats/observation.state/{s}" for s in ("min", "max", "mean", "std", "count", "q01", "q99")
        }
        assert (dataset / f"mocap/episode-{e:06d}.bvh").read_text().startswith("HIERARCHY")
    stats = json.loads((dataset / "meta/stats.json").read_text())
    assert stats["observation.state"]["count"] == [2 * n]
    assert check_dataset(dataset)["episodes"] == 2


def test_dataset_replay_reproduces_the_recorded_trajectory(dataset: Path) -> None:
    t = pq.read_table(dataset / "data/chunk-000/file-001.parquet")
    act = np.stack(t.column("action").to_numpy(zero_copy_only=False))
    assert np.ptp(act, axis=0).max() > 0.05  # the episode moves the robot (not a trivial hold)
    r = replay_episode(dataset, 1)
    assert r["frames_compared"] == r["frames"] == round(SECONDS * FPS)
    # The stated bound (README): within 0.01 rad per joint and 5 mm at the EE and base.
    assert r["joint_max_abs_rad"] < 0.01
    assert r["ee_pos_max_m"] < 0.005 and r["base_pos_max_m"] < 0.005


def test_check_names_the_first_problem(dataset: Path, tmp_path: Path) -> None:
    bad = tmp_path / "bad"
    shutil.copytree(dataset, bad)
    (bad / "videos/observation.images.wrist/chunk-000/file-001.mp4").unlink()
    with pytest.raises(layout.DatasetError, match=r"wrist/chunk-000/file-001\.mp4: missing"):
        check_dataset(bad)
    shutil.rmtree(bad)
    shutil.copytree(dataset, bad)
    t = pq.read_table(bad / "data/chunk-000/file-000.parquet")
    pq.write_table(t.slice(0, t.num_rows - 1), bad / "data/chunk-000/file-000.parquet")
    with pytest.raises(layout.DatasetError, match=r"file-000\.parquet"):
        check_dataset(bad)


def _record(root: Path, episodes: int, *extra: str) -> list[str]:
    return [
        sys.executable, "-m", "app.cli", "record", "--mocap", f"replay:{CLIP}", "--task", "reach",
        "--episodes", str(episodes), "--episode-time-s", str(SECONDS), "--root", str(root), *extra,
    ]  # fmt: skip


def test_sigkill_mid_episode_keeps_earlier_episodes_and_resume_continues(tmp_path: Path) -> None:
    root = tmp_path / "killed"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        _record(root, 4), cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    partial = root / "videos/observation.images.front/chunk-000/file-001.partial.mp4"
    try:
        wait_until(lambda: partial.exists() or proc.poll() is not None, "episode 1 to be under way")
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(60)
    finally:
        if proc.poll() is None:
            proc.kill()
    info = json.loads((root / "meta/info.json").read_text())
    assert info["total_episodes"] == 1  # episode 0 committed, episode 1 cut short
    t = pq.read_table(root / "data/chunk-000/file-000.parquet")  # complete and readable
    assert t.num_rows == info["total_frames"] == round(SECONDS * FPS)
    out = subprocess.run(_record(root, 1, "--resume"), cwd=REPO, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert (
        "removed a partial episode's file videos/observation.images.front/chunk-000/file-001.partial.mp4"
        in out.stdout
    )
    summary = check_dataset(root)
    assert (summary["episodes"], summary["removed"]) == (2, [])
    ep = pq.read_table(root / "meta/episodes/chunk-000/file-001.parquet").to_pylist()[0]
    assert (ep["episode_index"], ep["dataset_from_index"]) == (1, round(SECONDS * FPS))


def test_a_live_stream_records_in_real_time_with_the_streamed_rows_beside_it(tmp_path) -> None:
    """``record --mocap axis:`` against a stand-in for Axis Neuron's TCP broadcast (the
    sample clip's rows, paced at its 50 Hz, through a real socket)."""
    from axis_server import AxisServer

    from mocap_adapters.bvh import load_bvh

    server = AxisServer(CLIP, frames=400)
    root = tmp_path / "live"
    summary = run_record(
        RecordConfig(
            mocap=f"axis:127.0.0.1:{server.port}",
            task="live reach",
            episodes=1,
            episode_time_s=1.0,
            root=root,
            fps=FPS,
            width=W,
            height=H,
        ),
        say=lambda s: None,
    )
    server.release.set()
    assert summary["total"] == 1 and check_dataset(root)["episodes"] == 1
    kept = load_bvh(root / "mocap" / "episode-000000.bvh")
    clip = load_bvh(CLIP)
    assert [j.name for j in kept.joints] == [j.name for j in clip.joints]
    # the kept rows are the rows the stream sent, in order, with none missing
    m = kept.values.shape[0]
    assert m >= 1
    first = int(np.flatnonzero(np.abs(clip.values - kept.values[0]).max(axis=1) < 1e-3)[0])
    np.testing.assert_allclose(kept.values, clip.values[first : first + m], atol=1e-3)


def test_a_live_stream_that_sends_nothing_is_named(tmp_path) -> None:
    import socket

    with socket.create_server(("127.0.0.1", 0)) as quiet:  # accepts, never sends
        port = quiet.getsockname()[1]
        cfg = RecordConfig(f"axis:127.0.0.1:{port}", "t", 1, 1.0, tmp_path / "ds", width=W, height=H)
        cfg.connect_timeout_s = 1.0
        with pytest.raises(
            layout.DatasetError, match=f"no frame from the live stream 127.0.0.1:{port} within 1 s"
        ):
            run_record(cfg, say=lambda s: None)
