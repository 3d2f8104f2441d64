"""neatnav, the application: the `neatnav` command-line tool, the demo and the benchmarks.

A thin layer over the library packages (footbot_sim, ibug_controller, neatgru_controller,
evolution_manager): its modules parse arguments and call library functions; nothing below imports it.
"""
