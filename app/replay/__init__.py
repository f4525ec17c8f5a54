"""``lta-console replay``: a recorded mocap clip drives the controller headless; its report and metrics."""
