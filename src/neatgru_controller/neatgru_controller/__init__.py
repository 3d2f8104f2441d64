"""neatgru_controller library of neatnav."""
