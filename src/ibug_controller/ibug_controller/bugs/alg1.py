"""Alg1 (bug-zoo-facts A7, `alg_1_controller.py` at 7870bd3): Bug2 with a hit-point list and reversals.

- Bug2's machinery with slope tolerance 0.02, hit threshold d_ref + 0.1 and the 0.5 m hit-point distance.
- A hit point is appended when the robot *leaves* its obstacle; a position matches a stored point within
  +-0.5 m in x and y.
- At a hit that matches a stored point (a true match not missed by the per-hit false-negative draw, or a
  per-tick false positive) the direction is reversed at once (the follower's align state turns the robot)
  and "already reversed" is set.
- While wall following, back at a stored point, not reversed yet and more than 0.5 m from the current hit
  point: reverse and ROTATE_180 (in place until the heading changed by > 3.04 rad), one tick of TURN_COMP,
  back to WALL_FOLLOWING.
- ROTATE_TO_GOAL -> FORWARD puts the wall on the left again and clears the reversal.
"""

from __future__ import annotations

from ibug_controller.bugs import bug2
from ibug_controller.bugs import common as c
from ibug_controller.bugs import machine as m

SLOPE_TOLERANCE = 0.02  # Bug2: 0.1

RULES = m.rules(
    **{**bug2.CHOICES, "hit_margin_m": c.HIT_MARGIN_M, "slope_tolerance": SLOPE_TOLERANCE, "hit_points": True}
)
