# ibug_controller ibug_node parameters, used by episode.launch.py and `neatnav launch`:
#   ros2 run ibug_controller ibug_node --ros-args --params-file ibug_controller.yaml
# Run the simulator with sensors: ibug_24 and max_wheel_cm_s: -1.0 (simulator_ibug overrides).
ibug_controller:
  ros__parameters:
    robot_name: bot0
    sensor_source: scan      # scan: the ring + wedge LaserScans + status | status: status alone (exact)
    use_sim_time: true       # log times follow /clock
