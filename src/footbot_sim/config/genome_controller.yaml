# neatgru_controller genome_controller_node parameters, used by episode.launch.py and `neatnav launch`:
#   ros2 run neatgru_controller genome_controller_node --ros-args --params-file genome_controller.yaml \
#       -p genome:=/path/g1
genome_controller:
  ros__parameters:
    genome: ""               # required: original text or neatnav JSON genome file
    task_io: bearing         # bearing (EVOLVED_12 rays + range + bearing) | no-bearing (range only)
    robot_name: bot0
    sensor_source: scan      # scan: LaserScan + status | status: status alone (float64, exact)
    # true works (the node's clock and log times follow /clock) but adds a /clock callback per tick,
    # about 0.3 ms of CPU here, a quarter of the lockstep loop. The episode's stamps are sim time anyway.
    use_sim_time: false
