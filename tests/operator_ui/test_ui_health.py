"""The console's redraw-thread figures (operator_ui.ui_health)."""

from __future__ import annotations

import logging

from operator_ui.ui_health import UiHealth


def test_a_failed_redraw_is_counted_and_its_trace_logged_once_per_message(caplog) -> None:
    h = UiHealth()
    caplog.set_level(logging.ERROR, logger="operator_ui.ui_health")
    for _ in range(3):
        try:
            {}["feet"]
        except KeyError as exc:
            h.failed(exc)
    try:
        raise ValueError("bad pose")
    except ValueError as exc:
        h.failed(exc)
    assert h.errors == 4 and h.last_error == "ValueError: bad pose"
    logged = [r.getMessage() for r in caplog.records]
    assert len(logged) == 2  # the repeated KeyError once, then the new message
    assert "KeyError" in logged[0] and "Traceback" in logged[0] and "test_ui_health.py" in logged[0]
    assert h.as_dict(alive=True) == {
        "hz": 0.0, "updates": 0, "errors": 4, "last_error": "ValueError: bad pose", "alive": True,
    }  # fmt: skip
