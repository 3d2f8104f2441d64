"""Bug2 (bug-zoo-facts A6, `bug_2_controller.py` at 7870bd3): leave the wall on the M-line.

- The M-line slope is fixed on the first tick from the goal offset and, paper-era, the *absolute* start
  position (frames mixed; harmless on the kim mazes, whose start and goal share the diagonal);
  `CFG_CORRECTED_MLINE` uses the goal offset alone.
- ROTATE_TO_GOAL (initial): in place toward the sign of the bearing until |bearing| < 0.05; walls are not
  checked while turning.
- FORWARD (1, 0); a hit is d_wall < d_ref (no + 0.1): hit point and d_hit recorded.
- WALL_FOLLOWING (left wall): leave when the slope to the goal is within 0.1 of the M-line's, the goal
  still lies at larger x, the distance is < d_hit and the robot is more than 0.5 m from the hit point in x
  or y. There is no "back at the hit point: unreachable" exit.
"""

from __future__ import annotations

from typing import Any

from ibug_controller.bugs import machine as m

BEARING_TOLERANCE = 0.05
SLOPE_TOLERANCE = 0.1
LEAVE_MIN_MOVE_M = 0.5
HIT_MARGIN_M = 0.0  # the hit is d_wall < d_ref

CHOICES: dict[str, Any] = {
    "leave": m.LEAVE_M_LINE,
    "distance_memory": True,
    "leave_min_move_m": LEAVE_MIN_MOVE_M,
    "rotation": m.ROTATE_IN_PLACE,
    "bearing_tolerance": BEARING_TOLERANCE,
    "hit_margin_m": HIT_MARGIN_M,
    "slope_tolerance": SLOPE_TOLERANCE,
}
RULES = m.rules(**CHOICES)
