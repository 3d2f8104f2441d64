"""footbot_sim: the Foot-bot simulator library of neatnav (environments, A*, batched engine, pymunk engine)."""
