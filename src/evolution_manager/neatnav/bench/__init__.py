"""`neatnav bench` targets owned by the application (sim lives in footbot_sim.bench for now)."""
