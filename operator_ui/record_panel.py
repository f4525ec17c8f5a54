"""The console's *Record* panel: start / stop-and-keep / discard a dataset episode.

The buttons queue ``record`` commands on the service (``app.dataset.console_recorder``);
the panel shows the recorder's state from each snapshot. The operator's gesture does the
same from the suit (``lta_control.teleop.record_gesture``): both hands "OK" (11000) held
1 s starts or keeps, both hands "three" (10001) discards.
"""

from __future__ import annotations

from collections.abc import Callable

_ICONS = {"recording": "🔴", "starting": "🟡", "saving": "🟡", "discarding": "🟡"}


def record_markdown(rec: dict | None) -> str:
    """The panel's text for a snapshot's ``recording`` (ConsoleRecorder.status)."""
    if rec is None:
        return "recording off: start `lta-console serve --dataset DIR`"
    state = rec["state"]
    head = f"{_ICONS.get(state, '⚪')} **{state}**"
    if state == "recording":
        head += f" episode {rec['episode']}: {rec['seconds']:.1f} s, {rec['frames']} frames"
    total = "-" if rec["total"] is None else rec["total"]
    lines = [head, f"{rec['message']}", f"saved this session: {rec['saved']}; in the dataset: {total}"]
    if rec.get("error"):
        lines.append(f"**{rec['error']}**")
    return "  \n".join(lines)


class RecordPanel:
    """Builds the panel in ``gui`` (a viser GUI handle); ``submit`` queues a service
    command, ``guard`` wraps a callback with the console's access check."""

    def __init__(self, gui, submit: Callable[[str, object], None], guard: Callable, task: str) -> None:
        with gui.add_folder("Record (dataset)"):
            self.md = gui.add_markdown(record_markdown(None))
            self.task = gui.add_text("task", task)
            self.start = gui.add_button("Start episode", color="red")
            # Always enabled: the recorder refuses what its state does not allow and says so
            # in the panel (a button enabled by the server arrives late in a slow browser).
            self.keep = gui.add_button("Stop and keep")
            self.discard = gui.add_button("Discard")
            gui.add_markdown(
                "gesture: both hands **OK** `11000` held 1 s starts / keeps; both hands "
                "**three** `10001` held 1 s discards (the robot holds, TS0, meanwhile)"
            )
        self.start.on_click(guard(lambda _e: submit("record", ("start", self.task.value))))
        self.keep.on_click(guard(lambda _e: submit("record", ("keep",))))
        self.discard.on_click(guard(lambda _e: submit("record", ("discard",))))

    def draw(self, rec: dict | None) -> None:
        text = record_markdown(rec)
        if self.md.content != text:
            self.md.content = text
