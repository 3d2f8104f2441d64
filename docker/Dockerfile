# neatnav on the official ROS 2 Jazzy image: colcon-builds ros2_ws and runs one episode with ros2 launch.
#   docker build -f docker/Dockerfile -t neatnav .            (from the repository root)
#   docker run --rm -v $PWD/../shared:/shared:ro neatnav       (the default command below)
FROM ros:jazzy

SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive \
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    ROS_DOMAIN_ID=57 \
    RMW_IMPLEMENTATION=rmw_fastrtps_cpp \
    RMW_FASTRTPS_PUBLICATION_MODE=SYNCHRONOUS \
    PIP_BREAK_SYSTEM_PACKAGES=1

# ROS-side dependencies from apt (the message packages and launch come with ros:jazzy's ros-core/base);
# rosidl_default_generators builds neatnav_interfaces, tf2_msgs is a ROS package here (no venv build).
RUN apt-get update && apt-get install -y --no-install-recommends \
        python3-pip python3-numpy python3-colcon-common-extensions \
        ros-jazzy-rmw-fastrtps-cpp ros-jazzy-launch-ros ros-jazzy-std-srvs ros-jazzy-nav-msgs \
        ros-jazzy-sensor-msgs ros-jazzy-geometry-msgs ros-jazzy-tf2-msgs ros-jazzy-rosgraph-msgs \
        ros-jazzy-rosidl-default-generators \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /neatnav
# Pure-Python/numba dependencies pinned as in requirements.lock (the ROS wheels and the venv's interface
# build tools there are replaced by apt and the image's own CMake).
COPY requirements.lock ./
RUN grep -v -E '^(ros-jazzy-|catkin-pkg|docutils|cmake)' requirements.lock | grep -v '^#' > /tmp/requirements.txt \
    && pip3 install --no-cache-dir -r /tmp/requirements.txt

COPY src ./src
COPY ros2_ws ./ros2_ws
RUN source /opt/ros/jazzy/setup.bash \
    && cd ros2_ws \
    && colcon build --symlink-install --event-handlers console_direct+

# Defaults: I-Bug on the paper's third test environment, 10x real time; override ENV_FILE / CONTROLLER /
# GENOME. `exec`: ros2 launch replaces the shell, so the SIGINT of `docker stop`-like signals and of Ctrl-C
# (`docker run -it`, best with --init) reaches it and it stops the nodes cleanly (docker/check.sh).
ENV ENV_FILE=/shared/datasets/kim209/envs/rand_env_3.png CONTROLLER=ibug GENOME=""
CMD source /opt/ros/jazzy/setup.bash && source /neatnav/ros2_ws/install/setup.bash \
    && exec ros2 launch evolution_manager episode.launch.py env:="${ENV_FILE}" controller:="${CONTROLLER}" \
       genome:="${GENOME}" lockstep:=false real_time_factor:=10.0
