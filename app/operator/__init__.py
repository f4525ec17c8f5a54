"""The operator's input (virtual hands, a clip, a suit), its calibration, and an Axis-like BVH streamer."""
