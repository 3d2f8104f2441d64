"""ibug_controller library of neatnav."""
