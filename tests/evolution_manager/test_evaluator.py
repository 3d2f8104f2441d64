"""The Evaluator interface: backends agree exactly; work items round-trip; bad names are errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from evolution_manager.evaluation.chunked import split_evenly
from evolution_manager.evaluation.evaluator import make_evaluator
from evolution_manager.evaluation.processes import ProcessEvaluator
from evolution_manager.evaluation.work import decode_outcomes, encode_work, run_work
from toy_components import ToyPopulation, ToyTask


def _task() -> ToyTask:
    return ToyTask(experiment="bearing", seed=11, n_trials=4, time_limit_ticks=10, success_radius_m=0.4)


def test_split_evenly_covers_everything() -> None:
    assert split_evenly(7, 2) == [(0, 4), (4, 7)]
    assert split_evenly(1, 4) == [(0, 1)]
    assert split_evenly(0, 2) == []


def test_work_item_round_trip_is_exact() -> None:
    task, genomes = _task(), ToyPopulation(5, 1).ask()
    trials = task.trials(3)
    direct = task.simulate(genomes, trials)
    # What the ROS transport does: the work item and the reply each pass through one JSON document.
    request = json.loads(json.dumps(encode_work(task, trials, genomes)))
    via_json = decode_outcomes(json.loads(json.dumps(run_work(request))))
    np.testing.assert_array_equal(via_json.final_distance_m, direct.final_distance_m)
    np.testing.assert_array_equal(via_json.success, direct.success)


def test_inprocess_and_processes_give_identical_fitness() -> None:
    task, genomes = _task(), ToyPopulation(9, 2).ask()
    inprocess = make_evaluator("inprocess").evaluate(genomes, task, generation=5)
    with ProcessEvaluator(workers=2) as evaluator:
        parallel = evaluator.evaluate(genomes, task, generation=5)
        again = evaluator.evaluate(genomes, task, generation=6)
        assert parallel.per_trial.shape == (9, 4) and not hasattr(evaluator, "last")  # no side channel
    np.testing.assert_array_equal(parallel.fitness, inprocess.fitness)
    np.testing.assert_array_equal(parallel.per_trial, inprocess.per_trial)
    assert not np.array_equal(again.fitness, inprocess.fitness)  # a new generation brings new trials


def test_unknown_backend_and_bad_work_items() -> None:
    with pytest.raises(ValueError, match="backend: unknown value 'gpu'"):
        make_evaluator("gpu")
    with pytest.raises(ValueError, match="work item: malformed"):
        run_work({"format": "neatnav-eval-work"})
    with pytest.raises(ValueError, match="not a neatnav Task"):
        run_work({"format": "neatnav-eval-work", "task_class": "os:system", "task": {}})


def test_ros_backend_plugs_into_the_client_contract(monkeypatch: pytest.MonkeyPatch) -> None:
    """The `ros` backend only needs RosEvaluationClient(workers).run(list[dict]) -> list[dict] + close()."""
    import sys
    import types

    calls: list[int] = []

    class FakeClient:
        def __init__(self, workers: int) -> None:
            self.workers = workers

        def run(self, requests: list[dict]) -> list[dict]:
            calls.append(len(requests))
            return [run_work(r) for r in requests]  # what each worker node does with its request

        def close(self) -> None:
            calls.append(-1)

    module = types.ModuleType("evolution_manager.ros.evaluation_client")
    module.RosEvaluationClient = FakeClient  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "evolution_manager.ros.evaluation_client", module)
    task, genomes = _task(), ToyPopulation(7, 3).ask()
    with make_evaluator("ros", workers=3) as ros:
        got = ros.evaluate(genomes, task, generation=2)
    np.testing.assert_array_equal(got, make_evaluator("inprocess").evaluate(genomes, task, generation=2))
    assert calls == [3, -1]
