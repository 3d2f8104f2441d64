"""The whole-episode kernel: every robot's whole episode (move, sense, network, wheels) in one numba call.

The per-tick path (`footbot_sim.episode.run_episodes` with a `GenomePolicy`) crosses from Python into
numba twice a tick for the whole batch and builds the observation, the inputs and the wheel commands in
between. This kernel runs the same per-robot functions, tick after tick, inside one compiled loop per
robot, in parallel over robots:

    tick_robot, sense_one (footbot_sim._kernels)  ->  fill_input_row (policy_kernel)
        ->  activate_robot (batched_kernel)  ->  wheel = WHEEL_OFFSET + WHEEL_GAIN * output

One physics and one network semantics with two drivers: robots are independent, and each robot's ticks
run in the per-tick path's order, so every result is bit for bit that of the per-tick path (the tests
compare them). A robot stops as soon as it is done, so finished robots cost nothing (the batch compacts
itself). No trajectories: the per-tick path serves recordings.
"""

from __future__ import annotations

import math

import numpy as np
from footbot_sim._kernels import (
    Drive,
    Geometry,
    Motion,
    Poses,
    Readings,
    Sensing,
    Status,
    sense_one,
    tick_robot,
)
from footbot_sim.jit import compiled_as, hot
from numba import prange

from neatgru_controller.batched_kernel import Program, State, Topology, activate_robot
from neatgru_controller.policy import WHEEL_GAIN_CM_S, WHEEL_OFFSET_CM_S
from neatgru_controller.policy_kernel import fill_input_row

# controller: use_bearing (the inputs include bearing and rays), n_inputs
Controller = tuple[bool, int]
# episode outputs: wheels [N, 2] (the last command, scratch), non_finite [N] (ticks with a NaN/inf command)
EpisodeOutputs = tuple[np.ndarray, np.ndarray]
# scratch, one row per robot: inputs [N, n_inputs], neuron sums [N, max_nodes], contact [N, cells, 6]
Scratch = tuple[np.ndarray, np.ndarray, np.ndarray]


@hot()
def run_robot_episode(
    k: int,
    geometry: Geometry,
    poses: Poses,
    drive: Drive,
    status: Status,
    motion: Motion,
    sensing: Sensing,
    readings: Readings,
    topology: Topology,
    program: Program,
    network: State,
    controller: Controller,
    outputs: EpisodeOutputs,
    inputs_row: np.ndarray,
    sums: np.ndarray,
    contact: np.ndarray,
) -> None:
    """Robot k's episode from its current state to done, in the per-tick path's order.

    The robot lives in local variables for the whole episode (read from the batch arrays at the start,
    written back at the end), and each tick calls the per-tick path's own functions on them: `tick_robot`
    (what `move_robot` runs), `sense_one` (what `sense_robot` runs), `fill_input_row`, `activate_robot`.
    Tick 1 moves with the command in `wheels[k]` (zero); then, until done: move, sense, inputs, network,
    wheels.
    """
    solid, clearance, boxes, box_cells, lower_left, goal, cell = geometry
    world, xs, ys, yaws = poses
    vxs, vys, omegas = drive
    collided_all, done_all, success_all, steps_all, path_all = status
    ray_cos, ray_sin, ray_origin, ray_length, use_range, use_bearing_rays = sensing
    proximity, range_all, bearing_all = readings
    use_bearing, _ = controller
    wheels, non_finite = outputs
    output_nodes = topology[8]
    w = world[k]
    left_x = lower_left[w, 0]
    low_y = lower_left[w, 1]
    goal_x = goal[w, 0]
    goal_y = goal[w, 1]
    boxes_w = box_cells[w]
    proximity_k = proximity[k]  # empty when the sensors have no rays (no-bearing)
    act_k = network[1][k]
    g = network[0][k]
    out_left = output_nodes[g, 0]
    out_right = output_nodes[g, 1]
    x, y, yaw = xs[k], ys[k], yaws[k]
    vx, vy, omega = vxs[k], vys[k], omegas[k]
    steps, path_length = steps_all[k], path_all[k]
    collided = collided_all[k]
    left = wheels[k, 0]
    right = wheels[k, 1]
    faults = non_finite[k]
    done = done_all[k]
    success = success_all[k]
    range_cm = 0.0
    bearing = 0.0
    while not done:
        x, y, yaw, vx, vy, omega, touched, steps, path_length, success, done = tick_robot(
            solid,
            clearance,
            w,
            left_x,
            low_y,
            cell,
            goal_x,
            goal_y,
            motion,
            x,
            y,
            yaw,
            vx,
            vy,
            omega,
            steps,
            path_length,
            left,
            right,
            contact,
        )
        if touched:
            collided = True
        range_cm, bearing = sense_one(
            solid,
            clearance,
            boxes,
            boxes_w,
            w,
            left_x,
            low_y,
            cell,
            x,
            y,
            yaw,
            goal_x,
            goal_y,
            ray_cos,
            ray_sin,
            ray_origin,
            ray_length,
            use_range,
            use_bearing_rays,
            proximity_k,
        )
        if done:
            break
        fill_input_row(range_cm, bearing, proximity_k, use_bearing, inputs_row)
        activate_robot(k, topology, program, network, inputs_row, sums)
        left = WHEEL_OFFSET_CM_S + WHEEL_GAIN_CM_S * act_k[out_left]
        right = WHEEL_OFFSET_CM_S + WHEEL_GAIN_CM_S * act_k[out_right]
        # A controller fault: the engine drives such a wheel at 0 cm/s; counted per robot.
        if not (math.isfinite(left) and math.isfinite(right)):
            faults += 1
    xs[k], ys[k], yaws[k] = x, y, yaw
    vxs[k], vys[k], omegas[k] = vx, vy, omega
    steps_all[k], path_all[k] = steps, path_length
    collided_all[k], done_all[k], success_all[k] = collided, done, success
    range_all[k], bearing_all[k] = range_cm, bearing
    wheels[k, 0] = left
    wheels[k, 1] = right
    non_finite[k] = faults


def _run_all(
    geometry: Geometry,
    poses: Poses,
    drive: Drive,
    status: Status,
    motion: Motion,
    sensing: Sensing,
    readings: Readings,
    topology: Topology,
    program: Program,
    network: State,
    controller: Controller,
    outputs: EpisodeOutputs,
    scratch: Scratch,
) -> None:
    """Every robot's whole episode, in place."""
    inputs, sums, contact = scratch
    for k in prange(poses[1].shape[0]):
        run_robot_episode(
            k,
            geometry,
            poses,
            drive,
            status,
            motion,
            sensing,
            readings,
            topology,
            program,
            network,
            controller,
            outputs,
            inputs[k],
            sums[k],
            contact[k],
        )


# One body compiled twice (threads for big batches, the calling thread for small ones): bit-identical.
run_episodes_threaded = compiled_as(_run_all, "run_episodes_threaded", parallel=True)
run_episodes_serial = compiled_as(_run_all, "run_episodes_serial", parallel=False)
