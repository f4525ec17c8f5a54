"""The console's redraw thread's figures: rate, redraws, and the redraws that raised.

A daemon thread that dies leaves every browser on its last frame while clicks still reach
the service, which looks like a frozen page. So a redraw that raises is counted, its
traceback logged the first time its message is seen, and the thread goes on; the status
endpoint's ``ui`` says how many failed and why.
"""

from __future__ import annotations

import logging
import traceback
from dataclasses import dataclass

log = logging.getLogger(__name__)


@dataclass
class UiHealth:
    hz: float = 0.0  # measured redraw rate over the last second, Hz
    updates: int = 0  # redraws attempted
    errors: int = 0  # redraws that raised (each skipped)
    last_error: str | None = None

    def failed(self, exc: Exception) -> None:
        """Count a redraw that raised ``exc``; log its traceback if its message is new."""
        self.errors += 1
        msg = f"{type(exc).__name__}: {exc}"
        if msg != self.last_error:
            trace = "".join(traceback.format_exception(exc))
            log.error("console redraw failed (%d so far): %s", self.errors, trace)
        self.last_error = msg

    def as_dict(self, alive: bool) -> dict:
        """For the status endpoint; ``alive``: whether the redraw thread still runs."""
        return {"hz": self.hz, "updates": self.updates, "errors": self.errors,
                "last_error": self.last_error, "alive": alive}  # fmt: skip
