"""The operator console in headless Debian Chromium, against ``serve`` as a subprocess.

Server state is read from the service's JSON status endpoint. The service runs with
``--no-realtime`` (``serve_helpers``) so the browser keeps a CPU, one browser renders at a
time (two in the second-browser test), and waits poll a condition up to a generous limit.
"""

from __future__ import annotations

import io
import json
import os
import signal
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


def _browser(served: Served, scene: bool) -> Iterator[webdriver.Chrome]:
    """A fresh browser per test: at most one renders beside the service at a time.

    After each test the console's UI thread must be alive, still redrawing, and have had no
    failed redraw (a dead UI thread leaves pages on their last frame while clicks still work).
    """
    d = new_browser(scene=scene)
    try:
        d.get(served.url)
        yield d
        ui = served.state()["ui"]  # with this browser still connected: the console redraws
        assert ui["alive"] and ui["errors"] == 0, ui
        wait_until(lambda: served.state()["ui"]["updates"] > ui["updates"], "the console to redraw")
    finally:
        d.quit()


@pytest.fixture
def scene_browser(served) -> Iterator[webdriver.Chrome]:
    """A browser drawing the 3D view (the GPU-less renderer's slowest work)."""
    yield from _browser(served, scene=True)


@pytest.fixture
def browser(served) -> Iterator[webdriver.Chrome]:
    """A browser for the panels: the 3D view out of view (browser_helpers.new_browser)."""
    yield from _browser(served, scene=False)


def page_shows(served: Served, d: webdriver.Chrome, text: str, what: str) -> None:
    """Wait for ``text`` on the page; on giving up, say what the console's UI thread and the
    service's log said (a page that never updates is the UI thread's or the link's fault)."""
    try:
        wait_until(lambda: page_has(d, text), what)
    except AssertionError as exc:
        n = len(served.lines)
        served.proc.send_signal(signal.SIGUSR1)  # serve's threads' stacks (faulthandler)
        wait_until(lambda: any("most recent call first" in ln for ln in served.lines[n:]), "a stack dump", 30)
        queued = d.execute_script("return window.__viserMutable?.messageQueue.length ?? null")
        raise AssertionError(
            f"{exc}; console UI {served.state()['ui']}; messages queued in the page: {queued}; "
            "serve output:\n" + "".join(served.lines[-200:])
        ) from None


def test_page_renders_the_robot(served, scene_browser):
    browser = scene_browser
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
        # viser's toast about the test host's software WebGL is not part of the console:
        # close it (its own close button) so the picture shows what a user with a GPU sees
        warning = "Software WebGL rendering"
        close_toast = (
            "const n = [...document.querySelectorAll('[class*=\"Notification-root\"]')]"
            ".filter(n => n.textContent.includes(arguments[0]));"
            "n.forEach(n => n.querySelector('button')?.click()); return n.length;"
        )
        wait_until(lambda: browser.execute_script(close_toast, warning) == 0, "the toast closed")
        wait_until(lambda: not page_has(browser, warning), "no software-rendering warning")
        wait_until(settled, "a settled scene", every=1.0)
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        browser.save_screenshot(out)


def test_ts1a_posture_and_hand_nudges_move_the_ee(served, browser):
    click(browser, "TS1a")
    wait_until(lambda: served.state()["strategy"] == "TS1a", "TS1a")
    x0, t0 = served.state()["ee"][0], served.state()["ee_target"][0]
    for k in range(1, 4):
        # one click per nudge seen: the page coalesces clicks closer than 50 ms (viser's
        # input throttle), which a person's clicks never are
        click(browser, "+x")
        wait_until(lambda k=k: served.state()["ee_target"][0] - t0 > 0.02 * k - 0.005, f"nudge {k}")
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
    # the nudge reached the service (its virtual hand rose 2 cm), yet the robot stays put
    z0 = s0["hand"][2]
    wait_until(lambda: served.state()["hand"][2] - z0 > 0.015, "the +z nudge to reach the service")
    s1 = served.ticks_after(600, "1.2 s of loop ticks")
    assert s1["estop"] and s1["strategy"] == "TS0"
    assert np.linalg.norm(np.subtract(s1["ee"], s0["ee"])) < 0.005
    click(browser, "Release")
    # and so had the TS1a click: released, the controller takes it up
    wait_until(lambda: served.state()["strategy"] == "TS1a", "TS1a after release")
    click(browser, "TS0")
    wait_until(lambda: served.state()["strategy"] == "TS0", "TS0")


def test_second_browser_and_reload_keep_commanding(served, browser):
    other = new_browser(scene=False)
    try:
        other.get(served.url)
        click(other, "TS1c")
        wait_until(lambda: served.state()["strategy"] == "TS1c", "TS1c from the second browser")
        page_shows(served, browser, "TS1c", "the first browser to show TS1c")
        other.refresh()
        click(other, "TS0")
        wait_until(lambda: served.state()["strategy"] == "TS0", "TS0 after a reload")
    finally:
        other.quit()


def test_uploaded_broken_bvh_is_reported_with_file_and_line(served, browser):
    upload(browser, "broken_upload.bvh", "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    err = wait_until(lambda: served.state()["last_error"], "the load error")
    assert "broken_upload.bvh:4" in err, err
    page_shows(served, browser, "broken_upload.bvh:4", "the error on the page")
    assert served.state()["replay_t"] is None  # still on the virtual hands


def test_record_panel_start_and_keep_record_one_episode(served, browser):
    page_shows(served, browser, "Start episode", "the record panel")
    click(browser, "Start episode")
    wait_until(lambda: served.state()["recording"]["frames"] >= 15, "15 recorded frames")
    assert served.state()["recording"]["task"] == "wave"
    click(browser, "Stop and keep")
    wait_until(lambda: served.state()["recording"]["saved"] == 1, "the episode to be saved")
    page_shows(served, browser, "episode 0 saved", "the panel to show the save")
    assert check_dataset(served.dataset)["episodes"] == 1
    assert json.loads((served.dataset / "meta" / "info.json").read_text())["fps"] == 10


def test_sigusr1_prints_every_thread_and_serve_goes_on(served):
    n = len(served.lines)
    served.proc.send_signal(signal.SIGUSR1)
    wait_until(lambda: any("console-ui" in ln or "_run" in ln for ln in served.lines[n:]), "the stack dump")
    dump = "".join(served.lines[n:])
    assert "most recent call first" in dump and "Thread 0x" in dump, dump[-2000:]
    served.ticks_after(100, "loop ticks after the dump")
    assert served.proc.poll() is None
