"""Alg2 (bug-zoo-facts A8, `alg_2_controller.py` at 7870bd3): Com1's leave rule plus Alg1's hit points.

- Leave when the wall-side front ray reads nothing within 2 m, the distance (with its optional Gaussian
  noise) is < d_hit and the robot is more than 0.05 m from the hit point; the hit point is then stored.
- ROTATE_TO_GOAL like Com1's but 23 ticks straight and arc radius d_ref + 0.3, tolerance 0.05; a wall met
  while turning returns to WALL_FOLLOWING without a new hit record.
- Alg1's hit-point recognition and reversals (immediate at a hit, ROTATE_180 / TURN_COMP while following),
  with the per-hit false negative and per-tick false positive.
With p_FN = 1 it behaves as Com1 (paper §5.3).
"""

from __future__ import annotations

from ibug_controller.bugs import com1
from ibug_controller.bugs import machine as m

STRAIGHT_TICKS = 23.0  # Com1: 20
ARC_OFFSET_M = 0.3  # Com1: 0.4

RULES = m.rules(
    **{**com1.CHOICES, "straight_ticks": STRAIGHT_TICKS, "arc_offset_m": ARC_OFFSET_M, "hit_points": True}
)
