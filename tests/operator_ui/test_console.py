"""The operator console in headless Debian Chromium, against ``serve`` as a subprocess.

Server state is read from the service's JSON status endpoint. The service runs with
``--no-realtime`` (``serve_helpers``) so the browser keeps a CPU, one browser renders at a
time (two in the second-browser test), and waits poll a condition up to a generous limit.
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Iterator
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from browser_helpers import click, new_browser, page_has, upload
from selenium import webdriver
from serve_helpers import STARTED, Served, wait_until

from app.dataset.check import check_dataset


@pytest.fixture(scope="module")
def served(tmp_path_factory) -> Iterator[Served]:
    tmp = tmp_path_factory.mktemp("console")
    config = tmp / "serve.toml"
    # small images at 10 fps: the encoder renders every camera of every frame in software
    # beside the browser's; at 30 fps it fell ~50 s behind, and a keep waits for it
    config.write_text("dataset_image = [64, 48]\ndataset_fps = 10\n")
    s = Served("--dataset", str(tmp / "ds"), "--task", "wave", "--config", str(config))
    s.dataset = tmp / "ds"
    STARTED.remove(s)  # module-scoped: closed here, not after the first test
    yield s
    s.close()


@pytest.fixture
def browser(served) -> Iterator[webdriver.Chrome]:
    """A fresh browser per test: at most one renders beside the service at a time."""
    d = new_browser()
    try:
        d.get(served.url)
        yield d
    finally:
        d.quit()


def test_page_renders_the_robot(served, browser):
    wait_until(lambda: browser.execute_script("return !!document.querySelector('canvas')"), "the 3D canvas")

    def drawn() -> bool:
        img = iio.imread(io.BytesIO(browser.get_screenshot_as_png()))
        canvas = img[:, : img.shape[1] // 2, :3].reshape(-1, 3)  # the scene (left half)
        return len(np.unique(canvas // 16, axis=0)) > 20 and float(canvas.std()) > 10.0

    wait_until(drawn, "a non-blank scene", every=0.5)
    assert served.state()["strategy"] == "TS0"
    out = os.environ.get("LTA_SCREENSHOT")  # `make screenshot` -> docs/console.png for the README
    if out:
        # the scene fades in while the meshes arrive: save once two frames 1 s apart agree
        last = [None]

        def settled() -> bool:
            img = iio.imread(io.BytesIO(browser.get_screenshot_as_png()))[:, :, :3].astype(float)
            prev, last[0] = last[0], img
            return prev is not None and float(np.abs(img - prev).mean()) < 0.5

        wait_until(settled, "a settled scene", every=1.0)
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        browser.save_screenshot(out)


def test_ts1a_posture_and_hand_nudges_move_the_ee(served, browser):
    click(browser, "TS1a")
    wait_until(lambda: served.state()["strategy"] == "TS1a", "TS1a")
    x0 = served.state()["ee"][0]
    for _ in range(3):
        click(browser, "+x")
    wait_until(lambda: served.state()["ee"][0] - x0 > 0.05, "the EE to move 6 cm forward")
    click(browser, "TS0")
    wait_until(lambda: served.state()["strategy"] == "TS0", "TS0")


def test_estop_latches_and_blocks_commands_until_released(served, browser):
    click(browser, "E-STOP")
    wait_until(lambda: served.state()["estop"], "the e-stop to latch")
    s0 = served.state()
    assert s0["strategy"] == "TS0"
    click(browser, "TS1a")
    click(browser, "+z")
    s1 = served.ticks_after(600, "1.2 s of loop ticks")
    assert s1["estop"] and s1["strategy"] == "TS0"
    assert np.linalg.norm(np.subtract(s1["ee"], s0["ee"])) < 0.005
    click(browser, "Release")
    wait_until(lambda: served.state()["strategy"] == "TS1a", "TS1a after release")
    click(browser, "TS0")
    wait_until(lambda: served.state()["strategy"] == "TS0", "TS0")


def test_second_browser_and_reload_keep_commanding(served, browser):
    other = new_browser()
    try:
        other.get(served.url)
        click(other, "TS1c")
        wait_until(lambda: served.state()["strategy"] == "TS1c", "TS1c from the second browser")
        wait_until(lambda: page_has(browser, "TS1c"), "the first browser to show TS1c")
        other.refresh()
        click(other, "TS0")
        wait_until(lambda: served.state()["strategy"] == "TS0", "TS0 after a reload")
    finally:
        other.quit()


def test_uploaded_broken_bvh_is_reported_with_file_and_line(served, browser):
    upload(browser, "broken_upload.bvh", "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    err = wait_until(lambda: served.state()["last_error"], "the load error")
    assert "broken_upload.bvh:4" in err, err
    wait_until(lambda: page_has(browser, "broken_upload.bvh:4"), "the error on the page")
    assert served.state()["replay_t"] is None  # still on the virtual hands


def test_record_panel_start_and_keep_record_one_episode(served, browser):
    wait_until(lambda: page_has(browser, "Start episode"), "the record panel")
    click(browser, "Start episode")
    wait_until(lambda: served.state()["recording"]["frames"] >= 15, "15 recorded frames")
    assert served.state()["recording"]["task"] == "wave"
    click(browser, "Stop and keep")
    wait_until(lambda: served.state()["recording"]["saved"] == 1, "the episode to be saved")
    wait_until(lambda: page_has(browser, "episode 0 saved"), "the panel to show the save")
    assert check_dataset(served.dataset)["episodes"] == 1
    assert json.loads((served.dataset / "meta" / "info.json").read_text())["fps"] == 10
