"""The one control loop (runner), its clocks, heap and signal handling, and the remote-link watchdog."""
