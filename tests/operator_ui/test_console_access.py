"""Access control in the console: with a token, a browser is view-only until it enters it."""

from __future__ import annotations

from browser_helpers import click, new_browser, page_has, type_into_labelled
from serve_helpers import Served, wait_until


def _refused(s: Served, label: str) -> int:
    """How many events from the control labelled ``label...`` the console refused."""
    return sum(n for k, n in s.state()["access"]["refused"].items() if k.startswith(label))


def test_view_only_browser_cannot_command_until_it_enters_the_token():
    s = Served("--token", "s3cret")
    d = new_browser(scene=False)
    try:
        d.get(s.url)
        assert s.state()["access"]["token"]
        # each click first reaches the console and is refused there, so the robot's staying
        # put afterwards is the refusal's doing, not a click that never arrived
        click(d, "TS1a")
        wait_until(lambda: _refused(s, "TS1a") == 1, "the console to refuse the view-only TS1a")
        st = s.ticks_after(500, "1 s of loop ticks")
        assert st["strategy"] == "TS0" and st["right_code"] == "00000"
        click(d, "E-STOP")  # stopping is never gated
        wait_until(lambda: s.state()["estop"], "e-stop from a view-only browser")
        click(d, "Release")
        wait_until(lambda: _refused(s, "Release") == 1, "the console to refuse the view-only release")
        st = s.ticks_after(500, "1 s of loop ticks")
        assert st["estop"], "a view-only browser released the e-stop"
        type_into_labelled(d, "token", "s3cret")
        click(d, "Unlock")
        wait_until(lambda: page_has(d, "commands enabled"), "the unlock to be acknowledged")
        click(d, "Release")
        wait_until(lambda: not s.state()["estop"], "the release once unlocked")
        click(d, "TS1a")
        wait_until(lambda: s.state()["strategy"] == "TS1a", "TS1a once unlocked")
        # the same clicks, unlocked, went through: none more was refused
        assert _refused(s, "TS1a") == 1 and _refused(s, "Release") == 1, s.state()["access"]
    finally:
        d.quit()
