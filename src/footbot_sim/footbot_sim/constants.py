"""Physical constants of the simulated Foot-bot and of the ARGoS set-up of the paper (facts §4).

ARGoS writes its constants as C++ float literals, which become these doubles (argos-dynamics-facts §2).
The drive uses them exactly: closed-loop agreement with the ARGoS logs depends on the last digits.
"""

BODY_RADIUS_M = 0.0850367546081543  # foot-bot body disc, 0.085036758f
WHEEL_BASE_M = 0.14  # inter-wheel distance (nominal)
MAX_WHEEL_CM_S = 34.35  # wheel speed clamp, cm/s
DT_S = 0.1  # one control tick at 10 Hz
TICKS_PER_S = 10

# ARGoS dynamics2d drive (argos-dynamics-facts §2-§3)
ARGOS_CM_TO_M = 0.009999999776482582  # 0.01f: wheel speeds arrive in cm/s
ARGOS_HALF = 0.5  # 0.5f
ARGOS_WHEEL_BASE_M = 0.14000000059604645  # 0.14f
ARGOS_BODY_MASS_KG = 1.600000023841858  # 1.6f
ARGOS_GRIPPER_MASS_KG = 0.08  # m_fMass / 20 on a body pinned at the centre
ARGOS_MAX_FORCE_N = 15.0  # pivot joint to the kinematic control body
ARGOS_MAX_TORQUE_NM = 150.0  # gear joint to the control body
ARGOS_SUBSTEPS = 10  # physics steps per 0.1 s tick
ARGOS_SUBSTEP_S = DT_S / ARGOS_SUBSTEPS
# Largest change of the world-frame velocity in one substep: the 15 N joint on 1.68 kg (0.0892857 m/s).
ARGOS_MAX_DV_M_S = ARGOS_MAX_FORCE_N * ARGOS_SUBSTEP_S / (ARGOS_BODY_MASS_KG + ARGOS_GRIPPER_MASS_KG)
ROBOT_FRICTION = 0.7
WALL_FRICTION = 0.1
ARGOS_WALL_MU = ROBOT_FRICTION * WALL_FRICTION  # Chipmunk multiplies the two: 0.07
COLLISION_SLOP_M = 0.1  # Chipmunk slop: overlaps below it are never corrected
