"""Physical constants of the simulated Foot-bot and of the ARGoS set-up of the paper (facts §4)."""

BODY_RADIUS_M = 0.085036758  # foot-bot body disc
WHEEL_BASE_M = 0.14  # inter-wheel distance
MAX_WHEEL_CM_S = 34.35  # wheel speed clamp, cm/s
DT_S = 0.1  # one control tick at 10 Hz
TICKS_PER_S = 10
