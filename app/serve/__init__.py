"""``lta-console serve``: the real-time control service, its process, options, snapshots and helpers."""
