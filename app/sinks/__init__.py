"""Where the loop's output leaves the process: Rerun telemetry (``rerun_*``), the status endpoint."""
