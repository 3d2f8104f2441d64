"""I-Bug carries its episode settings: with default EpisodeParams it still runs unclamped (as its bridge)."""

from __future__ import annotations

import numpy as np
from footbot_sim.engine import EpisodeParams
from footbot_sim.environment import generate_environment
from footbot_sim.episode import run_episodes
from footbot_sim.experiment import run_experiment
from footbot_sim.experiment_io import write_experiment_run
from footbot_sim.policy import episode_params_for
from footbot_sim.sensors import IBUG_24
from footbot_sim.world import WorldBatch
from ibug_controller.ibug import IBugPolicy


class ClampedIBug(IBugPolicy):
    episode_settings = {}  # what every caller had to undo by hand before


def _run(policy: IBugPolicy, params: EpisodeParams) -> tuple[np.ndarray, np.ndarray]:
    envs = [generate_environment(seed) for seed in (0, 3)]
    results = run_episodes(WorldBatch.from_environments(envs), IBUG_24, params, policy, np.arange(2))
    return results.steps, results.path_length_m


def test_default_params_run_ibug_unclamped() -> None:
    limit = EpisodeParams(time_limit_ticks=600)
    assert episode_params_for(IBugPolicy(), limit).max_wheel_cm_s is None
    default = _run(IBugPolicy(), limit)
    unclamped = _run(IBugPolicy(), EpisodeParams(time_limit_ticks=600, max_wheel_cm_s=None))
    np.testing.assert_array_equal(default[0], unclamped[0])
    np.testing.assert_array_equal(default[1], unclamped[1])
    clamped = _run(ClampedIBug(), limit)
    assert not np.array_equal(clamped[1], default[1])  # the clamp changes I-Bug's episodes


def test_experiment_summary_records_the_applied_params(tmp_path) -> None:
    envs = [generate_environment(1)]
    run = run_experiment(envs, IBugPolicy(), IBUG_24, EpisodeParams(time_limit_ticks=50), label="ibug")
    assert run.params.max_wheel_cm_s is None
    summary = write_experiment_run(tmp_path, run, render=False)
    assert summary["params"]["max_wheel_cm_s"] is None
