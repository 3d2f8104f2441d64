# ibug_controller ibug_node parameters, used by episode.launch.py and `neatnav launch`:
#   ros2 run ibug_controller ibug_node --ros-args --params-file ibug_controller.yaml
# Run the simulator with sensors: ibug_24 and max_wheel_cm_s: -1.0 (episode.launch.py and `neatnav launch`
# set both for controller ibug).
ibug_controller:
  ros__parameters:
    robot_name: bot0
    algorithm: ibug2         # ibug2 (I-Bug 2) or a bug of the zoo: wf, com, com1, bug2, alg1, alg2
    sensor_source: scan      # scan: the ring + wedge LaserScans + status | status: status alone (exact)
    # true works (the node's clock and log times follow /clock) but adds a /clock callback per tick,
    # about 0.3 ms of CPU here, a quarter of the lockstep loop. The episode's stamps are sim time anyway.
    use_sim_time: false
