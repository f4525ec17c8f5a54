"""``lta-console robot-sim`` and the robot end of the Zenoh link, for a simulated or a real robot."""
