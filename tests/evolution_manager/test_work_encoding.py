"""Work items reuse the trial set's JSON only for the very same trial set."""

from __future__ import annotations

import json

from evolution_manager.evaluation.genome_columns import genome_to_columns
from evolution_manager.evaluation.work import encode_trials, encode_work
from toy_components import ToyPopulation, ToyTask


def test_trials_are_encoded_once_per_trial_set_and_spliced_in_exactly() -> None:
    task = ToyTask(experiment="bearing", seed=11, n_trials=4, time_limit_ticks=10, success_radius_m=0.4)
    genomes = ToyPopulation(4, 1).ask()
    first, second = task.trials(1), task.trials(2)
    a = json.loads(encode_work(task, first, genomes[:2]))
    b = json.loads(encode_work(task, first, genomes[2:]))
    c = json.loads(encode_work(task, second, genomes[:2]))
    assert a["trials"] == b["trials"] == json.loads(json.dumps(encode_trials(first)))
    assert c["trials"] == json.loads(json.dumps(encode_trials(second))) != a["trials"]
    assert a["genomes"] == [genome_to_columns(g) for g in genomes[:2]]
    assert b["genomes"] == [genome_to_columns(g) for g in genomes[2:]]
