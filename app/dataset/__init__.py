"""Demonstration datasets in LeRobot's v3.0 layout, written with pyarrow and PyAV.

``layout`` (paths, durable file writes), ``features`` (the columns and ``info.json``),
``stats`` (per-episode and aggregated statistics), ``video_encoder`` (the encoder
process), ``writer`` (episodes, committed one at a time), ``frame_sink`` (the loop's
sink that samples frames), ``record`` / ``check`` / ``replay`` (the commands).
"""
