"""The project's one root exception.

Every error the project raises on purpose derives from :class:`LtaError` (the WBC's
``WbcError``, the estimator's, the BVH reader's, the robot registry's, the CLI's option
errors), so a caller can catch "anything lta-console refused" in one clause and let real
bugs through. Messages name the bad value and the valid choices.
"""

from __future__ import annotations


class LtaError(Exception):
    """Root of every lta-console error."""
