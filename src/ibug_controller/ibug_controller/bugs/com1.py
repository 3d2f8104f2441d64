"""Com1 (bug-zoo-facts A5, code name `i_bug`, `i_bug_controller.py` at 7870bd3): Com with a distance memory.

- At each hit (FORWARD, d_wall < d_ref + 0.1) d_hit = the goal distance from odometry (with the distance
  noise: a Gaussian draw around it each tick, sigma in m).
- Leave when the front-left ray reads nothing within 2 m, the distance is < d_hit and the robot is more
  than 0.05 m from the hit point in x or y.
- ROTATE_TO_GOAL: tolerance 0.05 rad, 20 ticks straight, arc radius d_ref + 0.4; a wall met while turning
  returns to WALL_FOLLOWING without a new hit record (d_hit stays that of the last hit, 1000 before any).
This is I-Bug 1 of ibug-facts §4.5.
"""

from __future__ import annotations

from typing import Any

from ibug_controller.bugs import machine as m

BEARING_TOLERANCE = 0.05
STRAIGHT_TICKS = 20.0
ARC_OFFSET_M = 0.4
LEAVE_MIN_MOVE_M = 0.05

CHOICES: dict[str, Any] = {
    "leave": m.LEAVE_FRONT_FREE,
    "distance_memory": True,
    "leave_min_move_m": LEAVE_MIN_MOVE_M,
    "rotation": m.ROTATE_ARC,
    "bearing_tolerance": BEARING_TOLERANCE,
    "straight_ticks": STRAIGHT_TICKS,
    "arc_offset_m": ARC_OFFSET_M,
}
RULES = m.rules(**CHOICES)
