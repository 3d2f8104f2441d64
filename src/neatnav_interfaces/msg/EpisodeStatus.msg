# Where one robot's episode stands after a tick: `<robot>/status`, published last in each tick.
# header.stamp = the tick's sim time (tick * 0.1 s since the episode's reset), header.frame_id = map.
std_msgs/Header header

string robot                  # robot name (topic prefix)
uint32 episode                # episodes started by this simulator, from 0
uint32 tick                   # ticks simulated in this episode (0 = just reset)
bool done                     # success or time limit reached
bool success                  # reached the goal (centre within the success radius)
bool collided                 # sticky crash flag
float64 path_length_m         # metres travelled by the centre in this episode
float64 distance_m            # centre-to-centre distance to the goal, metres
string env                    # environment name
string sensors                # sensor preset: evolved_12 | ibug_24 | range_only
string simulator              # the publishing simulator's instance (node, host, pid): tells two apart

# The tick's exact readings, in the units of the original controllers (what the policies consume):
float64 range_cm              # centre-to-centre distance to the goal in cm (goal_range is the same in m)
float64 bearing               # goal direction in the robot frame, rad, CCW positive, [-pi, pi]
float64 x                     # ground-truth pose in the map frame: metres and rad
float64 y
float64 yaw
float64[] proximity           # metres from each ray's start on the body surface, 0 = nothing hit, preset order
