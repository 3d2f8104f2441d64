"""Work items: one JSON-able document, a generation's trials sent as their recipe, others inline."""

from __future__ import annotations

import json

import numpy as np
from evolution_manager.evaluation.genome_columns import genome_to_columns
from evolution_manager.evaluation.work import decode_outcomes, encode_trials, encode_work, run_work
from evolution_manager.experiment.tasks import make_task
from toy_components import ToyPopulation, ToyTask


def _strings(node: object) -> list[str]:
    if isinstance(node, str):
        return [node]
    if isinstance(node, dict):
        return [s for key, value in node.items() for s in (key, *_strings(value))]
    if isinstance(node, list):
        return [s for value in node for s in _strings(value)]
    return []


def test_explicit_trials_travel_inline_and_nothing_is_json_text() -> None:
    task = ToyTask(experiment="bearing", seed=11, n_trials=4, time_limit_ticks=10, success_radius_m=0.4)
    genomes = ToyPopulation(4, 1).ask()
    first, second = task.trials(1), task.trials(2)
    a, b, c = (
        encode_work(task, trials, g)
        for trials, g in ((first, genomes[:2]), (first, genomes[2:]), (second, genomes[:2]))
    )
    assert a["trials"] == b["trials"] == {"inline": encode_trials(first)}
    assert c["trials"] == {"inline": encode_trials(second)} != a["trials"]
    assert a["genomes"] == [genome_to_columns(g) for g in genomes[:2]]
    assert b["genomes"] == [genome_to_columns(g) for g in genomes[2:]]
    # No string in the item is itself a JSON document (no JSON inside JSON).
    for text in _strings(a):
        assert not text.lstrip().startswith(("{", "[")), text[:40]
    assert json.loads(json.dumps(a)) == a


def test_a_generation_travels_as_its_recipe_and_the_worker_rebuilds_it(genomes_dir) -> None:
    from neatgru_controller.formats import load_genome

    task = make_task("bearing", seed=4, n_trials=2, time_limit_s=20.0)
    trials = task.trials(3)
    genomes = [load_genome(genomes_dir / "bearing_neat_gru" / "g1")]
    request = encode_work(task, 3, genomes)
    assert request["trials"] == {"generation": 3}  # no environments in the item
    rebuilt = task.trials(3, with_astar=False)
    assert np.isnan(rebuilt.astar_m).all()
    for a, b in zip(trials.environments, rebuilt.environments, strict=True):
        np.testing.assert_array_equal(a.pixels, b.pixels)
    direct = task.simulate(genomes, trials)
    remote = decode_outcomes(run_work(json.loads(json.dumps(request))))
    for name in ("success", "collided", "steps", "path_length_m", "final_distance_m"):
        np.testing.assert_array_equal(getattr(remote, name), getattr(direct, name))
