"""`neatnav bench` targets: one module per target (sim, network, evolve, ros, ray): `add_arguments`, `run`."""
