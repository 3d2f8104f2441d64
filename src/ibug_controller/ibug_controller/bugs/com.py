"""Com (bug-zoo-facts A4, `com_bug_controller.py` at 7870bd3): leave the wall as soon as the way ahead is
free, with no distance memory.

- ROTATE_TO_GOAL (initial): turn away from the wall in place on the first rotation or with the goal on
  the non-wall side, else straight for 23 ticks then arc toward the wall, radius d_ref + 0.2; FORWARD
  when |bearing| < 0.1 rad; a wall within d_ref + 0.1 is a new hit (inferred: Com1 is said to differ by
  *not* recording it).
- FORWARD (1, 0); a hit is RANSAC d_wall < d_ref + 0.1: the hit point is recorded.
- WALL_FOLLOWING (left wall): leave when the front-left ray reads nothing within 2 m and the robot is more
  than 0.05 m from the hit point in x or y.
"""

from __future__ import annotations

from typing import Any

from ibug_controller.bugs import machine as m

BEARING_TOLERANCE = 0.1  # 0.05 at 02889c1
STRAIGHT_TICKS = 23.0
ARC_OFFSET_M = 0.2
LEAVE_MIN_MOVE_M = 0.05

CHOICES: dict[str, Any] = {
    "leave": m.LEAVE_FRONT_FREE,
    "distance_memory": False,
    "leave_min_move_m": LEAVE_MIN_MOVE_M,
    "rotation": m.ROTATE_ARC,
    "bearing_tolerance": BEARING_TOLERANCE,
    "straight_ticks": STRAIGHT_TICKS,
    "arc_offset_m": ARC_OFFSET_M,
    "rotation_hit_records": True,
}
RULES = m.rules(**CHOICES)
