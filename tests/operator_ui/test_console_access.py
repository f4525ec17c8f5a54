"""Access control in the console: with a token, a browser is view-only until it enters it."""

from __future__ import annotations

from browser_helpers import click, new_browser, page_has, type_into_labelled
from serve_helpers import Served, wait_until


def test_view_only_browser_cannot_command_until_it_enters_the_token():
    s = Served("--token", "s3cret")
    d = new_browser(scene=False)
    try:
        d.get(s.url)
        click(d, "TS1a")
        st = s.ticks_after(500, "1 s of loop ticks")
        assert st["strategy"] == "TS0" and st["right_code"] == "00000"
        click(d, "E-STOP")  # stopping is never gated
        wait_until(lambda: s.state()["estop"], "e-stop from a view-only browser")
        click(d, "Release")
        st = s.ticks_after(500, "1 s of loop ticks")
        assert st["estop"], "a view-only browser released the e-stop"
        type_into_labelled(d, "token", "s3cret")
        click(d, "Unlock")
        wait_until(lambda: page_has(d, "commands enabled"), "the unlock to be acknowledged")
        click(d, "Release")
        wait_until(lambda: not s.state()["estop"], "the release once unlocked")
        click(d, "TS1a")
        wait_until(lambda: s.state()["strategy"] == "TS1a", "TS1a once unlocked")
    finally:
        d.quit()
