# footbot_sim simulator_node parameters (the node's defaults), used by episode.launch.py and `neatnav launch`:
#   ros2 run footbot_sim simulator_node --ros-args --params-file simulator.yaml -p environment:=/path/env.png
# Units: SI except where a name says otherwise (max_wheel_cm_s is the original controllers' cm/s).
simulator:
  ros__parameters:
    environment: ""          # our JSON format or an original PNG; empty = generate_environment(seed)
    seed: 0
    sensors: evolved_12      # evolved_12 | ibug_24 | range_only
    lockstep: true           # step once per command received (as fast as the loop goes)
    real_time_factor: 1.0    # when not lockstep: 1.0 = 10 Hz, k = k x 10 Hz
    robot_name: bot0         # topic prefix and frame prefix (<robot>/base_link, <robot>/proximity)
    success_radius_m: 1.0
    time_limit_ticks: 3000   # 300 s of sim time at 10 Hz
    max_wheel_cm_s: 34.35    # wheel clamp; < 0 = none (the I-Bug bridge does not saturate)
    physics: argos           # argos (ARGoS dynamics2d drive and contact) | kinematic (unicycle)
    autostart: true          # start the first episode once min_subscribers nodes listen to status
    min_subscribers: 1
    auto_reset: false        # start a new episode when one ends
    map_frame: map
    odom_frame: odom
    wait_for_recorder: false # lockstep: step only once the recorder acknowledged the tick (recorded_tick)
    recorder_timeout_s: 60.0 # ...and stop waiting for a recorder silent this long (warning)
    use_sim_time: false      # the simulator is the /clock source and paces itself on the steady clock
