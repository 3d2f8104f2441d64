#!/usr/bin/env bash
# Build the neatnav Jazzy image and smoke-test it, on a machine with a docker engine:
#   docker/check.sh [SHARED_DIR]          (from anywhere; SHARED_DIR defaults to ../shared of the repository)
# Checks, in order: the image builds; ros2 finds the four packages, their executables and neatnav's
# interfaces; `ros2 launch evolution_manager episode.launch.py` runs an I-Bug episode whose status a
# `ros2 topic echo` hears; Ctrl-C as a terminal sends it (SIGINT to launch and to the nodes, then launch's
# own SIGINT to each node: two in a row) stops both nodes cleanly: no traceback, no "process has died",
# each node "finished cleanly". Exit status 0 when
# every check passes; otherwise the failing check's name and the container's log, status 1.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
shared="$(cd "${1:-$repo/../shared}" && pwd)"
image="${NEATNAV_IMAGE:-neatnav:check}"
name="neatnav-check-$$"
ros="source /opt/ros/jazzy/setup.bash && source /neatnav/ros2_ws/install/setup.bash"

fail() {
    echo "docker/check.sh: FAILED: $1" >&2
    if docker container inspect "$name" >/dev/null 2>&1; then
        docker logs "$name" >&2 || true
    fi
    exit 1
}

cleanup() {
    docker rm -f "$name" >/dev/null 2>&1 || true
}
trap cleanup EXIT

command -v docker >/dev/null || fail "no docker command on PATH"
docker info >/dev/null 2>&1 || fail "no docker engine answers (docker info)"
[ -f "$shared/datasets/kim209/envs/rand_env_3.png" ] || fail "no kim209 mazes under $shared (give SHARED_DIR)"

echo "== build $image"
docker build -f "$repo/docker/Dockerfile" -t "$image" "$repo" || fail "docker build"

echo "== packages, executables and interfaces"
packages="$(docker run --rm "$image" bash -c "$ros && ros2 pkg list")" || fail "ros2 pkg list"
for package in footbot_sim ibug_controller neatgru_controller evolution_manager neatnav_interfaces; do
    grep -qx "$package" <<<"$packages" || fail "ros2 pkg list has no $package"
done
executables="$(docker run --rm "$image" bash -c "$ros && ros2 pkg executables")" || fail "ros2 pkg executables"
for executable in "footbot_sim simulator_node" "ibug_controller ibug_node" \
    "neatgru_controller genome_controller_node" "evolution_manager manager_node"; do
    grep -qx "$executable" <<<"$executables" || fail "ros2 pkg executables has no '$executable'"
done
docker run --rm "$image" bash -c "$ros && ros2 interface show neatnav_interfaces/msg/EpisodeStatus" \
    >/dev/null || fail "ros2 interface show neatnav_interfaces/msg/EpisodeStatus"

echo "== one I-Bug episode with ros2 launch (the image's default command)"
docker run -d --init --name "$name" -v "$shared:/shared:ro" "$image" >/dev/null || fail "docker run"
for _ in $(seq 1 120); do
    if docker logs "$name" 2>&1 | grep -q "bug controller ready"; then
        break
    fi
    sleep 1
done
docker logs "$name" 2>&1 | grep -q "bug controller ready" || fail "the bug controller never said it was ready"
docker exec "$name" bash -c "$ros && timeout 60 ros2 topic echo --once /bot0/status" >/dev/null \
    || fail "ros2 topic echo heard no /bot0/status"

echo "== Ctrl-C as a terminal sends it: SIGINT to launch and to every node, then launch's own to the nodes"
# kill -INT -1 reaches every process of the container but the init (tini) and the caller: ros2 launch and
# both nodes, as the terminal's Ctrl-C reaches its whole process group; launch then sends each node its own.
docker exec "$name" bash -c 'kill -INT -1' || fail "docker exec kill -INT -1"
status="$(timeout 60 docker wait "$name")" || fail "the container did not stop within 60 s of SIGINT"
log="$(docker logs "$name" 2>&1)"
if grep -q "Traceback" <<<"$log"; then fail "a traceback on SIGINT"; fi
if grep -q "process has died" <<<"$log"; then fail "launch reports a node that died"; fi
clean="$(grep -c "process has finished cleanly" <<<"$log" || true)"
[ "$clean" -ge 2 ] || fail "$clean of 2 nodes finished cleanly"
echo "docker/check.sh: all checks passed (ros2 launch exited with status $status)"
