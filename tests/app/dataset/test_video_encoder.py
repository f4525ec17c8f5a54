"""The video encoder process: a slow one is waited for while it makes progress (nothing
is lost), a stuck one is reported. Real MuJoCo rendering (EGL) and real H.264 (PyAV)."""

from __future__ import annotations

import os
import signal

import av
import pytest

from app.backends.mujoco_sim import MujocoSim
from app.dataset.layout import DatasetError
from app.dataset.video_encoder import VideoEncoder
from app.robot.robot_sim import home_configuration
from robots import registry

DESC = registry.get("b1_z1")
KEY = "observation.images.front"


@pytest.fixture
def encoder():
    sim = MujocoSim(DESC, home_configuration(DESC))
    enc = VideoEncoder(10, 64, 48, MujocoSim.camera_spec_of(DESC, ("front",), 64, 48))
    yield enc, sim.render_state()
    os.kill(enc._proc.pid, signal.SIGCONT)  # a test may leave it stopped
    enc.close()


def test_finish_waits_for_the_whole_backlog_and_keeps_every_frame(encoder, tmp_path):
    enc, qpos = encoder
    enc.open({KEY: tmp_path / "front.mp4"})
    for _ in range(120):  # queued at once: the encoder renders each (~10 ms here) after
        enc.state(qpos)
    assert enc.queued == 120
    frames, stats = enc.finish(stall_s=30.0)[KEY]
    assert frames == 120 and enc.backlog == 0 and stats is not None
    with av.open(str(tmp_path / "front.mp4")) as f:
        assert sum(1 for _ in f.decode(video=0)) == 120


def test_an_encoder_that_stops_making_progress_is_reported_with_its_backlog(encoder, tmp_path):
    enc, qpos = encoder
    enc.open({KEY: tmp_path / "front.mp4"})
    os.kill(enc._proc.pid, signal.SIGSTOP)  # alive, but it will encode nothing more
    for _ in range(5):
        enc.state(qpos)
    with pytest.raises(DatasetError, match=r"no progress for 1 s \(\d+ frames behind\)"):
        enc.finish(stall_s=1.0)
    assert enc.backlog >= 1
