"""The whole-episode kernel: every robot's whole episode (move, sense, network, wheels) in one numba call.

The per-tick path (`footbot_sim.episode.run_episodes` with a `GenomePolicy`) crosses from Python into
numba twice a tick for the whole batch and builds the observation, the inputs and the wheel commands in
between. This kernel runs the same per-robot functions, tick after tick, inside one compiled loop per
robot, in parallel over robots:

    move_robot, sense_robot (footbot_sim._kernels)  ->  fill_input_row (policy_kernel)
        ->  activate_robot (batched_kernel)  ->  wheel = WHEEL_OFFSET + WHEEL_GAIN * output

One physics and one network semantics with two drivers: robots are independent, and each robot's ticks
run in the per-tick path's order, so every result is bit for bit that of the per-tick path (the tests
compare them). A robot stops as soon as it is done, so finished robots cost nothing (the batch compacts
itself). No trajectories: the per-tick path serves recordings.
"""

from __future__ import annotations

import math
import types
from collections.abc import Callable
from typing import Any

import numpy as np
from footbot_sim._kernels import (
    CONTACT_SCRATCH_CELLS,
    Drive,
    Geometry,
    Motion,
    Poses,
    Readings,
    Sensing,
    Status,
    move_robot,
    sense_robot,
)
from numba import njit, prange

from neatgru_controller.batched_kernel import Program, State, Topology, activate_robot
from neatgru_controller.policy import WHEEL_GAIN_CM_S, WHEEL_OFFSET_CM_S
from neatgru_controller.policy_kernel import fill_input_row

# controller: use_bearing (the inputs include bearing and rays), n_inputs
Controller = tuple[bool, int]
# episode outputs: wheels [N, 2] (the last command, scratch), non_finite [N] (ticks with a NaN/inf command)
EpisodeOutputs = tuple[np.ndarray, np.ndarray]


@njit(cache=True)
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

    Tick 1 moves with the zero command in `wheels[k]`; then, until the robot is done: move and sense, map
    the readings to inputs, activate the network, command the wheels.
    """
    done = status[1]
    proximity, range_cm, bearing = readings
    use_bearing, _ = controller
    wheels, non_finite = outputs
    output_nodes = topology[8]
    g = network[0][k]
    act_k = network[1][k]
    out_left = output_nodes[g, 0]
    out_right = output_nodes[g, 1]
    while True:
        move_robot(k, geometry, poses, drive, status, wheels, motion, contact)
        sense_robot(k, geometry, poses, sensing, readings)
        if done[k]:
            return
        # proximity[k] is empty when the sensors have no rays (no-bearing); only bearing inputs read it.
        fill_input_row(range_cm[k], bearing[k], proximity[k], use_bearing, inputs_row)
        activate_robot(k, topology, program, network, inputs_row, sums)
        left = WHEEL_OFFSET_CM_S + WHEEL_GAIN_CM_S * act_k[out_left]
        right = WHEEL_OFFSET_CM_S + WHEEL_GAIN_CM_S * act_k[out_right]
        wheels[k, 0] = left
        wheels[k, 1] = right
        # A controller fault: the engine drives such a wheel at 0 cm/s; counted per robot.
        if not (math.isfinite(left) and math.isfinite(right)):
            non_finite[k] += 1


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
) -> None:
    """Every robot's whole episode, in place."""
    n_inputs = controller[1]
    max_nodes = network[2].shape[1]
    for k in prange(poses[1].shape[0]):
        inputs_row = np.empty(n_inputs)
        sums = np.empty(max_nodes)
        contact = np.empty((CONTACT_SCRATCH_CELLS, 6))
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
            inputs_row,
            sums,
            contact,
        )


def _compile(body: Callable[..., Any], name: str, *, parallel: bool) -> Any:
    """`body` under its own name (numba keys its disk cache by name and bytecode, not by the flags)."""
    func = types.FunctionType(body.__code__, body.__globals__, name)
    func.__qualname__ = name
    where = "threads over robots" if parallel else "on the calling thread"
    func.__doc__ = f"{(body.__doc__ or '').rstrip('.')} ({where})."
    return njit(cache=True, parallel=parallel)(func)


# One body compiled twice (threads for big batches, the calling thread for small ones): bit-identical.
run_episodes_threaded = _compile(_run_all, "run_episodes_threaded", parallel=True)
run_episodes_serial = _compile(_run_all, "run_episodes_serial", parallel=False)
