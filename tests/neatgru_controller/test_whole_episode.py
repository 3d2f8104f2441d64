"""The whole-episode kernel against the per-tick path: every result bit for bit, serial and threaded.

Random genomes of both experiments (NEAT and NEAT-GRU, grown to hidden and GRU nodes), the authors'
NEAT-GRU winners (which reach goals, so successes are compared too), 20 kim mazes, full 3000-tick
episodes.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numba
import numpy as np
import pytest
from evolution_manager.experiment.tasks import no_bearing_environments
from footbot_sim.engine import EpisodeParams
from footbot_sim.environment import load_environment
from footbot_sim.envset import environment_files
from footbot_sim.world import WorldBatch
from neatgru_controller.config import PRESETS
from neatgru_controller.episodes import (
    EPISODE_PATH_ENV,
    default_episode_path,
    run_genome_episodes,
)
from neatgru_controller.formats import load_genome
from neatgru_controller.genome import Genome, NodeKind
from neatgru_controller.policy import GenomePolicy
from neatgru_controller.population import Population, start_genome
from neatgru_controller.task_io import task_io

FIELDS = ("success", "collided", "steps", "path_length_m", "final_distance_m", "world_index")


def grown(n_inputs: int, gru: bool, seed: int, n: int = 6, generations: int = 40) -> list[Genome]:
    """Genomes grown by structural mutations (random fitness): hidden nodes, and GRU nodes with `gru`."""
    config = PRESETS["ap_35"].replace(
        pop_size=24,
        mutate_add_node_prob=0.3,
        mutate_add_gru_node_prob=0.3 if gru else 0.0,
        mutate_add_link_prob=0.3,
    )
    population = Population(config, seed, start=start_genome(n_inputs - 1, 2))
    rng = np.random.default_rng(seed)
    for _ in range(generations):
        population.tell(rng.random(len(population.ask())).tolist())
    genomes = sorted(population.ask(), key=lambda g: -len(g.nodes))[:n]
    kinds = {node.kind for g in genomes for node in g.nodes}
    assert NodeKind.HIDDEN in kinds or NodeKind.GRU in kinds, "no genome grew a hidden node"
    if gru:
        assert any(node.gru is not None for g in genomes for node in g.nodes), "no GRU node grew"
    return genomes


@contextmanager
def numba_threads(n: int) -> Iterator[None]:
    before = numba.get_num_threads()
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))
    try:
        yield
    finally:
        numba.set_num_threads(before)


def run_both(
    genomes: list[Genome], experiment: str, envs: list, start: np.ndarray | None, params: EpisodeParams
) -> dict[str, object]:
    worlds = WorldBatch.from_environments(envs)
    n_envs = len(envs)
    net_index = np.repeat(np.arange(len(genomes), dtype=np.int32), n_envs)
    world_index = np.tile(np.arange(n_envs, dtype=np.int32), len(genomes))
    starts = None if start is None else np.tile(start, (len(genomes), 1))
    sensors = task_io(experiment).sensor_config
    results = {}
    for label, path, threads in (
        ("per-tick", "per-tick", 2),
        ("episode serial", "episode", 1),
        ("episode threaded", "episode", 2),
    ):
        policy = GenomePolicy.from_genomes(genomes, net_index, experiment)
        with numba_threads(threads):
            results[label] = run_genome_episodes(
                worlds, sensors, params, policy, world_index, start=starts, path=path
            )
    return results


def assert_identical(results: dict[str, object]) -> None:
    reference = results["per-tick"]
    for label, got in results.items():
        for name in (*FIELDS, "non_finite_commands"):
            expected = getattr(reference, name)
            actual = getattr(got, name)
            assert actual.dtype == expected.dtype, (label, name)
            # Bit for bit: compare the bytes, so -0.0 / 0.0 and NaN payloads count too.
            assert actual.tobytes() == expected.tobytes(), f"{label}: field {name} differs"


@pytest.fixture(scope="module")
def kim20(kim209_dir: Path) -> list:
    return [load_environment(p) for p in environment_files([kim209_dir])[:20]]


def test_bearing_genomes_are_bit_identical_on_20_kim_mazes(kim20: list, genomes_dir: Path) -> None:
    genomes = grown(16, gru=False, seed=3) + grown(16, gru=True, seed=4)
    genomes += [load_genome(genomes_dir / "bearing_neat_gru" / name) for name in ("g1", "g3")]
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=3000)
    results = run_both(genomes, "bearing", kim20, None, params)
    assert_identical(results)
    reference = results["per-tick"]
    # Not trivially equal: successes, failures, crashes and full-length episodes all occur.
    assert reference.success.any() and not reference.success.all()
    assert reference.collided.any() and (reference.steps == 3000).any()


def test_no_bearing_genomes_are_bit_identical() -> None:
    genomes = grown(2, gru=False, seed=5) + grown(2, gru=True, seed=6)
    envs = no_bearing_environments()
    params = EpisodeParams(success_radius_m=0.32, time_limit_ticks=800)
    results = run_both(genomes, "no-bearing", envs, None, params)
    assert_identical(results)
    assert np.unique(results["per-tick"].final_distance_m).size > 1


def test_non_finite_outputs_drive_at_zero_and_are_counted_on_both_paths(kim20: list) -> None:
    genome = grown(16, gru=True, seed=7, n=1)[0]
    # An infinite weight on a proximity input, which reads 0 away from walls: inf * 0 = NaN outputs there.
    ray_input = genome.input_ids[-1]
    output = genome.output_ids[0]
    innovation = max(g.innovation for g in genome.connections) + 1
    genes = [g for g in genome.connections if not (g.in_id == ray_input and g.out_id == output)]
    broken = dataclasses.replace(
        genome,
        connections=[
            *genes,
            dataclasses.replace(
                genes[0], innovation=innovation, in_id=ray_input, out_id=output, weight=math.inf, enabled=True
            ),
        ],
    )
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=300)
    results = run_both([broken, genome], "bearing", kim20[:4], None, params)
    assert_identical(results)
    counted = results["per-tick"].non_finite_commands
    assert counted[:4].min() > 0 and counted[4:].max() == 0


def test_recording_trajectories_takes_the_per_tick_path(kim20: list) -> None:
    genomes = grown(16, gru=True, seed=8, n=2)
    worlds = WorldBatch.from_environments(kim20[:2])
    policy = GenomePolicy.from_genomes(genomes, [0, 0, 1, 1], "bearing")
    sensors = task_io("bearing").sensor_config
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=50)
    recorded = run_genome_episodes(
        worlds, sensors, params, policy, [0, 1, 0, 1], path="episode", record_trajectories=True
    )
    assert recorded.trajectories is not None and len(recorded.trajectories) == 4
    policy = GenomePolicy.from_genomes(genomes, [0, 0, 1, 1], "bearing")
    plain = run_genome_episodes(worlds, sensors, params, policy, [0, 1, 0, 1], path="episode")
    assert plain.trajectories is None
    assert plain.path_length_m.tobytes() == recorded.path_length_m.tobytes()


def test_the_path_is_chosen_by_name_and_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(EPISODE_PATH_ENV, raising=False)
    assert default_episode_path() == "episode"
    monkeypatch.setenv(EPISODE_PATH_ENV, "per-tick")
    assert default_episode_path() == "per-tick"
    monkeypatch.setenv(EPISODE_PATH_ENV, "fast")
    with pytest.raises(ValueError, match=r"NEATNAV_EPISODE_PATH.*'fast'.*episode, per-tick"):
        default_episode_path()
