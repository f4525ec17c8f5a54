"""The console's *Hands* panel: each digit's live flexion as a bar between its open and closed
marks, the active calibration, and the *Calibrate* button (timed prompts, app.operator.live_calibration).

A bar spans flexion -0.25 .. 1.25 (0 = the open reference posture, 1 = the fist); ``|`` marks
the decoder's open-below and close-above thresholds, so an operator sees why a digit does or
does not read closed.
"""

from __future__ import annotations

from collections.abc import Callable

from lta_control.types import DIGITS

LO, HI, WIDTH = -0.25, 1.25, 24


def bar(x: float | None, open_below: float, close_above: float) -> str:
    """A text bar of flexion ``x`` with the two threshold marks (fixed width)."""
    cells = [" "] * WIDTH

    def col(v: float) -> int:
        return min(WIDTH - 1, max(0, round((v - LO) / (HI - LO) * (WIDTH - 1))))

    if x is not None and x == x:  # not NaN
        for i in range(col(x) + 1):
            cells[i] = "█"
    for v in (open_below, close_above):
        cells[col(v)] = "|" if cells[col(v)] == " " else "┃"
    value = "  -  " if x is None or x != x else f"{x:+.2f}"
    return "".join(cells) + f" {value}"


def hands_markdown(hands: dict | None) -> str:
    """The panel's text for a snapshot's ``hands`` (see ControlService._hands)."""
    if not hands:
        return "no hand data"
    cal = hands.get("calibration")
    lines = [
        f"**calibration:** {cal}" if cal else f"**no calibration** ({hands.get('references') or 'defaults'})"
    ]
    if hands.get("prompt"):
        lines.append(f"## {hands['prompt']}")
    rows = []
    for side in ("left", "right"):
        h = hands.get(side) or {}
        flex = h.get("flexion")
        for d, name in enumerate(DIGITS):
            x = None if flex is None else flex[d]
            rows.append(f"{side[0].upper()} {name:6s} {bar(x, h['open_below'][d], h['close_above'][d])}")
    lines.append("```\n" + "\n".join(rows) + "\n```")
    return "  \n".join(lines)


class HandPanel:
    """Builds the panel in ``gui`` (a viser GUI handle); ``submit`` queues a service command,
    ``guard`` wraps a callback with the console's access check."""

    def __init__(self, gui, submit: Callable[[str, object], None], guard: Callable) -> None:
        with gui.add_folder("Hands"):
            self.md = gui.add_markdown("no hand data")
            self.button = gui.add_button("Calibrate")
            gui.add_markdown("open both hands, then make two fists, 3 s each; the robot holds meanwhile")
        self.button.on_click(guard(lambda _e: submit("calibrate", None)))

    def draw(self, hands: dict | None) -> None:
        self.md.content = hands_markdown(hands)
