"""``lta-console serve`` as a subprocess, driven by headless Debian Chromium (Selenium).

Server state is read from the service's JSON status endpoint. Waits poll a
condition with a deadline; none is a fixed sleep.
"""

from __future__ import annotations

import io
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from collections.abc import Callable, Iterator
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_until(pred: Callable[[], object], timeout: float, what: str, every: float = 0.05):
    deadline = time.monotonic() + timeout
    while True:
        v = pred()
        if v:
            return v
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(every)


_STARTED: list[Served] = []


@pytest.fixture(autouse=True)
def _no_orphaned_service() -> Iterator[None]:
    """A test that fails before its own cleanup must not leave a real-time loop running."""
    n = len(_STARTED)
    yield
    for s in _STARTED[n:]:
        s.close()


class Served:
    def __init__(self, *extra: str) -> None:
        _STARTED.append(self)
        self.port, self.status_port = free_port(), free_port()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "app.cli", "serve", "--port", str(self.port),
             "--status-port", str(self.status_port), *extra],
            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
        self.lines: list[str] = []
        self._ready = threading.Event()
        threading.Thread(target=self._read, daemon=True).start()
        if not self._ready.wait(60):
            self.proc.kill()
            raise AssertionError("serve did not print its URL:\n" + "".join(self.lines))
        self.url = f"http://127.0.0.1:{self.port}"

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line)
            if "console at http://" in line:
                self._ready.set()

    def state(self) -> dict:
        with urllib.request.urlopen(f"http://127.0.0.1:{self.status_port}/state", timeout=5) as r:
            return json.loads(r.read())

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()


@pytest.fixture(scope="module")
def served() -> Iterator[Served]:
    s = Served()
    _STARTED.remove(s)  # module-scoped: closed here, not after the first test
    yield s
    s.close()


def _browser() -> webdriver.Chrome:
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
              "--window-size=1000,700"):  # fmt: skip
        opts.add_argument(a)
    return webdriver.Chrome(options=opts, service=Service(CHROMEDRIVER))


@pytest.fixture(scope="module")
def browser(served) -> Iterator[webdriver.Chrome]:
    d = _browser()
    d.get(served.url)
    yield d
    d.quit()


def type_into(d: webdriver.Chrome, field, text: str) -> None:
    """Type into a (React-controlled) input from the page: set its value with the native
    setter and dispatch the ``input`` event its handler listens to. Selenium's
    ``send_keys`` waits on rendered frames per key, like its mouse (see :func:`click`)."""
    d.execute_script(
        "const el = arguments[0];"
        "Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, 'value').set.call(el, arguments[1]);"
        "el.dispatchEvent(new Event('input', {bubbles: true}));",
        field,
        text,
    )


def click(d: webdriver.Chrome, text: str) -> None:
    """Click the visible button whose label contains ``text``.

    The click is dispatched in the page (``HTMLElement.click()``: a real click event
    that the console's React handlers receive). Selenium's emulated mouse click does
    the same but waits on rendered frames, and a GPU-less Chromium renders the WebGL
    scene at a few frames per second here: 5-15 s per click instead of ~0.5 s.
    """
    done = wait_until(
        lambda: d.execute_script(
            "const b = [...document.querySelectorAll('button')]"
            ".find(b => b.textContent.includes(arguments[0]) && b.offsetParent !== null);"
            "if (!b) return false; b.click(); return true;",
            text,
        ),
        20,
        f"button {text!r}",
    )
    assert done


def test_page_renders_the_robot(served, browser):
    wait_until(lambda: browser.find_elements(By.TAG_NAME, "canvas"), 30, "the 3D canvas")

    def drawn() -> bool:
        img = iio.imread(io.BytesIO(browser.get_screenshot_as_png()))
        canvas = img[:, : img.shape[1] // 2, :3].reshape(-1, 3)  # the scene (left half)
        return len(np.unique(canvas // 16, axis=0)) > 20 and float(canvas.std()) > 10.0

    wait_until(drawn, 30, "a non-blank scene", every=0.5)
    assert served.state()["strategy"] == "TS0"
    out = os.environ.get("LTA_SCREENSHOT")  # `make screenshot` -> docs/console.png for the README
    if out:
        # the scene fades in while the meshes arrive: save once two frames 1 s apart agree
        last = [None]

        def settled() -> bool:
            img = iio.imread(io.BytesIO(browser.get_screenshot_as_png()))[:, :, :3].astype(float)
            prev, last[0] = last[0], img
            return prev is not None and float(np.abs(img - prev).mean()) < 0.5

        wait_until(settled, 60, "a settled scene", every=1.0)
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        browser.save_screenshot(out)


def test_ts1a_posture_and_hand_nudges_move_the_ee(served, browser):
    click(browser, "TS1a")
    wait_until(lambda: served.state()["strategy"] == "TS1a", 10, "TS1a")
    x0 = served.state()["ee"][0]
    for _ in range(3):
        click(browser, "+x")
    wait_until(lambda: served.state()["ee"][0] - x0 > 0.05, 10, "the EE to move 6 cm forward")
    click(browser, "TS0")
    wait_until(lambda: served.state()["strategy"] == "TS0", 10, "TS0")


def test_estop_latches_and_blocks_commands_until_released(served, browser):
    click(browser, "E-STOP")
    wait_until(lambda: served.state()["estop"], 5, "the e-stop to latch")
    s0 = served.state()
    assert s0["strategy"] == "TS0"
    click(browser, "TS1a")
    click(browser, "+z")
    n0 = s0["ticks"]
    s1 = wait_until(lambda: (s := served.state())["ticks"] > n0 + 600 and s, 10, "1.2 s of loop ticks")
    assert s1["estop"] and s1["strategy"] == "TS0"
    assert np.linalg.norm(np.subtract(s1["ee"], s0["ee"])) < 0.005
    click(browser, "Release")
    wait_until(lambda: served.state()["strategy"] == "TS1a", 10, "TS1a after release")
    click(browser, "TS0")


def test_loop_runs_in_real_time(served):
    a = served.state()
    b = wait_until(lambda: (s := served.state())["ticks"] >= a["ticks"] + 500 and s, 10, "500 ticks")
    assert 400 <= b["loop_hz"] <= 600, b["loop_hz"]
    # standing still: the centre of pressure lies inside the four feet, near the CoM
    feet = np.array([b["feet"][k][:2] for k in ("FL", "FR", "RL", "RR")])
    cop = np.array(b["cop"])
    assert np.all(cop > feet.min(axis=0)) and np.all(cop < feet.max(axis=0)), (cop, feet)
    assert np.linalg.norm(cop - np.array(b["com"][:2])) < 0.05


def test_sigint_exits_zero_quickly_and_frees_the_port():
    s = Served()
    assert s.state()["ticks"] >= 0
    t0 = time.monotonic()
    s.proc.send_signal(signal.SIGINT)
    rc = s.proc.wait(5)
    assert rc == 0, "".join(s.lines)
    assert time.monotonic() - t0 < 2.0
    for port in (s.port, s.status_port):
        with socket.socket() as sock:
            # As a restarted server binds (SO_REUSEADDR passes TIME_WAIT, not a listener).
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind(("127.0.0.1", port))  # raises if something still listens
            sock.listen()


def test_remote_bind_warns_and_generates_a_token():
    p = subprocess.run(
        [sys.executable, "-m", "app.cli", "serve", "--host", "0.0.0.0", "--duration", "1",
         "--port", str(free_port()), "--status-port", str(free_port())],
        cwd=REPO, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert "WARNING" in p.stderr and "view-only until they enter the token: " in p.stderr
    assert len(p.stderr.split("token: ")[1].split()[0]) >= 8


def test_view_only_browser_cannot_command_until_it_enters_the_token():
    s = Served("--token", "s3cret")
    d = _browser()
    try:
        d.get(s.url)
        click(d, "TS1a")
        n0 = s.state()["ticks"]
        st = wait_until(lambda: (x := s.state())["ticks"] > n0 + 500 and x, 10, "1 s of loop ticks")
        assert st["strategy"] == "TS0" and st["right_code"] == "00000"
        click(d, "E-STOP")  # stopping is never gated
        wait_until(lambda: s.state()["estop"], 5, "e-stop from a view-only browser")
        click(d, "Release")
        n1 = s.state()["ticks"]
        st = wait_until(lambda: (x := s.state())["ticks"] > n1 + 500 and x, 10, "1 s of loop ticks")
        assert st["estop"], "a view-only browser released the e-stop"
        token_input = "//label[contains(., 'token')]/following::input[1]"
        field = wait_until(lambda: d.find_elements(By.XPATH, token_input), 20, "the token field")[0]
        type_into(d, field, "s3cret")
        click(d, "Unlock")
        wait_until(lambda: d.execute_script("return document.body.innerText.includes('commands enabled')"),
                   20, "the unlock to be acknowledged")  # fmt: skip
        click(d, "Release")
        click(d, "TS1a")
        wait_until(lambda: s.state()["strategy"] == "TS1a", 10, "TS1a once unlocked")
    finally:
        d.quit()
        s.close()


def test_second_browser_and_reload_keep_commanding(served, browser):
    other = _browser()
    try:
        other.get(served.url)
        click(other, "TS1c")
        wait_until(lambda: served.state()["strategy"] == "TS1c", 10, "TS1c from the second browser")
        wait_until(lambda: browser.execute_script("return document.body.innerText.includes('TS1c')"),
                   10, "the first browser to show TS1c")  # fmt: skip
        other.refresh()
        click(other, "TS0")
        wait_until(lambda: served.state()["strategy"] == "TS0", 10, "TS0 after a reload")
    finally:
        other.quit()


def test_uploaded_broken_bvh_is_reported_with_file_and_line(served, browser, tmp_path):
    bad = tmp_path / "broken_upload.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    inp = wait_until(
        lambda: browser.find_elements(By.CSS_SELECTOR, "input[type=file]"), 20, "the upload input"
    )
    inp[0].send_keys(str(bad))
    err = wait_until(lambda: served.state()["last_error"], 20, "the load error")
    assert "broken_upload.bvh:4" in err, err
    on_page = "return document.body.innerText.includes('broken_upload.bvh:4')"
    wait_until(lambda: browser.execute_script(on_page), 10, "the error on the page")
    assert served.state()["replay_t"] is None  # still on the virtual hands


def test_replay_mode_drives_the_robot_through_the_clip():
    s = Served("--mocap", f"replay:{REPO / 'recordings' / 'sample_all_strategies.bvh'}")
    try:
        st = wait_until(lambda: (x := s.state())["strategy"] == "TS1a" and x, 40, "the clip's TS1a")
        assert st["replay_t"] > 1.0 and not st["estop"]
    finally:
        s.close()


def test_broken_replay_file_is_refused_with_file_and_line(tmp_path):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    p = subprocess.run(
        [sys.executable, "-m", "app.cli", "serve", "--mocap", f"replay:{bad}", "--port", str(free_port())],
        cwd=REPO, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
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
    return loops[0], [k for k in _children(loops[0]) if "app.idle_filler" in _cmdline(k)]


def test_control_process_exits_when_the_console_process_is_killed():
    """No orphaned real-time loop: SIGKILL the parent, its control process must stop (and its filler)."""
    s = Served()
    kids = _children(s.proc.pid)
    _, fillers = _control_and_filler(s.proc.pid)
    s.proc.kill()
    s.proc.wait(5)
    gone = kids + fillers
    wait_until(lambda: not any(Path(f"/proc/{k}").exists() for k in gone), 10, "the control process to exit")


def test_idle_filler_shares_only_the_loops_cpu_and_a_stalled_loop_reports_its_misses():
    """The SCHED_IDLE filler sits on the loop's own CPU; a loop stopped for 0.15 s (SIGSTOP,
    as a host that takes the vCPU would) shows the stall in the status: a missed deadline
    overrun by the stall, in ``timing.recent_misses``."""
    s = Served()
    try:
        loop, fillers = _control_and_filler(s.proc.pid)
        loop_cpus = os.sched_getaffinity(loop)
        if len(os.sched_getaffinity(0)) >= 2:
            assert len(loop_cpus) == 1 and len(fillers) == 1, (loop_cpus, fillers)
            assert os.sched_getaffinity(fillers[0]) == loop_cpus  # pinned by its spawner
            wait_until(lambda: os.sched_getscheduler(fillers[0]) == os.SCHED_IDLE, 20, "SCHED_IDLE")
            assert "idle filler" in s.state()["scheduling"]  # the status says how the loop runs
        else:  # one CPU: nothing to pin, no filler
            assert fillers == []
        before = s.state()
        os.kill(loop, signal.SIGSTOP)
        try:
            time.sleep(0.15)  # the stimulus: a 150 ms stall of the loop process
        finally:
            os.kill(loop, signal.SIGCONT)
        n0 = before["ticks"]
        after = wait_until(lambda: (st := s.state())["ticks"] > n0 + 1000 and st, 20, "1000 more ticks")
        # every 2 ms period the stall swallowed counts as missed (skipped, not caught up)
        assert after["deadline_misses"] - before["deadline_misses"] >= 60, (before, after["deadline_misses"])
        assert after["timing"]["skipped_periods"] >= 60
        # wherever in the tick the stop fell (its work, its rest, its book-keeping), the
        # tick it hit ended > 0.1 s past its deadline
        over = [m["over_us"] for m in after["timing"]["recent_misses"]]
        assert max(over) > 100_000, after["timing"]["recent_misses"]
    finally:
        s.close()
    assert s.proc.returncode == 0
    wait_until(lambda: not any(Path(f"/proc/{k}").exists() for k in fillers), 5, "the filler to exit")


def test_live_suit_stream_drives_the_robot_and_a_stalled_or_dropped_stream_holds_it():
    """``--mocap axis:HOST:PORT``: a recording streamed like Axis Neuron's BVH broadcast over
    a real TCP socket drives the service; when the stream stalls the robot holds (TS0), and a
    dropped connection is shown and retried."""
    from axis_server import AxisServer

    server = AxisServer(REPO / "recordings" / "sample_all_strategies.bvh", frames=350)  # 7 s at 50 Hz
    s = Served("--mocap", f"axis:127.0.0.1:{server.port}")
    try:
        st = wait_until(lambda: (x := s.state())["strategy"] == "TS1a" and x, 40, "the streamed TS1a")
        assert st["mocap_source"] == "live" and st["live"]["state"] == "connected"
        assert st["live"]["frames"] > 100 and st["live"]["invalid_frames"] == 0
        wait_until(server.done.is_set, 30, "the end of the stream")
        # connected but silent: the frames go stale and the controller holds the robot
        st = wait_until(lambda: (x := s.state())["strategy"] == "TS0" and x, 10, "TS0 on a stalled stream")
        assert st["live"]["state"] == "connected" and st["mocap_age_s"] > 0.2
        server.release.set()  # the Axis software goes away
        st = wait_until(lambda: (x := s.state())["live"]["state"] != "connected" and x, 10, "the drop")
        assert st["strategy"] == "TS0" and not st["estop"]
    finally:
        server.release.set()
        s.close()


def test_bad_live_address_or_template_is_refused_clearly():
    p = subprocess.run(
        [sys.executable, "-m", "app.cli", "serve", "--mocap", "axis:localhost", "--port", str(free_port())],
        cwd=REPO, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert p.returncode == 2, p.stdout + p.stderr
    assert "axis:HOST:PORT" in p.stderr and "Traceback" not in p.stderr
    hand_only = REPO.parent / "shared" / "mocap" / "manipnet_teapot3_rightHand.bvh"  # no hips
    p = subprocess.run(
        [sys.executable, "-m", "app.cli", "serve", "--mocap", "axis:127.0.0.1:7001",
         "--mocap-template", str(hand_only), "--port", str(free_port())],
        cwd=REPO, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert p.returncode == 2, p.stdout + p.stderr
    assert f"mocap template {hand_only}" in p.stderr and "Traceback" not in p.stderr
