"""evolution_manager library of neatnav."""
