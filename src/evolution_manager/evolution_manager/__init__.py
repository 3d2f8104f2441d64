"""evolution_manager, the library of neatnav's evolution, in layers (each imports only those below it):

- `experiment/`: what the bearing and no-bearing experiments are (tasks, fitness);
- `ros/`: the ROS 2 protocol (no rclpy), QoS, node processes, evaluation client, episodes and bags;
- `evaluation/`: evaluators (in-process, processes, ROS workers), work items, test-set showcases;
- `run/`: the run loop, config, checkpoints, CSV / MCAP logs, atomic writes, campaigns;
- `report/`: discovery of runs, figures, tables;
- `nodes/`: ROS 2 node shells over the above.
The `neatnav` application package (CLI, demo, benchmarks) sits above it.
"""
