"""Sinks of the control loop's per-tick record that leave the process: Rerun telemetry
(``rerun_*``) and LeRobot datasets (``app.dataset``)."""
