"""Genome episodes on either driver: the per-tick loop or the whole-episode kernel, with one result.

`run_genome_episodes(..., path="episode")` runs every robot's whole episode in one numba call
(`episode_kernel`); `path="per-tick"` is `footbot_sim.episode.run_episodes` with the `GenomePolicy`, which
also records trajectories. Both give the same `EpisodeResults`, bit for bit. `EPISODE_PATHS` names them;
`default_episode_path()` is "episode" unless `$NEATNAV_EPISODE_PATH` says otherwise (a setting of where
the work runs, like the backend: it never changes a result, so runs do not record it).
"""

from __future__ import annotations

import os
from typing import Any

import numba
import numpy as np
from footbot_sim.engine import EpisodeParams, contact_scratch, kernel_arguments, new_state
from footbot_sim.episode import EpisodeResults, run_episodes
from footbot_sim.policy import BatchedPolicy, episode_params_for
from footbot_sim.sensors import SensorConfig
from footbot_sim.world import WorldBatch

from neatgru_controller.policy import GenomePolicy, network_inputs

EPISODE_PATHS = ("episode", "per-tick")
EPISODE_PATH_ENV = "NEATNAV_EPISODE_PATH"
# Whole episodes differ in length (a robot that arrives early stops): threads take robots a few at a
# time, so that one thread does not keep the slow half of the batch.
ROBOTS_PER_GRAB = 4
# Below this many robots the threads' start-up costs more than it shares (as in the engine).
PARALLEL_MIN_ROBOTS = 16


def check_episode_path(path: str, source: str = "path") -> str:
    """`path` if it names a driver; ValueError naming `source` and the choices otherwise."""
    if path not in EPISODE_PATHS:
        raise ValueError(
            f"{source}: unknown episode path {path!r} (expected one of {', '.join(EPISODE_PATHS)})"
        )
    return path


def default_episode_path() -> str:
    """The driver for evaluations that record no trajectories: `$NEATNAV_EPISODE_PATH`, else "episode"."""
    return check_episode_path(os.environ.get(EPISODE_PATH_ENV, "episode"), f"${EPISODE_PATH_ENV}")


def run_genome_episodes(
    worlds: WorldBatch,
    sensors: SensorConfig,
    params: EpisodeParams,
    policy: BatchedPolicy,
    world_index: Any,
    *,
    start: Any = None,
    path: str | None = None,
    record_trajectories: bool = False,
) -> EpisodeResults:
    """One episode per robot in world `world_index[r]`, as `footbot_sim.episode.run_episodes`.

    `path`: "episode" (the whole-episode kernel), "per-tick" (`run_episodes`), None for
    `default_episode_path()`.
    The kernel runs a `GenomePolicy` (robot r runs network `policy.net_index[r]`); any other policy, and
    any run that records trajectories, takes the per-tick path.
    """
    path = default_episode_path() if path is None else check_episode_path(path)
    if path == "per-tick" or record_trajectories or not isinstance(policy, GenomePolicy):
        return run_episodes(
            worlds, sensors, params, policy, world_index, start=start, record_trajectories=record_trajectories
        )
    params = episode_params_for(policy, params)
    state = new_state(worlds, world_index, start)
    n = state.n
    if n != policy.net_index.shape[0]:
        raise ValueError(f"policy built for {policy.net_index.shape[0]} robots, {n} world indices given")
    arguments = kernel_arguments(worlds, sensors, params, state)
    # The per-tick path checks the readings against the networks' inputs on its first tick: so do we.
    network_inputs(_FirstReadings(arguments.readings), policy.io, policy.batch.n_inputs)
    network = policy.reset(n)
    wheels = np.zeros((n, 2), dtype=np.float64)
    non_finite = np.zeros(n, dtype=np.int32)
    batch = policy.batch
    program = batch.settled_program.arrays
    controller = (bool(policy.io.uses_bearing), int(batch.n_inputs))
    groups = (
        arguments.geometry,
        arguments.poses,
        arguments.drive,
        arguments.status,
        arguments.motion,
        arguments.sensing,
        arguments.readings,
        batch.topology,
        program,
        network.arrays,
        controller,
        (wheels, non_finite),
        (np.empty((n, batch.n_inputs)), np.empty((n, batch.max_nodes)), contact_scratch(n)),
    )
    from neatgru_controller import episode_kernel

    if n >= PARALLEL_MIN_ROBOTS and numba.get_num_threads() > 1:
        with numba.parallel_chunksize(ROBOTS_PER_GRAB):
            episode_kernel.run_episodes_threaded(*groups)
    else:
        episode_kernel.run_episodes_serial(*groups)
    return EpisodeResults.of_finished(worlds, state, non_finite)


class _FirstReadings:
    """The reading buffers as `network_inputs` reads an observation (for its shape checks)."""

    def __init__(self, readings: tuple[np.ndarray, ...]) -> None:
        self.proximity, self.range_cm, self.bearing = readings
